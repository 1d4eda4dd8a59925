//! Typed model parameters and the one table that describes them.
//!
//! [`PARAMS`] lists every parameter once — section, key, unit, default, allowed range (with the
//! reason for it), the range a designer explores (sliders, new sweep and map axes), one-line
//! meaning and accessor. TOML reading, `--set`, the did-you-mean hints, validation, the
//! README's parameter table and the window's sliders all come from it.
//! [`Params::validate`] is the one gate: a `Params` it accepts can be given to every constructor
//! and solver of the model (docs/model.md §2–§7), which then finish in bounded time.

use super::number::{self, NumberError};
use super::tolerance::{self, Tolerances};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use toml::{Table, Value};

/// The default parameter file, embedded in the binary (its values equal the table's defaults;
/// a test checks this).
pub const DEFAULT_TOML: &str = include_str!("../../assets/peri.toml");

/// Number of Kresling cells in each tower (fixed by the robot's design).
pub const CELLS_PER_TOWER: usize = 6;

/// Standard gravity, m/s².
pub const GRAVITY_M_PER_S2: f64 = 9.81;

/// The largest servo angle the Table-1 gaits ask for, degrees (step 4 of every gait).
pub const GAIT_MAX_SERVO_DEG: f64 = 200.0;

/// Kresling cell geometry and crease stiffness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellParams {
    pub sides: u32,
    pub radius_mm: f64,
    pub folded_height_mm: f64,
    pub folded_twist_deg: f64,
    pub bar_stiffness_n_per_mm: f64,
}

/// Servo and compliant drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DriveParams {
    pub stiffness_nmm_per_rad: f64,
    pub speed_rpm: f64,
    /// Cell numbers (1 = back … 6 = front) in the order they deploy.
    pub snap_order: [u32; CELLS_PER_TOWER],
}

/// Front plate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlateParams {
    pub mass_kg: f64,
    pub spacing_mm: f64,
}

/// Bellows between the plates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BellowsParams {
    pub stiffness_n_per_m: f64,
    pub preload_mm: f64,
    pub free_length_mm: f64,
}

/// Anisotropic feet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeetParams {
    pub mu: f64,
}

/// Every model parameter, grouped as in `assets/peri.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub cell: CellParams,
    pub drive: DriveParams,
    pub plate: PlateParams,
    pub bellows: BellowsParams,
    pub feet: FeetParams,
    /// The fabrication tolerance of every real parameter (docs/model.md §12); a file without a
    /// `[tolerance]` table has the defaults.
    #[serde(default)]
    pub tolerance: Tolerances,
}

/// A rejected parameter file, override or value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("{source_name}: malformed TOML: {message}")]
    Syntax {
        source_name: String,
        message: String,
    },
    #[error("unknown section [{section}]; the sections are {known}{hint}")]
    UnknownSection {
        section: String,
        known: String,
        hint: String,
    },
    #[error("unknown key `{section}.{key}`; the keys of [{section}] are {known}{hint}")]
    UnknownKey {
        section: String,
        key: String,
        known: String,
        hint: String,
    },
    #[error("`{field}` = {value}: expected {expected}")]
    Type {
        field: String,
        value: String,
        expected: String,
    },
    #[error("`{field}` = {value} is out of range: allowed {allowed}")]
    Range {
        field: String,
        value: String,
        allowed: String,
    },
    /// Values that are each in range but together describe a robot the model cannot drive.
    #[error("{} = {values}: {why}", fields.iter().map(|f| format!("`{f}`")).collect::<Vec<_>>().join(" with "))]
    Combination {
        /// The `section.key` names, in the order of `values`.
        fields: Vec<String>,
        values: String,
        why: String,
    },
    #[error("malformed --set `{arg}`: {why} (expected section.key=value, e.g. feet.mu=0.4)")]
    SetSyntax { arg: String, why: String },
    /// A tolerance on a parameter that is not a real number.
    #[error(
        "`{field}`: {kind} has no tolerance (it is the same in every robot built); the \
         parameters with a tolerance are {known}"
    )]
    NotReal {
        field: String,
        kind: String,
        known: String,
    },
    #[error("`{field}` is given twice in {source_name}")]
    Twice { field: String, source_name: String },
}

impl ParamError {
    /// The `section.key` names the error is about (empty for syntax errors).
    pub fn fields(&self) -> Vec<String> {
        match self {
            ParamError::Type { field, .. }
            | ParamError::Range { field, .. }
            | ParamError::NotReal { field, .. }
            | ParamError::Twice { field, .. } => vec![field.clone()],
            ParamError::Combination { fields, .. } => fields.clone(),
            ParamError::UnknownKey { section, key, .. } => vec![format!("{section}.{key}")],
            _ => Vec::new(),
        }
    }
}

/// The values a designer explores of a parameter: where its slider runs and what a new sweep
/// or map axis over it spans, a part of the allowed range (which reaches designs far from
/// Peri's, allowed so that they can be typed, but that a slider over would squeeze the
/// interesting part of into a few pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Explore {
    pub min: f64,
    pub max: f64,
    /// Logarithmic slider: the range spans decades.
    pub log: bool,
}

