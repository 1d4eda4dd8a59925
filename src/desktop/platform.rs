//! The desktop's platform: threads for file I/O, dialogs (the XDG desktop portal), fits and
//! recordings, and the simulation on a thread of its own. Each job reports back as an
//! [`Event`], polled by the studio each frame.

use crate::app::platform::{
    Content, DialogKind, Event, FitJob, Platform, PlatformError, Progress, RecordingProgress,
};
use crate::app::recorder::outcome;
use crate::record::animation::{RecordSpec, record};
use crate::sim::{Inputs, Model, Sim};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Progress of a fit on its thread, and the flag that cancels it.
#[derive(Default)]
struct FitProgress {
    done: AtomicUsize,
    total: AtomicUsize,
    cancel: AtomicBool,
}

/// The desktop: threads for file I/O and dialogs, `record::animation` for recordings.
pub struct Native {
    tx: Sender<Event>,
    rx: Receiver<Event>,
    /// Asks the window for a frame (from other threads).
    wake: Arc<dyn Fn() + Send + Sync>,
    dialog: bool,
    recording: Option<Recording>,
    fitting: Option<Arc<FitProgress>>,
    /// Files being written: closing waits for them, so that none is cut off half-written
    /// (its temporary left behind).
    writes: Vec<JoinHandle<()>>,
}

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
            writes: Vec::new(),
        }
    }

    /// Runs `job` on a thread of its own and sends its event; where no thread starts, sends
    /// the event `failed` makes of why: the failure of the job asked for.
    fn spawn(
        &self,
        job: impl FnOnce() -> Event + Send + 'static,
        failed: impl FnOnce(PlatformError) -> Event,
    ) -> Option<JoinHandle<()>> {
        let (tx, wake) = (self.tx.clone(), Arc::clone(&self.wake));
        let started = std::thread::Builder::new()
            .name("peri-io".into())
            .spawn(move || {
                let _ = tx.send(job());
                wake();
            });
        match started {
            Ok(thread) => Some(thread),
            Err(source) => {
                let _ = self.tx.send(failed(PlatformError::Thread {
                    what: "a thread",
                    source,
                }));
                (self.wake)();
                None
            }
        }
    }
}

impl Drop for Native {
    fn drop(&mut self) {
        // A write is bounded (a regular file: `io::write_atomic` refuses FIFOs and devices).
        for t in self.writes.drain(..) {
            let _ = t.join();
        }
    }
}

impl Platform for Native {
    fn read(&mut self, path: PathBuf) {
        let asked = path.clone();
        self.spawn(
            move || {
                let result = crate::io::read_text(&path).map_err(PlatformError::from);
                Event::Read { path, result }
            },
            |e| Event::Read {
                path: asked,
                result: Err(e),
            },
        );
    }

    fn write(&mut self, path: PathBuf, content: Content) {
        let asked = path.clone();
        self.writes.retain(|t| !t.is_finished());
        let thread = self.spawn(
            move || {
                let result = content().map_err(PlatformError::from).and_then(|bytes| {
                    crate::io::write_atomic(&path, &bytes).map_err(PlatformError::Write)
                });
                Event::Wrote { path, result }
            },
            |e| Event::Wrote {
                path: asked,
                result: Err(e),
            },
        );
        self.writes.extend(thread);
    }

    fn dialog(&mut self, kind: DialogKind, current: &str) -> bool {
        if self.dialog {
            return false;
        }
        self.dialog = true;
        let current = PathBuf::from(current.trim());
        self.spawn(
            move || {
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
                Event::Chosen {
                    kind,
                    chosen: Ok(path),
                }
            },
            move |e| Event::Chosen {
                kind,
                chosen: Err(e),
            },
        );
        true
    }

    fn dialog_open(&self) -> bool {
        self.dialog
    }

    fn record(&mut self, spec: RecordSpec) -> Result<(), PlatformError> {
        if self.recording.is_some() {
            return Err(PlatformError::Busy {
                what: "a recording",
            });
        }
        self.recording = Some(Recording::start(spec, Arc::clone(&self.wake))?);
        Ok(())
    }

    fn recording(&self) -> Option<RecordingProgress> {
        self.recording.as_ref().map(|r| RecordingProgress {
            frames: r.progress(),
            out: r.out.clone(),
        })
    }

    fn cancel_recording(&mut self) {
        if let Some(r) = &self.recording {
            r.cancel();
        }
    }

    fn fit(&mut self, job: FitJob) -> Result<(), PlatformError> {
        if self.fitting.is_some() {
            return Err(PlatformError::Busy { what: "a fit" });
        }
        let progress = Arc::new(FitProgress::default());
        let (p, wake) = (Arc::clone(&progress), Arc::clone(&self.wake));
        let (source, measured) = (job.source.clone(), job.measured.clone());
        // Set first: the event of a thread that did not start ends it in the next poll.
        self.fitting = Some(progress);
        self.spawn(
            move || {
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
                    result: result.map_err(PlatformError::Fit),
                }
            },
            |e| Event::Fitted {
                source,
                measured,
                result: Err(e),
            },
        );
        Ok(())
    }

    fn fitting(&self) -> Option<Progress> {
        self.fitting.as_ref().map(|p| Progress {
            done: p.done.load(Ordering::Relaxed),
            total: p.total.load(Ordering::Relaxed),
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

    fn local_time(&self) -> crate::io::LocalTime {
        crate::io::local_time_now()
    }

    fn simulation(&self, inputs: Inputs, model: Model) -> Sim {
        let wake = Arc::clone(&self.wake);
        Sim::spawn_with(inputs, move || wake(), model)
    }
}

/// A recording in progress, on a thread with its own headless device.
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
