//! §2: the forward profile is a sequential repetition of the single-cell profile (the paper's
//! Fig. 8).

use std::fmt::Write as _;

use super::{Claim, Model, Section, Verdict, Writer, quote};
use crate::figures::{Figure, FigureError, FigureId};
use crate::model::params::fmt_num;
use crate::model::robot::Gait;
use crate::model::tower::{TowerState, TraceStep};

/// One step of the forward gait, one tower.
struct Step {
    /// Servo angle at the end of the step, degrees.
    phi_deg: f64,
    /// Dynamic expansion after the step, and what the step added, mm.
    y: f64,
    dy: f64,
    /// Kinematic expansion after the step, mm.
    kin: f64,
    /// The cells handed over during the step (1-based) and their extensions then, mm.
    cells: Vec<usize>,
    frozen: Vec<f64>,
    /// Extension carried into the next cell, mm.
    carried: f64,
    /// Share of the step's extension within 5° of servo rotation.
    share: f64,
    /// What the plate meets besides its cell at the start of the step, μN − K (y0 − y), mN.
    resistance_mn: f64,
}

/// The forward gait step by step, with the cell and the snap order.
pub(super) struct Numbers {
    fig: (String, Figure),
    /// Stroke S of a cell, mm, and its twist Δθ, degrees.
    stroke: f64,
    dtheta_deg: f64,
    /// The snap order, 1-based.
    order: Vec<usize>,
    /// Friction μN of one half plate, N.
    friction_n: f64,
    steps: Vec<Step>,
}

/// The share of a step's extension that happens within `window_deg` of servo rotation: the
/// largest rise of y over any servo interval that short, over the step's whole rise.
fn snap_share(steps: &[TraceStep], window_deg: f64) -> f64 {
    let pts: Vec<(f64, f64)> = steps
        .iter()
        .flat_map(|st| {
            (0..=20).map(move |i| {
                let t = st.step.t0 + (st.step.t1() - st.step.t0) * i as f64 / 20.0;
                (st.servo.phi(t).to_degrees(), st.step.at(t)[0])
            })
        })
        .collect();
    let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
        return 0.0;
    };
    let total = last.1 - first.1;
    if total <= 0.0 {
        return 0.0;
    }
    // φ only advances and y never falls back, so the best interval starting at a ends at the
    // last point within the window.
    let mut best: f64 = 0.0;
    let mut j = 0;
    for i in 0..pts.len() {
        j = j.max(i);
        while j + 1 < pts.len() && pts[j + 1].0 - pts[i].0 <= window_deg {
            j += 1;
        }
        best = best.max(pts[j].1 - pts[i].1);
    }
    best / total
}

pub(super) fn compute(m: &Model) -> Result<Numbers, FigureError> {
    let tower = &m.robot.tower;
    let cell = *tower.cell();
    let fig = m.figure(FigureId::GaitExpansion)?;
    let gait = m.robot.gait(Gait::Forward)?;
    // One tower through the forward gait, step by step, with its trace.
    let forces = tower.forces;
    let mut steps = Vec::new();
    let mut s: TowerState = tower.rest_state()?;
    for (k, &(phi, _)) in Gait::Forward.schedule_rad().iter().enumerate() {
        let (pos0, y0) = (s.pos, s.x[0]);
        let mut trace = Vec::new();
        tower.advance(&mut s, phi, Some(&mut trace))?;
        let handed: Vec<usize> = tower.order[pos0..s.pos].to_vec();
        steps.push(Step {
            phi_deg: phi.to_degrees(),
            y: gait[k + 1].dynamic.y_mm,
            dy: s.x[0] - y0,
            kin: gait[k + 1].kinematic.y_mm,
            frozen: handed.iter().map(|&c| s.frozen_ext_mm[c]).collect(),
            cells: handed.iter().map(|&c| c + 1).collect(),
            carried: s.x[0] - s.frozen_mm,
            share: snap_share(&trace, 5.0),
            resistance_mn: 1000.0 * forces.resistance_n(y0),
        });
    }
    Ok(Numbers {
        fig,
        stroke: cell.stroke_mm(),
        dtheta_deg: cell.twist_rad().to_degrees(),
        order: tower.order.iter().map(|c| c + 1).collect(),
        friction_n: forces.friction_n,
        steps,
    })
}