/// An exploration range with a linear slider.
const fn linear(min: f64, max: f64) -> Explore {
    Explore {
        min,
        max,
        log: false,
    }
}

/// An exploration range over decades, with a logarithmic slider.
const fn decades(min: f64, max: f64) -> Explore {
    Explore {
        min,
        max,
        log: true,
    }
}

/// How one parameter is stored in [`Params`].
#[derive(Clone, Copy)]
pub enum Field {
    /// A real number in `[min, max]` (inclusive; finer limits that depend on other parameters
    /// come from [`ParamSpec::bounds`]), explored over `explore`.
    Real {
        default: f64,
        min: f64,
        max: f64,
        explore: Explore,
        get: fn(&Params) -> f64,
        set: fn(&mut Params, f64),
    },
    /// A whole number in `min..=max`, explored over `explore`.
    Integer {
        default: u32,
        min: u32,
        max: u32,
        explore: Explore,
        get: fn(&Params) -> u32,
        set: fn(&mut Params, u32),
    },
    /// A permutation of the cell numbers 1..=6.
    Order {
        default: [u32; CELLS_PER_TOWER],
        get: fn(&Params) -> [u32; CELLS_PER_TOWER],
        set: fn(&mut Params, [u32; CELLS_PER_TOWER]),
    },
}

/// One parameter: where it lives, what it means and what it may be.
#[derive(Clone, Copy)]
pub struct ParamSpec {
    pub section: &'static str,
    pub key: &'static str,
    /// Symbol, as in docs/model.md (`k_b`, `μ`).
    pub symbol: &'static str,
    /// A few words naming it, for labels ("bellows stiffness").
    pub words: &'static str,
    /// Unit as printed next to values ("" for dimensionless).
    pub unit: &'static str,
    /// One-line meaning.
    pub doc: &'static str,
    /// Why the range is what it is.
    pub range_why: &'static str,
    pub field: Field,
}

impl std::fmt::Debug for ParamSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ParamSpec({})", self.name())
    }
}

