//! Text inputs named on the command line (`--params`, `--measurements`): [`crate::io`]'s
//! capped reading, with errors naming the flag and the path (control characters escaped).

use super::CliError;
use std::path::Path;

pub use crate::io::{LineNumbers, MAX_INPUT_BYTES};

/// Reads the UTF-8 text file given to `flag`. Bad input (missing, a directory, unreadable,
/// over `MAX_INPUT_BYTES`, not UTF-8) is a `CliError::Input` naming the flag and the path.
pub fn read_text(flag: &str, path: &Path) -> Result<String, CliError> {
    crate::io::read_text_or_stream(path)
        .map_err(|e| CliError::Input(format!("{flag} {}: {e}", crate::escape::path(path))))
}
