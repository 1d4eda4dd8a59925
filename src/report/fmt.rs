//! How the report prints numbers: rounded to significant digits, each one that sits at a
//! rounding boundary noted.

use std::cell::RefCell;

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

    /// The numbers noted at a rounding boundary, in the order they were printed.
    pub fn into_fragile(self) -> Vec<String> {
        self.fragile.into_inner()
    }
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
}
