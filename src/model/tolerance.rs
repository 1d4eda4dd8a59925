//! Fabrication tolerances of a design and the perturbed designs they describe
//! (docs/model.md §12).
//!
//! Every real parameter of [`PARAMS`] carries a [`Tolerance`]: a spread, absolute (in the
//! parameter's unit) or relative (a fraction of its value), and a distribution, normal (σ = the
//! spread, truncated to the parameter's allowed range) or uniform (± the spread, cut to that
//! range). One text form is read wherever a tolerance is written — the `[tolerance]` table of a
//! parameter file, `--set tolerance.section.key=…`, a design link:
//!
//! ```text
//! 10%            relative, normal
//! 0.2 mm         absolute in the parameter's unit (the unit may be left out: 0.2), normal
//! 10% uniform    relative, uniform
//! 0              exact
//! ```
//!
//! [`samples`] draws perturbed designs from scrambled Sobol points (the `sobol_burley` crate)
//! with common random numbers: point `i`, dimension `d` (the parameter's row in [`PARAMS`])
//! depends only on the seed, never on the design, so the designs of a sweep or a map are
//! perturbed alike and differ by the design, not by sampling noise. Everything is computed
//! with the software `libm` functions and IEEE arithmetic: the same seed gives the same bits on
//! every machine and thread count.

use super::number::{self, NumberError};
use super::params::{self, Field, PARAMS, ParamError, ParamSpec, Params, fmt_num};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The section of the parameter file, `--set` and design links that holds the tolerances.
pub const SECTION: &str = "tolerance";

/// The most perturbed designs [`samples`] draws from one seed (the Sobol points it has).
pub const MAX_SAMPLES: usize = 1 << 16;

/// How far a parameter's value may lie from its nominal value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spread {
    /// In the parameter's unit.
    Abs(f64),
    /// A fraction of the nominal value (0.1 = 10 %), below 1.
    Rel(f64),
}

/// The distribution of a parameter's value around its nominal value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dist {
    /// Normal with σ = the spread, truncated to the parameter's allowed range.
    Normal,
    /// Uniform over ± the spread, cut to the parameter's allowed range.
    Uniform,
}

impl Dist {
    pub fn name(self) -> &'static str {
        match self {
            Dist::Normal => "normal",
            Dist::Uniform => "uniform",
        }
    }
}

/// The tolerance of one real parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub spread: Spread,
    pub dist: Dist,
}

impl Tolerance {
    /// No spread: the value is exactly as designed.
    pub const EXACT: Tolerance = Tolerance::abs(0.0);

    /// A normal tolerance of `spread` in the parameter's unit.
    pub const fn abs(spread: f64) -> Tolerance {
        Tolerance {
            spread: Spread::Abs(spread),
            dist: Dist::Normal,
        }
    }

    /// A normal tolerance of `fraction` of the value (0.1 = 10 %).
    pub const fn rel(fraction: f64) -> Tolerance {
        Tolerance {
            spread: Spread::Rel(fraction),
            dist: Dist::Normal,
        }
    }

    /// The same spread, uniformly distributed.
    pub const fn uniform(self) -> Tolerance {
        Tolerance {
            spread: self.spread,
            dist: Dist::Uniform,
        }
    }

    /// The spread in the parameter's unit about the nominal value `x`.
    pub fn width(&self, x: f64) -> f64 {
        match self.spread {
            Spread::Abs(a) => a,
            Spread::Rel(r) => r * x.abs(),
        }
    }

    /// The tolerance as it is written (`10%`, `0.2 mm`, `10% uniform`); [`Tolerance::parse`]
    /// reads it back exactly.
    pub fn text(&self, spec: &ParamSpec) -> String {
        let spread = match self.spread {
            Spread::Abs(a) if spec.unit.is_empty() => fmt_num(a),
            Spread::Abs(a) => format!("{} {}", fmt_num(a), spec.unit),
            Spread::Rel(r) => format!("{}%", percent_text(r)),
        };
        match self.dist {
            Dist::Normal => spread,
            Dist::Uniform => format!("{spread} uniform"),
        }
    }

