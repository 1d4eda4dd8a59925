//! The reproduction report (`peri report`): one section per claim of the paper — bellows and
//! friction nearly cancel (its Fig. 6), the sequential forward profile (Fig. 8), left and right
//! turning (Fig. 9), the dynamic/kinematic divergence growing with expansion (Figs. 12/13) and
//! the two Pareto trade-offs (Figs. 14/15) — each with the paper's claim, this model's figure,
//! its numbers and a verdict computed from those numbers.
//!
//! Pure: [`build`] returns the Markdown text and the figures to write beside it; it writes no
//! files and prints nothing that depends on the machine, the clock or the program's version.
//! Numbers are rounded to three significant digits, so that regenerating the report elsewhere
//! gives the same text; [`Report::fragile`] lists any number that sits so close to a rounding
//! boundary that it might not.

use rayon::prelude::*;
use std::cell::RefCell;
use std::fmt::Write as _;

use crate::figures::{self, Figure, FigureError, FigureId, FigureInputs};
use crate::model::design::{SweepPoint, sweep, sweep_values};
use crate::model::params::{PARAMS, Params, fmt_num};
use crate::model::robot::{DesignMetrics, GAIT_STEPS, Gait, PosePair, Robot};
use crate::model::tower::{TowerForces, TowerState};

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
    /// The section's Markdown, without its heading.
    pub body: String,
    pub figures: Vec<(String, Figure)>,
}

/// Rounds numbers for the report and remembers the fragile ones.
#[derive(Debug, Default)]
pub struct Fmt {
    fragile: RefCell<Vec<String>>,
}

/// `v` with `digits` significant digits (at least the units: 1234 stays 1234), a Unicode minus
/// for negative values, and "0" for zero, −0 and anything below 1e-9 in magnitude.
pub fn sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "—".into()
        } else {
            "∞".into()
        };
    }
    if v.abs() < 1e-9 {
        return "0".into();
    }
    let decimals = |v: f64| {
        let e = v.abs().log10().floor() as i64;
        (digits as i64 - 1 - e).max(0) as usize
    };
    let mut d = decimals(v);
    let mut s = format!("{v:.d$}");
    // 9.996 rounds to "10.00": one digit too many.
    let back: f64 = s.parse().unwrap_or(v);
    if back != 0.0 && decimals(back) < d {
        d = decimals(back);
        s = format!("{v:.d$}");
    }
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return "0".into();
    }
    match s.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => s,
    }
}

impl Fmt {
    /// [`sig`] with three digits.
    pub fn n(&self, v: f64) -> String {
        self.d(v, 3)
    }

    /// [`sig`] with `digits` digits, noting a value at a rounding boundary.
    pub fn d(&self, v: f64, digits: usize) -> String {
        let s = sig(v, digits);
        if v.is_finite() && v.abs() >= 1e-9 {
            let (a, b) = (sig(v * (1.0 - 1e-6), digits), sig(v * (1.0 + 1e-6), digits));
            if a != s || b != s {
                self.fragile.borrow_mut().push(format!("{v:e} → {s}"));
            }
        }
        s
    }

