//! Typed model parameters: parsed from TOML, overridden by `section.key=value` strings and
//! validated once at the boundary. Errors name the field, the value and what is allowed.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use toml::{Table, Value};

/// The default parameter file, embedded in the binary.
pub const DEFAULT_TOML: &str = include_str!("../../assets/peri.toml");

/// Number of Kresling cells in each tower (fixed by the robot's design).
pub const CELLS_PER_TOWER: usize = 6;

/// Standard gravity, m/s².
pub const GRAVITY_M_PER_S2: f64 = 9.81;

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
    #[error("malformed --set `{arg}`: {why} (expected section.key=value, e.g. feet.mu=0.4)")]
    SetSyntax { arg: String, why: String },
}

/// The sections and keys of the parameter file, in file order.
pub const SCHEMA: &[(&str, &[&str])] = &[
    (
        "cell",
        &[
            "sides",
            "radius_mm",
            "folded_height_mm",
            "folded_twist_deg",
            "bar_stiffness_n_per_mm",
        ],
    ),
    (
        "drive",
        &["stiffness_nmm_per_rad", "speed_rpm", "snap_order"],
    ),
    ("plate", &["mass_kg", "spacing_mm"]),
    (
        "bellows",
        &["stiffness_n_per_m", "preload_mm", "free_length_mm"],
    ),
    ("feet", &["mu"]),
];

fn did_you_mean<'a>(word: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let best = candidates
        .map(|c| (strsim::jaro_winkler(word, c), c))
        .filter(|(score, _)| *score > 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((_, c)) => format!(" (did you mean `{c}`?)"),
        None => String::new(),
    }
}

fn keys_of(section: &str) -> Option<&'static [&'static str]> {
    SCHEMA.iter().find(|(s, _)| *s == section).map(|(_, k)| *k)
}

fn check_known(section: &str, key: &str) -> Result<(), ParamError> {
    let Some(keys) = keys_of(section) else {
        return Err(ParamError::UnknownSection {
            section: section.to_string(),
            known: SCHEMA
                .iter()
                .map(|(s, _)| format!("[{s}]"))
                .collect::<Vec<_>>()
                .join(", "),
            hint: did_you_mean(section, SCHEMA.iter().map(|(s, _)| *s)),
        });
    };
    if !keys.contains(&key) {
        let qualified = keys.iter().map(|k| format!("{section}.{k}"));
        let all = SCHEMA
            .iter()
            .flat_map(|(s, ks)| ks.iter().map(move |k| (*s, *k)));
        // Suggest within the section first, then anywhere (a key put in the wrong section).
        let mut hint = did_you_mean(key, keys.iter().copied());
        if hint.is_empty() {
            let full: Vec<String> = all.map(|(s, k)| format!("{s}.{k}")).collect();
            hint = did_you_mean(&format!("{section}.{key}"), full.iter().map(|s| s.as_str()));
        }
        return Err(ParamError::UnknownKey {
            section: section.to_string(),
            key: key.to_string(),
            known: qualified.collect::<Vec<_>>().join(", "),
            hint,
        });
    }
    Ok(())
}

fn overlay(base: &mut Table, user: &Table) -> Result<(), ParamError> {
    for (section, value) in user {
        if keys_of(section).is_none() {
            check_known(section, "")?;
        }
        let Value::Table(entries) = value else {
            return Err(ParamError::Type {
                field: section.clone(),
                value: value.to_string(),
                expected: format!("a table [{section}]"),
            });
        };
        for (key, v) in entries {
            check_known(section, key)?;
            if let Some(Value::Table(dst)) = base.get_mut(section) {
                dst.insert(key.clone(), v.clone());
            }
        }
    }
    Ok(())
}

fn parse_table(text: &str, source_name: &str) -> Result<Table, ParamError> {
    text.parse::<Table>().map_err(|e| ParamError::Syntax {
        source_name: source_name.to_string(),
        message: e.to_string().trim().replace('\n', "\n  "),
    })
}

fn default_table() -> Table {
    // The embedded default file is part of the program and is checked by a test.
    parse_table(DEFAULT_TOML, "assets/peri.toml").expect("embedded defaults are valid TOML")
}

/// Parses one `section.key=value` override; the value is read as a TOML value, and a bare word
/// that is not valid TOML is rejected rather than guessed at.
fn parse_set(arg: &str) -> Result<(String, String, Value), ParamError> {
    let err = |why: &str| ParamError::SetSyntax {
        arg: arg.to_string(),
        why: why.to_string(),
    };
    let (lhs, rhs) = arg.split_once('=').ok_or_else(|| err("no `=`"))?;
    let (section, key) = lhs
        .trim()
        .split_once('.')
        .ok_or_else(|| err("the key has no section"))?;
    let (section, key) = (section.trim(), key.trim());
    if section.is_empty() || key.is_empty() {
        return Err(err("empty section or key"));
    }
    check_known(section, key)?;
    let rhs = rhs.trim();
    if rhs.is_empty() {
        return Err(err("empty value"));
    }
    let doc = format!("v = {rhs}");
    let value = doc
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .ok_or_else(|| ParamError::Type {
            field: format!("{section}.{key}"),
            value: rhs.to_string(),
            expected: "a number, or for snap_order a list like [3, 4, 2, 5, 1, 6]".to_string(),
        })?;
    Ok((section.to_string(), key.to_string(), value))
}

