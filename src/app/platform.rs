//! The edge of the app: what the UI asks of the machine it runs on — reading and writing files,
//! file dialogs, recordings, the local time — behind one trait, so the panels and the command
//! handler run unchanged where there are no threads or no file system (a browser). Everything
//! that can block runs off the UI thread; answers come back as [`Event`]s, polled each frame.

#[cfg(not(target_arch = "wasm32"))]
use super::recorder::Recording;
use crate::model::params::Params;
use crate::model::validate::Measurement;
use crate::record::animation::RecordSpec;
use std::path::PathBuf;
#[cfg(not(target_arch = "wasm32"))]
use std::sync::Arc;
#[cfg(not(target_arch = "wasm32"))]
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
#[cfg(not(target_arch = "wasm32"))]
use std::sync::mpsc::{Receiver, Sender, channel};

/// Which file dialog.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogKind {
    Open,
    Save,
}

/// Something the platform finished.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A file was read (its text) or could not be (why).
    Read {
        path: PathBuf,
        result: Result<String, String>,
    },
    /// A file was written, or why not.
    Wrote {
        path: PathBuf,
        result: Result<(), String>,
    },
    /// A dialog was answered: the chosen path, or none.
    Chosen {
        kind: DialogKind,
        path: Option<PathBuf>,
    },
    /// A recording ended: its summary, or why it did not.
    Recorded(Result<String, String>),
    /// A fit ended: the fitted design and a one-line summary, or why there is none.
    Fitted {
        source: String,
        measured: Vec<Measurement>,
        result: Result<(Params, String), String>,
    },
}

/// A fit to run off the UI thread (`peri fit`'s work).
#[derive(Debug, Clone, PartialEq)]
pub struct FitJob {
    /// The starting design.
    pub params: Params,
    /// The free parameters' `section.key` names.
    pub free: Vec<String>,
    pub measured: Vec<Measurement>,
    /// Where the measurements came from, for messages.
    pub source: String,
}

impl FitJob {
    /// Runs the fit (on any thread): `progress(done, total)` as in [`crate::model::fit::fit`].
    pub fn run(
        &self,
        progress: &mut dyn FnMut(usize, usize) -> bool,
    ) -> Result<(Params, String), String> {
        let names: Vec<&str> = self.free.iter().map(String::as_str).collect();
        let free = crate::model::fit::free_parameters(&names).map_err(|e| e.to_string())?;
        crate::model::fit::fit(&self.params, &free, &self.measured, progress)
            .map(|r| (r.params.clone(), r.summary()))
            .map_err(|e| e.to_string())
    }
}

/// A fit job and its outcome as JSON, for a fit run elsewhere (a browser's web worker, which
/// is another instance of this program: the same [`FitJob::run`]).
impl FitJob {
    pub fn to_json(&self) -> String {
        let measured: Vec<serde_json::Value> = self
            .measured
            .iter()
            .map(|m| {
                serde_json::json!({
                    "gait": m.gait.name(), "step": m.step, "x_mm": m.x_mm, "y_mm": m.y_mm,
                })
            })
            .collect();
        serde_json::json!({
            "params": self.params, "free": self.free, "measured": measured,
            "source": self.source,
        })
        .to_string()
    }

    pub fn from_json(text: &str) -> Result<FitJob, String> {
        #[derive(serde::Deserialize)]
        struct Wire {
            params: Params,
            free: Vec<String>,
            measured: Vec<WireMeasurement>,
            source: String,
        }
        #[derive(serde::Deserialize)]
        struct WireMeasurement {
            gait: String,
            step: usize,
            x_mm: f64,
            y_mm: f64,
        }
        let w: Wire = serde_json::from_str(text).map_err(|e| format!("a fit job: {e}"))?;
        let measured = w
            .measured
            .into_iter()
            .map(|m| {
                let gait = crate::model::robot::Gait::from_name(&m.gait)
                    .ok_or_else(|| format!("a fit job: unknown gait {:?}", m.gait))?;
                Ok(Measurement {
                    gait,
                    step: m.step,
                    x_mm: m.x_mm,
                    y_mm: m.y_mm,
                })
            })
            .collect::<Result<_, String>>()?;
        Ok(FitJob {
            params: w.params,
            free: w.free,
            measured,
            source: w.source,
        })
    }