    /// A percentage of `of`, three digits.
    pub fn pct(&self, v: f64, of: f64) -> String {
        self.n(100.0 * v / of)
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
    md.push_str("| # | claim | verdict | in short |\n|---|---|---|---|\n");
    for (i, s) in sections.iter().enumerate() {
        let _ = writeln!(
            md,
            "| {} | {} | **{}** | {} |",
            i + 1,
            s.claim.title(),
            s.verdict.word(),
            s.finding
        );
    }
    for (i, s) in sections.iter().enumerate() {
        let _ = write!(md, "\n## {}. {}\n\n{}", i + 1, s.claim.title(), s.body);
    }
    md.push_str(&boundary(p, &f)?);
    let verdicts = sections.iter().map(|s| (s.claim, s.verdict)).collect();
    let figures = sections.into_iter().flat_map(|s| s.figures).collect();
    Ok(Report {
        markdown: md,
        figures,
        verdicts,
        fragile: f.fragile.into_inner(),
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
    let ctx = Ctx {
        p,
        robot: Robot::new(p),
        dir: figures_dir,
        f,
    };
    match claim {
        Claim::BellowsFriction => ctx.bellows_friction(),
        Claim::Sequential => ctx.sequential(),
        Claim::Turning => ctx.turning(),
        Claim::Divergence => ctx.divergence(),
        Claim::ParetoBellows => ctx.pareto(claim),
        Claim::ParetoFriction => ctx.pareto(claim),
    }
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

struct Ctx<'a> {
    p: &'a Params,
    robot: Robot,
    dir: &'a str,
    f: &'a Fmt,
}

/// Average ranks (ties share the mean of their ranks).
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0;
        for &k in &idx[i..=j] {
            r[k] = mean;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation of two equally long series (0 when either is constant).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa == 0.0 || sbb == 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// How often a series changes direction (ignoring flat stretches).
fn reversals(v: &[f64]) -> usize {
    let mut last = 0.0f64;
    let mut n = 0;
    for w in v.windows(2) {
        let d = w[1] - w[0];
        if d != 0.0 {
            if last != 0.0 && d.signum() != last.signum() {
                n += 1;
            }
            last = d;
        }
    }
    n
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn quote(text: &str) -> String {
    text.lines().map(|l| format!("> {l}\n")).collect::<String>()
}

/// The share of a step's extension that happens within `window_deg` of servo rotation: the
/// largest rise of y over any servo interval that short, over the step's whole rise.
fn snap_share(steps: &[crate::model::tower::TraceStep], window_deg: f64) -> f64 {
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

impl Ctx<'_> {
    fn figure(&self, id: FigureId, inputs: &FigureInputs) -> Result<(String, Figure), FigureError> {
        let fig = figures::build(id, inputs, &|| false)?;
        Ok((format!("{}.svg", id.name()), fig))
    }

    fn embed(&self, fig: &(String, Figure)) -> String {
        format!("![{}]({}/{})\n\n", fig.1.title, self.dir, fig.0)
    }

    fn bellows_friction(&self) -> Result<Section, FigureError> {
        let (f, p) = (self.f, self.p);
        let fig = self.figure(FigureId::CellExpansion, &FigureInputs::new(p.clone()))?;
        let end = |name: &str| {
            fig.1.panels[0]
                .series
                .iter()
                .find(|s| s.name == name)
                .and_then(|s| s.xy().last())
                .map_or(f64::NAN, |pt| pt[1])
        };
        let (origami, bellows, friction, all, kin) = (
            end("origami only"),
            end("+ bellows"),
            end("+ friction"),
            end("all"),
            end("kinematic"),
        );
        let forces = TowerForces::new(p);
        let (friction_n, bellows_n) = (forces.friction_n, forces.bellows_n(0.0));
        let near = (all - origami).abs() / origami;
        let assists = bellows > origami;
        let verdict = match (near <= 0.10, assists) {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        };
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
        b.push_str(&self.embed(&fig));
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
            f.n(origami),
            f.n(bellows),
            f.pct(bellows, origami),
            f.n(friction),
            f.pct(friction, origami),
            f.n(all),
            f.pct(all, origami),
            f.n(kin),
            f.pct(kin, origami),
            f.n(bellows_n),
            f.n(friction_n),
        );
        let _ = write!(
            b,
            "**Verdict: {}.** With all components the expansion is {} % of the origami-only one \
             ({} 10 % of it), while friction alone leaves {} %: {}. The bellows alone {} the \
             expansion ({} against {} mm){}. ",
            verdict.word(),
            f.pct(all, origami),
            if near <= 0.10 { "within" } else { "more than" },
            f.pct(friction, origami),
            if near <= 0.10 {
                "the two terms nearly cancel"
            } else {
                "they do not cancel"
            },
            if assists {
                "increases"
            } else {
                "does not increase"
            },
            f.n(bellows),
            f.n(origami),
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
            f.pct(all, origami),
            f.pct(friction, origami)
        );
        Ok(Section {
            claim: Claim::BellowsFriction,
            verdict,
            finding,
            body: b,
            figures: vec![fig],
        })
    }

    fn sequential(&self) -> Result<Section, FigureError> {
        let (f, p, robot) = (self.f, self.p, &self.robot);
        let tower = &robot.tower;
        let cell = *tower.cell();
        let stroke = cell.stroke_mm();
        let dtheta_deg = cell.twist_rad().to_degrees();
        let fig = self.figure(FigureId::GaitExpansion, &FigureInputs::new(p.clone()))?;
        let gait = robot.gait(Gait::Forward)?;
        // One tower through the forward gait, step by step, with its trace.
        let forces = tower.forces;
        struct Row {
            phi_deg: f64,
            y: f64,
            dy: f64,
            kin: f64,
            cells: Vec<usize>,
            frozen: Vec<f64>,
            carried: f64,
            share: f64,
            resistance_mn: f64,
        }
        let mut rows = Vec::new();
        let mut s: TowerState = tower.rest_state()?;
        for (k, &(phi, _)) in Gait::Forward.schedule_rad().iter().enumerate() {
            let (pos0, y0) = (s.pos, s.x[0]);
            let mut steps = Vec::new();
            tower.advance(&mut s, phi, Some(&mut steps))?;
            let handed: Vec<usize> = tower.order[pos0..s.pos].to_vec();
            rows.push(Row {
                phi_deg: phi.to_degrees(),
                y: gait[k + 1].dynamic.y_mm,
                dy: s.x[0] - y0,
                kin: gait[k + 1].kinematic.y_mm,
                frozen: handed.iter().map(|&c| s.frozen_ext_mm[c]).collect(),
                cells: handed.iter().map(|&c| c + 1).collect(),
                carried: s.x[0] - s.frozen_mm,
                share: snap_share(&steps, 5.0),
                resistance_mn: 1000.0 * forces.resistance_n(y0),
            });
        }
        let snaps = rows.iter().all(|r| r.share > 0.5);
        // Each step hands over one cell, the next of the snap order.
        let one_each = rows
            .iter()
            .enumerate()
            .all(|(k, r)| r.cells == [tower.order[k] + 1]);
        let first = rows[0].dy;
        let repeats = rows.iter().all(|r| (r.dy - first).abs() <= 0.25 * first);
        let frozen: Vec<f64> = rows.iter().flat_map(|r| r.frozen.clone()).collect();
        let complete = frozen.iter().filter(|&&e| e >= 0.99 * stroke).count();
        let verdict = match (snaps, repeats) {
            (true, true) => Verdict::Reproduced,
            (true, false) => Verdict::Partly,
            _ => Verdict::NotReproduced,
        };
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
        b.push_str(&self.embed(&fig));
        let order: Vec<String> = tower.order.iter().map(|c| (c + 1).to_string()).collect();
        let _ = write!(
            b,
            "Forward gait, one tower (both towers move alike); cells deploy in the order {}, \
             each over Δθ = {}° of servo rotation; the stroke of a cell is S = {} mm:\n\n\
             | step | φL = φR | expansion y (mm) | this step (mm) | within 5° of servo rotation | \
             handed over (mm) | carried into the next cell (mm) | net resistance at the \
             start, μN − K(y0 − y) (mN) | kinematic y (mm) |\n\
             |---|---|---|---|---|---|---|---|---|\n",
            order.join(", "),
            f.n(dtheta_deg),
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
                if r.resistance_mn.abs() < 0.1 * 1000.0 * forces.friction_n {
                    format!(
                        "at rest the bellows cancels all but {} % of friction, ",
                        f.pct(r.resistance_mn, 1000.0 * forces.friction_n)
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
        Ok(Section {
            claim: Claim::Sequential,
            verdict,
            finding,
            body: b,
            figures: vec![fig],
        })
    }

    fn turning(&self) -> Result<Section, FigureError> {
        let (f, p, robot) = (self.f, self.p, &self.robot);
        let fig = self.figure(FigureId::Paths, &FigureInputs::new(p.clone()))?;
        let tables: Vec<Vec<PosePair>> = Gait::ALL
            .iter()
            .map(|&g| robot.gait(g))
            .collect::<Result<_, _>>()?;
        let (fwd, left, right) = (&tables[0], &tables[1], &tables[2]);
        const TOL: f64 = 1e-9;
        let steps = 1..=GAIT_STEPS;
        let straight = steps.clone().all(|k| {
            fwd[k].dynamic.heading_rad.abs() < TOL
                && fwd[k].dynamic.x_mm.abs() < TOL
                && fwd[k].kinematic.heading_rad.abs() < TOL
                && fwd[k].kinematic.x_mm.abs() < TOL
        });
        let turns_left = steps.clone().all(|k| {
            left[k].dynamic.heading_rad > TOL
                && left[k].dynamic.x_mm < -TOL
                && left[k].kinematic.heading_rad > TOL
                && left[k].kinematic.x_mm < -TOL
        });
        let mirrored = steps.clone().all(|k| {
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
        });
        let verdict = match (straight && mirrored, turns_left) {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        };
        let mut b = String::from(
            "The paper's Fig. 9 shows the front plate's path for one expansion \"moving forward \
             or turning left or right\", where \"the turning profiles are given by φR = 2φL and \
             φL = 2φR for turning left and right, respectively\" (Table 1: φL = φR = 50k° \
             forward, (25k°, 50k°) left, (50k°, 25k°) right, k = 1…4). It gives no numbers for \
             the paths: the claim is that equal servo angles go straight, φR = 2φL turns left and \
             φL = 2φR turns right, the mirror image.\n\n",
        );
        b.push_str(&self.embed(&fig));
        b.push_str(
            "Front-plate centroid after step 4 (x to the robot's right, y forward, heading ψ \
             counter-clockwise, so a left turn has ψ > 0 and x < 0):\n\n\
             | gait | dynamic x (mm) | dynamic y (mm) | dynamic ψ (°) | kinematic x (mm) | \
             kinematic y (mm) | kinematic ψ (°) |\n|---|---|---|---|---|---|---|\n",
        );
        for (g, t) in Gait::ALL.iter().zip(&tables) {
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
        let psi_left: Vec<String> = steps
            .clone()
            .map(|k| f.n(left[k].dynamic.heading_rad.to_degrees()))
            .collect();
        let _ = write!(
            b,
            "\nChecked at every step 1–4, in both models, to 1e-9: the forward gait goes \
             straight (ψ = 0, x = 0): **{}**; the left gait turns left (ψ > 0, x < 0): **{}**; \
             the right gait is its mirror image (ψ and x of opposite sign, the same y): \
             **{}**.\n\n",
            yes(straight),
            yes(turns_left),
            yes(mirrored),
        );
        let (dl, kl) = (left[GAIT_STEPS].dynamic, left[GAIT_STEPS].kinematic);
        let less = dl.heading_rad.abs() < kl.heading_rad.abs();
        let diff = |pose: &crate::model::robot::RobotPose| {
            (pose.right.cells_mm.iter().sum::<f64>() - pose.left.cells_mm.iter().sum::<f64>()).abs()
        };
        let _ = writeln!(
            b,
            "**Verdict: {}.** The dynamic model's heading over the left gait is {}° at steps \
             1–4. It turns {} than the kinematic model ({}° against {}° at step 4){}.",
            verdict.word(),
            psi_left.join(", "),
            if less { "less" } else { "more" },
            f.n(dl.heading_rad.to_degrees()),
            f.n(kl.heading_rad.to_degrees()),
            if less == (diff(&dl) < diff(&kl)) {
                format!(
                    ": the difference between its towers' extensions is {} ({} against {} mm)",
                    if less { "smaller" } else { "larger" },
                    f.n(diff(&dl)),
                    f.n(diff(&kl))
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
        Ok(Section {
            claim: Claim::Turning,
            verdict,
            finding,
            body: b,
            figures: vec![fig],
        })
    }

    fn divergence(&self) -> Result<Section, FigureError> {
        let (f, p, robot) = (self.f, self.p, &self.robot);
        let fig = self.figure(FigureId::Validation, &FigureInputs::new(p.clone()))?;
        let tables: Vec<Vec<PosePair>> = Gait::ALL
            .iter()
            .map(|&g| robot.gait(g))
            .collect::<Result<_, _>>()?;
        let y_max = tables
            .iter()
            .flat_map(|t| t.iter().map(|s| s.dynamic.y_mm))
            .fold(0.0, f64::max)
            .max(1e-12);
        let dist = |s: &PosePair| {
            (s.kinematic.x_mm - s.dynamic.x_mm).hypot(s.kinematic.y_mm - s.dynamic.y_mm)
        };
        let d: Vec<Vec<f64>> = tables
            .iter()
            .map(|t| (1..=GAIT_STEPS).map(|k| dist(&t[k])).collect())
            .collect();
        let grows = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]);
        let grows_fwd = grows(&d[0]);
        let grows_all = d.iter().all(|v| grows(v));
        let small_first = d.iter().all(|v| v[0] <= 0.10 * y_max);
        // Losses of one tower along the forward gait: friction work and energy lost at events.
        let fwd_targets: Vec<f64> = Gait::Forward.schedule_rad().iter().map(|s| s.0).collect();
        let states = robot.tower_run(&fwd_targets)?;
        let losses: Vec<f64> = states.iter().map(|s| 2.0 * (s.x[3] + s.lost_mj)).collect();
        let work: Vec<f64> = states.iter().map(|s| 2.0 * s.x[2]).collect();
        let ahead = tables[0][GAIT_STEPS].kinematic.y_mm > tables[0][GAIT_STEPS].dynamic.y_mm;
        let verdict = if grows_all && small_first && ahead {
            Verdict::Reproduced
        } else if grows_fwd && ahead {
            Verdict::Partly
        } else {
            Verdict::NotReproduced
        };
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
        b.push_str(&self.embed(&fig));
        let _ = write!(
            b,
            "Distance between the kinematic and the dynamic front-plate position after each \
             step, mm, and in % of the largest dynamic forward expansion Y_max = {} mm:\n\n\
             | gait | step 1 | step 2 | step 3 | step 4 |\n|---|---|---|---|---|\n",
            f.n(y_max)
        );
        for (g, v) in Gait::ALL.iter().zip(&d) {
            let cells: Vec<String> = v
                .iter()
                .map(|x| format!("{} ({} %)", f.n(*x), f.pct(*x, y_max)))
                .collect();
            let _ = writeln!(b, "| {} | {} |", g.name(), cells.join(" | "));
        }
        let fwd = &tables[0];
        let _ = write!(
            b,
            "| forward, dynamic / kinematic y | {} |\n\
             | forward, servo work so far, both towers (mJ) | {} |\n\
             | forward, losses so far (friction and events), both towers (mJ) | {} |\n\n",
            (1..=GAIT_STEPS)
                .map(|k| format!("{} %", f.pct(fwd[k].dynamic.y_mm, fwd[k].kinematic.y_mm)))
                .collect::<Vec<_>>()
                .join(" | "),
            work.iter().map(|w| f.n(*w)).collect::<Vec<_>>().join(" | "),
            losses
                .iter()
                .map(|w| f.n(*w))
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
                    .zip(&d)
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
            f.n(last(&losses)),
            f.n(last(&work)),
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
        Ok(Section {
            claim: Claim::Divergence,
            verdict,
            finding,
            body: b,
            figures: vec![fig],
        })
    }

    /// The largest jumps of κ over a sweep, against jumps of the left gait's two towers'
    /// expansions (a jump: a change between neighbouring designs more than five times the
    /// median change).
    fn jumps(&self, key: &str, values: &[f64], kappa: &[f64]) -> Result<Jumps, FigureError> {
        let (slow, fast): (Vec<f64>, Vec<f64>) = Gait::Left.schedule_rad().into_iter().unzip();
        let ys: Vec<(f64, f64)> = values
            .par_iter()
            .map(|&v| {
                let r = Robot::new(&self.p.with_value(key, v)?);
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

    fn pareto(&self, claim: Claim) -> Result<Section, FigureError> {
        let (f, p) = (self.f, self.p);
        let inputs = FigureInputs::new(p.clone());
        let (id, spec, table_values, more_d, more_k, sym, unit, q): (
            _,
            _,
            Vec<f64>,
            bool,
            bool,
            &str,
            &str,
            &str,
        ) = match claim {
            Claim::ParetoBellows => (
                FigureId::ParetoBellows,
                inputs.bellows_sweep.clone(),
                vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0],
                true,
                false,
                "k_b",
                " (N/m)",
                "As the bellows stiffness is increased, the robot can achieve further forward\n\
                 locomotion, as shown by the simulations run using the dynamic model and\n\
                 presented in figure 14. However, the increased forward locomotion is\n\
                 accompanied by a decrease in the turning curvature of the robot.",
            ),
            _ => (
                FigureId::ParetoFriction,
                inputs.friction_sweep.clone(),
                vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0],
                false,
                true,
                "μ",
                "",
                "Figure 15 is the Pareto front for the anisotropic feet design, demonstrating\n\
                 that higher friction impedes the forward locomotion of the robot, but allows for\n\
                 a tighter turning radius.",
            ),
        };
        let fig = self.figure(id, &inputs)?;
        let values = sweep_values(spec.range.0, spec.range.1, spec.steps);
        let points = sweep(p, &spec.key, &values)?;
        let table = sweep(p, &spec.key, &table_values)?;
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
        let (r_dk, r_pc) = (spearman(&dv, &kv), spearman(&psi, &chord));
        // A trend as claimed: a rank correlation of at least 0.5 in the claimed direction.
        let agrees = |r: f64, more: bool| if more { r >= 0.5 } else { r <= -0.5 };
        let (ok_d, ok_k) = (agrees(rd, more_d), agrees(rk, more_k));
        let verdict = match (ok_d, ok_k) {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        };
        let n_opt = points.iter().filter(|pt| pt.pareto).count();
        let (k_lo, k_hi) = kv
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &k| {
                (a.min(k), b.max(k))
            });
        let mut b = quote(q);
        let _ = write!(
            b,
            "\nThe claim: a higher {sym} gives {} forward locomotion D and {} turning curvature \
             κ, so that the designs form a trade-off (a Pareto front) between the two.\n\n",
            if more_d { "more" } else { "less" },
            if more_k { "more" } else { "less" },
        );
        b.push_str(&self.embed(&fig));
        let _ = write!(b, "| {sym}{unit} |");
        for pt in &table {
            let _ = write!(b, " {} |", fmt_num(pt.value));
        }
        b.push_str("\n|---|");
        b.push_str(&"---|".repeat(table.len()));
        b.push_str("\n| D (mm) |");
        for pt in &table {
            let _ = write!(b, " {} |", f.n(pt.metrics.forward_mm));
        }
        b.push_str("\n| ψ (°) |");
        for pt in &table {
            let _ = write!(b, " {} |", f.n(pt.metrics.heading_rad.to_degrees()));
        }
        b.push_str("\n| κ (1/m) |");
        for pt in &table {
            let _ = write!(b, " {} |", f.n(pt.metrics.curvature_per_m));
        }
        let trend = |r: f64| {
            if r >= 0.5 {
                "rises"
            } else if r <= -0.5 {
                "falls"
            } else {
                "shows no clear trend"
            }
        };
        let _ = write!(
            b,
            "\n\nOver the figure's {} designs from {sym} = {} to {}: rank correlation with \
             {sym} of D {} and of κ {}; of D with κ {} (a trade-off would make it negative); \
             {} designs are non-dominated; κ lies between {} and {} 1/m and changes direction \
             {} times.\n\n",
            values.len(),
            fmt_num(spec.range.0),
            fmt_num(spec.range.1),
            f.d(rd, 2),
            f.d(rk, 2),
            f.d(r_dk, 2),
            n_opt,
            f.n(k_lo),
            f.n(k_hi),
            reversals(&kv),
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
            let (psi_lo, psi_hi) = psi
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, c), &x| (a.min(x), c.max(x)));
            let _ = write!(
                b,
                " In this model a turn comes only from the difference between the two towers' \
                 extensions: over the sweep the heading ψ {} (between {}° and {}°) and the \
                 chord c the front plate travels {} (rank correlation of ψ and c {}); κ = \
                 2 sin(ψ/2)/c, their ratio, follows neither: its rank correlation with {sym} is \
                 {} against {} for ψ.",
                trend(spearman(&values, &psi)),
                f.n(psi_lo.to_degrees()),
                f.n(psi_hi.to_degrees()),
                if r_pc >= 0.5 {
                    "grows and shrinks with it"
                } else {
                    "does not simply follow it"
                },
                f.d(r_pc, 2),
                f.d(rk, 2),
                f.d(spearman(&values, &psi), 2),
            );
            let j = self.jumps(&spec.key, &values, &kv)?;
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
        b.push('\n');
        let finding = format!(
            "D {} (rank corr. {}), κ {} (rank corr. {})",
            trend(rd),
            f.d(rd, 2),
            trend(rk),
            f.d(rk, 2)
        );
        Ok(Section {
            claim,
            verdict,
            finding,
            body: b,
            figures: vec![fig],
        })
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

/// The closing section: how close the defaults sit to the drive's stall/snap boundary.
fn boundary(p: &Params, f: &Fmt) -> Result<String, FigureError> {
    let base = Robot::new(p).metrics()?;
    let mut s = String::from(
        "\n## Where the defaults sit\n\n\
         Several verdicts above turn on discrete events: whether a cell completes its snap \
         within its Δθ, or is handed over part-way. Changing one parameter by 4 % at a time:\n\n\
         | parameter | −4 %: D change | +4 %: D change | −4 %: κ change | +4 %: κ change |\n\
         |---|---|---|---|---|\n",
    );
    let mut elastic = Vec::new();
    for key in [
        "drive.stiffness_nmm_per_rad",
        "feet.mu",
        "bellows.preload_mm",
        "bellows.stiffness_n_per_m",
    ] {
        let spec = crate::model::params::ParamSpec::find(key).expect("a parameter of the table");
        let v = p.value_of(key).unwrap_or(f64::NAN);
        let mut cells = Vec::new();
        let mut d_rel = [f64::NAN; 2];
        let mut k_rel = [f64::NAN; 2];
        for (i, factor) in [0.96, 1.04].into_iter().enumerate() {
            if let Ok(q) = p.with_value(key, v * factor) {
                let m = Robot::new(&q).metrics()?;
                d_rel[i] = 100.0 * (m.forward_mm - base.forward_mm) / base.forward_mm;
                k_rel[i] = 100.0 * (m.curvature_per_m - base.curvature_per_m)
                    / base.curvature_per_m.abs().max(1e-12);
            }
        }
        for x in d_rel.iter().chain(&k_rel) {
            cells.push(if x.is_finite() {
                format!("{} %", f.d(*x, 2))
            } else {
                "—".into()
            });
        }
        elastic.push((
            spec.symbol,
            d_rel.iter().fold(0.0f64, |m, x| m.max(x.abs())) / 4.0,
        ));
        let _ = writeln!(
            s,
            "| {} = {} | {} |",
            spec.axis_label(),
            fmt_num(v),
            cells.join(" | ")
        );
    }
    let steep: Vec<String> = elastic
        .iter()
        .filter(|(_, e)| *e >= 2.0)
        .map(|(sym, e)| format!("{sym} (×{})", f.d(*e, 2)))
        .collect();
    let _ = write!(
        s,
        "\nAt these parameters D = {} mm and κ = {} 1/m. {} See `docs/model.md` §10 and \
         `assets/CALIBRATION.md`.\n",
        f.n(base.forward_mm),
        f.n(base.curvature_per_m),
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
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_rounds_to_significant_digits() {
        assert_eq!(sig(15.7149, 3), "15.7");
        assert_eq!(sig(0.0012345, 3), "0.00123");
        assert_eq!(sig(9.996, 3), "10.0");
        assert_eq!(sig(1234.4, 3), "1234");
        assert_eq!(sig(-2.5e-12, 3), "0");
        assert_eq!(sig(-0.0, 3), "0");
        assert_eq!(sig(-0.0004, 1), "−0.0004");
        assert_eq!(sig(-7.185, 3), "−7.18");
    }

    #[test]
    fn a_value_at_a_rounding_boundary_is_noted() {
        let f = Fmt::default();
        f.n(1.2345);
        assert!(f.fragile.borrow().is_empty());
        f.n(1.235);
        assert_eq!(f.fragile.borrow().len(), 1);
    }

    #[test]
    fn spearman_and_reversals() {
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 40.0]), 1.0);
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]), -1.0);
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[5.0, 5.0, 5.0]), 0.0);
        assert_eq!(reversals(&[1.0, 2.0, 2.0, 1.0, 3.0]), 2);
    }
}
