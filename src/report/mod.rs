//! The reproduction report (`peri report`): one section per claim of the paper — bellows and
//! friction nearly cancel (its Fig. 6), the sequential forward profile (Fig. 8), left and right
//! turning (Fig. 9), the dynamic/kinematic divergence growing with expansion (Figs. 12/13) and
//! the two Pareto trade-offs (Figs. 14/15) — each with the paper's claim, this model's figure,
//! its numbers and a verdict computed from those numbers.
//!
//! Each section is written in three steps, one module per section: `compute` asks the model
//! (and the figures) for what the section needs, once, and returns it as a struct of numbers;
//! the verdict is a function of those numbers; `text` writes the Markdown from them without
//! asking the model anything.
//!
//! Pure: [`build`] returns the Markdown text and the figures to write beside it; it writes no
//! files and prints nothing that depends on the machine, the clock or the program's version.
//! Numbers are rounded to three significant digits, so that regenerating the report elsewhere
//! gives the same text; [`Report::fragile`] lists any number that sits so close to a rounding
//! boundary that it might not.

mod bellows_friction;
mod boundary;
mod divergence;
mod fmt;
mod pareto;
mod sequential;
mod stats;
mod turning;

pub use fmt::{Fmt, sig};
pub use stats::spearman;

use std::fmt::Write as _;

use crate::figures::{self, Figure, FigureError, FigureId, FigureInputs};
use crate::model::params::{PARAMS, Params, fmt_num};
use crate::model::robot::Robot;

/// A claim of the paper that the report checks, in the order of the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Claim {
    /// Fig. 6: for Peri the bellows and friction nearly cancel.
    BellowsFriction,
    /// Fig. 8: the forward profile repeats the single-cell profile, cell after cell.
    Sequential,
    /// Fig. 9: φR = 2φL turns left, φL = 2φR turns right, mirrored.
    Turning,
    /// Figs. 12/13: the kinematic model departs from the robot as it expands further.
    Divergence,
    /// Fig. 14: a stiffer bellows gives more forward locomotion and less curvature.
    ParetoBellows,
    /// Fig. 15: more friction gives less forward locomotion and more curvature.
    ParetoFriction,
}

impl Claim {
    pub const ALL: [Claim; 6] = [
        Claim::BellowsFriction,
        Claim::Sequential,
        Claim::Turning,
        Claim::Divergence,
        Claim::ParetoBellows,
        Claim::ParetoFriction,
    ];

    /// The heading of the claim's section.
    pub fn title(self) -> &'static str {
        match self {
            Claim::BellowsFriction => "Bellows and friction nearly cancel (Fig. 6)",
            Claim::Sequential => "The forward profile is sequential (Fig. 8)",
            Claim::Turning => "Left and right turning (Fig. 9)",
            Claim::Divergence => {
                "The kinematic model departs further as the robot expands (Figs. 12, 13)"
            }
            Claim::ParetoBellows => "Bellows stiffness: more D, less κ (Fig. 14)",
            Claim::ParetoFriction => "Friction: less D, more κ (Fig. 15)",
        }
    }
}

/// Whether the model agrees with a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Reproduced,
    Partly,
    NotReproduced,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly reproduced",
            Verdict::NotReproduced => "not reproduced",
        }
    }
}

/// The report: its Markdown text and the figures its links name.
#[derive(Debug, Clone)]
pub struct Report {
    pub markdown: String,
    /// (file name, figure), to be written as SVG into the folder the links name.
    pub figures: Vec<(String, Figure)>,
    pub verdicts: Vec<(Claim, Verdict)>,
    /// Numbers printed that sit within a relative 1e-6 of a rounding boundary (should be
    /// empty: such a number could print differently on another machine).
    pub fragile: Vec<String>,
}

/// One claim's section.
#[derive(Debug, Clone)]
pub struct Section {
    pub claim: Claim,
    pub verdict: Verdict,
    /// One line for the summary table.
    pub finding: String,
    /// Whether the claimed trend holds for the expected values as built (over the design's
    /// tolerances), and in short why; `None` for a claim about one design's motion rather than
    /// a trend over designs.
    pub as_built: Option<(Verdict, String)>,
    /// The section's Markdown, without its heading.
    pub body: String,
    pub figures: Vec<(String, Figure)>,
}

/// What the sections' numbers are computed from: the design and its robot.
struct Model<'a> {
    p: &'a Params,
    robot: Robot,
}

/// How the sections' text is written: numbers rounded by `f`, figure links into `dir`.
struct Writer<'a> {
    f: &'a Fmt,
    dir: &'a str,
}

impl Model<'_> {
    /// Figure `id` of the design at its default inputs, named as the report's links name it.
    fn figure(&self, id: FigureId) -> Result<(String, Figure), FigureError> {
        let fig = figures::build(id, &FigureInputs::new(self.p.clone()), &|| false)?;
        Ok((format!("{}.svg", id.name()), fig))
    }
}