    /// [`FitJob::run`]'s outcome as JSON: `{"params": …, "summary": …}` or `{"error": …}`.
    pub fn outcome_json(outcome: &Result<(Params, String), String>) -> String {
        match outcome {
            Ok((params, summary)) => serde_json::json!({ "params": params, "summary": summary }),
            Err(e) => serde_json::json!({ "error": e }),
        }
        .to_string()
    }

    pub fn outcome_from_json(text: &str) -> Result<(Params, String), String> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("the fit's answer: {e}"))?;
        if let Some(e) = v.get("error") {
            return Err(e.as_str().unwrap_or("the fit failed").to_string());
        }
        let params: Params = serde_json::from_value(v["params"].clone())
            .map_err(|e| format!("the fit's answer: {e}"))?;
        params
            .validate()
            .map_err(|e| format!("the fit's answer: {e}"))?;
        let summary = v["summary"].as_str().unwrap_or_default().to_string();
        Ok((params, summary))
    }
}

#[cfg(not(target_arch = "wasm32"))]
/// Progress of a fit on its thread, and the flag that cancels it.
#[derive(Default)]
struct FitProgress {
    done: AtomicUsize,
    total: AtomicUsize,
    cancel: AtomicBool,
}

/// The bytes of a file to write, made where the writing happens.
pub type Content = Box<dyn FnOnce() -> Result<Vec<u8>, String> + Send>;

/// What the app needs from the machine.
pub trait Platform {
    /// Starts reading the text file at `path` (an [`Event::Read`] follows).
    fn read(&mut self, path: PathBuf);
    /// Starts writing what `content` makes (e.g. a figure drawn as PNG, which takes a while)
    /// to `path` atomically, off the UI thread (an [`Event::Wrote`] follows).
    fn write(&mut self, path: PathBuf, content: Content);
    /// Where this platform rasterises SVG itself (a browser), writes the image the SVG
    /// document `svg` makes, at `size` pixels, to `path` as a PNG and returns `None` (an
    /// [`Event::Wrote`] follows). Elsewhere (the desktop draws PNG figures with plotters) it
    /// hands `path` and `svg` back unused.
    fn write_svg_as_png(
        &mut self,
        path: PathBuf,
        svg: Content,
        size: (u32, u32),
    ) -> Option<(PathBuf, Content)> {
        let _ = size;
        Some((path, svg))
    }
    /// Opens a file dialog (an [`Event::Chosen`] follows); false if one is open already.
    fn dialog(&mut self, kind: DialogKind, current: &str) -> bool;
    /// Whether a dialog is open.
    fn dialog_open(&self) -> bool;
    /// Starts a recording (an [`Event::Recorded`] follows), or says why it cannot start.
    fn record(&mut self, spec: RecordSpec) -> Result<(), String>;
    /// The recording in progress: frames done, frames in all, the target.
    fn recording(&self) -> Option<(usize, usize, PathBuf)>;
    fn cancel_recording(&mut self);
    /// What recordings this platform cannot make, said under the recording form (none
    /// natively).
    fn record_note(&self) -> Option<&'static str> {
        None
    }
    /// Starts a fit (an [`Event::Fitted`] follows), or says why it cannot start.
    fn fit(&mut self, job: FitJob) -> Result<(), String>;
    /// The fit in progress: model evaluations done, and the most it will make.
    fn fitting(&self) -> Option<(usize, usize)>;
    fn cancel_fit(&mut self);
    /// What finished since the last call.
    fn poll(&mut self) -> Vec<Event>;
    /// The local date and time as `YYYY-MM-DD HH:MM:SS`, and as `YYYYMMDD-HHMMSS` for file
    /// names.
    fn local_time(&self) -> (String, String);
}

/// Maximum size of a design file read from the window, bytes (as on the command line).
pub const MAX_READ_BYTES: u64 = crate::io::MAX_INPUT_BYTES;

#[cfg(not(target_arch = "wasm32"))]
/// The desktop: threads for file I/O and dialogs, `record::animation` for recordings.
pub struct Native {
    tx: Sender<Event>,
    rx: Receiver<Event>,
    /// Asks the window for a frame (from other threads).
    wake: Arc<dyn Fn() + Send + Sync>,
    dialog: bool,
    recording: Option<Recording>,
    fitting: Option<Arc<FitProgress>>,
}

#[cfg(not(target_arch = "wasm32"))]
impl Native {
    pub fn new(wake: Arc<dyn Fn() + Send + Sync>) -> Native {
        let (tx, rx) = channel();
        Native {
            tx,
            rx,
            wake,
            dialog: false,
            recording: None,
            fitting: None,
        }
    }

