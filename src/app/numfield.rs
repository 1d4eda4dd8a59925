//! Numbers typed into a box: applied whole when committed (Enter, or the box losing focus),
//! never per keystroke, so `1,5` is not taken as 1 nor `0x10` as 0; Esc cancels the edit. What
//! does not parse is refused with the text exactly as typed.

use crate::model::number::NumberError;
use egui::{Id, Key, Response, Ui};

/// What a commit gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Typed {
    Value(f64),
    /// The text as typed and why it is not a value.
    Refused {
        text: String,
        why: NumberError,
    },
}

/// Why a typed text is not a whole number from 0 up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WholeError {
    #[error(transparent)]
    Number(#[from] NumberError),
    /// A number, but not a whole one from 0 up (the text as typed, trimmed).
    #[error("{}: not a whole number from 0 up", shown(.0))]
    NotWhole(String),
}

/// Parses a typed number as a whole, in the one number syntax of files, `--set` and links
/// ([`crate::model::number::parse`]).
pub fn parse_number(text: &str) -> Result<f64, NumberError> {
    crate::model::number::parse(text)
}

/// Parses a typed whole number.
pub fn parse_whole(text: &str) -> Result<u64, WholeError> {
    let v = parse_number(text)?;
    if v.fract() != 0.0 || !(0.0..=1e15).contains(&v) {
        return Err(WholeError::NotWhole(text.trim().to_string()));
    }
    Ok(v as u64)
}

pub use crate::escape::shown;

/// A value as a box shows it: at most six significant digits, exponent form for very large or
/// small magnitudes (a bounded width whatever the value).
pub fn format_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.4e}");
    }
    let digits = (5 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A box showing `shown_text` (the value, or a refused text); while focused it edits a buffer
/// of its own. Returns the response and, on a commit, what was typed.
pub fn number_box(ui: &mut Ui, id: Id, shown_text: &str, width: f32) -> (Response, Option<Typed>) {
    let (r, text) = text_box(ui, id, shown_text, width);
    let typed = text.map(|text| match parse_number(&text) {
        Ok(v) => Typed::Value(v),
        Err(why) => Typed::Refused { text, why },
    });
    (r, typed)
}

/// As [`number_box`], for a text the caller parses: on a commit of an edited text, the text
/// exactly as typed.
pub fn text_box(ui: &mut Ui, id: Id, shown_text: &str, width: f32) -> (Response, Option<String>) {
    let buffer_id = id.with("buffer");
    let editing: Option<String> = ui.data(|d| d.get_temp(buffer_id));
    let mut text = editing.clone().unwrap_or_else(|| shown_text.to_string());
    let r = ui.add(
        egui::TextEdit::singleline(&mut text)
            .id(id)
            .desired_width(width),
    );
    if r.has_focus() {
        ui.data_mut(|d| d.insert_temp(buffer_id, text.clone()));
    }
    let mut typed = None;
    if r.lost_focus() {
        ui.data_mut(|d| d.remove::<String>(buffer_id));
        let cancelled = ui.input(|i| i.key_pressed(Key::Escape));
        if !cancelled && editing.is_some() && text != shown_text {
            typed = Some(text);
        }
    }
    (r, typed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_whole_finite_numbers_parse() {
        assert_eq!(parse_number(" 1.5 "), Ok(1.5));
        assert_eq!(parse_number("1e-3"), Ok(1e-3));
        for bad in ["1,5", "0x10", "NaN", "inf", "1e308000", "", "1.5.2", "5 mm"] {
            assert!(parse_number(bad).is_err(), "{bad}");
        }
        assert!(
            parse_number("1,5")
                .unwrap_err()
                .to_string()
                .contains("\"1,5\"")
        );
        assert_eq!(parse_whole("3"), Ok(3));
        for bad in ["-1", "2.5", "NaN", "1e300"] {
            assert!(parse_whole(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn values_show_in_a_bounded_width() {
        assert_eq!(format_value(0.51), "0.51");
        assert_eq!(format_value(10.5), "10.5");
        assert_eq!(format_value(200.0), "200");
        assert!(format_value(1e308).len() <= 12);
        assert!(format_value(1e-300).len() <= 12);
        assert!(shown(&"9".repeat(400)).chars().count() <= 100);
        assert_eq!(shown("a\u{1b}b"), "\"a\\u{1b}b\"");
    }
}