    /// Reads the tolerance of `spec` from its text (see the module's documentation); every
    /// refusal names `tolerance.section.key`, the text and what is allowed.
    pub fn parse(spec: &ParamSpec, text: &str) -> Result<Tolerance, ParamError> {
        let field = field_name(spec);
        let shown = crate::escape::shown(text.trim());
        let example = match spec.unit {
            "" => "0.05".to_string(),
            unit => format!("0.2 {unit}"),
        };
        let syntax_err = |why: String| ParamError::Type {
            field: field.clone(),
            value: shown.clone(),
            expected: format!(
                "a tolerance such as 10%, {example} or 10% uniform: a spread, relative (%) or \
                 absolute (in {unit}), then optionally normal (the default) or uniform ({why})",
                unit = if spec.unit.is_empty() {
                    "the parameter's unit, here none"
                } else {
                    spec.unit
                },
            ),
        };
        let range_err = |value: String, allowed: &str| ParamError::Range {
            field: field.clone(),
            value,
            allowed: allowed.to_string(),
        };
        let mut tokens: Vec<&str> = text.split_whitespace().collect();
        if tokens.is_empty() {
            return Err(syntax_err("empty".into()));
        }
        // A last word `normal` or `uniform` names the distribution.
        let mut dist = Dist::Normal;
        let named = match tokens.last() {
            Some(&"normal") => Some(Dist::Normal),
            Some(&"uniform") => Some(Dist::Uniform),
            _ => None,
        };
        if let Some(d) = named {
            dist = d;
            tokens.pop();
        }
        let unit_shown = if spec.unit.is_empty() {
            "none"
        } else {
            spec.unit
        };
        let with_unit =
            |t: &str| !spec.unit.is_empty() && t.len() > spec.unit.len() && t.ends_with(spec.unit);
        let not_dist = |w: &str| {
            syntax_err(format!(
                "{}: not a distribution; normal or uniform",
                crate::escape::shown(w)
            ))
        };
        let (number_text, relative) = match tokens.as_slice() {
            [] => return Err(syntax_err("no spread before the distribution".into())),
            [one] => match one.strip_suffix('%') {
                Some(n) => (n, true),
                None if with_unit(one) => (one.strip_suffix(spec.unit).unwrap_or(one), false),
                None => (*one, false),
            },
            [n, "%"] => (*n, true),
            [n, unit] if *unit == spec.unit => (*n, false),
            [n, w] if named.is_none() && (n.ends_with('%') || with_unit(n)) => {
                return Err(not_dist(w));
            }
            [_, w] => {
                return Err(syntax_err(format!(
                    "{}: neither the unit of {} ({unit_shown}) nor a distribution (normal or \
                     uniform)",
                    crate::escape::shown(w),
                    spec.name(),
                )));
            }
            [_, u, w] if named.is_none() && (*u == spec.unit || *u == "%") => {
                return Err(not_dist(w));
            }
            _ => return Err(syntax_err("text after the tolerance".into())),
        };
        let v = match number::parse(number_text) {
            Ok(v) => v + 0.0,
            Err(NumberError::Overflow(_)) => {
                return Err(range_err(shown.clone(), "a finite spread"));
            }
            Err(e) => return Err(syntax_err(e.why().into())),
        };
        if v < 0.0 {
            return Err(range_err(
                shown.clone(),
                "a spread of at least 0 (it is ± the spread either side)",
            ));
        }
        let spread = if relative {
            let fraction = fraction_of_percent(number_text) + 0.0;
            if v >= 100.0 || fraction >= 1.0 {
                return Err(range_err(
                    shown.clone(),
                    "a relative spread below 100% (a spread of 100 % or more reaches zero)",
                ));
            }
            Spread::Rel(fraction)
        } else {
            Spread::Abs(v)
        };
        Ok(Tolerance { spread, dist })
    }

