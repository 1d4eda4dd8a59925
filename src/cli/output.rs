//! JSON and CSV printing shared by the subcommands.

use super::{CliError, CliResult, Format};
use serde::Serialize;
use serde_json::{Map, Value};
use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};

/// Prints one line on stderr. A closed or full stderr is ignored: there is nowhere left to
/// say anything (unlike `eprintln!`, which panics). Messages echo what the user typed, so their
/// control characters are escaped (except the line breaks between their own lines) wherever
/// the text came from.
pub fn err_line(msg: impl std::fmt::Display) {
    let text = msg.to_string();
    let _ = writeln!(io::stderr(), "{}", crate::escape::message(&text));
}

/// A failed write of an output file, as the exit-code table says (`crate::cli::EXIT_CODES`):
/// a target that cannot be written there at all (refused because of what it is, a missing
/// folder, no permission, a read-only file system) is the input's fault (2); anything else —
/// the disk filled up, the device failed — is the run's (1). The message names the flag and
/// the target.
pub fn write_error(flag: &str, target: &std::path::Path, e: io::Error) -> CliError {
    use io::ErrorKind::*;
    // Errors of the atomic writers name their target already ("cannot write TARGET: why").
    let text = if e.to_string().starts_with("cannot write ") {
        format!("{flag}: {e}")
    } else {
        format!("{flag} = {}: {e}", crate::escape::path(target))
    };
    match e.kind() {
        InvalidInput | NotFound | PermissionDenied | IsADirectory | NotADirectory
        | ReadOnlyFilesystem | AlreadyExists | InvalidFilename => CliError::Input(text),
        _ => CliError::Failure(text),
    }
}

/// Set once a write to stdout failed because its reader went away.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Whether the reader of stdout went away (a broken pipe) during this run.
pub fn stdout_closed() -> bool {
    STDOUT_CLOSED.load(Ordering::Relaxed)
}

/// Standard output that notes a broken pipe, the one place where it is told apart from other
/// write errors (see `stdout_closed`).
pub struct Stdout<W: Write>(pub W);

impl<W: Write> Stdout<W> {
    fn note<T>(r: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &r
            && e.kind() == io::ErrorKind::BrokenPipe
        {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
        }
        r
    }
}

impl<W: Write> Write for Stdout<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        Self::note(self.0.write(buf))
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        Self::note(self.0.write_all(buf))
    }
    fn flush(&mut self) -> io::Result<()> {
        Self::note(self.0.flush())
    }
}

pub use crate::io::plan::r6;

fn io(e: impl std::fmt::Display) -> CliError {
    CliError::Failure(format!("cannot write output: {e}"))
}

/// Prints rows as `{"rows": [...]}` or as CSV with one column per field.
pub fn rows<T: Serialize>(
    format: Format,
    rows: &[T],
    extra: Map<String, Value>,
    out: &mut impl Write,
) -> CliResult {
    match format {
        Format::Json => {
            let mut obj = Map::new();
            obj.insert("rows".into(), serde_json::to_value(rows).map_err(io)?);
            obj.extend(extra);
            writeln!(
                out,
                "{}",
                serde_json::to_string_pretty(&Value::Object(obj)).map_err(io)?
            )
            .map_err(io)
        }
        Format::Csv => {
            let mut w = csv::Writer::from_writer(out);
            for r in rows {
                w.serialize(r).map_err(io)?;
            }
            w.flush().map_err(io)
        }
        _ => Err(images_only()),
    }
}

/// The error for an image format where a table is written (checked before any work, too).
fn images_only() -> CliError {
    CliError::Input(
        "--format: only `peri figures` and `peri export` write files; use json or csv".into(),
    )
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(m) => m.iter().for_each(|(k, v)| flatten(&key(k), v, out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| flatten(&key(&(i + 1).to_string()), v, out)),
        Value::Null => out.push((prefix.to_string(), String::new())),
        Value::String(s) => out.push((prefix.to_string(), s.clone())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

/// Prints one object as pretty JSON, or as a one-row CSV with dotted column names.
pub fn object<T: Serialize>(format: Format, value: &T, out: &mut impl Write) -> CliResult {
    let v = serde_json::to_value(value).map_err(io)?;
    match format {
        Format::Json => {
            writeln!(out, "{}", serde_json::to_string_pretty(&v).map_err(io)?).map_err(io)
        }
        Format::Csv => {
            let mut cells = Vec::new();
            flatten("", &v, &mut cells);
            let mut w = csv::Writer::from_writer(out);
            w.write_record(cells.iter().map(|(k, _)| k)).map_err(io)?;
            w.write_record(cells.iter().map(|(_, v)| v)).map_err(io)?;
            w.flush().map_err(io)
        }
        _ => Err(images_only()),
    }
}

pub use crate::escape::shown;
