//! The figures computed from a design: the paper's (free-twist curve, expansion profiles,
//! paths, cell heights, validation, Pareto fronts) and those beyond it (torque demand, floor
//! path, turning map, design map, sensitivity). Pure functions of [`FigureInputs`]; long ones
//! ask `cancel` between pieces of work and give up with [`FigureError::Cancelled`].

use super::axes::{axis_values, explored};
use super::palette::{self as pal};
use super::{
    Axis, Cursor, Figure, FigureId, Heatmap, Item, Mark, MarkKind, Panel, Pick, Scale, Series,
    Shape,
};
use crate::model::design::{
    MapError, MetricsMemo, SweepError, design_map_resumable, sweep_resumable, sweep_values,
    turning_map,
};
use crate::model::drive::{free_twist_curve, free_twist_summary};
use crate::model::params::{PARAMS, ParamError, ParamSpec, Params};
use crate::model::robot::{GAIT_STEPS, Gait, Robot, RobotPose, ServoRangeError, TraceSample};
use crate::model::tower::TowerError;
use crate::model::validate::{Measurement, compare};

use crate::analysis::TIMELINE_DT_S;

/// Points of the free-twist curve between the stable states.
const CURVE_SAMPLES: usize = 400;

/// A two-parameter grid: keys, inclusive ranges and points per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSpec {
    pub x_key: String,
    pub x_range: (f64, f64),
    pub y_key: String,
    pub y_range: (f64, f64),
    pub steps: (usize, usize),
}

impl Default for MapSpec {
    fn default() -> Self {
        let (x, y) = ("bellows.stiffness_n_per_m", "feet.mu");
        MapSpec {
            x_key: x.into(),
            x_range: explored(x),
            y_key: y.into(),
            y_range: explored(y),
            steps: (64, 64),
        }
    }
}

/// Most designs one map or sweep computes (bounds time and memory: about 1 ms each).
pub const MAX_DESIGNS: usize = 65_536;

impl MapSpec {
    /// Checks the spec against the parameter table: numeric keys, distinct, finite ranges
    /// inside the allowed ones for `p`, non-empty and bounded grids. Errors name the fields
    /// `x_key`, `x_range`, `y_key`, `y_range` or `steps`; a range beyond what a parameter
    /// allows is refused by the parameter table, naming the parameter.
    pub fn check(&self, p: &Params) -> Result<(), FigureError> {
        let numeric = || {
            PARAMS
                .iter()
                .filter(|s| s.is_numeric())
                .map(ParamSpec::name)
                .collect::<Vec<_>>()
                .join(", ")
        };
        for (field, key) in [("x_key", &self.x_key), ("y_key", &self.y_key)] {
            if !ParamSpec::find(key).is_some_and(ParamSpec::is_numeric) {
                return Err(FigureError::input(
                    field,
                    format!("{key:?} is not a numeric parameter; allowed: {}", numeric()),
                ));
            }
        }
        if self.x_key == self.y_key {
            return Err(FigureError::input(
                "y_key",
                format!(
                    "{} is on both axes: choose two different parameters",
                    self.x_key
                ),
            ));
        }
        for (field, (a, b)) in [("x_range", self.x_range), ("y_range", self.y_range)] {
            if !(a.is_finite() && b.is_finite()) || a >= b {
                return Err(FigureError::input(
                    field,
                    format!("{a}:{b} is not a range: give A:B with finite A < B"),
                ));
            }
        }
        for (key, (a, b)) in [(&self.x_key, self.x_range), (&self.y_key, self.y_range)] {
            p.with_value(key, a)?;
            p.with_value(key, b)?;
        }
        let (nx, ny) = self.steps;
        if nx < 2 || ny < 2 || nx.saturating_mul(ny) > MAX_DESIGNS {
            return Err(FigureError::input(
                "steps",
                format!(
                    "{nx},{ny}: allowed 2 or more per axis and at most {MAX_DESIGNS} designs in all"
                ),
            ));
        }
        Ok(())
    }

    pub fn xs(&self) -> Vec<f64> {
        axis_values(&self.x_key, self.x_range, self.steps.0)
    }

    pub fn ys(&self) -> Vec<f64> {
        axis_values(&self.y_key, self.y_range, self.steps.1)
    }
}

/// A one-parameter sweep for a Pareto figure.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    pub key: String,
    pub range: (f64, f64),
    pub steps: usize,
}

impl SweepSpec {
    /// 256 designs over the exploration range of `key`.
    pub fn over(key: &str) -> SweepSpec {
        SweepSpec {
            key: key.into(),
            range: explored(key),
            steps: 256,
        }
    }

    pub fn bellows() -> SweepSpec {
        SweepSpec::over("bellows.stiffness_n_per_m")
    }

    pub fn friction() -> SweepSpec {
        SweepSpec::over("feet.mu")
    }

    pub fn values(&self) -> Vec<f64> {
        axis_values(&self.key, self.range, self.steps)
    }
}

/// What the figures are computed from.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureInputs {
    pub params: Params,
    /// The servo angles of the pose now shown, degrees.
    pub phi_l_deg: f64,
    pub phi_r_deg: f64,
    /// The gait of the gait-dependent figures (expansion, torque).
    pub gait: Gait,
    /// Crawl cycles of the floor path.
    pub cycles: usize,
    /// Measured front-plate positions, if any.
    pub measurements: Option<Vec<Measurement>>,
    pub bellows_sweep: SweepSpec,
    pub friction_sweep: SweepSpec,
    pub map: MapSpec,
    /// Points per axis of the turning map.
    pub turning_steps: usize,
}

impl FigureInputs {
    pub fn new(params: Params) -> FigureInputs {
        FigureInputs {
            params,
            phi_l_deg: 0.0,
            phi_r_deg: 0.0,
            gait: Gait::Forward,
            cycles: 10,
            measurements: None,
            bellows_sweep: SweepSpec::bellows(),
            friction_sweep: SweepSpec::friction(),
            map: MapSpec::default(),
            turning_steps: 32,
        }
    }
}

