//! §4: the kinematic model departs further from the robot as it expands and its losses grow
//! (the paper's Figs. 12 and 13).

use std::fmt::Write as _;

use super::{Claim, Model, Section, Verdict, Writer, quote};
use crate::figures::{Figure, FigureError, FigureId};
use crate::model::robot::{GAIT_STEPS, Gait, PosePair};

/// How far the models part, step by step, and what the forward gait loses on the way.
pub(super) struct Numbers {
    fig: (String, Figure),
    /// The gait tables of [`Gait::ALL`].
    tables: Vec<Vec<PosePair>>,
    /// The largest dynamic forward expansion over every gait step, mm.
    y_max: f64,
    /// Distance between the kinematic and the dynamic front plate after each step 1–4, per
    /// gait, mm.
    d: Vec<Vec<f64>>,
    /// Along the forward gait, both towers, after each step: the losses (friction work and
    /// energy lost at events) and the servo work, mJ.
    losses: Vec<f64>,
    work: Vec<f64>,
}

pub(super) fn compute(m: &Model) -> Result<Numbers, FigureError> {
    let robot = &m.robot;
    let fig = m.figure(FigureId::Validation)?;
    let tables: Vec<Vec<PosePair>> = Gait::ALL
        .iter()
        .map(|&g| robot.gait(g))
        .collect::<Result<_, _>>()?;
    let y_max = tables
        .iter()
        .flat_map(|t| t.iter().map(|s| s.dynamic.y_mm))
        .fold(0.0, f64::max)
        .max(1e-12);
    let dist =
        |s: &PosePair| (s.kinematic.x_mm - s.dynamic.x_mm).hypot(s.kinematic.y_mm - s.dynamic.y_mm);
    let d: Vec<Vec<f64>> = tables
        .iter()
        .map(|t| (1..=GAIT_STEPS).map(|k| dist(&t[k])).collect())
        .collect();
    // Losses of one tower along the forward gait: friction work and energy lost at events.
    let fwd_targets: Vec<f64> = Gait::Forward.schedule_rad().iter().map(|s| s.0).collect();
    let states = robot.tower_run(&fwd_targets)?;
    Ok(Numbers {
        fig,
        tables,
        y_max,
        d,
        losses: states.iter().map(|s| 2.0 * (s.x[3] + s.lost_mj)).collect(),
        work: states.iter().map(|s| 2.0 * s.x[2]).collect(),
    })
}

/// The series grows at every step.
fn grows(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[1] > w[0])
}

impl Numbers {
    fn forward(&self) -> &[PosePair] {
        &self.tables[0]
    }

    /// The distance grows at every step of the forward gait, and of every gait.
    fn grows_forward(&self) -> bool {
        grows(&self.d[0])
    }

    fn grows_all(&self) -> bool {
        self.d.iter().all(|v| grows(v))
    }

    /// After step 1 the models are at most 10 % of Y_max apart in every gait.
    fn small_first(&self) -> bool {
        self.d.iter().all(|v| v[0] <= 0.10 * self.y_max)
    }

    /// The kinematic model ends ahead of the dynamic one in the forward gait.
    fn ahead(&self) -> bool {
        let fwd = &self.forward()[GAIT_STEPS];
        fwd.kinematic.y_mm > fwd.dynamic.y_mm
    }

    fn verdict(&self) -> Verdict {
        if self.grows_all() && self.small_first() && self.ahead() {
            Verdict::Reproduced
        } else if self.grows_forward() && self.ahead() {
            Verdict::Partly
        } else {
            Verdict::NotReproduced
        }
    }
}