/// Every parameter, in file order. The single source of truth for keys, units, defaults and
/// ranges.
///
/// The ranges are those of a robot built like Peri (printed or paper Kresling cells a few
/// millimetres to a few decimetres across, hobby servos, plates of grams to kilograms); every
/// parameter set inside them — with the combined checks of [`Params::validate`] — runs every
/// gait in bounded time.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        section: "cell",
        key: "sides",
        symbol: "n",
        words: "sides",
        unit: "",
        doc: "number of sides n of the Kresling polygon",
        range_why: "Kresling towers are folded with 3 to 12 sides; beyond that the panels are too narrow to fold",
        field: Field::Integer {
            default: 6,
            min: 3,
            max: 12,
            explore: linear(3.0, 12.0),
            get: |p| p.cell.sides,
            set: |p, v| p.cell.sides = v,
        },
    },
    ParamSpec {
        section: "cell",
        key: "radius_mm",
        symbol: "R",
        words: "cell radius",
        unit: "mm",
        doc: "circumradius R of the polygon",
        range_why: "cells from a few millimetres to a few decimetres across can be printed or folded",
        field: Field::Real {
            default: 11.0,
            min: 2.0,
            max: 200.0,
            explore: linear(5.0, 30.0),
            get: |p| p.cell.radius_mm,
            set: |p, v| p.cell.radius_mm = v,
        },
    },
    ParamSpec {
        section: "cell",
        key: "folded_height_mm",
        symbol: "H1",
        words: "folded height",
        unit: "mm",
        doc: "height H1 of the folded stable state",
        range_why: "from nearly flat-folded (0.5 mm) to twice the radius: taller cells barely extend",
        field: Field::Real {
            default: 12.0,
            min: 0.5,
            max: 400.0,
            explore: linear(2.0, 30.0),
            get: |p| p.cell.folded_height_mm,
            set: |p, v| p.cell.folded_height_mm = v,
        },
    },
    ParamSpec {
        section: "cell",
        key: "folded_twist_deg",
        symbol: "θ1",
        words: "folded twist",
        unit: "°",
        doc: "twist θ1 of the folded stable state (deployed twist θ2 = 180° − 360°/n − θ1)",
        range_why: "θ2 must be at least 1° and six cells must turn the 200° the gaits ask for: (180° − 360°/n + 200°/6)/2 ≤ θ1 ≤ 179° − 360°/n",
        field: Field::Real {
            default: 85.0,
            min: 30.0,
            max: 170.0,
            // The allowed range: the twist bounds for the number of sides narrow it further.
            explore: linear(30.0, 170.0),
            get: |p| p.cell.folded_twist_deg,
            set: |p, v| p.cell.folded_twist_deg = v,
        },
    },
    ParamSpec {
        section: "cell",
        key: "bar_stiffness_n_per_mm",
        symbol: "k",
        words: "bar stiffness",
        unit: "N/mm",
        doc: "axial stiffness k of each crease bar (both diagonals)",
        range_why: "paper creases (about 0.1 N/mm) to stiff printed hinges (100 N/mm)",
        field: Field::Real {
            default: 2.71,
            min: 0.05,
            max: 100.0,
            explore: decades(0.1, 20.0),
            get: |p| p.cell.bar_stiffness_n_per_mm,
            set: |p, v| p.cell.bar_stiffness_n_per_mm = v,
        },
    },
    ParamSpec {
        section: "drive",
        key: "stiffness_nmm_per_rad",
        symbol: "k_t",
        words: "drive stiffness",
        unit: "N·mm/rad",
        doc: "torsional compliance k_t between the servo horn and the active cell",
        range_why: "from a drive too soft to fold any cell to one that imposes the servo twist (the kinematic limit)",
        field: Field::Real {
            default: 11.5,
            min: 0.1,
            max: 10_000.0,
            // From a drive that barely folds a cell to one close to the kinematic limit.
            explore: decades(1.0, 1000.0),
            get: |p| p.drive.stiffness_nmm_per_rad,
            set: |p, v| p.drive.stiffness_nmm_per_rad = v,
        },
    },
    ParamSpec {
        section: "drive",
        key: "speed_rpm",
        symbol: "ω",
        words: "servo speed",
        unit: "rpm",
        doc: "servo speed (120 rpm = 720°/s)",
        range_why: "hobby and robot servos turn at 5 to 600 rpm",
        field: Field::Real {
            default: 120.0,
            min: 5.0,
            max: 600.0,
            explore: linear(10.0, 300.0),
            get: |p| p.drive.speed_rpm,
            set: |p, v| p.drive.speed_rpm = v,
        },
    },
    ParamSpec {
        section: "drive",
        key: "snap_order",
        symbol: "order",
        words: "snap order",
        unit: "",
        doc: "order in which cells 1 (back) … 6 (front) deploy",
        range_why: "each cell deploys exactly once",
        field: Field::Order {
            default: [3, 4, 2, 5, 1, 6],
            get: |p| p.drive.snap_order,
            set: |p, v| p.drive.snap_order = v,
        },
    },
    ParamSpec {
        section: "plate",
        key: "mass_kg",
        symbol: "m",
        words: "plate mass",
        unit: "kg",
        doc: "mass m of the front plate (each tower drives half of it)",
        range_why: "a few grams (a paper plate) to 5 kg (a tower this size carries no more)",
        field: Field::Real {
            default: 0.0662,
            min: 0.005,
            max: 5.0,
            // Paper plates to a printed plate carrying electronics.
            explore: decades(0.01, 1.0),
            get: |p| p.plate.mass_kg,
            set: |p, v| p.plate.mass_kg = v,
        },
    },
    ParamSpec {
        section: "plate",
        key: "spacing_mm",
        symbol: "l",
        words: "tower spacing",
        unit: "mm",
        doc: "distance l between the two towers at the plates",
        range_why: "the towers may not overlap (l ≥ 2R) and stay within a metre",
        field: Field::Real {
            default: 44.0,
            min: 4.0,
            max: 1000.0,
            explore: linear(20.0, 100.0),
            get: |p| p.plate.spacing_mm,
            set: |p, v| p.plate.spacing_mm = v,
        },
    },
    ParamSpec {
        section: "bellows",
        key: "stiffness_n_per_m",
        symbol: "k_b",
        words: "bellows stiffness",
        unit: "N/m",
        doc: "axial stiffness of the bellows (each tower sees half)",
        range_why: "no bellows (0) to a bellows a hundred times stiffer than Peri's",
        field: Field::Real {
            default: 10.5,
            min: 0.0,
            max: 1000.0,
            // The paper's Pareto sweep of the bellows stiffness (Fig. 14), the default map's x.
            explore: linear(0.0, 50.0),
            get: |p| p.bellows.stiffness_n_per_m,
            set: |p, v| p.bellows.stiffness_n_per_m = v,
        },
    },
    ParamSpec {
        section: "bellows",
        key: "preload_mm",
        symbol: "y0",
        words: "bellows preload",
        unit: "mm",
        doc: "compression y0 of the bellows with the robot at rest",
        range_why: "a bellows cannot be compressed by more than its free length",
        field: Field::Real {
            default: 31.5,
            min: 0.0,
            max: 1000.0,
            explore: linear(0.0, 100.0),
            get: |p| p.bellows.preload_mm,
            set: |p, v| p.bellows.preload_mm = v,
        },
    },
    ParamSpec {
        section: "bellows",
        key: "free_length_mm",
        symbol: "L0",
        words: "bellows free length",
        unit: "mm",
        doc: "free (uncompressed) length of the bellows",
        range_why: "1 mm to a metre",
        field: Field::Real {
            default: 130.0,
            min: 1.0,
            max: 1000.0,
            explore: linear(30.0, 300.0),
            get: |p| p.bellows.free_length_mm,
            set: |p, v| p.bellows.free_length_mm = v,
        },
    },
    ParamSpec {
        section: "feet",
        key: "mu",
        symbol: "μ",
        words: "feet friction",
        unit: "",
        doc: "Coulomb friction coefficient of the low-friction feet (static = kinetic)",
        range_why: "frictionless (0) to rubber on rough ground (2)",
        field: Field::Real {
            default: 0.51,
            min: 0.0,
            max: 2.0,
            // The paper's Pareto sweep of the feet friction (Fig. 15), the default map's y.
            explore: linear(0.1, 1.0),
            get: |p| p.feet.mu,
            set: |p, v| p.feet.mu = v,
        },
    },
];