    /// Checks a tolerance built in code (as [`Tolerance::parse`] checks a text).
    fn check(&self, spec: &ParamSpec) -> Result<(), ParamError> {
        let bad = |allowed: &str| {
            Err(ParamError::Range {
                field: field_name(spec),
                value: self.text(spec),
                allowed: allowed.into(),
            })
        };
        match self.spread {
            Spread::Abs(a) if !(a.is_finite() && a >= 0.0) => bad("a finite spread of at least 0"),
            Spread::Rel(r) if !(0.0..1.0).contains(&r) => bad("a relative spread in [0, 100)%"),
            _ => Ok(()),
        }
    }
}

/// `text` (a decimal that [`number::parse`] accepts) with its decimal point moved `shift`
/// places to the right, as a decimal in exponent form: `12.5`, -2 → `12.5e-2`. Reading a
/// percentage so, rather than dividing by 100, gives the fraction nearest to what is written,
/// and every fraction has a percentage that reads back as it.
fn shifted(text: &str, shift: i32) -> String {
    let t = text.trim();
    let (mantissa, exp) = match t.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (t, 0),
    };
    format!("{mantissa}e{}", exp.saturating_add(shift))
}

/// The shortest percentage that reads back exactly as `fraction` (through [`shifted`]),
/// written as a plain decimal where it is of a reasonable size: 0.1 → `10`, 1/3 →
/// `33.33333333333333`.
fn percent_text(fraction: f64) -> String {
    if fraction == 0.0 {
        return "0".into();
    }
    // The shortest digits of the fraction, d.ddd × 10^e: the percentage is d.ddd × 10^(e+2).
    let sci = format!("{fraction:e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp = exp.parse::<i32>().unwrap_or(0) + 2;
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    if !(-6..=20).contains(&exp) {
        return format!("{sign}{mantissa}e{exp}");
    }
    // Decimal point after `point` digits.
    let point = exp + 1;
    let body = if point <= 0 {
        format!("0.{}{digits}", "0".repeat((-point) as usize))
    } else if point as usize >= digits.len() {
        format!("{digits}{}", "0".repeat(point as usize - digits.len()))
    } else {
        let (a, b) = digits.split_at(point as usize);
        format!("{a}.{b}")
    };
    format!("{sign}{body}")
}

/// The fraction a percentage `text` (accepted by [`number::parse`]) stands for.
fn fraction_of_percent(text: &str) -> f64 {
    shifted(text, -2).parse::<f64>().unwrap_or(f64::NAN)
}

/// `tolerance.section.key`.
fn field_name(spec: &ParamSpec) -> String {
    format!("{SECTION}.{}", spec.name())
}

/// The defaults, by parameter: values a robot built like Peri (printed and folded cells,
/// hobby servo, weighed plate) holds; docs/model.md §12 gives the reason for each.
const DEFAULTS: &[(&str, Tolerance)] = &[
    ("cell.radius_mm", Tolerance::abs(0.2)),
    ("cell.folded_height_mm", Tolerance::abs(0.2)),
    ("cell.folded_twist_deg", Tolerance::abs(1.0)),
    ("cell.bar_stiffness_n_per_mm", Tolerance::rel(0.1)),
    ("drive.stiffness_nmm_per_rad", Tolerance::rel(0.1)),
    ("drive.speed_rpm", Tolerance::rel(0.05)),
    ("plate.mass_kg", Tolerance::rel(0.02)),
    ("plate.spacing_mm", Tolerance::abs(0.5)),
    ("bellows.stiffness_n_per_m", Tolerance::rel(0.1)),
    ("bellows.preload_mm", Tolerance::abs(2.0)),
    ("bellows.free_length_mm", Tolerance::abs(1.0)),
    ("feet.mu", Tolerance::rel(0.1)),
];

/// The tolerance of every parameter, by its row in [`PARAMS`] (the whole numbers and the snap
/// order are exact: they are the same in every robot built). Shared: a design is cloned
/// often (every point of a sweep), its tolerances seldom change.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances(Arc<[Tolerance; PARAMS.len()]>);

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances::defaults()
    }
}

impl Tolerances {
    /// Every parameter exact.
    pub fn exact() -> Tolerances {
        Tolerances(Arc::new([Tolerance::EXACT; PARAMS.len()]))
    }

