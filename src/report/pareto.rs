//! §§5, 6: a stiffer bellows gives more forward locomotion and less curvature, more friction
//! less locomotion and more curvature (the paper's Figs. 14 and 15).

use rayon::prelude::*;
use std::fmt::Write as _;

use super::stats::{reversals, spearman};
use super::{Claim, Model, Section, Verdict, Writer, quote};
use crate::figures::build::SweepSpec;
use crate::figures::{Figure, FigureError, FigureId, FigureInputs};
use crate::model::design::{SweepPoint, sweep, sweep_values};
use crate::model::params::fmt_num;
use crate::model::robot::{DesignMetrics, Gait, Robot};
use crate::model::robust::{DEFAULT_SEED, Robust, RobustError, robust_batch};

/// What the paper says of one sweep, and how the report shows it.
struct Said {
    id: FigureId,
    /// The values of the parameter in the section's table.
    table_values: &'static [f64],
    /// Whether D and κ should rise with the parameter.
    more_d: bool,
    more_k: bool,
    sym: &'static str,
    /// The unit as the table's heading writes it.
    unit: &'static str,
    quote: &'static str,
}

fn said(claim: Claim) -> Said {
    match claim {
        Claim::ParetoBellows => Said {
            id: FigureId::ParetoBellows,
            table_values: &[0.0, 10.0, 20.0, 30.0, 40.0, 50.0],
            more_d: true,
            more_k: false,
            sym: "k_b",
            unit: " (N/m)",
            quote: "As the bellows stiffness is increased, the robot can achieve further forward\n\
                 locomotion, as shown by the simulations run using the dynamic model and\n\
                 presented in figure 14. However, the increased forward locomotion is\n\
                 accompanied by a decrease in the turning curvature of the robot.",
        },
        _ => Said {
            id: FigureId::ParetoFriction,
            table_values: &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0],
            more_d: false,
            more_k: true,
            sym: "μ",
            unit: "",
            quote: "Figure 15 is the Pareto front for the anisotropic feet design, demonstrating\n\
                 that higher friction impedes the forward locomotion of the robot, but allows for\n\
                 a tighter turning radius.",
        },
    }
}

/// How the largest jumps of κ over a sweep line up with jumps of the two towers.
struct Jumps {
    largest: usize,
    top: f64,
    one: usize,
    both: usize,
    neither: usize,
    slow_deg: f64,
    fast_deg: f64,
}

/// The figure's sweep, the section's table, and the trends read from them.
pub(super) struct Numbers {
    claim: Claim,
    said: Said,
    fig: (String, Figure),
    spec: SweepSpec,
    /// The sweep's values of the parameter, and at each: D, κ, |ψ| and the chord the front
    /// plate travels over a left-gait cycle.
    values: Vec<f64>,
    points: Vec<SweepPoint>,
    kv: Vec<f64>,
    psi: Vec<f64>,
    /// The designs of the section's table.
    table: Vec<SweepPoint>,
    /// Rank correlations: of D and of κ with the parameter, of D with κ, of |ψ| with the
    /// chord, and of |ψ| with the parameter.
    rd: f64,
    rk: f64,
    r_dk: f64,
    r_pc: f64,
    r_psi: f64,
    /// Where κ does not follow the claim: how its jumps line up with the towers'.
    jumps: Option<Jumps>,
    /// The same sweep as built: the designs, and the rank correlations with the parameter of
    /// the mean D and the mean κ over each design's tolerances.
    built: Built,
}

/// Designs and samples of the report's sweeps as built.
pub const BUILT_DESIGNS: usize = 64;
pub const BUILT_SAMPLES: usize = 32;

/// The claim's trends for the expected values as built.
struct Built {
    rd: f64,
    rk: f64,
}

/// A trend as claimed: a rank correlation of at least 0.5 in the claimed direction.
fn agrees(r: f64, more: bool) -> bool {
    if more { r >= 0.5 } else { r <= -0.5 }
}

