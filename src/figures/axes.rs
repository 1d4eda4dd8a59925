//! The axes of sweeps and maps: what a new axis over a parameter spans (its exploration range
//! from the parameter table, narrowed to what the design and the other axis of a map allow),
//! and the values along it (whole numbers for a whole-number parameter).

use super::build::MAX_DESIGNS;
use crate::model::design::sweep_values;
use crate::model::params::{Field, ParamError, ParamSpec, Params, fmt_num};

/// The exploration range of parameter `key` from the parameter table: what a sweep or a map
/// axis over it spans unless told otherwise.
pub fn explored(key: &str) -> (f64, f64) {
    ParamSpec::find(key)
        .and_then(ParamSpec::explore)
        .map_or((0.0, 1.0), |e| (e.min, e.max))
}

/// The values of a sweep or map axis over `key`: `steps` evenly spaced from one end of `range`
/// to the other, or, for a whole-number parameter (the number of sides), the whole numbers in
/// it, at most `steps` of them and each once (evenly chosen where there are more).
pub fn axis_values(key: &str, range: (f64, f64), steps: usize) -> Vec<f64> {
    let whole = ParamSpec::find(key).is_some_and(|s| matches!(s.field, Field::Integer { .. }));
    if !whole {
        return sweep_values(range.0, range.1, steps);
    }
    let (lo, hi) = (range.0.ceil(), range.1.floor());
    if !(lo.is_finite() && hi.is_finite()) || lo > hi || steps == 0 {
        return Vec::new();
    }
    // At least one apart, so that the rounded values are distinct.
    let count = (hi - lo).min(MAX_DESIGNS as f64) as usize + 1;
    sweep_values(lo, hi, steps.min(count))
        .into_iter()
        .map(f64::round)
        .collect()
}

/// Why a sweep or map axis over a parameter has no range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AxisError {
    #[error("{0:?} is not a numeric parameter")]
    NotNumeric(String),
    /// An end of the other axis is not a design the parameter table allows.
    #[error(transparent)]
    Other(#[from] ParamError),
    /// The design (and the other axis anywhere along its range, `with`: " and SYMBOL anywhere
    /// from A to B", or empty) leaves no values of `symbol` between `lo` and `hi`.
    #[error(
        "no range of {symbol} is left with this design{with}: it allows only {}…{}",
        fmt_num(*.lo),
        fmt_num(*.hi)
    )]
    NoRange {
        symbol: &'static str,
        with: String,
        lo: f64,
        hi: f64,
    },
}

/// What a sweep or map axis over `key` may span for design `p`, with the parameter of the
/// other axis anywhere along its range (`other`): the allowed values of `key` at both ends of
/// that range (the combined limits are monotonic in each parameter, so its ends bound it), or
/// why no range is left.
pub fn axis_bounds(
    p: &Params,
    key: &str,
    other: Option<(&str, (f64, f64))>,
) -> Result<(f64, f64), AxisError> {
    let spec = ParamSpec::find(key)
        .filter(|s| s.is_numeric())
        .ok_or_else(|| AxisError::NotNumeric(key.to_string()))?;
    let designs = match other {
        Some((k, (a, b))) if k != key => vec![p.with_value(k, a)?, p.with_value(k, b)?],
        _ => vec![p.clone()],
    };
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for q in &designs {
        if let Some((a, b)) = spec.bounds(q) {
            (lo, hi) = (lo.max(a), hi.min(b));
        }
    }
    if matches!(spec.field, Field::Integer { .. }) {
        (lo, hi) = (lo.ceil(), hi.floor());
    }
    if lo < hi {
        return Ok((lo, hi));
    }
    let with = match other {
        Some((k, (a, b))) if k != key => {
            let sym = ParamSpec::find(k).map_or(k, |s| s.symbol);
            format!(" and {sym} anywhere from {a} to {b}")
        }
        _ => String::new(),
    };
    Err(AxisError::NoRange {
        symbol: spec.symbol,
        with,
        lo,
        hi,
    })
}

/// The range a new sweep or map axis over `key` starts with: the exploration range, narrowed to
/// [`axis_bounds`] (all of them where the two do not meet).
pub fn axis_range(
    p: &Params,
    key: &str,
    other: Option<(&str, (f64, f64))>,
) -> Result<(f64, f64), AxisError> {
    let (lo, hi) = axis_bounds(p, key, other)?;
    let e = explored(key);
    let (mut a, mut b) = (e.0.max(lo), e.1.min(hi));
    if ParamSpec::find(key).is_some_and(|s| matches!(s.field, Field::Integer { .. })) {
        (a, b) = (a.ceil(), b.floor());
    }
    Ok(if a < b { (a, b) } else { (lo, hi) })
}