impl ParamSpec {
    /// `section.key`.
    pub fn name(&self) -> String {
        format!("{}.{}", self.section, self.key)
    }

    /// Symbol and words, e.g. "k_b  bellows stiffness" (a control's label).
    pub fn label(&self) -> String {
        format!("{}  {}", self.symbol, self.words)
    }

    /// Symbol, words and unit, e.g. "k_b bellows stiffness (N/m)" (an axis label).
    pub fn axis_label(&self) -> String {
        if self.unit.is_empty() {
            format!("{} {}", self.symbol, self.words)
        } else {
            format!("{} {} ({})", self.symbol, self.words, self.unit)
        }
    }

    /// Looks a parameter up by its `section.key` name.
    pub fn find(name: &str) -> Option<&'static ParamSpec> {
        let (section, key) = name.split_once('.')?;
        PARAMS.iter().find(|s| s.section == section && s.key == key)
    }

    /// Is the parameter a number (not the snap order)?
    pub fn is_numeric(&self) -> bool {
        !matches!(self.field, Field::Order { .. })
    }

    /// The current value of a numeric parameter.
    pub fn get(&self, p: &Params) -> Option<f64> {
        match self.field {
            Field::Real { get, .. } => Some(get(p)),
            Field::Integer { get, .. } => Some(get(p) as f64),
            Field::Order { .. } => None,
        }
    }

    /// The default of a numeric parameter.
    pub fn default_value(&self) -> Option<f64> {
        match self.field {
            Field::Real { default, .. } => Some(default),
            Field::Integer { default, .. } => Some(default as f64),
            Field::Order { .. } => None,
        }
    }

    /// The allowed range of a numeric parameter given the other parameters of `p` (inclusive);
    /// `None` for the snap order.
    pub fn bounds(&self, p: &Params) -> Option<(f64, f64)> {
        let (lo, hi) = match self.field {
            Field::Real { min, max, .. } => (min, max),
            Field::Integer { min, max, .. } => (min as f64, max as f64),
            Field::Order { .. } => return None,
        };
        // Every combined check of `validate` bounds both of its parameters: each is narrowed
        // here by the other's value, so that the range is exactly what the gate accepts.
        Some(match (self.section, self.key) {
            ("cell", "folded_twist_deg") => twist_bounds_deg(p.cell.sides),
            ("cell", "sides") => sides_bounds(p.cell.folded_twist_deg).unwrap_or((lo, hi)),
            ("bellows", "preload_mm") => (lo, hi.min(p.bellows.free_length_mm)),
            ("bellows", "free_length_mm") => (lo.max(p.bellows.preload_mm), hi),
            ("plate", "spacing_mm") => (lo.max(2.0 * p.cell.radius_mm), hi),
            ("cell", "folded_height_mm") => (lo, hi.min(MAX_HEIGHT_PER_RADIUS * p.cell.radius_mm)),
            ("cell", "radius_mm") => (
                lo.max(p.cell.folded_height_mm / MAX_HEIGHT_PER_RADIUS),
                hi.min(p.plate.spacing_mm / 2.0),
            ),
            _ => (lo, hi),
        })
    }

    /// The exploration range of a numeric parameter (`None` for the snap order).
    pub fn explore(&self) -> Option<Explore> {
        match self.field {
            Field::Real { explore, .. } | Field::Integer { explore, .. } => Some(explore),
            Field::Order { .. } => None,
        }
    }

    /// The exploration range narrowed to what the other parameters of `p` allow ([`bounds`]);
    /// where the two do not meet (a design far from Peri's), the allowed range.
    ///
    /// [`bounds`]: ParamSpec::bounds
    pub fn explore_in(&self, p: &Params) -> Option<(f64, f64)> {
        let (lo, hi) = self.bounds(p)?;
        let e = self.explore()?;
        let (a, b) = (e.min.max(lo), e.max.min(hi));
        Some(if a < b { (a, b) } else { (lo, hi) })
    }

    /// The range as written in messages and the README, e.g. `[2, 200] mm`.
    pub fn range_text(&self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        match self.field {
            Field::Real { min, max, .. } => format!("[{min}, {max}]{unit}"),
            Field::Integer { min, max, .. } => format!("an integer in {min}..={max}"),
            Field::Order { .. } => "a permutation of 1..6, e.g. [3, 4, 2, 5, 1, 6]".into(),
        }
    }

    fn default_text(&self) -> String {
        match self.field {
            Field::Real { default, .. } => format!("{default}"),
            Field::Integer { default, .. } => format!("{default}"),
            Field::Order { default, .. } => format!("{default:?}"),
        }
    }

    /// Sets a numeric parameter (no validation; see [`Params::with_value`]).
    fn set_number(&self, p: &mut Params, v: f64) -> Result<(), ParamError> {
        match self.field {
            Field::Real { set, .. } => set(p, v),
            Field::Integer { set, min, max, .. } => {
                if !v.is_finite() || v.fract() != 0.0 {
                    return Err(ParamError::Type {
                        field: self.name(),
                        value: fmt_num(v),
                        expected: "an integer".into(),
                    });
                }
                if v < min as f64 || v > max as f64 {
                    return Err(self.range_err(v));
                }
                set(p, v as u32)
            }
            Field::Order { .. } => {
                return Err(ParamError::Type {
                    field: self.name(),
                    value: fmt_num(v),
                    expected: "a numeric parameter (snap_order is a list)".into(),
                });
            }
        }
        Ok(())
    }

    /// Reads the parameter from a TOML value into `p` (types only; ranges are `validate`'s).
    fn set_toml(&self, p: &mut Params, value: &Value) -> Result<(), ParamError> {
        let type_err = |expected: &str| ParamError::Type {
            field: self.name(),
            value: value.to_string(),
            expected: expected.into(),
        };
        match (self.field, value) {
            (Field::Real { set, .. }, Value::Float(f)) => set(p, *f),
            (Field::Real { set, .. }, Value::Integer(i)) => set(p, *i as f64),
            (Field::Real { .. }, _) => return Err(type_err("a number")),
            // An integer is a number without a fractional part, however it is written (`5`,
            // `5.0`, `5e0`), as everywhere a number is read.
            (Field::Integer { set, min, max, .. }, v) if whole(v).is_some() => {
                let i = whole(v).unwrap_or_default();
                if i < min as f64 || i > max as f64 {
                    return Err(self.range_err(i));
                }
                set(p, i as u32)
            }
            (Field::Integer { .. }, _) => return Err(type_err("an integer")),
            (Field::Order { set, .. }, Value::Array(items)) => {
                let expected = "a permutation of 1..6, e.g. [3, 4, 2, 5, 1, 6]";
                if items.len() != CELLS_PER_TOWER {
                    return Err(type_err(expected));
                }
                let mut out = [0u32; CELLS_PER_TOWER];
                for (slot, item) in out.iter_mut().zip(items) {
                    match whole(item) {
                        Some(i) if (1.0..=CELLS_PER_TOWER as f64).contains(&i) => *slot = i as u32,
                        _ => return Err(type_err(expected)),
                    }
                }
                set(p, out)
            }
            (Field::Order { .. }, _) => {
                return Err(type_err("a permutation of 1..6, e.g. [3, 4, 2, 5, 1, 6]"));
            }
        }
        Ok(())
    }

    fn range_err(&self, v: f64) -> ParamError {
        ParamError::Range {
            field: self.name(),
            value: fmt_num(v),
            allowed: format!("{} ({})", self.range_text(), self.range_why),
        }
    }

    /// Checks the parameter's own range (not the combined limits).
    fn check(&self, p: &Params) -> Result<(), ParamError> {
        match self.field {
            Field::Real { min, max, get, .. } => {
                let v = get(p);
                if !(v.is_finite() && v >= min && v <= max) {
                    return Err(self.range_err(v));
                }
            }
            Field::Integer { min, max, get, .. } => {
                let v = get(p);
                if v < min || v > max {
                    return Err(self.range_err(v as f64));
                }
            }
            Field::Order { get, .. } => {
                let order = get(p);
                let mut seen = [false; CELLS_PER_TOWER];
                for c in order {
                    let ok = (1..=CELLS_PER_TOWER as u32).contains(&c) && !seen[c as usize - 1];
                    if !ok {
                        return Err(ParamError::Type {
                            field: self.name(),
                            value: format!("{order:?}"),
                            expected: self.range_text(),
                        });
                    }
                    seen[c as usize - 1] = true;
                }
            }
        }
        Ok(())
    }
}

