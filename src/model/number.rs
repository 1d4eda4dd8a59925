//! The one syntax of a number, wherever a user writes one: a parameter file, `--set`, a design
//! link, a box in the window. A number is a plain decimal: an optional sign, digits with at
//! most one decimal point, and an optional exponent (`0.51`, `-3`, `.5`, `1e-3`, `2.5E+2`).
//! Nothing else: no hexadecimal (`0x10`), no digit separators (`1_000`), no decimal comma
//! (`1,5`), no `inf` or `nan`, no units, nothing after the number (`0.3#junk`). A number too
//! large for a double (`1e999`) is refused too.

/// Why a text is not a number; the messages quote the text (bounded, escaped).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NumberError {
    #[error("empty: type a number")]
    Empty,
    #[error(
        "{}: not a number (a decimal such as 1.5, -3 or 1e-3: no hexadecimal, digit separators, \
         commas, units or text after it)",
        crate::escape::shown(.0)
    )]
    Syntax(String),
    #[error("{}: too large for a number", crate::escape::shown(.0))]
    Overflow(String),
    #[error("{}: not a whole number", crate::escape::shown(.0))]
    NotWhole(String),
}

impl NumberError {
    /// What is wrong, without the text (for messages that show it already).
    pub fn why(&self) -> &'static str {
        match self {
            NumberError::Empty => "empty",
            NumberError::Syntax(_) => {
                "a decimal such as 1.5, -3 or 1e-3: no hexadecimal, digit separators, commas, \
                 units or text after it"
            }
            NumberError::Overflow(_) => "too large for a number",
            NumberError::NotWhole(_) => "not a whole number",
        }
    }
}

/// Whether `t` (already trimmed) is written as a plain decimal.
fn is_decimal(t: &str) -> bool {
    let b = t.as_bytes();
    let mut i = usize::from(matches!(b.first(), Some(b'+' | b'-')));
    let digits = |i: &mut usize| {
        let from = *i;
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
        *i - from
    };
    let mut mantissa = digits(&mut i);
    if b.get(i) == Some(&b'.') {
        i += 1;
        mantissa += digits(&mut i);
    }
    if mantissa == 0 {
        return false;
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        if matches!(b.get(i), Some(b'+' | b'-')) {
            i += 1;
        }
        if digits(&mut i) == 0 {
            return false;
        }
    }
    i == b.len()
}

/// Parses a whole text as one finite decimal number (surrounding white space is ignored).
pub fn parse(text: &str) -> Result<f64, NumberError> {
    let t = text.trim();
    if t.is_empty() {
        return Err(NumberError::Empty);
    }
    if !is_decimal(t) {
        return Err(NumberError::Syntax(t.to_string()));
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(NumberError::Overflow(t.to_string())),
    }
}

/// Parses a whole number (`3`, `3.0` and `3e0` are 3; `2.5` is refused).
pub fn parse_whole(text: &str) -> Result<f64, NumberError> {
    let v = parse(text)?;
    if v.fract() != 0.0 {
        return Err(NumberError::NotWhole(text.trim().to_string()));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_decimals_and_nothing_else() {
        for (t, v) in [
            ("0.51", 0.51),
            (" -3 ", -3.0),
            ("+2", 2.0),
            (".5", 0.5),
            ("5.", 5.0),
            ("1e-3", 1e-3),
            ("2.5E+2", 250.0),
        ] {
            assert_eq!(parse(t), Ok(v), "{t}");
        }
        for bad in [
            "0x10", "0x1", "1_00", "0.3#junk", "1,5", "NaN", "inf", "-inf", "", "1.5.2", "5 mm",
            "e5", ".", "-", "1e", "1e+", "0o7", "0b1", "１", "1 2",
        ] {
            assert!(parse(bad).is_err(), "{bad:?}");
        }
        assert_eq!(parse("1e999"), Err(NumberError::Overflow("1e999".into())));
        assert!(parse("0x10").unwrap_err().to_string().contains("\"0x10\""));
        assert_eq!(parse_whole("3e0"), Ok(3.0));
        assert!(parse_whole("2.5").is_err());
    }
}
