//! Recording from the window: the current gait and cycle count through the same function as
//! `peri record`, on a background thread with its own headless device, with progress shown in
//! the window and a cancel button. A failed or cancelled recording leaves no file.

use super::platform::{PlatformError, Progress};
use crate::record::animation::{RecordError, RecordSpec, RecordSummary, record};
use crate::scene::camera::CameraChoice;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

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

/// A recording in progress.
pub struct Recording {
    progress: Arc<Mutex<Progress>>,
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<String, PlatformError>>>,
    pub out: PathBuf,
}

impl Recording {
    /// Checks the spec (the same messages as `peri record`) and starts the thread; `wake` asks
    /// the window for a frame when there is progress to show.
    pub fn start(
        spec: RecordSpec,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) -> Result<Recording, PlatformError> {
        spec.check().map_err(PlatformError::RecordRefused)?;
        let progress = Arc::new(Mutex::new(Progress::default()));
        let cancel = Arc::new(AtomicBool::new(false));
        let (p, c) = (Arc::clone(&progress), Arc::clone(&cancel));
        let out = spec.out.clone();
        let thread = std::thread::Builder::new()
            .name("peri-record".into())
            .spawn(move || {
                let report = |done: usize, total: usize| {
                    if let Ok(mut g) = p.lock() {
                        (g.done, g.total) = (done, total);
                    }
                    wake();
                };
                let result = outcome(record(&spec, None, &report, &c), "recorded");
                wake();
                result
            })
            .map_err(|source| PlatformError::Thread {
                what: "the recording",
                source,
            })?;
        Ok(Recording {
            progress,
            cancel,
            thread: Some(thread),
            out,
        })
    }

    /// Frames done and in all (none of none until the device is open).
    pub fn progress(&self) -> Progress {
        self.progress.lock().map(|g| *g).unwrap_or_default()
    }

    /// Asks the thread to stop; it removes its temporary file.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The outcome once the thread has finished (`None` while it runs).
    pub fn finished(&mut self) -> Option<Result<String, PlatformError>> {
        if !self.thread.as_ref().is_some_and(|t| t.is_finished()) {
            return None;
        }
        let t = self.thread.take()?;
        Some(
            t.join()
                .unwrap_or_else(|_| Err(PlatformError::RecorderPanicked)),
        )
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        // Closing the window mid-recording: stop and wait, so the temporary is removed.
        self.cancel();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
