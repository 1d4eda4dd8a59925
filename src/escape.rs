//! User-given text as messages show it. Messages echo paths, keys and values the user typed;
//! a control character among them must not reach the terminal as it is (an ESC starts a
//! sequence that colours or moves it, a carriage return overwrites the line), so it is written
//! as Rust writes it in a string literal: `\u{1b}`, `\r`, `\n`.

use std::borrow::Cow;
use std::path::Path;

fn escaped(s: &str, keep: impl Fn(char) -> bool) -> Cow<'_, str> {
    let escape = |c: char| c.is_control() && !keep(c);
    if !s.chars().any(escape) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if escape(c) {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// `s` with its control characters escaped, everything else as it is (unquoted).
pub fn text(s: &str) -> Cow<'_, str> {
    escaped(s, |_| false)
}

/// A path as `Path::display` writes it, with its control characters escaped.
pub fn path(p: &Path) -> String {
    text(&p.to_string_lossy()).into_owned()
}

/// A whole message: its control characters escaped except the line breaks it is made of.
pub fn message(s: &str) -> Cow<'_, str> {
    escaped(s, |c| c == '\n')
}

/// The most characters of one user-given value a message echoes.
pub const SHOWN_CHARS: usize = 60;

/// A user-given value (a key, a number, a link's value) as a message echoes it: quoted, control
/// characters escaped, and at most [`SHOWN_CHARS`] characters of it, saying how many more there
/// were (a 1 MB value must not fill a status line or a terminal).
pub fn shown(s: &str) -> String {
    let n = s.chars().count();
    if n <= SHOWN_CHARS {
        return format!("{s:?}");
    }
    let head: String = s.chars().take(SHOWN_CHARS).collect();
    format!("{head:?}… ({} more characters)", n - SHOWN_CHARS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_nothing_else() {
        assert_eq!(text("plain/ü x.png"), "plain/ü x.png");
        assert!(matches!(text("plain"), Cow::Borrowed(_)));
        assert_eq!(text("a\u{1b}[31mb"), "a\\u{1b}[31mb");
        assert_eq!(text("a\rb\nc\td\u{7f}"), "a\\rb\\nc\\td\\u{7f}");
        assert_eq!(path(Path::new("/tmp/x\u{1b}.png")), "/tmp/x\\u{1b}.png");
        assert_eq!(message("one\ntwo\u{1b}"), "one\ntwo\\u{1b}");
    }

    #[test]
    fn an_echoed_value_is_quoted_escaped_and_bounded() {
        assert_eq!(shown("0x1"), "\"0x1\"");
        assert_eq!(shown("a\u{1b}b"), "\"a\\u{1b}b\"");
        let long = shown(&"9".repeat(1_000_000));
        assert!(long.len() < 120, "{long}");
        assert!(long.ends_with("(999940 more characters)"), "{long}");
    }
}