/// The inputs figure `id` depends on: the others set to fixed values, so two requests that
/// differ only in what the figure does not show compare equal (a cache key). The servo angles
/// of the turning map only move its marker ([`place_current`]).
pub fn relevant(id: FigureId, inp: &FigureInputs) -> FigureInputs {
    let mut k = FigureInputs::new(inp.params.clone());
    match id {
        FigureId::Paths => (k.phi_l_deg, k.phi_r_deg) = (inp.phi_l_deg, inp.phi_r_deg),
        FigureId::GaitExpansion | FigureId::Torque => k.gait = inp.gait,
        FigureId::FloorPath => k.cycles = inp.cycles,
        FigureId::Validation | FigureId::Fit => k.measurements = inp.measurements.clone(),
        FigureId::ParetoBellows => k.bellows_sweep = inp.bellows_sweep.clone(),
        FigureId::ParetoFriction => k.friction_sweep = inp.friction_sweep.clone(),
        FigureId::DesignMap => k.map = inp.map.clone(),
        FigureId::TurningMap => k.turning_steps = inp.turning_steps,
        FigureId::FreeTwist
        | FigureId::CellExpansion
        | FigureId::CellHeights
        | FigureId::Sensitivity => {}
    }
    k
}

/// Points per axis of a coarse first pass of a map, and designs of a coarse sweep.
pub const COARSE_MAP: usize = 16;
pub const COARSE_SWEEP: usize = 32;

/// The inputs of a quick first pass of a figure that sweeps or maps (a coarser grid), if the
/// full grid is finer than that.
pub fn coarse(id: FigureId, inp: &FigureInputs) -> Option<FigureInputs> {
    let mut c = inp.clone();
    match id {
        FigureId::DesignMap if inp.map.steps.0 * inp.map.steps.1 > COARSE_MAP * COARSE_MAP => {
            c.map.steps = (
                inp.map.steps.0.min(COARSE_MAP),
                inp.map.steps.1.min(COARSE_MAP),
            );
        }
        FigureId::TurningMap if inp.turning_steps > COARSE_MAP => c.turning_steps = COARSE_MAP,
        FigureId::ParetoBellows if inp.bellows_sweep.steps > COARSE_SWEEP => {
            c.bellows_sweep.steps = COARSE_SWEEP
        }
        FigureId::ParetoFriction if inp.friction_sweep.steps > COARSE_SWEEP => {
            c.friction_sweep.steps = COARSE_SWEEP
        }
        _ => return None,
    }
    Some(c)
}

/// Moves the marks that stand for the servo angles now to `inp`'s (a figure served from a
/// cache, computed for other servo angles).
pub fn place_current(fig: &mut Figure, inp: &FigureInputs) {
    if fig.id != FigureId::TurningMap {
        return;
    }
    for p in &mut fig.panels {
        for m in p.marks.iter_mut().filter(|m| m.kind == MarkKind::Current) {
            m.at = [inp.phi_l_deg, inp.phi_r_deg];
        }
    }
}

/// Why a figure has no data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FigureError {
    /// Bad input; `fields` names what to change (`section.key` parameters or a spec field).
    #[error("{message}")]
    Input {
        message: String,
        fields: Vec<String>,
    },
    /// The inputs changed while it was computed.
    #[error("abandoned: the inputs changed")]
    Cancelled,
}

impl FigureError {
    fn input(field: &str, message: String) -> FigureError {
        FigureError::Input {
            message: format!("{field}: {message}"),
            fields: vec![field.to_string()],
        }
    }

    /// The fields the error is about.
    pub fn fields(&self) -> &[String] {
        match self {
            FigureError::Input { fields, .. } => fields,
            FigureError::Cancelled => &[],
        }
    }
}

impl From<ParamError> for FigureError {
    fn from(e: ParamError) -> Self {
        FigureError::Input {
            fields: e.fields(),
            message: e.to_string(),
        }
    }
}

impl From<TowerError> for FigureError {
    fn from(e: TowerError) -> Self {
        FigureError::Input {
            fields: e.fields().iter().map(|s| s.to_string()).collect(),
            message: e.to_string(),
        }
    }
}

impl From<SweepError> for FigureError {
    fn from(e: SweepError) -> Self {
        match e {
            SweepError::Param(p) => p.into(),
            SweepError::Cancelled => FigureError::Cancelled,
            SweepError::Model { ref source, .. } => FigureError::Input {
                fields: source.fields().iter().map(|s| s.to_string()).collect(),
                message: e.to_string(),
            },
        }
    }
}

impl From<MapError> for FigureError {
    fn from(e: MapError) -> Self {
        match e {
            MapError::Param(p) => p.into(),
            MapError::Cancelled => FigureError::Cancelled,
            MapError::Model { ref source, .. } => FigureError::Input {
                fields: source.fields().iter().map(|s| s.to_string()).collect(),
                message: e.to_string(),
            },
        }
    }
}

type Cancel<'a> = &'a (dyn Fn() -> bool + Sync);

/// Computes one figure. `cancel` is asked between pieces of work.
pub fn build(id: FigureId, inp: &FigureInputs, cancel: Cancel) -> Result<Figure, FigureError> {
    build_resumable(id, inp, cancel, &MetricsMemo::default())
}