struct Reader<'a> {
    table: &'a Table,
}

impl Reader<'_> {
    fn value(&self, section: &str, key: &str) -> &Value {
        // Every schema key is present: the defaults hold all of them and overlays only replace.
        &self.table[section][key]
    }
    fn f64(&self, section: &str, key: &str) -> Result<f64, ParamError> {
        match self.value(section, key) {
            Value::Float(f) => Ok(*f),
            Value::Integer(i) => Ok(*i as f64),
            other => Err(ParamError::Type {
                field: format!("{section}.{key}"),
                value: other.to_string(),
                expected: "a number".to_string(),
            }),
        }
    }
    fn int(&self, section: &str, key: &str) -> Result<i64, ParamError> {
        match self.value(section, key) {
            Value::Integer(i) => Ok(*i),
            other => Err(ParamError::Type {
                field: format!("{section}.{key}"),
                value: other.to_string(),
                expected: "an integer".to_string(),
            }),
        }
    }
    fn order(&self) -> Result<[u32; CELLS_PER_TOWER], ParamError> {
        let value = self.value("drive", "snap_order");
        let bad = || ParamError::Type {
            field: "drive.snap_order".to_string(),
            value: value.to_string(),
            expected: "a permutation of 1..6, e.g. [3, 4, 2, 5, 1, 6]".to_string(),
        };
        let Value::Array(items) = value else {
            return Err(bad());
        };
        if items.len() != CELLS_PER_TOWER {
            return Err(bad());
        }
        let mut out = [0u32; CELLS_PER_TOWER];
        let mut seen = [false; CELLS_PER_TOWER];
        for (slot, item) in out.iter_mut().zip(items) {
            let Value::Integer(i) = item else {
                return Err(bad());
            };
            if !(1..=CELLS_PER_TOWER as i64).contains(i) || seen[(*i - 1) as usize] {
                return Err(bad());
            }
            seen[(*i - 1) as usize] = true;
            *slot = *i as u32;
        }
        Ok(out)
    }
}

fn range_err(field: &str, value: f64, allowed: impl Into<String>) -> ParamError {
    ParamError::Range {
        field: field.to_string(),
        value: fmt_num(value),
        allowed: allowed.into(),
    }
}

fn fmt_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        format!("{v} (not finite)")
    }
}

/// Checks `lo < v <= hi` (or `lo <= v` when `lo_inclusive`) and finiteness.
fn check(field: &str, v: f64, lo: f64, lo_inclusive: bool, hi: f64) -> Result<(), ParamError> {
    let lo_ok = if lo_inclusive { v >= lo } else { v > lo };
    if !v.is_finite() || !lo_ok || v > hi {
        let open = if lo_inclusive { "[" } else { "(" };
        return Err(range_err(
            field,
            v,
            format!("a finite value in {open}{lo}, {hi}]"),
        ));
    }
    Ok(())
}

impl Params {
    /// The embedded defaults.
    pub fn defaults() -> Params {
        Self::from_table(&default_table()).expect("embedded defaults are valid")
    }

    /// Parses a parameter file over the defaults (keys it omits keep their default), then
    /// applies `section.key=value` overrides in order, then validates.
    pub fn load(file: Option<(&str, &str)>, sets: &[String]) -> Result<Params, ParamError> {
        let mut table = default_table();
        if let Some((name, text)) = file {
            let user = parse_table(text, name)?;
            overlay(&mut table, &user)?;
        }
        for arg in sets {
            let (section, key, value) = parse_set(arg)?;
            if let Some(Value::Table(dst)) = table.get_mut(&section) {
                dst.insert(key, value);
            }
        }
        Self::from_table(&table)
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
        check_known(section, name)?;
        let mut table: Table = parse_table(&self.to_toml_string(), "parameters")?;
        let v = if section == "cell" && name == "sides" {
            if value.fract() != 0.0 || !value.is_finite() {
                return Err(ParamError::Type {
                    field: key.to_string(),
                    value: fmt_num(value),
                    expected: "an integer".to_string(),
                });
            }
            Value::Integer(value as i64)
        } else if section == "drive" && name == "snap_order" {
            return Err(ParamError::Type {
                field: key.to_string(),
                value: fmt_num(value),
                expected: "a numeric parameter (snap_order is a list)".to_string(),
            });
        } else {
            Value::Float(value)
        };
        if let Some(Value::Table(dst)) = table.get_mut(section) {
            dst.insert(name.to_string(), v);
        }
        Self::from_table(&table)
    }

