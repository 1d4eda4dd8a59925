//! The edge of the app: what the UI asks of the machine it runs on — reading and writing files,
//! file dialogs, recordings, fits, the simulation, the local time — behind one trait, so the panels and the command
//! handler run unchanged where there are no threads or no file system (a browser). Everything
//! that can block runs off the UI thread; answers come back as [`Event`]s, polled each frame.

use crate::io::ReadError;
use crate::model::fit::{FitError, LANDSCAPE_CELLS, Landscape};
use crate::model::params::Params;
use crate::model::validate::Measurement;
use crate::record::animation::{RecordError, RecordSpec};
use crate::sim::{Inputs, Model, Sim};
use std::io;
use std::path::PathBuf;

/// Which file dialog.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogKind {
    Open,
    Save,
}

/// Why something the platform was asked to do did not happen. The messages are what the
/// status bar says after "cannot open FILE: ", "cannot save FILE: ", "cannot record: " and
/// the like.
#[derive(Debug, thiserror::Error)]
pub enum PlatformError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error(transparent)]
    Write(io::Error),
    /// What was to be written could not be made.
    #[error(transparent)]
    Content(#[from] super::command::ContentError),
    /// No thread could be started for the job (`what`: "a thread", "the recording").
    #[error("cannot start {what}: {source}")]
    Thread {
        what: &'static str,
        source: io::Error,
    },
    /// One is under way already (`what`: "a recording", "a fit").
    #[error("{what} is in progress")]
    Busy { what: &'static str },
    /// A fit ended without a design.
    #[error(transparent)]
    Fit(#[from] FitJobError),
    /// A recording refused before it started, its fields named as the form names them.
    #[error("{}", super::recorder::refusal(.0))]
    RecordRefused(RecordError),
    /// A recording failed or was cancelled (no file is left).
    #[error("{}", super::recorder::failure(.0))]
    Recording(RecordError),
    #[error("the recording thread failed")]
    RecorderPanicked,
    /// A browser refused, in its own words (a JavaScript error has no type to keep).
    #[error("{0}")]
    Browser(String),
    /// The file picker was closed without a file.
    #[error("no file was picked")]
    NothingPicked,
}

/// How far a job has got: steps done, and steps in all (0 until that is known).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Progress {
    pub done: usize,
    pub total: usize,
}

impl Progress {
    /// The share done, 0 to 1 (0 while the total is unknown).
    pub fn fraction(self) -> f32 {
        if self.total > 0 {
            self.done as f32 / self.total as f32
        } else {
            0.0
        }
    }
}

/// The recording under way: frames done and in all, and the file it makes.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingProgress {
    pub frames: Progress,
    pub out: PathBuf,
}

/// Something the platform finished.
#[derive(Debug)]
pub enum Event {
    /// A file was read (its text) or could not be (why).
    Read {
        path: PathBuf,
        result: Result<String, PlatformError>,
    },
    /// A file was written, or why not.
    Wrote {
        path: PathBuf,
        result: Result<(), PlatformError>,
    },
    /// A dialog was answered: the chosen path or none, or why no dialog could be shown.
    Chosen {
        kind: DialogKind,
        chosen: Result<Option<PathBuf>, PlatformError>,
    },
    /// A recording ended: what the status bar says of the file made, or why there is none.
    Recorded(Result<String, PlatformError>),
    /// A fit ended: the fitted design, or why there is none.
    Fitted {
        source: String,
        measured: Vec<Measurement>,
        result: Result<FittedDesign, PlatformError>,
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
    /// The measurements' noise, mm, where stated (else estimated from them, as `peri fit`
    /// without `--noise-mm`).
    pub noise_mm: Option<f64>,
}

/// What a fit gave: the fitted design, a one-line summary of it, whether it explained the
/// measurements, and the objective's landscape over its two leading free parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedDesign {
    pub params: Params,
    pub summary: String,
    pub explained: bool,
    /// Boxed: it is large, and travels in an [`Event`].
    pub landscape: Option<Box<Landscape>>,
}