impl Numbers {
    /// Every step snaps: more than half its extension within 5° of servo rotation.
    fn snaps(&self) -> bool {
        self.steps.iter().all(|r| r.share > 0.5)
    }

    /// Each step hands over one cell, the next of the snap order.
    fn one_each(&self) -> bool {
        self.steps
            .iter()
            .enumerate()
            .all(|(k, r)| r.cells == [self.order[k]])
    }

    /// Every step's increment within 25 % of the first's.
    fn repeats(&self) -> bool {
        let first = self.steps[0].dy;
        self.steps
            .iter()
            .all(|r| (r.dy - first).abs() <= 0.25 * first)
    }

    /// The extensions of every cell handed over, mm.
    fn frozen(&self) -> Vec<f64> {
        self.steps.iter().flat_map(|r| r.frozen.clone()).collect()
    }

    fn verdict(&self) -> Verdict {
        match (self.snaps(), self.repeats()) {
            (true, true) => Verdict::Reproduced,
            (true, false) => Verdict::Partly,
            _ => Verdict::NotReproduced,
        }
    }
}

pub(super) fn text(n: &Numbers, w: &Writer) -> Section {
    let f = w.f;
    let rows = &n.steps;
    let (snaps, one_each, repeats, verdict) = (n.snaps(), n.one_each(), n.repeats(), n.verdict());
    let (stroke, first) = (n.stroke, rows[0].dy);
    let frozen = n.frozen();
    let complete = frozen.iter().filter(|&&e| e >= 0.99 * stroke).count();
    let mut b = quote(
        "Due to the assumption that the origami cells snap one after another, the expansion\n\
         profile of figure 8 is a sequential repetition of the single cell model profile for\n\
         all components presented in figure 6.",
    );
    b.push_str(
        "\nThe cells are assumed to snap \"from the center of the towers, where the cells are \
         the least constrained, outwards, with one cell expanding completely before the next \
         cell begins to expand\". The forward gait turns both servos by 50° per step, \
         stop-and-stare (the paper's Table 1).\n\n",
    );
    b.push_str(&w.embed(&n.fig));
    let order: Vec<String> = n.order.iter().map(usize::to_string).collect();
    let _ = write!(
        b,
        "Forward gait, one tower (both towers move alike); cells deploy in the order {}, \
         each over Δθ = {}° of servo rotation; the stroke of a cell is S = {} mm:\n\n\
         | step | φL = φR | expansion y (mm) | this step (mm) | within 5° of servo rotation | \
         handed over (mm) | carried into the next cell (mm) | net resistance at the \
         start, μN − K(y0 − y) (mN) | kinematic y (mm) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
        order.join(", "),
        f.n(n.dtheta_deg),
        f.n(stroke)
    );
    for (k, r) in rows.iter().enumerate() {
        let handed: Vec<String> = r
            .cells
            .iter()
            .zip(&r.frozen)
            .map(|(c, e)| format!("cell {c} at {}", f.n(*e)))
            .collect();
        let _ = writeln!(
            b,
            "| {} | {}° | {} | {} | {} % | {} | {} | {} | {} |",
            k + 1,
            fmt_num(r.phi_deg),
            f.n(r.y),
            f.n(r.dy),
            f.d(100.0 * r.share, 2),
            if handed.is_empty() {
                "—".into()
            } else {
                handed.join("; ")
            },
            f.n(r.carried),
            f.n(r.resistance_mn),
            f.n(r.kin),
        );
    }
    let (lo, hi) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, c), r| {
        (a.min(r.share), c.max(r.share))
    });
    let _ = write!(
        b,
        "\n**Verdict: {}.** {} The increments are {} mm{}. ",
        verdict.word(),
        if snaps {
            format!(
                "Every step snaps: {}–{} % of its extension happens within 5° of servo \
                 rotation (an even expansion over the step's 50° would put 10 % there){}.",
                f.d(100.0 * lo, 2),
                f.d(100.0 * hi, 2),
                if one_each {
                    ", one cell after the other in the snap order, as the paper describes"
                } else {
                    ""
                }
            )
        } else {
            format!(
                "Not every step snaps: as little as {} % of a step's extension happens \
                 within 5° of servo rotation (an even expansion would put 10 % there, a snap \
                 most of it): the drive creeps instead of snapping.",
                f.d(100.0 * lo, 2)
            )
        },
        rows.iter()
            .map(|r| f.n(r.dy))
            .collect::<Vec<_>>()
            .join(", "),
        if repeats {
            ", within 25 % of the first: the profile repeats"
        } else {
            ": the profile does not simply repeat the first step"
        }
    );
    let mut departures = Vec::new();
    if complete < frozen.len() {
        departures.push(format!(
            "{} of the {} cells handed over completes its stroke ({}–{} mm of S = {} mm): \
             the model hands a cell over when the servo has turned through its Δθ, \
             completed or not, and a plate still sliding then extends the next cell \
             (`docs/model.md` §5, §9 item 6), where the paper assumes one cell completes \
             before the next starts.",
            if complete == 0 {
                "None".to_string()
            } else {
                complete.to_string()
            },
            frozen.len(),
            f.n(frozen.iter().copied().fold(f64::INFINITY, f64::min)),
            f.n(frozen.iter().copied().fold(0.0, f64::max)),
            f.n(stroke),
        ));
    }
    let last = &rows[rows.len() - 1];
    if last.resistance_mn > rows[0].resistance_mn && rows[1..].iter().all(|r| r.dy < first) {
        departures.push(format!(
            "The resistance the plate meets grows with the expansion, from {} mN at rest to \
             {} mN before step {}, since the bellows pushes less the further it extends \
             (K = k_b/2; `docs/model.md` §5), and every later step moves the plate less than \
             the first.",
            f.n(rows[0].resistance_mn),
            f.n(last.resistance_mn),
            rows.len(),
        ));
    }
    if !repeats && !departures.is_empty() {
        let _ = write!(
            b,
            "What departs from the paper's assumption shows in the table. {}",
            departures.join(" ")
        );
    }
    if rows[0].y > stroke {
        let r = &rows[0];
        let _ = write!(
            b,
            " Step 1 goes beyond one cell's stroke ({} against S = {} mm; the kinematic \
             model gives {} mm): {}the first cell is frozen at {} mm when the servo \
             reaches {}°, and the plate's momentum extends the next cell by a further {} \
             mm.",
            f.n(r.y),
            f.n(stroke),
            f.n(r.kin),
            if r.resistance_mn.abs() < 0.1 * 1000.0 * n.friction_n {
                format!(
                    "at rest the bellows cancels all but {} % of friction, ",
                    f.pct(r.resistance_mn, 1000.0 * n.friction_n)
                )
            } else {
                String::new()
            },
            r.frozen.first().map_or("—".into(), |e| f.n(*e)),
            fmt_num(r.phi_deg),
            f.n(r.carried),
        );
    }
    b.push('\n');
    let finding = format!(
        "{}; increments {} mm",
        if snaps {
            "every step snaps"
        } else {
            "not every step snaps"
        },
        rows.iter()
            .map(|r| f.n(r.dy))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Section {
        claim: Claim::Sequential,
        verdict,
        as_built: None,
        finding,
        body: b,
        figures: vec![n.fig.clone()],
    }
}