    /// The documented defaults (docs/model.md §12).
    pub fn defaults() -> Tolerances {
        let mut t = Tolerances::exact();
        for (name, tol) in DEFAULTS {
            if let Some(i) = PARAMS.iter().position(|s| s.name() == *name) {
                Arc::make_mut(&mut t.0)[i] = *tol;
            }
        }
        t
    }

    /// The tolerance of the parameter `section.key`, if it is a real parameter.
    pub fn get(&self, name: &str) -> Option<Tolerance> {
        let i = PARAMS.iter().position(|s| s.name() == name)?;
        is_real(&PARAMS[i]).then_some(self.0[i])
    }

    /// Sets the tolerance of the parameter `section.key`, checked.
    pub fn set(&mut self, name: &str, tol: Tolerance) -> Result<(), ParamError> {
        let (i, spec) = lookup(name)?;
        tol.check(spec)?;
        Arc::make_mut(&mut self.0)[i] = tol;
        Ok(())
    }

    /// Sets the tolerance of `section.key` from its text.
    pub fn set_text(&mut self, name: &str, text: &str) -> Result<(), ParamError> {
        let (i, spec) = lookup(name)?;
        Arc::make_mut(&mut self.0)[i] = Tolerance::parse(spec, text)?;
        Ok(())
    }

    /// The real parameters and their tolerances, in table order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static ParamSpec, Tolerance)> + '_ {
        PARAMS
            .iter()
            .zip(self.0.iter().copied())
            .filter(|(spec, _)| is_real(spec))
    }

    /// The tolerances that differ from the defaults, as `tolerance.section.key=text` (the
    /// `--set` syntax), in table order.
    pub fn changed(&self) -> Vec<String> {
        let d = Tolerances::defaults();
        self.iter()
            .zip(d.iter())
            .filter(|((_, a), (_, b))| !same(a, b))
            .map(|((spec, t), _)| format!("{}={}", field_name(spec), t.text(spec)))
            .collect()
    }

    /// Every tolerance finite, non-negative, relative ones below 100 %, none on a parameter
    /// that is not real.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (spec, tol) in PARAMS.iter().zip(self.0.iter().copied()) {
            if is_real(spec) {
                tol.check(spec)?;
            } else if tol != Tolerance::EXACT {
                return Err(not_real(spec));
            }
        }
        Ok(())
    }
}

/// Equal to the bit (a link or a file writes every tolerance that differs).
fn same(a: &Tolerance, b: &Tolerance) -> bool {
    let bits = |t: &Tolerance| match t.spread {
        Spread::Abs(v) => (0, v.to_bits()),
        Spread::Rel(v) => (1, v.to_bits()),
    };
    bits(a) == bits(b) && a.dist == b.dist
}

fn is_real(spec: &ParamSpec) -> bool {
    matches!(spec.field, Field::Real { .. })
}

fn real_names() -> String {
    PARAMS
        .iter()
        .filter(|s| is_real(s))
        .map(ParamSpec::name)
        .collect::<Vec<_>>()
        .join(", ")
}

fn not_real(spec: &ParamSpec) -> ParamError {
    ParamError::NotReal {
        field: field_name(spec),
        kind: match spec.field {
            Field::Integer { .. } => "a whole number",
            _ => "a list",
        }
        .into(),
        known: real_names(),
    }
}

/// The real parameter `section.key` (normalised), or an error naming the tolerance's field.
fn lookup(name: &str) -> Result<(usize, &'static ParamSpec), ParamError> {
    let name = params::normalise_key(name);
    match PARAMS.iter().position(|s| s.name() == name) {
        Some(i) if is_real(&PARAMS[i]) => Ok((i, &PARAMS[i])),
        Some(i) => Err(not_real(&PARAMS[i])),
        None => {
            let reals: Vec<String> = PARAMS
                .iter()
                .filter(|s| is_real(s))
                .map(ParamSpec::name)
                .collect();
            Err(ParamError::UnknownKey {
                section: SECTION.into(),
                key: name.clone(),
                known: real_names(),
                hint: params::did_you_mean(&name, reals.iter().map(String::as_str)),
            })
        }
    }
}

