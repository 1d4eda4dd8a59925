//! Files read and written by both the command line and the window: text inputs read with a
//! size cap (a huge file or an endless device is refused instead of filling memory), and
//! outputs written atomically. Errors say what is wrong with the file, not which flag or field
//! named it: the caller adds that.

pub mod atomic;
pub mod plan;

use std::io::{ErrorKind, Read};
use std::path::Path;

/// The largest input file accepted, bytes (16 MiB).
pub const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

/// Why a text file could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReadError {
    #[error("no such file")]
    NotFound,
    #[error("permission denied")]
    PermissionDenied,
    #[error("is a directory; expected a file")]
    Directory,
    #[error("is not a regular file (a pipe, FIFO or device); expected a file")]
    NotRegular,
    #[error("is {0} bytes; the limit is 16 MiB (16777216 bytes)")]
    TooLarge(u64),
    #[error("is larger than 16777216 bytes; the limit is 16 MiB (16777216 bytes)")]
    Endless,
    #[error("is not UTF-8 text (invalid byte 0x{byte:02x} at byte {at}, line {line})")]
    NotUtf8 { byte: u8, at: usize, line: u64 },
    #[error("cannot read: {0}")]
    Other(String),
}

fn read_error(e: std::io::Error) -> ReadError {
    match e.kind() {
        ErrorKind::NotFound => ReadError::NotFound,
        ErrorKind::PermissionDenied => ReadError::PermissionDenied,
        ErrorKind::IsADirectory => ReadError::Directory,
        _ => ReadError::Other(e.to_string()),
    }
}

/// Reads a UTF-8 text file of at most [`MAX_INPUT_BYTES`]. Pipes and devices are read up to
/// the cap (the command line's `--params /dev/stdin`); see [`read_text`] for files only.
pub fn read_text_or_stream(path: &Path) -> Result<String, ReadError> {
    read(path, false)
}

/// Reads a regular UTF-8 text file of at most [`MAX_INPUT_BYTES`]. Anything else is refused
/// before it is read: opening a FIFO for reading would wait for a writer forever.
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    read(path, true)
}

fn read(path: &Path, regular_only: bool) -> Result<String, ReadError> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    if regular_only {
        // Non-blocking open: a FIFO swapped in after a check must not block either. (A
        // browser, wasm32, has no file system: the open below fails there.)
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            options.custom_flags(libc::O_NONBLOCK);
        }
    }
    let file = options.open(path).map_err(read_error)?;
    let meta = file.metadata().map_err(read_error)?;
    if meta.is_dir() {
        return Err(ReadError::Directory);
    }
    if regular_only && !meta.is_file() {
        return Err(ReadError::NotRegular);
    }
    if meta.is_file() && meta.len() > MAX_INPUT_BYTES {
        return Err(ReadError::TooLarge(meta.len()));
    }
    // Devices and pipes report no useful length: the cap is what stops them.
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(read_error)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(ReadError::Endless);
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = LineNumbers::new(e.as_bytes()).line_of(at);
        ReadError::NotUtf8 {
            byte: e.as_bytes()[at],
            at,
            line,
        }
    })
}

/// Writes `bytes` to `target` atomically: a temporary beside it, renamed into place; on error
/// the target is left as it was.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> std::io::Result<()> {
    crate::io::atomic::write_file(target, |w| std::io::Write::write_all(w, bytes))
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

/// The header comment of a design file (written by the window and by `peri fit --out`).
pub fn design_header(saved_at: &str) -> String {
    format!(
        "# Peri Studio design: the parameters of a Peri origami crawling robot, saved {saved_at}.\n\
         # Units are those of assets/peri.toml, named in the keys (_mm millimetres, _deg degrees,\n\
         # _kg kilograms, _rpm revolutions per minute, _n_per_mm N/mm, _n_per_m N/m,\n\
         # _nmm_per_rad N·mm/rad; mu is dimensionless). Open it in the window, or with\n\
         # `peri --params FILE`.\n\n"
    )
}

/// A local date and time, to the second, or none where the clock's time cannot be told.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LocalTime {
    Known {
        year: i32,
        month: u32,
        day: u32,
        hour: u32,
        minute: u32,
        second: u32,
    },
    Unknown,
}

impl LocalTime {
    /// As shown: `YYYY-MM-DD HH:MM:SS`.
    pub fn shown(&self) -> String {
        self.format("unknown time", |y, mo, d, h, mi, s| {
            format!("{y:04}-{mo:02}-{d:02} {h:02}:{mi:02}:{s:02}")
        })
    }

    /// As used in file names: `YYYYMMDD-HHMMSS`.
    pub fn stamp(&self) -> String {
        self.format("unknown-time", |y, mo, d, h, mi, s| {
            format!("{y:04}{mo:02}{d:02}-{h:02}{mi:02}{s:02}")
        })
    }

    fn format(&self, unknown: &str, f: impl Fn(i32, u32, u32, u32, u32, u32) -> String) -> String {
        match *self {
            LocalTime::Known {
                year,
                month,
                day,
                hour,
                minute,
                second,
            } => f(year, month, day, hour, minute, second),
            LocalTime::Unknown => unknown.into(),
        }
    }
}

/// The local date and time now (the C library's time zone).
#[cfg(not(target_arch = "wasm32"))]
pub fn local_time_now() -> LocalTime {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as libc::time_t;
    // SAFETY: localtime_r writes only into `tm`, which lives for the call; a null result (a
    // time it cannot represent) is handled below.
    let mut tm: libc::tm = unsafe { std::mem::zeroed() };
    let ok = unsafe { !libc::localtime_r(&t, &mut tm).is_null() };
    if !ok {
        return LocalTime::Unknown;
    }
    let field = |v: libc::c_int| u32::try_from(v).unwrap_or(0);
    LocalTime::Known {
        year: tm.tm_year + 1900,
        month: field(tm.tm_mon + 1),
        day: field(tm.tm_mday),
        hour: field(tm.tm_hour),
        minute: field(tm.tm_min),
        second: field(tm.tm_sec),
    }
}

/// The local date and time now (the browser's time zone).
#[cfg(target_arch = "wasm32")]
pub fn local_time_now() -> LocalTime {
    let t = js_sys::Date::new_0();
    LocalTime::Known {
        year: t.get_full_year() as i32,
        month: t.get_month() + 1,
        day: t.get_date(),
        hour: t.get_hours(),
        minute: t.get_minutes(),
        second: t.get_seconds(),
    }
}