pub(super) fn compute(m: &Model, claim: Claim) -> Result<Numbers, FigureError> {
    let p = m.p;
    let said = said(claim);
    let inputs = FigureInputs::new(p.clone());
    let spec = match claim {
        Claim::ParetoBellows => inputs.bellows_sweep,
        _ => inputs.friction_sweep,
    };
    let fig = m.figure(said.id)?;
    let values = sweep_values(spec.range.0, spec.range.1, spec.steps);
    let points = sweep(p, &spec.key, &values)?;
    let table = sweep(p, &spec.key, said.table_values)?;
    let col = |g: fn(&DesignMetrics) -> f64| -> Vec<f64> {
        points
            .iter()
            .map(|pt: &SweepPoint| g(&pt.metrics))
            .collect()
    };
    let (dv, kv, psi) = (
        col(|m| m.forward_mm),
        col(|m| m.curvature_per_m),
        col(|m| m.heading_rad.abs()),
    );
    let chord = col(|m| {
        if m.radius_mm.is_finite() {
            2.0 * m.radius_mm * (m.heading_rad.abs() / 2.0).sin()
        } else {
            0.0
        }
    });
    let (rd, rk) = (spearman(&values, &dv), spearman(&values, &kv));
    let built_values = sweep_values(spec.range.0, spec.range.1, BUILT_DESIGNS);
    let designs: Vec<crate::model::params::Params> = built_values
        .iter()
        .map(|&v| p.with_value(&spec.key, v))
        .collect::<Result<_, _>>()?;
    let robust = robust_batch(&designs, BUILT_SAMPLES, DEFAULT_SEED, &|| {}, &|| false).map_err(
        |e| match e {
            RobustError::Cancelled => FigureError::Cancelled,
            RobustError::Param(pe) => FigureError::from(pe),
        },
    )?;
    let mean = |f: fn(&Robust) -> f64| robust.iter().map(f).collect::<Vec<_>>();
    let built = Built {
        rd: spearman(&built_values, &mean(|r| r.forward_mm.mean)),
        rk: spearman(&built_values, &mean(|r| r.curvature_per_m.mean)),
    };
    let jumps = if agrees(rk, said.more_k) {
        None
    } else {
        Some(jumps(m, &spec.key, &values, &kv)?)
    };
    Ok(Numbers {
        claim,
        r_dk: spearman(&dv, &kv),
        r_pc: spearman(&psi, &chord),
        r_psi: spearman(&values, &psi),
        said,
        fig,
        spec,
        values,
        points,
        kv,
        psi,
        table,
        rd,
        rk,
        jumps,
        built,
    })
}

/// The largest jumps of κ over a sweep, against jumps of the left gait's two towers'
/// expansions (a jump: a change between neighbouring designs more than five times the
/// median change).
fn jumps(m: &Model, key: &str, values: &[f64], kappa: &[f64]) -> Result<Jumps, FigureError> {
    let (slow, fast): (Vec<f64>, Vec<f64>) = Gait::Left.schedule_rad().into_iter().unzip();
    let ys: Vec<(f64, f64)> = values
        .par_iter()
        .map(|&v| {
            let r = Robot::new(&m.p.with_value(key, v)?);
            let y = |t: &[f64]| -> Result<f64, FigureError> {
                Ok(r.tower_run(t)?.last().map_or(0.0, |s| s.x[0]))
            };
            Ok((y(&slow)?, y(&fast)?))
        })
        .collect::<Result<_, FigureError>>()?;
    let jumped = |y: Vec<f64>| -> Vec<bool> {
        let d: Vec<f64> = y.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
        let mut sorted = d.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
        d.iter().map(|&x| x > 5.0 * median).collect()
    };
    let js = jumped(ys.iter().map(|y| y.0).collect());
    let jf = jumped(ys.iter().map(|y| y.1).collect());
    let dk: Vec<f64> = kappa.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let mut idx: Vec<usize> = (0..dk.len()).collect();
    idx.sort_by(|&a, &b| dk[b].total_cmp(&dk[a]));
    idx.truncate(5);
    let mut j = Jumps {
        largest: idx.len(),
        top: idx.first().map_or(0.0, |&i| dk[i]),
        one: 0,
        both: 0,
        neither: 0,
        slow_deg: slow.last().map_or(0.0, |x| x.to_degrees()),
        fast_deg: fast.last().map_or(0.0, |x| x.to_degrees()),
    };
    for i in idx {
        match (js[i], jf[i]) {
            (true, true) => j.both += 1,
            (false, false) => j.neither += 1,
            _ => j.one += 1,
        }
    }
    Ok(j)
}

impl Numbers {
    /// Whether D and κ follow the claim.
    fn ok(&self) -> (bool, bool) {
        (
            agrees(self.rd, self.said.more_d),
            agrees(self.rk, self.said.more_k),
        )
    }

    /// Whether the mean D and mean κ as built follow the claim.
    fn ok_built(&self) -> (bool, bool) {
        (
            agrees(self.built.rd, self.said.more_d),
            agrees(self.built.rk, self.said.more_k),
        )
    }

    fn verdict_built(&self) -> Verdict {
        match self.ok_built() {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        }
    }

    fn verdict(&self) -> Verdict {
        match self.ok() {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        }
    }
}

/// The word for a rank correlation's trend.
fn trend(r: f64) -> &'static str {
    if r >= 0.5 {
        "rises"
    } else if r <= -0.5 {
        "falls"
    } else {
        "shows no clear trend"
    }
}