/// Reads one `--set tolerance.section.key=text`; `None` when the key is not in the tolerance
/// section (an ordinary parameter).
pub(super) fn parse_set(arg: &str, into: &mut Tolerances) -> Option<Result<(), ParamError>> {
    let (lhs, rhs) = arg.split_once('=')?;
    let lhs = params::normalise_key(lhs);
    let name = match lhs.split_once('.') {
        Some((SECTION, name)) => name,
        _ if lhs == SECTION => "",
        _ => return None,
    };
    if name.is_empty() {
        return Some(Err(ParamError::SetSyntax {
            arg: arg.to_string(),
            why: "a tolerance names its parameter: tolerance.section.key=spread".into(),
        }));
    }
    Some(into.set_text(name, rhs))
}

/// Reads the `[tolerance]` table of a parameter file into `into`: keys as in `--set`
/// (`"feet.mu" = "10%"`, or as TOML's dotted keys `feet.mu = "10%"`, or a `[tolerance.feet]`
/// table), values as text. A key given twice is refused.
pub(super) fn apply_table(
    table: &toml::Table,
    source_name: &str,
    into: &mut Tolerances,
) -> Result<(), ParamError> {
    let mut entries: Vec<(String, &toml::Value)> = Vec::new();
    for (k, v) in table {
        match v {
            toml::Value::Table(inner) => {
                for (k2, v2) in inner {
                    entries.push((format!("{k}.{k2}"), v2));
                }
            }
            _ => entries.push((k.clone(), v)),
        }
    }
    let mut seen = std::collections::HashSet::new();
    for (raw, value) in entries {
        let name = params::normalise_key(&raw);
        let (_, spec) = lookup(&name)?;
        if !seen.insert(name.clone()) {
            return Err(ParamError::Twice {
                field: field_name(spec),
                source_name: source_name.into(),
            });
        }
        let toml::Value::String(text) = value else {
            return Err(ParamError::Type {
                field: field_name(spec),
                value: value.to_string(),
                expected: "a tolerance as text, e.g. \"10%\", \"0.2 mm\" or \"10% uniform\"".into(),
            });
        };
        into.set_text(&name, text)?;
    }
    Ok(())
}

impl Serialize for Tolerances {
    /// A table of every real parameter's tolerance as text, keyed `section.key`.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.iter().map(|(spec, t)| (spec.name(), t.text(spec))))
    }
}

impl<'de> Deserialize<'de> for Tolerances {
    /// The table [`Serialize`] writes; tolerances it leaves out keep their defaults.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let map = BTreeMap::<String, String>::deserialize(d)?;
        let mut t = Tolerances::defaults();
        for (k, v) in map {
            t.set_text(&k, &v).map_err(D::Error::custom)?;
        }
        Ok(t)
    }
}

/// The Sobol point of sample `i`, dimension `d`, strictly inside (0, 1): the middle of the
/// point's cell of the 2⁻²³ grid `sobol_burley` returns.
fn unit_point(i: usize, d: usize, seed: u32) -> f64 {
    let u = f64::from(sobol_burley::sample(i as u32, d as u32, seed));
    ((u * 8_388_608.0).floor() + 0.5) / 8_388_608.0
}

/// The standard normal distribution function Φ.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// The inverse Φ⁻¹ of the standard normal distribution function, for `p` in (0, 1) (Acklam's
/// rational approximation, refined by one Halley step to full precision).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        let t = libm::sqrt(-2.0 * libm::log(q));
        (((((C[0] * t + C[1]) * t + C[2]) * t + C[3]) * t + C[4]) * t + C[5])
            / ((((D[0] * t + D[1]) * t + D[2]) * t + D[3]) * t + 1.0)
    };
    const P_LOW: f64 = 0.02425;
    let x = if p < P_LOW {
        tail(p)
    } else if p > 1.0 - P_LOW {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    let e = normal_cdf(x) - p;
    let u = e * libm::sqrt(2.0 * std::f64::consts::PI) * libm::exp(x * x / 2.0);
    x - u / (1.0 + x * u / 2.0)
}