    /// Reads a numeric parameter by its `section.key` name.
    pub fn value_of(&self, key: &str) -> Option<f64> {
        Some(match key {
            "cell.sides" => self.cell.sides as f64,
            "cell.radius_mm" => self.cell.radius_mm,
            "cell.folded_height_mm" => self.cell.folded_height_mm,
            "cell.folded_twist_deg" => self.cell.folded_twist_deg,
            "cell.bar_stiffness_n_per_mm" => self.cell.bar_stiffness_n_per_mm,
            "drive.stiffness_nmm_per_rad" => self.drive.stiffness_nmm_per_rad,
            "drive.speed_rpm" => self.drive.speed_rpm,
            "plate.mass_kg" => self.plate.mass_kg,
            "plate.spacing_mm" => self.plate.spacing_mm,
            "bellows.stiffness_n_per_m" => self.bellows.stiffness_n_per_m,
            "bellows.preload_mm" => self.bellows.preload_mm,
            "bellows.free_length_mm" => self.bellows.free_length_mm,
            "feet.mu" => self.feet.mu,
            _ => return None,
        })
    }

    fn from_table(table: &Table) -> Result<Params, ParamError> {
        let r = Reader { table };
        let sides = r.int("cell", "sides")?;
        if !(3..=12).contains(&sides) {
            return Err(range_err(
                "cell.sides",
                sides as f64,
                "an integer in 3..=12",
            ));
        }
        let p = Params {
            cell: CellParams {
                sides: sides as u32,
                radius_mm: r.f64("cell", "radius_mm")?,
                folded_height_mm: r.f64("cell", "folded_height_mm")?,
                folded_twist_deg: r.f64("cell", "folded_twist_deg")?,
                bar_stiffness_n_per_mm: r.f64("cell", "bar_stiffness_n_per_mm")?,
            },
            drive: DriveParams {
                stiffness_nmm_per_rad: r.f64("drive", "stiffness_nmm_per_rad")?,
                speed_rpm: r.f64("drive", "speed_rpm")?,
                snap_order: r.order()?,
            },
            plate: PlateParams {
                mass_kg: r.f64("plate", "mass_kg")?,
                spacing_mm: r.f64("plate", "spacing_mm")?,
            },
            bellows: BellowsParams {
                stiffness_n_per_m: r.f64("bellows", "stiffness_n_per_m")?,
                preload_mm: r.f64("bellows", "preload_mm")?,
                free_length_mm: r.f64("bellows", "free_length_mm")?,
            },
            feet: FeetParams {
                mu: r.f64("feet", "mu")?,
            },
        };
        p.validate()?;
        Ok(p)
    }

    /// Range checks, including that the geometry has a valid pair of stable states.
    pub fn validate(&self) -> Result<(), ParamError> {
        let c = &self.cell;
        check("cell.radius_mm", c.radius_mm, 0.0, false, 1000.0)?;
        check(
            "cell.folded_height_mm",
            c.folded_height_mm,
            0.0,
            false,
            1000.0,
        )?;
        check(
            "cell.bar_stiffness_n_per_mm",
            c.bar_stiffness_n_per_mm,
            0.0,
            false,
            1e6,
        )?;
        // θ2 = π − 2π/n − θ1 must be positive (a deployed state exists) and below θ1
        // (deploying un-twists the cell and lengthens it).
        let n = c.sides as f64;
        let hi = 180.0 - 360.0 / n;
        let lo = hi / 2.0;
        let t = c.folded_twist_deg;
        if !t.is_finite() || t <= lo || t >= hi {
            return Err(range_err(
                "cell.folded_twist_deg",
                t,
                format!(
                    "({lo}, {hi}) for {} sides, so that the deployed twist θ2 = {hi} − θ1 \
                     is positive and smaller than θ1",
                    c.sides
                ),
            ));
        }
        check(
            "drive.stiffness_nmm_per_rad",
            self.drive.stiffness_nmm_per_rad,
            0.0,
            false,
            1e9,
        )?;
        check(
            "drive.speed_rpm",
            self.drive.speed_rpm,
            0.0,
            false,
            10_000.0,
        )?;
        check("plate.mass_kg", self.plate.mass_kg, 0.0, false, 100.0)?;
        check(
            "plate.spacing_mm",
            self.plate.spacing_mm,
            0.0,
            false,
            10_000.0,
        )?;
        let b = &self.bellows;
        check(
            "bellows.stiffness_n_per_m",
            b.stiffness_n_per_m,
            0.0,
            true,
            1e6,
        )?;
        check(
            "bellows.free_length_mm",
            b.free_length_mm,
            0.0,
            false,
            10_000.0,
        )?;
        check(
            "bellows.preload_mm",
            b.preload_mm,
            0.0,
            true,
            b.free_length_mm,
        )?;
        check("feet.mu", self.feet.mu, 0.0, true, 10.0)?;
        Ok(())
    }

    /// Folded twist θ1 in radians.
    pub fn theta1_rad(&self) -> f64 {
        self.cell.folded_twist_deg * PI / 180.0
    }
}
