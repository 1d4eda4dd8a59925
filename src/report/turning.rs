//! §3: equal servo angles go straight, φR = 2φL turns left and φL = 2φR right, mirrored (the
//! paper's Fig. 9).

use std::fmt::Write as _;

use super::{Claim, Model, Section, Verdict, Writer, yes};
use crate::figures::{Figure, FigureError, FigureId};
use crate::model::robot::{GAIT_STEPS, Gait, PosePair, RobotPose};

/// How close two poses must agree to count as the same (straight, mirrored), mm and rad.
const TOL: f64 = 1e-9;

/// The three gaits step by step, in both models.
pub(super) struct Numbers {
    fig: (String, Figure),
    /// The gait tables of [`Gait::ALL`]: forward, left, right.
    tables: Vec<Vec<PosePair>>,
}

pub(super) fn compute(m: &Model) -> Result<Numbers, FigureError> {
    let fig = m.figure(FigureId::Paths)?;
    let tables: Vec<Vec<PosePair>> = Gait::ALL
        .iter()
        .map(|&g| m.robot.gait(g))
        .collect::<Result<_, _>>()?;
    Ok(Numbers { fig, tables })
}

/// How different the two towers' extensions are, mm.
fn tower_difference(pose: &RobotPose) -> f64 {
    (pose.right.cells_mm.iter().sum::<f64>() - pose.left.cells_mm.iter().sum::<f64>()).abs()
}

impl Numbers {
    fn gaits(&self) -> (&[PosePair], &[PosePair], &[PosePair]) {
        (&self.tables[0], &self.tables[1], &self.tables[2])
    }

    /// The forward gait goes straight at every step, in both models.
    fn straight(&self) -> bool {
        let fwd = self.gaits().0;
        (1..=GAIT_STEPS).all(|k| {
            fwd[k].dynamic.heading_rad.abs() < TOL
                && fwd[k].dynamic.x_mm.abs() < TOL
                && fwd[k].kinematic.heading_rad.abs() < TOL
                && fwd[k].kinematic.x_mm.abs() < TOL
        })
    }

    /// The left gait turns left at every step, in both models.
    fn turns_left(&self) -> bool {
        let left = self.gaits().1;
        (1..=GAIT_STEPS).all(|k| {
            left[k].dynamic.heading_rad > TOL
                && left[k].dynamic.x_mm < -TOL
                && left[k].kinematic.heading_rad > TOL
                && left[k].kinematic.x_mm < -TOL
        })
    }

    /// The right gait is the left one's mirror image at every step, in both models.
    fn mirrored(&self) -> bool {
        let (_, left, right) = self.gaits();
        (1..=GAIT_STEPS).all(|k| {
            [
                (left[k].dynamic, right[k].dynamic),
                (left[k].kinematic, right[k].kinematic),
            ]
            .iter()
            .all(|(l, r)| {
                (l.heading_rad + r.heading_rad).abs() < TOL
                    && (l.x_mm + r.x_mm).abs() < TOL
                    && (l.y_mm - r.y_mm).abs() < TOL
            })
        })
    }

    fn verdict(&self) -> Verdict {
        match (self.straight() && self.mirrored(), self.turns_left()) {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        }
    }
}

pub(super) fn text(n: &Numbers, w: &Writer) -> Section {
    let f = w.f;
    let (fwd, left, right) = n.gaits();
    let verdict = n.verdict();
    let mut b = String::from(
        "The paper's Fig. 9 shows the front plate's path for one expansion \"moving forward \
         or turning left or right\", where \"the turning profiles are given by φR = 2φL and \
         φL = 2φR for turning left and right, respectively\" (Table 1: φL = φR = 50k° \
         forward, (25k°, 50k°) left, (50k°, 25k°) right, k = 1…4). It gives no numbers for \
         the paths: the claim is that equal servo angles go straight, φR = 2φL turns left and \
         φL = 2φR turns right, the mirror image.\n\n",
    );
    b.push_str(&w.embed(&n.fig));
    b.push_str(
        "Front-plate centroid after step 4 (x to the robot's right, y forward, heading ψ \
         counter-clockwise, so a left turn has ψ > 0 and x < 0):\n\n\
         | gait | dynamic x (mm) | dynamic y (mm) | dynamic ψ (°) | kinematic x (mm) | \
         kinematic y (mm) | kinematic ψ (°) |\n|---|---|---|---|---|---|---|\n",
    );
    for (g, t) in Gait::ALL.iter().zip(&n.tables) {
        let (d, k) = (t[GAIT_STEPS].dynamic, t[GAIT_STEPS].kinematic);
        let _ = writeln!(
            b,
            "| {} | {} | {} | {} | {} | {} | {} |",
            g.name(),
            f.n(d.x_mm),
            f.n(d.y_mm),
            f.n(d.heading_rad.to_degrees()),
            f.n(k.x_mm),
            f.n(k.y_mm),
            f.n(k.heading_rad.to_degrees()),
        );
    }
    let psi_left: Vec<String> = (1..=GAIT_STEPS)
        .map(|k| f.n(left[k].dynamic.heading_rad.to_degrees()))
        .collect();
    let _ = write!(
        b,
        "\nChecked at every step 1–4, in both models, to 1e-9: the forward gait goes \
         straight (ψ = 0, x = 0): **{}**; the left gait turns left (ψ > 0, x < 0): **{}**; \
         the right gait is its mirror image (ψ and x of opposite sign, the same y): \
         **{}**.\n\n",
        yes(n.straight()),
        yes(n.turns_left()),
        yes(n.mirrored()),
    );
    let (dl, kl) = (left[GAIT_STEPS].dynamic, left[GAIT_STEPS].kinematic);
    let less = dl.heading_rad.abs() < kl.heading_rad.abs();
    let _ = writeln!(
        b,
        "**Verdict: {}.** The dynamic model's heading over the left gait is {}° at steps \
         1–4. It turns {} than the kinematic model ({}° against {}° at step 4){}.",
        verdict.word(),
        psi_left.join(", "),
        if less { "less" } else { "more" },
        f.n(dl.heading_rad.to_degrees()),
        f.n(kl.heading_rad.to_degrees()),
        if less == (tower_difference(&dl) < tower_difference(&kl)) {
            format!(
                ": the difference between its towers' extensions is {} ({} against {} mm)",
                if less { "smaller" } else { "larger" },
                f.n(tower_difference(&dl)),
                f.n(tower_difference(&kl))
            )
        } else {
            String::new()
        },
    );
    let finding = format!(
        "left ψ = {}°, right ψ = {}° (mirrored), forward ψ = {}°",
        f.n(dl.heading_rad.to_degrees()),
        f.n(right[GAIT_STEPS].dynamic.heading_rad.to_degrees()),
        f.n(fwd[GAIT_STEPS].dynamic.heading_rad.to_degrees()),
    );
    Section {
        claim: Claim::Turning,
        verdict,
        as_built: None,
        finding,
        body: b,
        figures: vec![n.fig.clone()],
    }
}