/// Tallest folded cell, in radii: the stroke S ≈ 2R² cos(π/n) sin(Δθ/2) / H1 of a taller cell
/// is a fraction of its height, and such a tower barely moves the plate.
pub const MAX_HEIGHT_PER_RADIUS: f64 = 2.0;

/// Allowed folded twist θ1 (degrees, inclusive) for `sides`: the deployed twist θ2 = 180° −
/// 360°/n − θ1 at least 1°, and six cells' twist Δθ = θ1 − θ2 at least the 200°/6 the gaits ask
/// for.
pub fn twist_bounds_deg(sides: u32) -> (f64, f64) {
    let sum = 180.0 - 360.0 / sides.max(3) as f64;
    (
        (sum + GAIT_MAX_SERVO_DEG / CELLS_PER_TOWER as f64) / 2.0,
        sum - 1.0,
    )
}

/// The numbers of sides (inclusive) whose twist bounds ([`twist_bounds_deg`]) hold a folded
/// twist of `twist_deg`; `None` if no number of sides does. Both bounds grow with the number of
/// sides, so the numbers that hold it are one run.
pub fn sides_bounds(twist_deg: f64) -> Option<(f64, f64)> {
    let Some(Field::Integer { min, max, .. }) = ParamSpec::find("cell.sides").map(|s| s.field)
    else {
        return None;
    };
    let holds = |n: &u32| {
        let (lo, hi) = twist_bounds_deg(*n);
        twist_deg >= lo && twist_deg <= hi
    };
    let first = (min..=max).find(holds)?;
    let last = (min..=max).rev().find(holds)?;
    Some((first as f64, last as f64))
}