/// As `build`, keeping the metrics of the designs a sweep, map or sensitivity figure evaluates
/// in `memo`: after [`FigureError::Cancelled`], the same call with the same memo goes on where
/// it stopped (one memo per figure and inputs).
pub fn build_resumable(
    id: FigureId,
    inp: &FigureInputs,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Figure, FigureError> {
    inp.params.validate()?;
    let robot = Robot::new(&inp.params);
    let (title, caption, panels) = match id {
        FigureId::FreeTwist => free_twist(&robot),
        FigureId::CellExpansion => cell_expansion(&inp.params)?,
        FigureId::GaitExpansion => gait_expansion(&robot, inp.gait)?,
        FigureId::Paths => paths(&robot, [inp.phi_l_deg, inp.phi_r_deg])?,
        FigureId::CellHeights => cell_heights(&robot),
        FigureId::Validation => validation(&robot, inp.measurements.as_deref())?,
        FigureId::Fit => fit_residuals(&robot, inp.measurements.as_deref())?,
        FigureId::ParetoBellows => pareto(&inp.params, &inp.bellows_sweep, cancel, memo)?,
        FigureId::ParetoFriction => pareto(&inp.params, &inp.friction_sweep, cancel, memo)?,
        FigureId::Torque => torque(&robot, inp.gait)?,
        FigureId::FloorPath => floor_path(&robot, inp.cycles)?,
        FigureId::TurningMap => turning(&robot, inp, cancel)?,
        FigureId::DesignMap => design(&inp.params, &inp.map, cancel, memo)?,
        FigureId::Sensitivity => sensitivity(&inp.params, cancel, memo)?,
    };
    Ok(Figure {
        id,
        title,
        caption,
        panels,
    })
}

type Parts = (String, String, Vec<Panel>);

fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Servo rotation axis.
fn servo_axis(label: &str) -> Axis {
    Axis::new(format!("{label} (°)"), "servo_deg")
}

fn free_twist(robot: &Robot) -> Parts {
    let c = robot.tower.cell();
    let curve = free_twist_curve(c, CURVE_SAMPLES);
    let sum = free_twist_summary(c);
    let s = |h: f64| h - c.h1_mm;
    let s_axis = || Axis::new("extension s = H − H1 (mm)", "extension_mm");
    let mut force = Panel::new(
        "free-twist force",
        s_axis(),
        Axis::new("F_zt = dE/dH (N), > 0 resists extension", "force_n"),
    )
    .legend(super::Corner::LowerLeft);
    force.series.push(Series::line(
        "F_zt",
        pal::DYNAMIC,
        curve.iter().map(|p| [s(p.h_mm), p.force_n]).collect(),
    ));
    let stroke = c.stroke_mm();
    force.marks = vec![
        Mark::point(MarkKind::Stable, "folded (stable)", 0.0, 0.0),
        Mark::point(MarkKind::Stable, "deployed (stable)", stroke, 0.0),
        Mark::point(
            MarkKind::Unstable,
            "snap-through (unstable)",
            s(sum.snap_height_mm),
            0.0,
        ),
        Mark::point(
            MarkKind::Extremum,
            "largest resisting force",
            s(sum.peak_h_mm),
            sum.peak_force_n,
        ),
        Mark::point(
            MarkKind::Extremum,
            "largest pulling force",
            s(sum.min_h_mm),
            sum.min_force_n,
        ),
    ];
    let mut energy = Panel::new(
        "truss energy",
        s_axis(),
        Axis::new("E(H, θ_zt) (mJ)", "energy_mj"),
    )
    .legend(super::Corner::UpperRight);
    energy.series.push(Series::line(
        "E",
        pal::SECOND,
        curve.iter().map(|p| [s(p.h_mm), p.energy_mj]).collect(),
    ));
    let e_end = curve.last().map_or(0.0, |p| p.energy_mj);
    energy.marks = vec![
        Mark::point(MarkKind::Stable, "folded (stable)", 0.0, curve[0].energy_mj),
        Mark::point(MarkKind::Stable, "deployed (stable)", stroke, e_end),
        Mark::point(
            MarkKind::Unstable,
            "energy barrier (unstable)",
            s(sum.snap_height_mm),
            sum.barrier_mj,
        ),
    ];
    (
        "Free-twist force and energy of one Kresling cell".into(),
        format!(
            "Pulled with one end free to rotate: zero force at the stable states s = 0 and s = {stroke:.3} mm and at the snap-through s = {:.3} mm; barrier {:.3} mJ.",
            s(sum.snap_height_mm),
            sum.barrier_mj
        ),
        vec![force, energy],
    )
}

/// Samples a timeline with at most `max` samples (the duration decides the interval).
fn sample(
    robot: &Robot,
    schedule: &[(f64, f64)],
    max: usize,
) -> Result<Vec<TraceSample>, TowerError> {
    let timeline = robot.simulate(schedule)?;
    let dt = (timeline.duration_s / max as f64).max(TIMELINE_DT_S);
    let mut rows = Vec::with_capacity(timeline.sample_count(dt));
    robot.sample_timeline(&timeline, timeline.sample_times(dt), |s| rows.push(s));
    Ok(rows)
}

/// Kinematic poses along the servo angles of a dynamic timeline (continued sample to sample).
fn kinematic_along(robot: &Robot, rows: &[TraceSample]) -> Vec<RobotPose> {
    let mut prev: Option<RobotPose> = None;
    rows.iter()
        .map(|r| {
            let k = robot.kinematic_pose(r.left.phi_rad, r.right.phi_rad, prev.as_ref());
            prev = Some(k);
            k
        })
        .collect()
}

fn cell_expansion(p: &Params) -> Result<Parts, FigureError> {
    let dtheta = Robot::new(p).tower.cell().twist_rad();
    let variants = [
        ("origami only", 0.0, 0.0),
        ("+ bellows", p.bellows.stiffness_n_per_m, 0.0),
        ("+ friction", 0.0, p.feet.mu),
        ("all", p.bellows.stiffness_n_per_m, p.feet.mu),
    ];
    let mut panel = Panel::new(
        "one cell, servo from 0 to Δθ",
        servo_axis("servo rotation φ"),
        Axis::new("half-plate expansion y (mm)", "expansion_mm"),
    );
    for (i, (name, kb, mu)) in variants.into_iter().enumerate() {
        let q = p
            .with_value("bellows.stiffness_n_per_m", kb)?
            .with_value("feet.mu", mu)?;
        let robot = Robot::new(&q);
        let rows = sample(&robot, &[(dtheta, dtheta)], 600)?;
        panel.series.push(Series::line(
            name,
            pal::VARIANTS[i],
            rows.iter()
                .map(|r| [deg(r.left.phi_rad), r.left.y_mm])
                .collect(),
        ));
    }
    let robot = Robot::new(p);
    let kin: Vec<[f64; 2]> = (0..=100)
        .map(|i| {
            let phi = dtheta * i as f64 / 100.0;
            [
                deg(phi),
                robot.tower.kinematic_cells(phi).ext_mm.iter().sum(),
            ]
        })
        .collect();
    panel
        .series
        .push(Series::dashed("kinematic", pal::KINEMATIC, kin));
    Ok((
        "Single-cell expansion: origami, bellows and friction".into(),
        format!(
            "One tower turned through one cell's twist Δθ = {:.1}° and held until the plate rests; bellows k_b = {} N/m preloaded {} mm, friction μ = {}.",
            deg(dtheta),
            p.bellows.stiffness_n_per_m,
            p.bellows.preload_mm,
            p.feet.mu
        ),
        vec![panel],
    ))
}

/// Servo angle that moves through the whole gait (the faster servo), rad.
fn lead(r: &TraceSample) -> f64 {
    r.left.phi_rad.max(r.right.phi_rad)
}

/// Hand-over lines at multiples of Δθ up to `max_rad`.
fn hand_overs(robot: &Robot, max_rad: f64) -> Vec<Mark> {
    let dtheta = robot.tower.cell().twist_rad();
    (1..6)
        .map(|k| k as f64 * dtheta)
        .filter(|&phi| phi < max_rad - 1e-9)
        .map(|phi| Mark::vline(MarkKind::HandOver, "hand-over", deg(phi)))
        .collect()
}

/// The samples at which a tower's active cell first passes the snap-through extension.
fn snaps(robot: &Robot, rows: &[TraceSample], left: bool) -> Vec<usize> {
    let c = robot.tower.cell();
    let snap_ext = free_twist_summary(c).snap_height_mm - c.h1_mm;
    let mut out = Vec::new();
    let mut done = [false; 6];
    for (i, r) in rows.iter().enumerate() {
        let t = if left { &r.left } else { &r.right };
        let cell = t.active_cell.saturating_sub(1).min(5);
        if !done[cell] && t.cells.ext_mm[cell] >= snap_ext {
            done[cell] = true;
            out.push(i);
        }
    }
    out
}

fn gait_expansion(robot: &Robot, gait: Gait) -> Result<Parts, FigureError> {
    let rows = sample(robot, &gait.schedule_rad(), 4000)?;
    let kin = kinematic_along(robot, &rows);
    let table = robot.gait(gait)?;
    let mut panel = Panel::new(
        format!("{} gait", gait.name()),
        servo_axis("servo rotation max(φL, φR)"),
        Axis::new("forward expansion y (mm)", "expansion_mm"),
    );
    panel.series.push(Series::line(
        "dynamic",
        pal::DYNAMIC,
        rows.iter().map(|r| [deg(lead(r)), r.pose.y_mm]).collect(),
    ));
    panel.series.push(Series::dashed(
        "kinematic",
        pal::KINEMATIC,
        rows.iter()
            .zip(&kin)
            .map(|(r, k)| [deg(lead(r)), k.y_mm])
            .collect(),
    ));
    let step_x = |k: usize| {
        let (l, r) = gait.step_deg(k);
        l.max(r)
    };
    panel.series.push(Series::points(
        "dynamic, stop-and-stare steps",
        pal::DYNAMIC,
        Shape::Circle,
        table
            .iter()
            .enumerate()
            .map(|(k, s)| [step_x(k), s.dynamic.y_mm])
            .collect(),
    ));
    panel.series.push(Series::points(
        "kinematic steps",
        pal::KINEMATIC,
        Shape::Square,
        table
            .iter()
            .enumerate()
            .map(|(k, s)| [step_x(k), s.kinematic.y_mm])
            .collect(),
    ));
    panel.marks = hand_overs(robot, step_x(GAIT_STEPS).to_radians());
    for i in snaps(robot, &rows, gait != Gait::Left) {
        let r = &rows[i];
        panel.marks.push(Mark::point(
            MarkKind::Snap,
            "snap",
            deg(lead(r)),
            r.pose.y_mm,
        ));
    }
    panel.cursor = Some(Cursor::ServoDeg);
    let (d, k) = (
        table[GAIT_STEPS].dynamic.y_mm,
        table[GAIT_STEPS].kinematic.y_mm,
    );
    Ok((
        format!("Forward expansion over the {} gait", gait.name()),
        format!(
            "Stop-and-stare steps of Table 1; after step 4 the dynamic model reaches {d:.2} mm, {:.0} % of the kinematic {k:.2} mm.",
            100.0 * d / k
        ),
        vec![panel],
    ))
}

fn servo_error(field: &'static str) -> impl Fn(ServoRangeError) -> FigureError {
    move |e| FigureError::Input {
        message: e.to_string(),
        fields: vec![field.to_string()],
    }
}

fn paths(robot: &Robot, phi_deg: [f64; 2]) -> Result<Parts, FigureError> {
    let mut panel = Panel::new(
        "front-plate centroid",
        Axis::new("x (mm), robot's right +", "x_mm"),
        Axis::new("y (mm), forward +", "y_mm"),
    );
    panel.equal_aspect = true;
    for (g, colour) in Gait::ALL.into_iter().zip(pal::GAITS) {
        let rows = sample(robot, &g.schedule_rad(), 2000)?;
        let kin = kinematic_along(robot, &rows);
        panel.series.push(Series::line(
            format!("{}, dynamic", g.name()),
            colour,
            rows.iter().map(|r| [r.pose.x_mm, r.pose.y_mm]).collect(),
        ));
        panel.series.push(Series::dashed(
            format!("{}, kinematic", g.name()),
            colour,
            kin.iter().map(|k| [k.x_mm, k.y_mm]).collect(),
        ));
    }
    let (l, r) = (
        robot
            .servo_rad("phi_l", phi_deg[0])
            .map_err(servo_error("phi_l"))?,
        robot
            .servo_rad("phi_r", phi_deg[1])
            .map_err(servo_error("phi_r"))?,
    );
    let rows = sample(robot, &[(l, r)], 2000)?;
    panel.series.push(Series::line(
        "both servos from rest to (φL, φR)",
        pal::CURRENT,
        rows.iter().map(|r| [r.pose.x_mm, r.pose.y_mm]).collect(),
    ));
    Ok((
        "Front-plate paths of the three gaits".into(),
        format!(
            "The centroid of the front plate over steps 1–4 of each gait, back plate fixed; solid: dynamic, dashed: kinematic; black: both servos driven from rest to φL = {:.1}°, φR = {:.1}°.",
            phi_deg[0], phi_deg[1]
        ),
        vec![panel],
    ))
}

fn cell_heights(robot: &Robot) -> Parts {
    let t = &robot.tower;
    let c = t.cell();
    let max = t.max_phi();
    let n = 600;
    let cells: Vec<_> = (0..=n)
        .map(|i| {
            let phi = max * i as f64 / n as f64;
            (deg(phi), t.kinematic_cells(phi))
        })
        .collect();
    let mut panel = Panel::new(
        "kinematic model",
        servo_axis("servo rotation φ"),
        Axis::new("cell height H (mm)", "height_mm"),
    );
    for (k, &cell) in t.order.iter().enumerate() {
        panel.series.push(Series::line(
            format!("cell {} (deploys {})", cell + 1, ordinal(k + 1)),
            pal::cell_colour(k),
            cells
                .iter()
                .map(|(phi, s)| [*phi, c.h1_mm + s.ext_mm[cell]])
                .collect(),
        ));
    }
    panel.marks = hand_overs(robot, max);
    (
        "Kinematic cell heights over the servo rotation".into(),
        format!(
            "Each cell deploys from H1 = {:.2} mm to H2 = {:.2} mm over its Δθ = {:.1}°, one at a time in snap order.",
            c.h1_mm,
            c.h2_mm,
            deg(c.twist_rad())
        ),
        vec![panel],
    )
}

fn ordinal(k: usize) -> String {
    match k {
        1 => "1st".into(),
        2 => "2nd".into(),
        3 => "3rd".into(),
        k => format!("{k}th"),
    }
}

fn validation(robot: &Robot, measured: Option<&[Measurement]>) -> Result<Parts, FigureError> {
    let step_axis = || Axis::new("gait step", "step");
    let mut exp = Panel::new(
        "forward expansion per step",
        step_axis(),
        Axis::new("y (mm)", "y_mm"),
    );
    let mut err = Panel::new(
        "error per step",
        step_axis(),
        Axis::new("error (% of Y_max)", "error_pct"),
    );
    let tables: Vec<_> = Gait::ALL
        .into_iter()
        .map(|g| Ok((g, robot.gait(g)?)))
        .collect::<Result<_, TowerError>>()?;
    for ((g, table), colour) in tables.iter().zip(pal::GAITS) {
        let pts = |f: &dyn Fn(usize) -> f64| (0..table.len()).map(|k| [k as f64, f(k)]).collect();
        exp.series.push(Series::line(
            format!("{}, dynamic", g.name()),
            colour,
            pts(&|k| table[k].dynamic.y_mm),
        ));
        exp.series.push(Series::dashed(
            format!("{}, kinematic", g.name()),
            colour,
            pts(&|k| table[k].kinematic.y_mm),
        ));
    }
    let caption = match measured {
        Some(m) => {
            let errors = compare(robot, m).map_err(|e| FigureError::Input {
                message: format!("measurements: {e}"),
                fields: vec!["measurements".into()],
            })?;
            for (g, colour) in Gait::ALL.into_iter().zip(pal::GAITS) {
                let of_gait: Vec<_> = m
                    .iter()
                    .zip(&errors)
                    .filter(|(mm, _)| mm.gait == g)
                    .collect();
                if of_gait.is_empty() {
                    continue;
                }
                exp.series.push(Series::points(
                    format!("{}, measured", g.name()),
                    colour,
                    Shape::Diamond,
                    of_gait
                        .iter()
                        .map(|(mm, _)| [mm.step as f64, mm.y_mm])
                        .collect(),
                ));
                // Errors at the measured steps only: markers (a gait measured at one step has
                // no line to draw).
                err.series.push(Series::points(
                    format!("{}, dynamic", g.name()),
                    colour,
                    Shape::Circle,
                    of_gait
                        .iter()
                        .map(|(mm, e)| [mm.step as f64, e.dyn_error_pct])
                        .collect(),
                ));
                err.series.push(Series::points(
                    format!("{}, kinematic", g.name()),
                    colour,
                    Shape::Square,
                    of_gait
                        .iter()
                        .map(|(mm, e)| [mm.step as f64, e.kin_error_pct])
                        .collect(),
                ));
            }
            let worst = |f: fn(&crate::model::validate::StepError) -> f64| {
                errors.iter().map(f).fold(0.0, f64::max)
            };
            format!(
                "Model against {} measured positions: error |P_model − P_measured| / Y_max up to {:.1} % (dynamic) and {:.1} % (kinematic).",
                m.len(),
                worst(|e| e.dyn_error_pct),
                worst(|e| e.kin_error_pct)
            )
        }
        None => {
            // Without measurements: how far the kinematic model is from the dynamic one, on the
            // same scale (% of the largest dynamic forward expansion).
            let y_max = tables
                .iter()
                .flat_map(|(_, t)| t.iter().map(|s| s.dynamic.y_mm))
                .fold(0.0, f64::max)
                .max(1e-12);
            for ((g, table), colour) in tables.iter().zip(pal::GAITS) {
                err.series.push(Series::line(
                    format!("{}, kinematic − dynamic", g.name()),
                    colour,
                    table
                        .iter()
                        .enumerate()
                        .map(|(k, s)| {
                            let d = (s.kinematic.x_mm - s.dynamic.x_mm)
                                .hypot(s.kinematic.y_mm - s.dynamic.y_mm);
                            [k as f64, 100.0 * d / y_max]
                        })
                        .collect(),
                ));
            }
            "No measurements given (peri figures --measurements FILE.csv adds them): the error panel shows the kinematic model's distance from the dynamic one, in % of the largest dynamic expansion.".into()
        }
    };
    Ok((
        "Dynamic and kinematic models per gait step".into(),
        caption,
        vec![exp, err],
    ))
}

/// The dynamic model's front-plate position per gait step against the measured one, and the
/// residual |model − measured| in mm: what `peri fit` minimises (docs/model.md §11).
fn fit_residuals(robot: &Robot, measured: Option<&[Measurement]>) -> Result<Parts, FigureError> {
    let step_axis = || Axis::new("gait step", "step");
    let mut ys = Panel::new(
        "forward position y per step",
        step_axis(),
        Axis::new("y (mm)", "y_mm"),
    );
    let mut xs = Panel::new(
        "lateral position x per step",
        step_axis(),
        Axis::new("x (mm)", "x_mm"),
    );
    let mut res = Panel::new(
        "residual per step",
        step_axis(),
        Axis::new("|model − measured| (mm)", "residual_mm"),
    );
    let tables: Vec<_> = Gait::ALL
        .into_iter()
        .map(|g| Ok((g, robot.gait(g)?)))
        .collect::<Result<_, TowerError>>()?;
    for ((g, table), colour) in tables.iter().zip(pal::GAITS) {
        let line = |f: &dyn Fn(&RobotPose) -> f64| {
            table
                .iter()
                .enumerate()
                .map(|(k, s)| [k as f64, f(&s.dynamic)])
                .collect()
        };
        ys.series.push(Series::line(
            format!("{}, model", g.name()),
            colour,
            line(&|p| p.y_mm),
        ));
        xs.series.push(Series::line(
            format!("{}, model", g.name()),
            colour,
            line(&|p| p.x_mm),
        ));
        let Some(m) = measured else { continue };
        let of_gait: Vec<(&Measurement, RobotPose)> = m
            .iter()
            .filter(|mm| mm.gait == *g)
            .filter_map(|mm| table.get(mm.step).map(|s| (mm, s.dynamic)))
            .collect();
        if of_gait.is_empty() {
            continue;
        }
        let pts = |f: &dyn Fn(&Measurement, &RobotPose) -> f64| {
            of_gait
                .iter()
                .map(|(mm, p)| [mm.step as f64, f(mm, p)])
                .collect()
        };
        let name = format!("{}, measured", g.name());
        ys.series.push(Series::points(
            name.clone(),
            colour,
            Shape::Diamond,
            pts(&|mm, _| mm.y_mm),
        ));
        xs.series.push(Series::points(
            name,
            colour,
            Shape::Diamond,
            pts(&|mm, _| mm.x_mm),
        ));
        res.series.push(Series::points(
            format!("{}, residual", g.name()),
            colour,
            Shape::Circle,
            pts(&|mm, p| (p.x_mm - mm.x_mm).hypot(p.y_mm - mm.y_mm)),
        ));
    }
    let caption = match measured {
        Some(m) => {
            let ssr: f64 = res
                .series
                .iter()
                .flat_map(|s| s.xy().iter().map(|p| p[1] * p[1]))
                .sum();
            format!(
                "The dynamic model against {} measured positions: RMS residual {:.3} mm over their x and y (what peri fit minimises).",
                m.len(),
                (ssr / (2 * m.len()).max(1) as f64).sqrt()
            )
        }
        None => "No measurements given (peri figures --measurements FILE.csv, or a fit in the window, adds them): the dynamic model's positions only.".into(),
    };
    let mut panels = vec![ys, xs];
    if !res.series.is_empty() {
        panels.push(res);
    }
    Ok(("Model against measured positions".into(), caption, panels))
}

fn param_axis(key: &str) -> Axis {
    let label = ParamSpec::find(key).map_or_else(|| key.to_string(), ParamSpec::axis_label);
    Axis::new(label, key.to_string())
}

fn d_axis() -> Axis {
    Axis::new("forward locomotion D (mm / cycle)", "forward_mm")
}

fn k_axis() -> Axis {
    Axis::new("turning curvature κ (1/m)", "curvature_per_m")
}

fn pareto(
    p: &Params,
    spec: &SweepSpec,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    let values = spec.values();
    let points = sweep_resumable(p, &spec.key, &values, &|| {}, cancel, memo)?;
    if cancel() {
        return Err(FigureError::Cancelled);
    }
    let current = Robot::new(p).metrics()?;
    let here = p.value_of(&spec.key).unwrap_or(f64::NAN);
    let sym = ParamSpec::find(&spec.key).map_or(spec.key.as_str(), |s| s.symbol);
    let mut front = Panel::new(format!("Pareto front over {sym}"), d_axis(), k_axis());
    let dk: Vec<[f64; 2]> = points
        .iter()
        .map(|pt| [pt.metrics.forward_mm, pt.metrics.curvature_per_m])
        .collect();
    front.series.push(Series::points(
        "designs",
        pal::DOMINATED,
        Shape::Circle,
        dk.iter()
            .zip(&points)
            .filter(|(_, pt)| !pt.pareto)
            .map(|(q, _)| *q)
            .collect(),
    ));
    let mut optimal: Vec<[f64; 2]> = dk
        .iter()
        .zip(&points)
        .filter(|(_, pt)| pt.pareto)
        .map(|(q, _)| *q)
        .collect();
    optimal.sort_by(|a, b| a[0].total_cmp(&b[0]));
    front
        .series
        .push(Series::line("Pareto front", pal::PARETO, optimal.clone()));
    front.series.push(Series::points(
        "non-dominated",
        pal::PARETO,
        Shape::Circle,
        optimal,
    ));
    front.marks.push(Mark::point(
        MarkKind::Current,
        "this design",
        current.forward_mm,
        current.curvature_per_m,
    ));
    front.pick = Some(Pick::Sweep {
        key: spec.key.clone(),
        values: values.clone(),
        points: dk,
    });
    let mut vs_d = Panel::new(format!("D over {sym}"), param_axis(&spec.key), d_axis());
    vs_d.series.push(Series::line(
        "D",
        pal::DYNAMIC,
        points
            .iter()
            .map(|pt| [pt.value, pt.metrics.forward_mm])
            .collect(),
    ));
    vs_d.marks.push(Mark::point(
        MarkKind::Current,
        "this design",
        here,
        current.forward_mm,
    ));
    let mut vs_k = Panel::new(format!("κ over {sym}"), param_axis(&spec.key), k_axis());
    vs_k.series.push(Series::line(
        "κ",
        pal::SECOND,
        points
            .iter()
            .map(|pt| [pt.value, pt.metrics.curvature_per_m])
            .collect(),
    ));
    vs_k.marks.push(Mark::point(
        MarkKind::Current,
        "this design",
        here,
        current.curvature_per_m,
    ));
    let n_opt = points.iter().filter(|pt| pt.pareto).count();
    // The overall trend: the sign of the least-squares slope over the sweep.
    let trend = |f: fn(&crate::model::robot::DesignMetrics) -> f64| {
        let n = points.len() as f64;
        let (mx, my) = points.iter().fold((0.0, 0.0), |(a, b), pt| {
            (a + pt.value / n, b + f(&pt.metrics) / n)
        });
        let slope: f64 = points
            .iter()
            .map(|pt| (pt.value - mx) * (f(&pt.metrics) - my))
            .sum();
        let monotone = points
            .windows(2)
            .all(|w| (f(&w[1].metrics) - f(&w[0].metrics)) * slope >= 0.0);
        let word = if slope > 0.0 {
            "more"
        } else if slope < 0.0 {
            "less"
        } else {
            "the same"
        };
        if monotone {
            word.to_string()
        } else {
            format!("{word} (not monotonically)")
        }
    };
    Ok((
        format!(
            "Trade-off of forward locomotion and turning over {}",
            param_axis(&spec.key).label
        ),
        format!(
            "{} designs from {sym} = {} to {}: {n_opt} non-dominated; higher {sym} gives {} D and {} κ overall.",
            points.len(),
            spec.range.0,
            spec.range.1,
            trend(|m| m.forward_mm),
            trend(|m| m.curvature_per_m)
        ),
        vec![front, vs_d, vs_k],
    ))
}

fn torque(robot: &Robot, gait: Gait) -> Result<Parts, FigureError> {
    let rows = sample(robot, &gait.schedule_rad(), 4000)?;
    let mut panel = Panel::new(
        format!("{} gait", gait.name()),
        Axis::new("simulation time t (s)", "time_s"),
        Axis::new("servo torque demand (N·mm)", "torque_nmm"),
    );
    panel.series.push(Series::line(
        "left tower",
        pal::LEFT,
        rows.iter().map(|r| [r.t_s, r.left.torque_nmm]).collect(),
    ));
    panel.series.push(Series::line(
        "right tower",
        pal::RIGHT,
        rows.iter().map(|r| [r.t_s, r.right.torque_nmm]).collect(),
    ));
    for left in [true, false] {
        let side = if left { "left" } else { "right" };
        let tower = |r: &TraceSample| if left { r.left } else { r.right };
        for w in rows.windows(2) {
            if tower(&w[1]).active_cell != tower(&w[0]).active_cell {
                panel.marks.push(Mark::vline(
                    MarkKind::HandOver,
                    format!("{side} hand-over"),
                    w[1].t_s,
                ));
            }
        }
        for i in snaps(robot, &rows, left) {
            let r = &rows[i];
            panel.marks.push(Mark::point(
                MarkKind::Snap,
                format!("{side} snap"),
                r.t_s,
                tower(r).torque_nmm,
            ));
        }
    }
    panel.cursor = Some(Cursor::TimeS);
    let mut plates = Panel::new(
        "half plates",
        Axis::new("simulation time t (s)", "time_s"),
        Axis::new("half-plate expansion y (mm)", "expansion_mm"),
    );
    plates.series.push(Series::line(
        "left tower",
        pal::LEFT,
        rows.iter().map(|r| [r.t_s, r.left.y_mm]).collect(),
    ));
    plates.series.push(Series::line(
        "right tower",
        pal::RIGHT,
        rows.iter().map(|r| [r.t_s, r.right.y_mm]).collect(),
    ));
    plates.marks = panel.marks.iter().filter(|m| m.vertical).cloned().collect();
    plates.cursor = Some(Cursor::TimeS);
    let peak = rows
        .iter()
        .map(|r| r.left.torque_nmm.abs().max(r.right.torque_nmm.abs()))
        .fold(0.0, f64::max);
    Ok((
        format!("Servo torque demand over the {} gait", gait.name()),
        format!(
            "Torque each servo must give its tower through the drive stiffness; peak {peak:.2} N·mm (servo sizing)."
        ),
        vec![panel],
    ))
}

fn floor_path(robot: &Robot, cycles: usize) -> Result<Parts, FigureError> {
    let mut panel = Panel::new(
        format!("{cycles} crawl cycles"),
        Axis::new("floor x (mm)", "x_mm"),
        Axis::new("floor y (mm)", "y_mm"),
    );
    panel.equal_aspect = true;
    for (g, colour) in Gait::ALL.into_iter().zip(pal::GAITS) {
        let mut pts = vec![[0.0, 0.0]];
        pts.extend(robot.crawl(g, cycles)?.iter().map(|f| [f.x_mm, f.y_mm]));
        panel
            .series
            .push(Series::line(g.name(), colour, pts.clone()));
        panel.series.push(Series::points(
            format!("{}, after each cycle", g.name()),
            colour,
            Shape::Circle,
            pts,
        ));
    }
    Ok((
        "The back plate's path on the floor".into(),
        "Each cycle expands through the gait (back feet grip) and contracts as its reversal (front feet grip): the body moves by the same rigid motion every cycle.".into(),
        vec![panel],
    ))
}

fn turning(robot: &Robot, inp: &FigureInputs, cancel: Cancel) -> Result<Parts, FigureError> {
    let n = inp.turning_steps;
    if !(2..=256).contains(&n) {
        return Err(FigureError::input(
            "turning_steps",
            format!("{n}: allowed 2..=256"),
        ));
    }
    let max = robot.tower.max_phi();
    let angles = sweep_values(0.0, max, n);
    let map = turning_map(robot, &angles, cancel)?.ok_or(FigureError::Cancelled)?;
    let centres: Vec<f64> = angles.iter().map(|a| deg(*a)).collect();
    let psi: Vec<f64> = map.heading_rad.iter().map(|h| deg(*h)).collect();
    let top = psi.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-9);
    let worst = map.residual_mm.iter().fold(0.0f64, |m, v| m.max(*v));
    let panel = |title: &str, values: Vec<f64>, value: Axis, scale, range| {
        let mut p = Panel::new(
            title,
            servo_axis("left servo φL"),
            servo_axis("right servo φR"),
        );
        p.y.key = "servo_r_deg".into();
        p.x.key = "servo_l_deg".into();
        p.equal_aspect = true;
        p.series.push(Series {
            name: value.label.clone(),
            colour: pal::CURRENT,
            item: Item::Heatmap(Heatmap {
                x: centres.clone(),
                y: centres.clone(),
                outlined: vec![false; values.len()],
                values,
                value,
                scale,
                range,
            }),
        });
        for (g, colour) in Gait::ALL.into_iter().zip(pal::GAITS) {
            p.series.push(Series {
                name: format!("{} gait steps", g.name()),
                colour,
                item: Item::Points {
                    points: (0..=GAIT_STEPS)
                        .map(|k| {
                            let (l, r) = g.step_deg(k);
                            [l, r]
                        })
                        .collect(),
                    shape: Shape::Circle,
                    radius: 3.0,
                    filled: true,
                },
            });
        }
        p.marks.push(Mark::point(
            MarkKind::Current,
            "servo angles now",
            inp.phi_l_deg,
            inp.phi_r_deg,
        ));
        p.pick = Some(Pick::Servos);
        p
    };
    let heading = panel(
        "heading ψ",
        psi,
        Axis::new("heading ψ (°), left turn > 0", "heading_deg"),
        Scale::Diverging,
        (-top, top),
    );
    let residual = panel(
        "loop residual",
        map.residual_mm.clone(),
        Axis::new("loop residual (mm)", "residual_mm"),
        Scale::Sequential,
        (0.0, worst.max(1e-9)),
    );
    Ok((
        "Turning map: heading over both servo angles".into(),
        format!(
            "Both servos driven from rest to (φL, φR) on a {n} × {n} grid; |ψ| up to {top:.1}°, loop residual up to {worst:.3} mm (the loop closes where it is 0). Dots: the Table-1 gait steps; cross: the servo angles now."
        ),
        vec![heading, residual],
    ))
}

