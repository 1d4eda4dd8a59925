//! The sweeps and maps a figure computes: parameters, ranges and grids, checked against the
//! parameter table.

use super::FigureError;
use crate::figures::axes::{axis_values, explored};
use crate::model::params::{PARAMS, ParamSpec, Params};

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
    /// [`MapSpec::DEFAULT_KEYS`], each over its exploration range, on
    /// [`MapSpec::DEFAULT_STEPS`].
    fn default() -> Self {
        let (x, y) = MapSpec::DEFAULT_KEYS;
        MapSpec {
            x_key: x.into(),
            x_range: explored(x),
            y_key: y.into(),
            y_range: explored(y),
            steps: MapSpec::DEFAULT_STEPS,
        }
    }
}

/// Most designs one map or sweep computes (bounds time and memory: about 1 ms each).
pub const MAX_DESIGNS: usize = 65_536;

impl MapSpec {
    /// The parameters along x and y of the map one starts with: the two of the paper's
    /// Pareto fronts.
    pub const DEFAULT_KEYS: (&str, &str) = ("bellows.stiffness_n_per_m", "feet.mu");
    /// Points along x and y of the map one starts with.
    pub const DEFAULT_STEPS: (usize, usize) = (64, 64);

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

    /// The event audit's sweep: [`SweepSpec::EVENT_STEPS`] designs over the exploration range
    /// of the drive stiffness k_t.
    pub fn events() -> SweepSpec {
        SweepSpec {
            steps: SweepSpec::EVENT_STEPS,
            ..SweepSpec::over("drive.stiffness_nmm_per_rad")
        }
    }

    /// Designs of the event audit's sweep unless told otherwise (`peri figures`).
    pub const EVENT_STEPS: usize = 1024;

    /// Designs of the event audit's sweep in the window (bounded, as it is redrawn live).
    pub const LIVE_EVENT_STEPS: usize = 256;

    pub fn values(&self) -> Vec<f64> {
        axis_values(&self.key, self.range, self.steps)
    }
}