/// The value of a parameter of nominal value `x0`, spread `s` (> 0) and distribution `dist`,
/// allowed in `[lo, hi]`, at the unit point `u`. The truncation maps `u` into the part of the
/// unit interval whose values are allowed (for the normal distribution, the interval of Φ
/// between the bounds), so every value is allowed and where the range does not cut the
/// distribution the offset is that of `u` alone.
fn perturb(x0: f64, s: f64, dist: Dist, u: f64, lo: f64, hi: f64) -> f64 {
    let x = match dist {
        Dist::Uniform => {
            let a = ((lo - x0) / s).max(-1.0);
            let b = ((hi - x0) / s).min(1.0);
            x0 + s * (a + (b - a) * u)
        }
        Dist::Normal => {
            let pa = normal_cdf((lo - x0) / s);
            let pb = normal_cdf((hi - x0) / s);
            x0 + s * normal_quantile(pa + (pb - pa) * u)
        }
    };
    // Catches rounding only (and a range that the distribution does not reach at all).
    if x.is_finite() {
        x.clamp(lo, hi)
    } else {
        x0.clamp(lo, hi)
    }
}

/// `n` perturbed designs of `params` under the tolerances `tol` (at most [`MAX_SAMPLES`]).
///
/// Sample `i` perturbs the parameter in row `d` of [`PARAMS`] by the scrambled Sobol point
/// `(seed, i, d)`, the same for every design (common random numbers); parameters are perturbed
/// in table order, each truncated to the range the parameters perturbed before it allow
/// ([`ParamSpec::bounds`]), so every sample passes [`Params::validate`]. Each sample keeps the
/// tolerances of `params`.
pub fn samples(
    params: &Params,
    tol: &Tolerances,
    n: usize,
    seed: u32,
) -> Result<Vec<Params>, ParamError> {
    if n > MAX_SAMPLES {
        return Err(ParamError::Range {
            field: "samples".into(),
            value: n.to_string(),
            allowed: format!("at most {MAX_SAMPLES} samples (the Sobol points of one seed)"),
        });
    }
    params.validate()?;
    tol.validate()?;
    Ok((0..n)
        .map(|i| {
            let mut q = params.clone();
            for (d, (spec, t)) in PARAMS.iter().zip(tol.0.iter().copied()).enumerate() {
                let Field::Real { get, set, .. } = spec.field else {
                    continue;
                };
                let x0 = get(params);
                let s = t.width(x0);
                let Some((lo, hi)) = spec.bounds(&q) else {
                    continue;
                };
                if s > 0.0 {
                    set(
                        &mut q,
                        perturb(x0, s, t.dist, unit_point(i, d, seed), lo, hi),
                    );
                }
            }
            q
        })
        .collect())
}

/// The mean of `values` and its standard error s/√n (s the sample standard deviation): for
/// scrambled Sobol points an upper estimate, their error is usually smaller. The standard
/// error is infinite for fewer than two values; the mean of none is NaN.
pub fn mean_and_se(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, f64::INFINITY);
    }
    let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
    (mean, libm::sqrt(ss / (n - 1.0) / n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quantile_inverts_the_distribution_function() {
        assert!((normal_quantile(0.975) - 1.959963984540054).abs() < 1e-13);
        assert_eq!(normal_quantile(0.5), 0.0);
        for p in [1e-12, 1e-6, 0.01, 0.3, 0.5, 0.7, 0.99, 1.0 - 1e-9] {
            let x = normal_quantile(p);
            assert!((normal_cdf(x) - p).abs() <= 1e-14 * p.max(1e-3), "{p}: {x}");
        }
    }

    #[test]
    fn percentages_read_back_exactly() {
        for f in [
            0.1,
            0.02,
            0.05,
            0.123456789,
            1.0 / 3.0,
            0.07,
            0.999,
            1e-9,
            0.5,
            2.0 / 3.0,
        ] {
            let t = percent_text(f);
            assert!(number::parse(&t).is_ok(), "{t}");
            assert_eq!(fraction_of_percent(&t), f, "{t}");
        }
        assert_eq!(percent_text(0.1), "10");
        assert_eq!(percent_text(0.123), "12.3");
        assert_eq!(percent_text(0.0005), "0.05");
        assert_eq!(percent_text(1.0 / 3.0), "33.33333333333333");
    }
}