/// Why a fit job gave no design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitJobError {
    #[error(transparent)]
    Fit(#[from] FitError),
    /// A job or an answer that does not read as one (`what`: "a fit job", "the fit's
    /// answer").
    #[error("{what}: {why}")]
    Wire { what: &'static str, why: String },
    /// Why a fit run by another instance of this program failed: its message is all that
    /// comes back as JSON.
    #[error("{0}")]
    Remote(String),
    /// The browser's worker running the fit failed, in the browser's words.
    #[error("the fit's worker failed: {0}")]
    Worker(String),
}

impl FitJob {
    /// Runs the fit, then its landscape (on any thread): `progress(done, total)` as in
    /// [`crate::model::fit::fit`], over both.
    pub fn run(
        &self,
        progress: &mut dyn FnMut(usize, usize) -> bool,
    ) -> Result<FittedDesign, FitJobError> {
        let names: Vec<&str> = self.free.iter().map(String::as_str).collect();
        let free = crate::model::fit::free_parameters(&names)?;
        let cells = if free.len() >= 2 {
            LANDSCAPE_CELLS * LANDSCAPE_CELLS
        } else {
            0
        };
        let mut fit_total = 0;
        let options = crate::model::fit::FitOptions {
            noise_mm: self.noise_mm,
        };
        let r = crate::model::fit::fit_with(
            &self.params,
            &free,
            &self.measured,
            options,
            &mut |d, t| {
                fit_total = t;
                progress(d, t + cells)
            },
        )?;
        let done = r.evaluations;
        let total = fit_total.max(done) + cells;
        let landscape =
            crate::model::fit::landscape(&r, &self.measured, LANDSCAPE_CELLS, &mut |d, _| {
                progress(done + d, total)
            })?;
        Ok(FittedDesign {
            params: r.params.clone(),
            summary: r.summary(),
            explained: r.verdict.explained,
            landscape: landscape.map(Box::new),
        })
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
            "source": self.source, "noise_mm": self.noise_mm,
        })
        .to_string()
    }

    pub fn from_json(text: &str) -> Result<FitJob, FitJobError> {
        let wire = |why: String| FitJobError::Wire {
            what: "a fit job",
            why,
        };
        #[derive(serde::Deserialize)]
        struct Wire {
            params: Params,
            free: Vec<String>,
            measured: Vec<WireMeasurement>,
            source: String,
            #[serde(default)]
            noise_mm: Option<f64>,
        }
        #[derive(serde::Deserialize)]
        struct WireMeasurement {
            gait: String,
            step: usize,
            x_mm: f64,
            y_mm: f64,
        }
        let w: Wire = serde_json::from_str(text).map_err(|e| wire(e.to_string()))?;
        let measured = w
            .measured
            .into_iter()
            .map(|m| {
                let gait = crate::model::robot::Gait::from_name(&m.gait)
                    .ok_or_else(|| wire(format!("unknown gait {:?}", m.gait)))?;
                Ok(Measurement {
                    gait,
                    step: m.step,
                    x_mm: m.x_mm,
                    y_mm: m.y_mm,
                })
            })
            .collect::<Result<_, FitJobError>>()?;
        Ok(FitJob {
            params: w.params,
            free: w.free,
            measured,
            source: w.source,
            noise_mm: w.noise_mm,
        })
    }

    /// [`FitJob::run`]'s outcome as JSON: `{"params": …, "summary": …, "explained": …,
    /// "landscape": …}` or `{"error": …}`.
    pub fn outcome_json(outcome: &Result<FittedDesign, FitJobError>) -> String {
        match outcome {
            Ok(f) => serde_json::json!({
                "params": f.params, "summary": f.summary, "explained": f.explained,
                "landscape": f.landscape,
            }),
            Err(e) => serde_json::json!({ "error": e.to_string() }),
        }
        .to_string()
    }

    /// The outcome [`FitJob::outcome_json`] wrote; a failure comes back as its message.
    pub fn outcome_from_json(text: &str) -> Result<FittedDesign, FitJobError> {
        let answer = |e: &dyn std::fmt::Display| FitJobError::Wire {
            what: "the fit's answer",
            why: e.to_string(),
        };
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| answer(&e))?;
        if let Some(e) = v.get("error") {
            return Err(FitJobError::Remote(
                e.as_str().unwrap_or("the fit failed").to_string(),
            ));
        }
        let params: Params = serde_json::from_value(v["params"].clone()).map_err(|e| answer(&e))?;
        params.validate().map_err(|e| answer(&e))?;
        let summary = v["summary"].as_str().unwrap_or_default().to_string();
        let explained = v["explained"].as_bool().unwrap_or(true);
        let landscape: Option<Landscape> =
            serde_json::from_value(v["landscape"].clone()).map_err(|e| answer(&e))?;
        Ok(FittedDesign {
            params,
            summary,
            explained,
            landscape: landscape.map(Box::new),
        })
    }
}

/// The bytes of a file to write, made where the writing happens.
pub type Content = Box<dyn FnOnce() -> Result<Vec<u8>, super::command::ContentError> + Send>;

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
    fn record(&mut self, spec: RecordSpec) -> Result<(), PlatformError>;
    /// The recording in progress.
    fn recording(&self) -> Option<RecordingProgress>;
    fn cancel_recording(&mut self);
    /// What recordings this platform cannot make, said under the recording form (none
    /// natively).
    fn record_note(&self) -> Option<&'static str> {
        None
    }
    /// Starts a fit (an [`Event::Fitted`] follows), or says why it cannot start.
    fn fit(&mut self, job: FitJob) -> Result<(), PlatformError>;
    /// The fit in progress: model evaluations done, and the most it will make.
    fn fitting(&self) -> Option<Progress>;
    fn cancel_fit(&mut self);
    /// What finished since the last call.
    fn poll(&mut self) -> Vec<Event>;
    /// The local date and time (a saved design's header, a screenshot's name).
    fn local_time(&self) -> crate::io::LocalTime;
    /// Starts the simulation of `inputs`, its snapshots computed by `model`, the way this
    /// platform runs work: natively on a thread of its own that wakes the UI when it
    /// publishes; in a browser, which has no threads, on the page's thread between frames
    /// ([`crate::app::Studio::pump`]).
    fn simulation(&self, inputs: Inputs, model: Model) -> Sim;
}

/// Maximum size of a design file read from the window, bytes (as on the command line).
pub const MAX_READ_BYTES: u64 = crate::io::MAX_INPUT_BYTES;