    /// Runs `job` on a thread of its own and sends its event.
    fn spawn(&self, job: impl FnOnce() -> Event + Send + 'static) {
        let (tx, wake) = (self.tx.clone(), Arc::clone(&self.wake));
        let started = std::thread::Builder::new()
            .name("peri-io".into())
            .spawn(move || {
                let _ = tx.send(job());
                wake();
            });
        if let Err(e) = started {
            // No thread: say so as the job's own failure.
            let _ = self
                .tx
                .send(Event::Recorded(Err(format!("cannot start a thread: {e}"))));
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
impl Platform for Native {
    fn read(&mut self, path: PathBuf) {
        self.spawn(move || {
            let result = crate::io::read_text(&path).map_err(|e| e.to_string());
            Event::Read { path, result }
        });
    }

    fn write(&mut self, path: PathBuf, content: Content) {
        self.spawn(move || {
            let result = content().and_then(|bytes| {
                crate::io::write_atomic(&path, &bytes).map_err(|e| e.to_string())
            });
            Event::Wrote { path, result }
        });
    }

    fn dialog(&mut self, kind: DialogKind, current: &str) -> bool {
        if self.dialog {
            return false;
        }
        self.dialog = true;
        let current = PathBuf::from(current.trim());
        self.spawn(move || {
            // The `rfd` crate: the XDG desktop portal. Where no portal answers, it returns
            // nothing and the path field stays the way to name a file.
            let mut d = rfd::FileDialog::new()
                .set_title(match kind {
                    DialogKind::Open => "Open Peri parameters",
                    DialogKind::Save => "Save Peri parameters",
                })
                .add_filter("Peri parameters (TOML)", &["toml"]);
            if let Some(dir) = current.parent().filter(|d| d.is_dir()) {
                d = d.set_directory(dir);
            }
            if let Some(name) = current.file_name() {
                d = d.set_file_name(name.to_string_lossy());
            }
            let path = match kind {
                DialogKind::Open => d.pick_file(),
                DialogKind::Save => d.save_file(),
            };
            Event::Chosen { kind, path }
        });
        true
    }

    fn dialog_open(&self) -> bool {
        self.dialog
    }

    fn record(&mut self, spec: RecordSpec) -> Result<(), String> {
        if self.recording.is_some() {
            return Err("a recording is in progress".into());
        }
        self.recording = Some(Recording::start(spec, Arc::clone(&self.wake))?);
        Ok(())
    }

    fn recording(&self) -> Option<(usize, usize, PathBuf)> {
        self.recording.as_ref().map(|r| {
            let (done, total) = r.progress();
            (done, total, r.out.clone())
        })
    }

    fn cancel_recording(&mut self) {
        if let Some(r) = &self.recording {
            r.cancel();
        }
    }

    fn fit(&mut self, job: FitJob) -> Result<(), String> {
        if self.fitting.is_some() {
            return Err("a fit is in progress".into());
        }
        let progress = Arc::new(FitProgress::default());
        let (p, wake) = (Arc::clone(&progress), Arc::clone(&self.wake));
        self.spawn(move || {
            let result = job.run(&mut |done, total| {
                p.done.store(done, Ordering::Relaxed);
                p.total.store(total, Ordering::Relaxed);
                if done % 16 == 0 {
                    wake();
                }
                !p.cancel.load(Ordering::Relaxed)
            });
            Event::Fitted {
                source: job.source,
                measured: job.measured,
                result,
            }
        });
        self.fitting = Some(progress);
        Ok(())
    }

    fn fitting(&self) -> Option<(usize, usize)> {
        self.fitting.as_ref().map(|p| {
            (
                p.done.load(Ordering::Relaxed),
                p.total.load(Ordering::Relaxed),
            )
        })
    }

    fn cancel_fit(&mut self) {
        if let Some(p) = &self.fitting {
            p.cancel.store(true, Ordering::Relaxed);
        }
    }

    fn poll(&mut self) -> Vec<Event> {
        let mut out = Vec::new();
        if let Some(r) = &mut self.recording
            && let Some(outcome) = r.finished()
        {
            self.recording = None;
            out.push(Event::Recorded(outcome));
        }
        while let Ok(e) = self.rx.try_recv() {
            if matches!(e, Event::Chosen { .. }) {
                self.dialog = false;
            }
            if matches!(e, Event::Fitted { .. }) {
                self.fitting = None;
            }
            out.push(e);
        }
        out
    }

    fn local_time(&self) -> (String, String) {
        crate::io::local_time_now()
    }
}