impl Writer<'_> {
    /// The Markdown image link of a figure.
    fn embed(&self, fig: &(String, Figure)) -> String {
        format!("![{}]({}/{})\n\n", fig.1.title, self.dir, fig.0)
    }
}

/// The whole report for the parameters `p`; the figure links point into `figures_dir` (a
/// folder name relative to the report, e.g. "reproduction").
pub fn build(p: &Params, figures_dir: &str) -> Result<Report, FigureError> {
    p.validate()?;
    let f = Fmt::default();
    let sections = Claim::ALL
        .into_iter()
        .map(|c| section(c, p, figures_dir, &f))
        .collect::<Result<Vec<_>, _>>()?;
    let mut md = String::new();
    md.push_str(&header(p));
    md.push_str(
        "| # | claim | verdict | in short | expected values as built |\n|---|---|---|---|---|\n",
    );
    for (i, s) in sections.iter().enumerate() {
        let built = match &s.as_built {
            Some((v, why)) => format!("**{}**: {why}", v.word()),
            None => "— (one design's motion, not a trend over designs)".to_string(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | **{}** | {} | {built} |",
            i + 1,
            s.claim.title(),
            s.verdict.word(),
            s.finding
        );
    }
    for (i, s) in sections.iter().enumerate() {
        let _ = write!(md, "\n## {}. {}\n\n{}", i + 1, s.claim.title(), s.body);
    }
    md.push_str(&boundary::text(&boundary::compute(p)?, &f));
    let verdicts = sections.iter().map(|s| (s.claim, s.verdict)).collect();
    let figures = sections.into_iter().flat_map(|s| s.figures).collect();
    Ok(Report {
        markdown: md,
        figures,
        verdicts,
        fragile: f.into_fragile(),
    })
}

/// One claim's section for the parameters `p`.
pub fn section(
    claim: Claim,
    p: &Params,
    figures_dir: &str,
    f: &Fmt,
) -> Result<Section, FigureError> {
    p.validate()?;
    let model = Model {
        p,
        robot: Robot::new(p),
    };
    let w = Writer {
        f,
        dir: figures_dir,
    };
    Ok(match claim {
        Claim::BellowsFriction => bellows_friction::text(&bellows_friction::compute(&model)?, &w),
        Claim::Sequential => sequential::text(&sequential::compute(&model)?, &w),
        Claim::Turning => turning::text(&turning::compute(&model)?, &w),
        Claim::Divergence => divergence::text(&divergence::compute(&model)?, &w),
        Claim::ParetoBellows | Claim::ParetoFriction => {
            pareto::text(&pareto::compute(&model, claim)?, &w)
        }
    })
}

/// The verdict on one claim for the parameters `p` (computes that section only).
pub fn verdict(claim: Claim, p: &Params) -> Result<Verdict, FigureError> {
    Ok(section(claim, p, "figures", &Fmt::default())?.verdict)
}

fn header(p: &Params) -> String {
    let mut s = String::from(
        "# Reproducing the paper's claims\n\n\
         <!-- Generated by `peri report --out docs/reproduction.md`; do not edit. -->\n\n\
         This report checks the claims of *\"Model-based design of a multistable origami-enabled \
         crawling robot\"*, Smart Mater. Struct. 29 (2020) 015013 (\"the paper\") against this \
         program's model (`docs/model.md`). The paper's figures and measured data are not \
         available, only its text: each section below gives a claim as the paper states it, \
         with its numbers where it gives any, this model's figure (drawn from the same \
         definition as `peri figures`, `docs/figures.md`), this model's numbers, and a verdict \
         computed from those numbers by the program that wrote this file. Where the model does \
         not agree, the section says why, with numbers the model computes.\n\n",
    );
    let changed: Vec<String> = PARAMS
        .iter()
        .filter_map(|spec| {
            let (v, d) = (spec.get(p)?, spec.default_value()?);
            (v != d).then(|| format!("`{}` = {}", spec.name(), fmt_num(v)))
        })
        .chain(
            (p.drive.snap_order != Params::defaults().drive.snap_order)
                .then(|| format!("`drive.snap_order` = {:?}", p.drive.snap_order)),
        )
        .collect();
    if changed.is_empty() {
        let _ = write!(
            s,
            "Parameters: the defaults (`assets/peri.toml`). Two of them the paper leaves open \
             and were calibrated (`docs/model.md` §10): the drive compliance k_t = {} N·mm/rad \
             and the bellows preload y0 = {} mm.",
            fmt_num(p.drive.stiffness_nmm_per_rad),
            fmt_num(p.bellows.preload_mm)
        );
    } else {
        let _ = write!(
            s,
            "Parameters: the defaults (`assets/peri.toml`) except {}.",
            changed.join(", ")
        );
    }
    s.push_str(" D is the forward locomotion per cycle (forward expansion after step 4 of the forward gait), κ the turning curvature of the left gait (`docs/model.md` §7).\n\n");
    s
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The paper's words as a Markdown quote.
fn quote(text: &str) -> String {
    text.lines().map(|l| format!("> {l}\n")).collect::<String>()
}
