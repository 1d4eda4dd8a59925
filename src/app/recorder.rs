//! Recording from the UI: the form (what the user chose, kept between recordings) and what the
//! status line says of a recording. The platform makes it, through the same function as
//! `peri record` (natively on a thread with its own headless device, `crate::desktop`; in a
//! page a frame at a time, `crate::web`). A failed or cancelled recording leaves no file.

use super::platform::PlatformError;
use crate::record::animation::{RecordError, RecordSummary};
use crate::scene::camera::CameraChoice;

/// The recording form's fields (what the user chose), kept between recordings.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordForm {
    pub out: String,
    pub fps: u32,
    pub width: u32,
    pub height: u32,
    pub camera: CameraChoice,
    pub slowdown: f64,
    pub overlay: bool,
}

impl Default for RecordForm {
    fn default() -> Self {
        RecordForm {
            out: "peri-crawl.gif".into(),
            fps: 25,
            width: 960,
            height: 540,
            camera: CameraChoice::Follow,
            slowdown: 3.0,
            overlay: true,
        }
    }
}

/// A refused recording's message, naming the fields as the form labels them ("file", not the
/// command line's `--out`).
pub fn refusal(e: &RecordError) -> String {
    match e {
        RecordError::Input(i) => i.as_arguments(|f| {
            match f {
                "out" => "file",
                "size" => "width × height",
                other => other,
            }
            .to_string()
        }),
        other => other.to_string(),
    }
}

/// What the status line says of a recording that failed or was cancelled.
pub fn failure(e: &RecordError) -> String {
    match e {
        RecordError::Cancelled => "recording cancelled; no file written".into(),
        e => format!("recording failed: {e}"),
    }
}

/// What the status line says when a recording ends: "`done` FILE (frames, size, length)" or
/// why there is no file ([`failure`]).
pub fn outcome(
    result: Result<RecordSummary, RecordError>,
    done: &str,
) -> Result<String, PlatformError> {
    match result {
        Ok(s) => Ok(format!(
            "{done} {} ({} frames, {}x{}{}, {:.2} s at {} fps)",
            s.out.display(),
            s.frames,
            s.written_size.0,
            s.written_size.1,
            if s.written_size != (s.width, s.height) {
                format!(": {}x{} padded to even sides for MP4", s.width, s.height)
            } else {
                String::new()
            },
            s.seconds,
            s.fps
        )),
        Err(e) => Err(PlatformError::Recording(e)),
    }
}