/// The parameter table as Markdown (the README embeds it; a test keeps the two equal).
pub fn markdown_table() -> String {
    let mut s =
        String::from("| parameter | unit | default | allowed | meaning |\n|---|---|---|---|---|\n");
    for spec in PARAMS {
        let unit = if spec.unit.is_empty() {
            "–"
        } else {
            spec.unit
        };
        s.push_str(&format!(
            "| `{}` | {unit} | {} | {} — {} | {} |\n",
            spec.name(),
            spec.default_text(),
            spec.range_text(),
            spec.range_why,
            spec.doc
        ));
    }
    s
}

/// The sections of a parameter file: the parameters' and the tolerances'.
fn sections() -> impl Iterator<Item = &'static str> {
    PARAMS
        .iter()
        .enumerate()
        .filter(|(i, s)| *i == 0 || PARAMS[i - 1].section != s.section)
        .map(|(_, s)| s.section)
        .chain([tolerance::SECTION])
}

pub(super) fn did_you_mean<'a>(word: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let best = candidates
        .map(|c| (strsim::jaro_winkler(word, c), c))
        .filter(|(score, _)| *score > 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((_, c)) => format!(" (did you mean `{c}`?)"),
        None => String::new(),
    }
}

/// " (did you mean `section.key`?)" for the parameter name nearest to `word`, or "" when none
/// is near.
pub fn name_hint(word: &str) -> String {
    let full: Vec<String> = PARAMS.iter().map(ParamSpec::name).collect();
    did_you_mean(word, full.iter().map(|s| s.as_str()))
}

/// The table entry for `section.key`, or an error naming the known sections or keys.
fn lookup(section: &str, key: &str) -> Result<&'static ParamSpec, ParamError> {
    if let Some(spec) = PARAMS.iter().find(|s| s.section == section && s.key == key) {
        return Ok(spec);
    }
    if !sections().any(|s| s == section) {
        return Err(ParamError::UnknownSection {
            section: section.to_string(),
            known: sections()
                .map(|s| format!("[{s}]"))
                .collect::<Vec<_>>()
                .join(", "),
            hint: did_you_mean(section, sections()),
        });
    }
    let in_section = || PARAMS.iter().filter(|s| s.section == section);
    // Suggest within the section first, then anywhere (a key put in the wrong section).
    let mut hint = did_you_mean(key, in_section().map(|s| s.key));
    if hint.is_empty() {
        let full: Vec<String> = PARAMS.iter().map(ParamSpec::name).collect();
        hint = did_you_mean(&format!("{section}.{key}"), full.iter().map(|s| s.as_str()));
    }
    Err(ParamError::UnknownKey {
        section: section.to_string(),
        key: key.to_string(),
        known: in_section()
            .map(ParamSpec::name)
            .collect::<Vec<_>>()
            .join(", "),
        hint,
    })
}

fn parse_table(text: &str, source_name: &str) -> Result<Table, ParamError> {
    let table = text.parse::<Table>().map_err(|e| ParamError::Syntax {
        source_name: source_name.to_string(),
        message: e.to_string().trim().replace('\n', "\n  "),
    })?;
    check_number_literals(text)?;
    Ok(table)
}

/// The value of a TOML number without a fractional part.
fn whole(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) if f.is_finite() && f.fract() == 0.0 => Some(*f),
        _ => None,
    }
}

