//! §1: for Peri the bellows and friction nearly cancel (the paper's Fig. 6).

use std::fmt::Write as _;

use super::{Claim, Model, Section, Verdict, Writer, quote};
use crate::figures::{Figure, FigureError, FigureId};

/// One cell's expansion with each force of the half plate, and the forces at rest.
pub(super) struct Numbers {
    fig: (String, Figure),
    /// Half-plate expansion after one cell's twist, mm: the origami force alone, with the
    /// bellows, with friction, with both, and the kinematic stroke.
    origami: f64,
    bellows: f64,
    friction: f64,
    all: f64,
    kin: f64,
    /// At rest: the bellows' push K y0 and what friction holds, μN, N.
    bellows_n: f64,
    friction_n: f64,
}

pub(super) fn compute(m: &Model) -> Result<Numbers, FigureError> {
    let fig = m.figure(FigureId::CellExpansion)?;
    let end = |name: &str| {
        fig.1.panels[0]
            .series
            .iter()
            .find(|s| s.name == name)
            .and_then(|s| s.xy().last())
            .map_or(f64::NAN, |pt| pt[1])
    };
    let forces = m.robot.tower.forces;
    Ok(Numbers {
        origami: end("origami only"),
        bellows: end("+ bellows"),
        friction: end("+ friction"),
        all: end("all"),
        kin: end("kinematic"),
        bellows_n: forces.bellows_n(0.0),
        friction_n: forces.friction_n,
        fig,
    })
}

impl Numbers {
    /// All components within 10 % of the origami-only expansion.
    fn near(&self) -> bool {
        (self.all - self.origami).abs() / self.origami <= 0.10
    }

    /// The bellows alone expands the cell further than the origami force alone.
    fn assists(&self) -> bool {
        self.bellows > self.origami
    }

    fn verdict(&self) -> Verdict {
        match (self.near(), self.assists()) {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        }
    }
}

pub(super) fn text(n: &Numbers, w: &Writer) -> Section {
    let f = w.f;
    let (near, assists, verdict) = (n.near(), n.assists(), n.verdict());
    let mut b = quote(
        "For the specific design configuration of Peri, the bellows and friction terms nearly\n\
         cancel, making the solution for all components very similar to that of just the\n\
         origami force acting on the front plate.",
    );
    b.push_str(
        "\nand, before it: the bellows operates under compression for the full operating \
         range, \"meaning that the bellows assists the forward locomotion of the robot\". The \
         paper's Fig. 6 drives one cell through its twist with the origami force alone, with \
         the bellows, with friction and with all three.\n\n",
    );
    b.push_str(&w.embed(&n.fig));
    let _ = write!(
        b,
        "One tower turned through one cell's twist Δθ and held until the half plate rests \
         (`docs/model.md` §5):\n\n\
         | model | half-plate expansion (mm) | against origami only |\n|---|---|---|\n\
         | origami only | {} | 100 % |\n\
         | + bellows | {} | {} % |\n\
         | + friction | {} | {} % |\n\
         | all | {} | {} % |\n\
         | kinematic (the cell's stroke) | {} | {} % |\n\n\
         At rest the bellows pushes each half plate with K y0 = {} N and friction holds it \
         with μN = {} N.\n\n",
        f.n(n.origami),
        f.n(n.bellows),
        f.pct(n.bellows, n.origami),
        f.n(n.friction),
        f.pct(n.friction, n.origami),
        f.n(n.all),
        f.pct(n.all, n.origami),
        f.n(n.kin),
        f.pct(n.kin, n.origami),
        f.n(n.bellows_n),
        f.n(n.friction_n),
    );
    let _ = write!(
        b,
        "**Verdict: {}.** With all components the expansion is {} % of the origami-only one \
         ({} 10 % of it), while friction alone leaves {} %: {}. The bellows alone {} the \
         expansion ({} against {} mm){}. ",
        verdict.word(),
        f.pct(n.all, n.origami),
        if near { "within" } else { "more than" },
        f.pct(n.friction, n.origami),
        if near {
            "the two terms nearly cancel"
        } else {
            "they do not cancel"
        },
        if assists {
            "increases"
        } else {
            "does not increase"
        },
        f.n(n.bellows),
        f.n(n.origami),
        if assists {
            ": it assists the forward motion"
        } else {
            ""
        },
    );
    b.push_str(
        "Two things make this so, both documented in `docs/model.md`: the preload y0 is not \
         given by the paper and was calibrated to the balance K y0 = μN (§10), and the \
         bellows energy is ½ K (y0 − y)², whose force pushes forward; the paper's eq. 4 as \
         printed, ¼ k (y + y0)², would make the bellows resist the expansion (§9 item 1).\n",
    );
    let finding = format!(
        "all components give {} % of the origami-only expansion; friction alone {} %",
        f.pct(n.all, n.origami),
        f.pct(n.friction, n.origami)
    );
    Section {
        claim: Claim::BellowsFriction,
        verdict,
        as_built: None,
        finding,
        body: b,
        figures: vec![n.fig.clone()],
    }
}
