//! The closing section: how close the defaults sit to the drive's stall/snap boundary.

use std::fmt::Write as _;

use super::Fmt;
use crate::figures::FigureError;
use crate::model::params::{ParamSpec, Params, fmt_num};
use crate::model::robot::{DesignMetrics, Robot};

/// The parameters changed, each by ±4 %.
const KEYS: [&str; 4] = [
    "drive.stiffness_nmm_per_rad",
    "feet.mu",
    "bellows.preload_mm",
    "bellows.stiffness_n_per_m",
];

/// One parameter changed by −4 % and +4 %.
struct Row {
    spec: &'static ParamSpec,
    value: f64,
    /// Relative change of D and of κ at −4 % and +4 %, %; NaN where the value is not allowed.
    d_rel: [f64; 2],
    k_rel: [f64; 2],
}

/// The design's D and κ, and how they move with each parameter.
pub(super) struct Numbers {
    base: DesignMetrics,
    rows: Vec<Row>,
}

pub(super) fn compute(p: &Params) -> Result<Numbers, FigureError> {
    let base = Robot::new(p).metrics()?;
    let mut rows = Vec::new();
    for key in KEYS {
        let Some(spec) = ParamSpec::find(key) else {
            continue;
        };
        let value = p.value_of(key).unwrap_or(f64::NAN);
        let mut d_rel = [f64::NAN; 2];
        let mut k_rel = [f64::NAN; 2];
        for (i, factor) in [0.96, 1.04].into_iter().enumerate() {
            if let Ok(q) = p.with_value(key, value * factor) {
                let m = Robot::new(&q).metrics()?;
                d_rel[i] = 100.0 * (m.forward_mm - base.forward_mm) / base.forward_mm;
                k_rel[i] = 100.0 * (m.curvature_per_m - base.curvature_per_m)
                    / base.curvature_per_m.abs().max(1e-12);
            }
        }
        rows.push(Row {
            spec,
            value,
            d_rel,
            k_rel,
        });
    }
    Ok(Numbers { base, rows })
}

impl Row {
    /// The largest relative change of D over the parameter's relative change (4 %).
    fn elasticity(&self) -> f64 {
        self.d_rel.iter().fold(0.0f64, |m, x| m.max(x.abs())) / 4.0
    }
}

pub(super) fn text(n: &Numbers, f: &Fmt) -> String {
    let mut s = String::from(
        "\n## Where the defaults sit\n\n\
         Several verdicts above turn on discrete events: whether a cell completes its snap \
         within its Δθ, or is handed over part-way. Changing one parameter by 4 % at a time:\n\n\
         | parameter | −4 %: D change | +4 %: D change | −4 %: κ change | +4 %: κ change |\n\
         |---|---|---|---|---|\n",
    );
    for r in &n.rows {
        let cells: Vec<String> = r
            .d_rel
            .iter()
            .chain(&r.k_rel)
            .map(|x| {
                if x.is_finite() {
                    format!("{} %", f.d(*x, 2))
                } else {
                    "—".into()
                }
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} = {} | {} |",
            r.spec.axis_label(),
            fmt_num(r.value),
            cells.join(" | ")
        );
    }
    let steep: Vec<String> = n
        .rows
        .iter()
        .filter(|r| r.elasticity() >= 2.0)
        .map(|r| format!("{} (×{})", r.spec.symbol, f.d(r.elasticity(), 2)))
        .collect();
    let _ = write!(
        s,
        "\nAt these parameters D = {} mm and κ = {} 1/m. {} See `docs/model.md` §10 and \
         `assets/CALIBRATION.md`.\n",
        f.n(n.base.forward_mm),
        f.n(n.base.curvature_per_m),
        if steep.is_empty() {
            "No parameter moves D by more than twice its own relative change: the design is not \
             at a regime boundary."
                .to_string()
        } else {
            format!(
                "D changes by more than twice the parameter's relative change for {}: the \
                 defaults sit near the boundary between stalling and snapping, where a few \
                 per cent decide whether a cell completes its snap. The trends of §§2, 5 and 6 \
                 are read over whole sweeps for that reason, not from neighbouring designs.",
                steep.join(", ")
            )
        },
    );
    s
}