fn design(
    p: &Params,
    spec: &MapSpec,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    spec.check(p)?;
    let (xs, ys) = (spec.xs(), spec.ys());
    let map = design_map_resumable(
        p,
        (&spec.x_key, &xs),
        (&spec.y_key, &ys),
        &|| {},
        cancel,
        memo,
    )?;
    let here = [
        p.value_of(&spec.x_key).unwrap_or(f64::NAN),
        p.value_of(&spec.y_key).unwrap_or(f64::NAN),
    ];
    let panel = |title: &str, values: Vec<f64>, value: Axis| {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let range = if lo < hi {
            (lo, hi)
        } else {
            (lo - 0.5, lo + 0.5)
        };
        let mut panel = Panel::new(title, param_axis(&spec.x_key), param_axis(&spec.y_key));
        panel.series.push(Series {
            name: value.label.clone(),
            colour: pal::CURRENT,
            item: Item::Heatmap(Heatmap {
                x: xs.clone(),
                y: ys.clone(),
                values,
                value,
                scale: Scale::Sequential,
                range,
                outlined: map.pareto.clone(),
            }),
        });
        panel.marks.push(Mark::point(
            MarkKind::Current,
            "this design",
            here[0],
            here[1],
        ));
        panel.pick = Some(Pick::Design {
            x_key: spec.x_key.clone(),
            y_key: spec.y_key.clone(),
        });
        panel
    };
    let d = panel(
        "forward locomotion D",
        map.metrics.iter().map(|m| m.forward_mm).collect(),
        d_axis(),
    );
    let k = panel(
        "turning curvature κ",
        map.metrics.iter().map(|m| m.curvature_per_m).collect(),
        k_axis(),
    );
    let n_opt = map.pareto.iter().filter(|b| **b).count();
    Ok((
        "Design map: forward locomotion and turning over two parameters".into(),
        format!(
            "{} × {} designs; outlined: the {n_opt} Pareto-optimal ones (no other design has both more D and more κ); cross: this design.",
            xs.len(),
            ys.len()
        ),
        vec![d, k],
    ))
}

