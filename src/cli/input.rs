//! Text inputs named on the command line, read with a size cap so that a huge file or an
//! endless device (`/dev/zero`) is refused instead of filling memory.

use super::CliError;
use std::io::{ErrorKind, Read};
use std::path::Path;

/// The largest input file accepted, bytes (16 MiB).
pub const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

/// Reads the UTF-8 text file given to `flag`. Bad input (missing, a directory, unreadable,
/// over `MAX_INPUT_BYTES`, not UTF-8) is a `CliError::Input` naming the flag and the path.
pub fn read_text(flag: &str, path: &Path) -> Result<String, CliError> {
    let shown = crate::escape::path(path);
    let bad = |why: String| CliError::Input(format!("{flag} {shown}: {why}"));
    let limit = format!(
        "the limit is {} MiB ({MAX_INPUT_BYTES} bytes)",
        MAX_INPUT_BYTES / (1024 * 1024)
    );
    let io = |e: std::io::Error| match e.kind() {
        ErrorKind::NotFound => bad("no such file".into()),
        ErrorKind::PermissionDenied => bad("permission denied".into()),
        ErrorKind::IsADirectory => bad("is a directory; expected a file".into()),
        _ => bad(format!("cannot read: {e}")),
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if meta.is_dir() {
        return Err(bad("is a directory; expected a file".into()));
    }
    if meta.is_file() && meta.len() > MAX_INPUT_BYTES {
        return Err(bad(format!("is {} bytes; {limit}", meta.len())));
    }
    // Devices and pipes report no useful length: the cap is what stops them.
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(bad(format!(
            "is larger than {MAX_INPUT_BYTES} bytes; {limit}"
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = LineNumbers::new(e.as_bytes()).line_of(at);
        bad(format!(
            "is not UTF-8 text (invalid byte 0x{:02x} at byte {at}, line {line})",
            e.as_bytes()[at]
        ))
    })
}

/// Physical line numbers of byte offsets in a text: LF, CRLF (one break) and a lone CR each
/// end a line. Offsets asked in increasing order are found in one pass over the text.
pub struct LineNumbers<'a> {
    text: &'a [u8],
    pos: usize,
    line: u64,
}

impl<'a> LineNumbers<'a> {
    pub fn new(text: &'a [u8]) -> Self {
        LineNumbers {
            text,
            pos: 0,
            line: 1,
        }
    }

    /// The 1-based line that the byte at `offset` is on (offsets past the end: the last line).
    pub fn line_of(&mut self, offset: usize) -> u64 {
        let offset = offset.min(self.text.len());
        if offset < self.pos {
            (self.pos, self.line) = (0, 1);
        }
        for i in self.pos..offset {
            match self.text[i] {
                b'\n' => self.line += 1,
                b'\r' if self.text.get(i + 1) != Some(&b'\n') => self.line += 1,
                _ => {}
            }
        }
        self.pos = offset;
        self.line
    }
}