pub(super) fn text(n: &Numbers, w: &Writer) -> Section {
    let f = w.f;
    let (d, y_max, fwd) = (&n.d, n.y_max, n.forward());
    let (losses, work) = (&n.losses, &n.work);
    let (grows_fwd, grows_all, small_first, ahead) =
        (n.grows_forward(), n.grows_all(), n.small_first(), n.ahead());
    let verdict = n.verdict();
    let mut b = quote(
        "The 2D dynamic model performs similar to the kinematic model of the robot for small\n\
         forward expansions, but the dynamic model demonstrates superior tracking of the\n\
         robot locomotion for larger expansions as the system losses increase. The maximum\n\
         error reported between the dynamic model and experimental results is 10% compared\n\
         to the 40% error reported for the kinematic model.",
    );
    b.push_str(
        "\n(the abstract; Figs. 12 and 13). The error is the distance between the modelled \
         and measured front-plate positions at a step, in % of the largest measured \
         expansion; \"as the robot expands further and the system losses increase, the \
         kinematic model becomes increasingly inaccurate, while the dynamic model error \
         remains consistent\". The measurements are not available, so this checks what the \
         models alone can show: that they agree at small expansions and part as the robot \
         expands and its losses grow. The figure's error panel shows the kinematic model's \
         distance from the dynamic one in % of the largest dynamic expansion \
         (`peri validate` and `peri figures --measurements` compare both with measured \
         positions).\n\n",
    );
    b.push_str(&w.embed(&n.fig));
    let _ = write!(
        b,
        "Distance between the kinematic and the dynamic front-plate position after each \
         step, mm, and in % of the largest dynamic forward expansion Y_max = {} mm:\n\n\
         | gait | step 1 | step 2 | step 3 | step 4 |\n|---|---|---|---|---|\n",
        f.n(y_max)
    );
    for (g, v) in Gait::ALL.iter().zip(d) {
        let cells: Vec<String> = v
            .iter()
            .map(|x| format!("{} ({} %)", f.n(*x), f.pct(*x, y_max)))
            .collect();
        let _ = writeln!(b, "| {} | {} |", g.name(), cells.join(" | "));
    }
    let _ = write!(
        b,
        "| forward, dynamic / kinematic y | {} |\n\
         | forward, servo work so far, both towers (mJ) | {} |\n\
         | forward, losses so far (friction and events), both towers (mJ) | {} |\n\n",
        (1..=GAIT_STEPS)
            .map(|k| format!("{} %", f.pct(fwd[k].dynamic.y_mm, fwd[k].kinematic.y_mm)))
            .collect::<Vec<_>>()
            .join(" | "),
        work.iter().map(|x| f.n(*x)).collect::<Vec<_>>().join(" | "),
        losses
            .iter()
            .map(|x| f.n(*x))
            .collect::<Vec<_>>()
            .join(" | "),
    );
    let last = |v: &[f64]| v[GAIT_STEPS - 1];
    let _ = write!(
        b,
        "**Verdict: {}.** After step 1 the models are at most {} % of Y_max apart ({} \
         10 %). {} The losses, which the kinematic model does not have, reach {} mJ after \
         step 1 and {} mJ after step 4 (of {} mJ of servo work), and the kinematic model ends {} the dynamic one: {} against {} mm after step 4 of the \
         forward gait, a distance of {} % of Y_max (the paper: a kinematic error of up to \
         40 %, were the dynamic model the robot).",
        verdict.word(),
        f.pct(d.iter().map(|v| v[0]).fold(0.0, f64::max), y_max),
        if small_first { "within" } else { "more than" },
        if grows_all {
            "The distance grows at every step in every gait.".to_string()
        } else {
            let which: Vec<String> = Gait::ALL
                .iter()
                .zip(d)
                .filter(|(_, v)| !grows(v))
                .map(|(g, v)| {
                    let falls: Vec<String> = v
                        .windows(2)
                        .enumerate()
                        .filter(|(_, w)| w[1] <= w[0])
                        .map(|(k, w)| {
                            format!(
                                "from step {} to {} ({} → {} mm)",
                                k + 1,
                                k + 2,
                                f.n(w[0]),
                                f.n(w[1])
                            )
                        })
                        .collect();
                    format!("in the {} gait {}", g.name(), falls.join(" and "))
                })
                .collect();
            format!(
                "The distance {}, but not in every gait: it shrinks {}.",
                if grows_fwd {
                    "grows at every step of the forward gait"
                } else {
                    "does not grow at every step even in the forward gait"
                },
                which.join("; ")
            )
        },
        f.n(losses[0]),
        f.n(last(losses)),
        f.n(last(work)),
        if ahead { "ahead of" } else { "behind" },
        f.n(fwd[GAIT_STEPS].kinematic.y_mm),
        f.n(fwd[GAIT_STEPS].dynamic.y_mm),
        f.pct(last(&d[0]), y_max),
    );
    if fwd[1].dynamic.y_mm > fwd[1].kinematic.y_mm {
        let _ = write!(
            b,
            " At step 1 the dynamic model is ahead ({} % of the kinematic expansion): the \
             first cell snaps with the plate's momentum and carries on into the next (§2 \
             above). The paper finds the kinematic model the more accurate one at small \
             rotations; if so, this overshoot is an error of the dynamic model at step 1, \
             not a sign that the robot moves further than the kinematic model says.",
            f.pct(fwd[1].dynamic.y_mm, fwd[1].kinematic.y_mm)
        );
    }
    b.push_str(
        " How far the models part is a consequence of the calibrated drive compliance \
         (`docs/model.md` §10: chosen so that the dynamic expansion after 200° is 60–90 % of \
         the kinematic one with a shortfall that grows step by step), not a prediction \
         independent of the paper.\n",
    );
    let finding = format!(
        "forward distance {} mm by step; grows in {} of 3 gaits",
        d[0].iter().map(|x| f.n(*x)).collect::<Vec<_>>().join(" → "),
        d.iter().filter(|v| grows(v)).count()
    );
    Section {
        claim: Claim::Divergence,
        verdict,
        as_built: None,
        finding,
        body: b,
        figures: vec![n.fig.clone()],
    }
}
