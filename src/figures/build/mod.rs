//! The figures computed from a design: the paper's (free-twist curve, expansion profiles,
//! paths, cell heights, validation, Pareto fronts) and those beyond it (torque demand, floor
//! path, turning map, design map, sensitivity). Pure functions of [`FigureInputs`]; long ones
//! ask `cancel` between pieces of work and give up with [`FigureError::Cancelled`].
//!
//! One module per family of figures: [`cell`] (one cell and one tower), [`motion`] (the robot
//! moving), [`validation`] (the models against measurements), [`pareto`], [`maps`] and
//! [`sensitivity`] (designs compared); [`spec`] holds the sweeps and maps they compute.

mod cell;
mod common;
mod error;
mod events;
mod maps;
mod motion;
mod pareto;
mod sensitivity;
mod spec;
pub mod tolerance;
mod validation;

pub use error::FigureError;
pub use events::event_values;
pub use spec::{MAX_DESIGNS, MapSpec, SweepSpec};

use super::{Figure, FigureId, MarkKind, Panel};
use crate::model::design::MetricsMemo;
use crate::model::params::Params;
use crate::model::robot::{Gait, Robot};
use crate::model::validate::Measurement;
use cell::{cell_expansion, cell_heights, free_twist};
use events::events;
use maps::{design, turning};
use motion::{floor_path, gait_expansion, paths, torque};
use pareto::pareto;
use sensitivity::sensitivity;
use tolerance::tolerance;
use validation::{fit_residuals, validation};

/// The floor path's crawl cycles unless asked otherwise (the window's and `peri figures`').
pub const FLOOR_PATH_CYCLES: crate::model::timeline::Cycles =
    match crate::model::timeline::Cycles::new(10) {
        Ok(c) => c,
        Err(_) => panic!("10 cycles are allowed"),
    };

/// What the figures are computed from.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureInputs {
    pub params: Params,
    /// The servo angles of the pose now shown, degrees.
    pub phi_l_deg: f64,
    pub phi_r_deg: f64,
    /// The gait of the gait-dependent figures (expansion, torque).
    pub gait: Gait,
    /// Crawl cycles of the floor path (as [`Cycles`](crate::model::timeline::Cycles) allows).
    pub cycles: usize,
    /// Measured front-plate positions, if any.
    pub measurements: Option<Vec<Measurement>>,
    /// The objective's landscape of a fit (the fit figure shows it), if any.
    pub landscape: Option<crate::model::fit::Landscape>,
    pub bellows_sweep: SweepSpec,
    pub friction_sweep: SweepSpec,
    /// Which number of each swept design the Pareto figures and the design map use, and of
    /// each cell the turning map: as designed, or a statistic as built.
    pub stat: crate::model::robust::StatSpec,
    /// The sweep of the event audit (`events`).
    pub events_sweep: SweepSpec,
    pub map: MapSpec,
    /// Points per axis of the turning map.
    pub turning_steps: usize,
    /// A turning radius to draw on the turning map, mm (positive: a left turn, negative: a
    /// right one): where crawl cycles turn with it, and the one that travels furthest.
    pub turning_radius_mm: Option<f64>,
    /// Samples of the design's tolerances of the as-built histograms.
    pub samples: usize,
}

impl FigureInputs {
    pub fn new(params: Params) -> FigureInputs {
        FigureInputs {
            params,
            phi_l_deg: 0.0,
            phi_r_deg: 0.0,
            gait: Gait::Forward,
            cycles: FLOOR_PATH_CYCLES.get(),
            measurements: None,
            landscape: None,
            bellows_sweep: SweepSpec::bellows(),
            friction_sweep: SweepSpec::friction(),
            stat: Default::default(),
            events_sweep: SweepSpec::events(),
            map: MapSpec::default(),
            turning_steps: 32,
            turning_radius_mm: None,
            samples: crate::model::robust::DEFAULT_SAMPLES,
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
        FigureId::Validation => k.measurements = inp.measurements.clone(),
        FigureId::Fit => {
            k.measurements = inp.measurements.clone();
            k.landscape = inp.landscape.clone();
        }
        FigureId::ParetoBellows => {
            k.bellows_sweep = inp.bellows_sweep.clone();
            k.stat = inp.stat;
        }
        FigureId::ParetoFriction => {
            k.friction_sweep = inp.friction_sweep.clone();
            k.stat = inp.stat;
        }
        FigureId::Events => k.events_sweep = inp.events_sweep.clone(),
        FigureId::DesignMap => {
            k.map = inp.map.clone();
            k.stat = inp.stat;
        }
        FigureId::TurningMap => {
            k.turning_steps = inp.turning_steps;
            k.stat = inp.stat;
            k.turning_radius_mm = inp.turning_radius_mm;
        }
        FigureId::Tolerance => k.samples = inp.samples,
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

/// Samples of a coarse first pass of the as-built histograms.
pub const COARSE_SAMPLES: usize = 32;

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
        FigureId::TurningMap if inp.turning_steps > COARSE_MAP => {
            // The coarse pass without the radius contour (its table is the slow part).
            c.turning_steps = COARSE_MAP;
            c.turning_radius_mm = None;
        }
        FigureId::Tolerance if inp.samples > COARSE_SAMPLES => c.samples = COARSE_SAMPLES,
        FigureId::ParetoBellows if inp.bellows_sweep.steps > COARSE_SWEEP => {
            c.bellows_sweep.steps = COARSE_SWEEP
        }
        FigureId::ParetoFriction if inp.friction_sweep.steps > COARSE_SWEEP => {
            c.friction_sweep.steps = COARSE_SWEEP
        }
        FigureId::Events if inp.events_sweep.steps > COARSE_SWEEP => {
            c.events_sweep.steps = COARSE_SWEEP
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

/// Asked between pieces of work: true when the figure is no longer wanted.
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
        FigureId::Fit => {
            fit_residuals(&robot, inp.measurements.as_deref(), inp.landscape.as_ref())?
        }
        FigureId::ParetoBellows => pareto(&inp.params, &inp.bellows_sweep, inp.stat, cancel, memo)?,
        FigureId::ParetoFriction => {
            pareto(&inp.params, &inp.friction_sweep, inp.stat, cancel, memo)?
        }
        FigureId::Torque => torque(&robot, inp.gait)?,
        FigureId::FloorPath => floor_path(&robot, inp.cycles)?,
        FigureId::TurningMap => turning(&robot, inp, cancel, memo)?,
        FigureId::DesignMap => design(&inp.params, &inp.map, inp.stat, cancel, memo)?,
        FigureId::Sensitivity => sensitivity(&inp.params, cancel, memo)?,
        FigureId::Events => events(&inp.params, &inp.events_sweep, cancel, memo)?,
        FigureId::Tolerance => tolerance(&inp.params, inp.samples, cancel, memo)?,
    };
    Ok(Figure {
        id,
        title,
        caption,
        panels,
    })
}

/// A figure's title, caption and panels.
type Parts = (String, String, Vec<Panel>);