/// Holds a file's numbers to the one number syntax ([`number::parse`]) that `--set`, links and
/// the window use: TOML also reads `0x10`, `1_000` and `+inf`, which are refused here as they
/// are everywhere else. Numbers are checked as written, through the spans of the values; a
/// document of another shape is left to `apply_table`, which names what is wrong with it.
fn check_number_literals(text: &str) -> Result<(), ParamError> {
    type Doc = std::collections::BTreeMap<
        String,
        std::collections::BTreeMap<String, toml::Spanned<Value>>,
    >;
    let Ok(doc) = toml::from_str::<Doc>(text) else {
        return Ok(());
    };
    for (section, entries) in &doc {
        for (key, value) in entries {
            let raw = text.get(value.span()).unwrap_or("").trim();
            let items: Vec<&str> = match value.get_ref() {
                Value::Integer(_) | Value::Float(_) => vec![raw],
                Value::Array(_) => raw
                    .trim_start_matches('[')
                    .trim_end_matches(']')
                    .split(',')
                    .map(str::trim)
                    .filter(|item| !item.is_empty())
                    .collect(),
                _ => continue,
            };
            for item in items {
                if let Err(e) = number::parse(item) {
                    return Err(ParamError::Type {
                        field: format!("{section}.{key}"),
                        value: crate::escape::shown(raw),
                        expected: format!("a number ({})", e.why()),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Applies a parsed document's values to `p`.
fn apply_table(p: &mut Params, user: &Table, source_name: &str) -> Result<(), ParamError> {
    for (section, value) in user {
        if let (tolerance::SECTION, Value::Table(entries)) = (section.as_str(), value) {
            tolerance::apply_table(entries, source_name, &mut p.tolerance)?;
            continue;
        }
        let Value::Table(entries) = value else {
            if !sections().any(|s| s == section) {
                lookup(section, "")?;
            }
            return Err(ParamError::Type {
                field: section.clone(),
                value: value.to_string(),
                expected: format!("a table [{section}]"),
            });
        };
        if entries.is_empty() {
            // `[section]` alone: check the section name.
            if !sections().any(|s| s == section) {
                lookup(section, "")?;
            }
        }
        for (key, v) in entries {
            lookup(section, key)?.set_toml(p, v)?;
        }
    }
    Ok(())
}

/// The one form of a parameter key wherever it is written (`--set`, a design link): white space
/// around the section and the key dropped, `" feet . mu "` → `"feet.mu"` (and around every
/// part of a tolerance's key, `"tolerance . feet . mu"` → `"tolerance.feet.mu"`). Two spellings
/// of one key are the same key (a link that gives `feet.mu` and `feet.mu+` gives it twice).
pub fn normalise_key(raw: &str) -> String {
    raw.split('.').map(str::trim).collect::<Vec<_>>().join(".")
}

/// Parses one `section.key=value` override. The key is normalised as every key is (white space
/// around its parts is dropped: [`normalise_key`]); the value is one number in the one number
/// syntax ([`number::parse`]: no hexadecimal, separators, comments or text after it), or for
/// the snap order a bracketed list of them.
fn parse_set(arg: &str) -> Result<(&'static ParamSpec, Value), ParamError> {
    let err = |why: &str| ParamError::SetSyntax {
        arg: arg.to_string(),
        why: why.to_string(),
    };
    let (lhs, rhs) = arg.split_once('=').ok_or_else(|| err("no `=`"))?;
    let lhs = normalise_key(lhs);
    let (section, key) = lhs
        .split_once('.')
        .ok_or_else(|| err("the key has no section"))?;
    if section.is_empty() || key.is_empty() {
        return Err(err("empty section or key"));
    }
    let spec = lookup(section, key)?;
    let rhs = rhs.trim();
    if rhs.is_empty() {
        return Err(err("empty value"));
    }
    let type_err = |expected: &str, why: &str| ParamError::Type {
        field: spec.name(),
        value: crate::escape::shown(rhs),
        expected: format!("{expected} ({why})"),
    };
    let value = match spec.field {
        Field::Real { .. } => match number::parse(rhs) {
            Ok(v) => Value::Float(v),
            Err(NumberError::Overflow(_)) => return Err(spec.range_err(f64::INFINITY)),
            Err(e) => return Err(type_err("a number", e.why())),
        },
        Field::Integer { .. } => match number::parse_whole(rhs) {
            Ok(v) if v.abs() < 1e15 => Value::Integer(v as i64),
            Ok(v) => return Err(spec.range_err(v)),
            Err(e) => return Err(type_err("an integer", e.why())),
        },
        Field::Order { .. } => {
            let expected = "a permutation of 1..6 in square brackets, e.g. [3, 4, 2, 5, 1, 6]";
            let inner = rhs
                .strip_prefix('[')
                .and_then(|r| r.strip_suffix(']'))
                .ok_or_else(|| type_err(expected, "in square brackets"))?;
            let items = inner
                .split(',')
                .map(|item| match number::parse_whole(item) {
                    Ok(v) if v.abs() < 1e15 => Ok(Value::Integer(v as i64)),
                    Ok(_) => Err(type_err(expected, "cell numbers 1 to 6")),
                    Err(e) => Err(type_err(expected, e.why())),
                })
                .collect::<Result<Vec<_>, _>>()?;
            Value::Array(items)
        }
    };
    Ok((spec, value))
}

/// A number as messages show it: exactly (the shortest form that reads back as the same
/// number), in exponent form where the plain one would run to many digits (`1e308`, not 309
/// digits), so a message keeps a bounded width whatever was typed.
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() {
        format!("{v} (not finite)")
    } else if a != 0.0 && !(1e-6..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Params {
    /// The table's defaults (equal to `assets/peri.toml`).
    pub fn defaults() -> Params {
        let mut p = Params {
            cell: CellParams {
                sides: 0,
                radius_mm: 0.0,
                folded_height_mm: 0.0,
                folded_twist_deg: 0.0,
                bar_stiffness_n_per_mm: 0.0,
            },
            drive: DriveParams {
                stiffness_nmm_per_rad: 0.0,
                speed_rpm: 0.0,
                snap_order: [0; CELLS_PER_TOWER],
            },
            plate: PlateParams {
                mass_kg: 0.0,
                spacing_mm: 0.0,
            },
            bellows: BellowsParams {
                stiffness_n_per_m: 0.0,
                preload_mm: 0.0,
                free_length_mm: 0.0,
            },
            feet: FeetParams { mu: 0.0 },
            tolerance: Tolerances::defaults(),
        };
        for spec in PARAMS {
            match spec.field {
                Field::Real { default, set, .. } => set(&mut p, default),
                Field::Integer { default, set, .. } => set(&mut p, default),
                Field::Order { default, set, .. } => set(&mut p, default),
            }
        }
        p
    }

    /// Parses a parameter file over the defaults (keys it omits keep their default), then
    /// applies `section.key=value` overrides in order, then validates.
    pub fn load(file: Option<(&str, &str)>, sets: &[String]) -> Result<Params, ParamError> {
        let mut p = Params::defaults();
        if let Some((name, text)) = file {
            apply_table(&mut p, &parse_table(text, name)?, name)?;
        }
        for arg in sets {
            if let Some(done) = tolerance::parse_set(arg, &mut p.tolerance) {
                done?;
                continue;
            }
            let (spec, value) = parse_set(arg)?;
            spec.set_toml(&mut p, &value)?;
        }
        p.validate()?;
        Ok(p)
    }

    /// Parses a complete or partial TOML document over the defaults.
    pub fn from_toml_str(text: &str) -> Result<Params, ParamError> {
        Self::load(Some(("parameters", text)), &[])
    }

    /// Writes every parameter as TOML (no comments); `from_toml_str` reads it back exactly.
    pub fn to_toml_string(&self) -> String {
        // Plain structs of numbers and arrays always serialise.
        toml::to_string(self).expect("parameters serialise to TOML")
    }

    /// Returns a copy with one numeric `section.key` set to `value`, validated.
    pub fn with_value(&self, key: &str, value: f64) -> Result<Params, ParamError> {
        let (section, name) = key.split_once('.').ok_or_else(|| ParamError::SetSyntax {
            arg: key.to_string(),
            why: "the key has no section".to_string(),
        })?;
        let spec = lookup(section, name)?;
        let mut p = self.clone();
        spec.set_number(&mut p, value)?;
        p.validate()?;
        Ok(p)
    }

    /// Reads a numeric parameter by its `section.key` name.
    pub fn value_of(&self, key: &str) -> Option<f64> {
        ParamSpec::find(key)?.get(self)
    }

    /// The complete gate: every parameter in its range (the table's), the snap order a
    /// permutation, and the combinations the model needs — a folded twist that has a deployed
    /// state and lets six cells turn the gaits' 200°, a preload within the bellows, towers that
    /// do not overlap.
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in PARAMS {
            spec.check(self)?;
        }
        self.tolerance.validate()?;
        let c = &self.cell;
        let (lo, hi) = twist_bounds_deg(c.sides);
        let t = c.folded_twist_deg;
        if !(t >= lo && t <= hi) {
            let sum = 180.0 - 360.0 / c.sides as f64;
            return Err(ParamError::Combination {
                fields: vec!["cell.folded_twist_deg".into(), "cell.sides".into()],
                values: format!("{t} with {}", c.sides),
                why: format!(
                    "allowed a folded twist in [{lo:.3}, {hi:.3}]° with {n} sides: the \
                     deployed twist θ2 = {sum:.3}° − θ1 = {t2:.3}° must be at least 1°, and the \
                     twist per cell Δθ = θ1 − θ2 = {dt:.3}° must let six cells turn the \
                     {GAIT_MAX_SERVO_DEG}° the gaits ask for (Δθ ≥ {min_dt:.3}°)",
                    n = c.sides,
                    t2 = sum - t,
                    dt = 2.0 * t - sum,
                    min_dt = GAIT_MAX_SERVO_DEG / CELLS_PER_TOWER as f64,
                ),
            });
        }
        let b = &self.bellows;
        if b.preload_mm > b.free_length_mm {
            return Err(ParamError::Combination {
                fields: vec!["bellows.preload_mm".into(), "bellows.free_length_mm".into()],
                values: format!("{} with {}", b.preload_mm, b.free_length_mm),
                why: format!(
                    "allowed a preload in [0, {}] mm: the bellows cannot be compressed by more \
                     than its free length",
                    b.free_length_mm
                ),
            });
        }
        if c.folded_height_mm > MAX_HEIGHT_PER_RADIUS * c.radius_mm {
            return Err(ParamError::Combination {
                fields: vec!["cell.folded_height_mm".into(), "cell.radius_mm".into()],
                values: format!("{} with {}", c.folded_height_mm, c.radius_mm),
                why: format!(
                    "allowed a folded height of at most {MAX_HEIGHT_PER_RADIUS} R = {} mm: a \
                     taller cell barely extends",
                    MAX_HEIGHT_PER_RADIUS * c.radius_mm
                ),
            });
        }
        if self.plate.spacing_mm < 2.0 * c.radius_mm {
            return Err(ParamError::Combination {
                fields: vec!["plate.spacing_mm".into(), "cell.radius_mm".into()],
                values: format!("{} with {}", self.plate.spacing_mm, c.radius_mm),
                why: format!(
                    "allowed a spacing of at least 2R = {} mm, or the towers would overlap",
                    2.0 * c.radius_mm
                ),
            });
        }
        Ok(())
    }

    /// Folded twist θ1 in radians.
    pub fn theta1_rad(&self) -> f64 {
        self.cell.folded_twist_deg * PI / 180.0
    }
}