pub(super) fn text(n: &Numbers, w: &Writer) -> Section {
    let f = w.f;
    let Said {
        more_d,
        more_k,
        sym,
        unit,
        ..
    } = n.said;
    let (ok_d, ok_k) = n.ok();
    let verdict = n.verdict();
    let (rd, rk, kv) = (n.rd, n.rk, &n.kv);
    let n_opt = n.points.iter().filter(|pt| pt.pareto).count();
    let (k_lo, k_hi) = kv
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &k| {
            (a.min(k), b.max(k))
        });
    let mut b = quote(n.said.quote);
    let _ = write!(
        b,
        "\nThe claim: a higher {sym} gives {} forward locomotion D and {} turning curvature \
         κ, so that the designs form a trade-off (a Pareto front) between the two.\n\n",
        if more_d { "more" } else { "less" },
        if more_k { "more" } else { "less" },
    );
    b.push_str(&w.embed(&n.fig));
    let _ = write!(b, "| {sym}{unit} |");
    for pt in &n.table {
        let _ = write!(b, " {} |", fmt_num(pt.value));
    }
    b.push_str("\n|---|");
    b.push_str(&"---|".repeat(n.table.len()));
    b.push_str("\n| D (mm) |");
    for pt in &n.table {
        let _ = write!(b, " {} |", f.n(pt.metrics.forward_mm));
    }
    b.push_str("\n| ψ (°) |");
    for pt in &n.table {
        let _ = write!(b, " {} |", f.n(pt.metrics.heading_rad.to_degrees()));
    }
    b.push_str("\n| κ (1/m) |");
    for pt in &n.table {
        let _ = write!(b, " {} |", f.n(pt.metrics.curvature_per_m));
    }
    let _ = write!(
        b,
        "\n\nOver the figure's {} designs from {sym} = {} to {}: rank correlation with \
         {sym} of D {} and of κ {}; of D with κ {} (a trade-off would make it negative); \
         {} designs are non-dominated; κ lies between {} and {} 1/m and changes direction \
         {} times.\n\n",
        n.values.len(),
        fmt_num(n.spec.range.0),
        fmt_num(n.spec.range.1),
        f.d(rd, 2),
        f.d(rk, 2),
        f.d(n.r_dk, 2),
        n_opt,
        f.n(k_lo),
        f.n(k_hi),
        reversals(kv),
    );
    let said = |ok: bool, more: bool| {
        if ok {
            "as the paper says".to_string()
        } else {
            format!(
                "the paper: it should {}",
                if more { "rise" } else { "fall" }
            )
        }
    };
    let _ = write!(
        b,
        "**Verdict: {}.** D {} with {sym} ({}); κ {} ({}).",
        verdict.word(),
        trend(rd),
        said(ok_d, more_d),
        trend(rk),
        said(ok_k, more_k),
    );
    if !ok_k {
        let (psi_lo, psi_hi) = n
            .psi
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, c), &x| (a.min(x), c.max(x)));
        let _ = write!(
            b,
            " In this model a turn comes only from the difference between the two towers' \
             extensions: over the sweep the heading ψ {} (between {}° and {}°) and the \
             chord c the front plate travels {} (rank correlation of ψ and c {}); κ = \
             2 sin(ψ/2)/c, their ratio, follows neither: its rank correlation with {sym} is \
             {} against {} for ψ.",
            trend(n.r_psi),
            f.n(psi_lo.to_degrees()),
            f.n(psi_hi.to_degrees()),
            if n.r_pc >= 0.5 {
                "grows and shrinks with it"
            } else {
                "does not simply follow it"
            },
            f.d(n.r_pc, 2),
            f.d(rk, 2),
            f.d(n.r_psi, 2),
        );
    }
    if let Some(j) = &n.jumps {
        let _ = write!(
            b,
            " κ jumps between neighbouring designs: of its {} largest jumps (up to {} 1/m), \
             {} coincide with a jump of the expansion of one of the left gait's towers \
             only (the slow one, turned to {}°, or the fast one, to {}°), {} with a jump of \
             both and {} with neither{}{}. The model is reported as it is, not tuned to the \
             paper's front.",
            j.largest,
            f.n(j.top),
            j.one,
            fmt_num(j.slow_deg),
            fmt_num(j.fast_deg),
            j.both,
            j.neither,
            if j.one + j.both >= 4 {
                ": its largest changes come with discrete jumps of the towers' expansions \
                 (the stall/snap events of the closing section), not with a trend"
            } else {
                ""
            },
            if j.one + j.both >= 4 && j.one > j.both {
                format!(
                    ", mostly where one tower crosses such an event at a value of {sym} \
                     where the other does not"
                )
            } else {
                String::new()
            },
        );
    }
    let built = n.verdict_built();
    let _ = write!(
        b,
        "\n\n**As built** (the mean over {BUILT_SAMPLES} samples of the design's tolerances, the \
         same sample offsets for each of {BUILT_DESIGNS} designs from {sym} = {} to {}): the \
         expected D {} with {sym} (rank correlation {}) and the expected κ {} ({}): **{}**.",
        fmt_num(n.spec.range.0),
        fmt_num(n.spec.range.1),
        trend(n.built.rd),
        f.d(n.built.rd, 2),
        trend(n.built.rk),
        f.d(n.built.rk, 2),
        built.word(),
    );
    b.push('\n');
    let as_built = Some((
        built,
        format!(
            "mean D {} ({}), mean κ {} ({})",
            trend(n.built.rd),
            f.d(n.built.rd, 2),
            trend(n.built.rk),
            f.d(n.built.rk, 2)
        ),
    ));
    let finding = format!(
        "D {} (rank corr. {}), κ {} (rank corr. {})",
        trend(rd),
        f.d(rd, 2),
        trend(rk),
        f.d(rk, 2)
    );
    Section {
        claim: n.claim,
        verdict,
        as_built,
        finding,
        body: b,
        figures: vec![n.fig.clone()],
    }
}