/// Relative change of D and κ, %, for −10 % and +10 % of every real parameter.
fn sensitivity(p: &Params, cancel: Cancel, memo: &MetricsMemo) -> Result<Parts, FigureError> {
    // Memo indices: 0 the design itself, 1 + 2j + i parameter j at −10 % (i = 0) or +10 %.
    let real = |s: &&ParamSpec| matches!(s.field, crate::model::params::Field::Real { .. });
    memo.expect(1 + 2 * PARAMS.iter().filter(real).count());
    let base = memo.metrics(0, p)?;
    struct Row {
        label: String,
        d: [f64; 2],
        k: [f64; 2],
    }
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for (j, spec) in PARAMS.iter().enumerate() {
        if !matches!(spec.field, crate::model::params::Field::Real { .. }) {
            continue;
        }
        if cancel() {
            return Err(FigureError::Cancelled);
        }
        let Some(v) = spec.get(p) else { continue };
        let name = spec.name();
        let mut d = [f64::NAN; 2];
        let mut k = [f64::NAN; 2];
        for (i, f) in [0.9, 1.1].into_iter().enumerate() {
            // A value outside the allowed range (or a zero, which ±10 % leaves unchanged) is
            // not a design: that side of the bar is left out and named in the caption.
            let Ok(q) = p.with_value(&name, v * f) else {
                skipped.push(format!(
                    "{} {}",
                    spec.symbol,
                    if f < 1.0 { "−10 %" } else { "+10 %" }
                ));
                continue;
            };
            if v == 0.0 {
                continue;
            }
            let m = memo.metrics(1 + 2 * j + i, &q)?;
            let rel = |a: f64, b: f64| {
                if b != 0.0 {
                    100.0 * (a - b) / b.abs()
                } else {
                    f64::NAN
                }
            };
            d[i] = rel(m.forward_mm, base.forward_mm);
            k[i] = rel(m.curvature_per_m, base.curvature_per_m);
        }
        rows.push(Row {
            label: spec.label(),
            d,
            k,
        });
    }
    let tornado = |title: &str, what: fn(&Row) -> [f64; 2], axis: Axis| {
        let mut order: Vec<&Row> = rows.iter().collect();
        let size = |r: &Row| {
            what(r)
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        // Largest effect on top (the last row is drawn highest).
        order.sort_by(|a, b| size(a).total_cmp(&size(b)));
        let mut panel = Panel::new(title, axis, Axis::new("parameter", "parameter"));
        panel.categories = order.iter().map(|r| r.label.clone()).collect();
        panel.legend = super::Corner::LowerRight;
        for (i, (name, colour)) in [("−10 %", pal::DYNAMIC), ("+10 %", pal::RIGHT)]
            .into_iter()
            .enumerate()
        {
            let dy = if i == 0 {
                -super::BAR_OFFSET
            } else {
                super::BAR_OFFSET
            };
            panel.series.push(Series {
                name: format!("parameter {name}"),
                colour,
                item: Item::HBars {
                    bars: order
                        .iter()
                        .enumerate()
                        .filter(|(_, r)| what(r)[i].is_finite())
                        .map(|(row, r)| [what(r)[i], row as f64 + dy])
                        .collect(),
                },
            });
        }
        panel
    };
    let d = tornado("D", |r| r.d, Axis::new("change of D (%)", "d_change_pct"));
    let k = tornado(
        "κ",
        |r| r.k,
        Axis::new("change of κ (%)", "kappa_change_pct"),
    );
    let top = rows
        .iter()
        .max_by(|a, b| {
            let s = |r: &Row| {
                r.d.iter()
                    .filter(|v| v.is_finite())
                    .fold(0.0f64, |m, v| m.max(v.abs()))
            };
            s(a).total_cmp(&s(b))
        })
        .map_or(String::new(), |r| r.label.clone());
    let mut caption = format!(
        "Relative change of D = {:.2} mm and κ = {:.2} 1/m for ±10 % of each parameter; D depends most on {top}.",
        base.forward_mm, base.curvature_per_m
    );
    if !skipped.is_empty() {
        caption.push_str(&format!(
            " Outside the allowed range, left out: {}.",
            skipped.join(", ")
        ));
    }
    Ok((
        "Sensitivity of forward locomotion and turning".into(),
        caption,
        vec![d, k],
    ))
}
