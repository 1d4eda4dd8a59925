//! The browser's side of [`Platform`]: files come from a file picker and leave as downloads,
//! and there are no threads. A recording is a GIF made in memory a frame at a time by the
//! page ([`crate::record::stepped`], driven through [`Recordings`]) and downloaded; MP4
//! (ffmpeg) and PNG sequences stay on the desktop.
//!
//! What the browser refuses comes back as a JavaScript value, shown as its text: the glue
//! functions here (`pick`, `download`, `rasterise`) carry it as a `String`, which becomes a
//! [`PlatformError::Browser`] where it reaches the app.

use crate::app::platform::{
    Content, DialogKind, Event, FitJob, FitJobError, FittedDesign, Platform, PlatformError,
    Progress, RecordingProgress,
};
use crate::model::fit::FitError;
use crate::model::validate::Measurement;
use crate::record::animation::RecordSpec;
use crate::sim::{Inputs, Model, Sim};
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::Arc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// What the page's callbacks hand back to the frame loop.
#[derive(Default)]
struct Shared {
    events: Vec<Event>,
    /// The text of each file picked so far, by name: the path field names them.
    files: HashMap<PathBuf, String>,
    /// A recording asked for and not started yet; the one under way (frames done, in all,
    /// the file); whether it is to be cancelled.
    record_request: Option<RecordSpec>,
    recording: Option<RecordingProgress>,
    cancel: bool,
    /// The fit under way in its worker: the worker, its progress (evaluations done, the most
    /// it will make), and what the outcome is reported with.
    fit: Option<FitRun>,
}

struct FitRun {
    worker: web_sys::Worker,
    progress: Progress,
    source: String,
    measured: Vec<Measurement>,
}

impl Shared {
    /// The fit ended (or was stopped): its worker is terminated and `result` reported.
    fn fit_ended(&mut self, result: Result<FittedDesign, FitJobError>) {
        if let Some(run) = self.fit.take() {
            run.worker.terminate();
            self.events.push(Event::Fitted {
                source: run.source,
                measured: run.measured,
                result: result.map_err(PlatformError::Fit),
            });
        }
    }
}

/// What a file picker is for: a design to open, or a file the app asked to read.
enum Pick {
    Open,
    Read(PathBuf),
}

/// The page's end of the recordings: it takes the requests, reports progress and the outcome.
#[derive(Clone)]
pub struct Recordings {
    shared: Rc<RefCell<Shared>>,
    wake: Arc<dyn Fn() + Send + Sync>,
}

impl Recordings {
    /// The recording asked for, if one is (it is then under way, at 0 frames).
    pub fn take_request(&self) -> Option<RecordSpec> {
        let mut s = self.shared.borrow_mut();
        let spec = s.record_request.take()?;
        s.recording = Some(RecordingProgress {
            frames: Progress::default(),
            out: spec.out.clone(),
        });
        s.cancel = false;
        Some(spec)
    }

    /// Whether the user cancelled the recording under way.
    pub fn cancelled(&self) -> bool {
        self.shared.borrow().cancel
    }

    pub fn progress(&self, done: usize, total: usize) {
        if let Some(r) = &mut self.shared.borrow_mut().recording {
            r.frames = Progress { done, total };
        }
    }

    /// The recording ended: what the status line says.
    pub fn finish(&self, result: Result<String, PlatformError>) {
        let mut s = self.shared.borrow_mut();
        s.recording = None;
        s.cancel = false;
        s.events.push(Event::Recorded(result));
        drop(s);
        (self.wake)();
    }
}

/// The browser platform.
pub struct Web {
    shared: Rc<RefCell<Shared>>,
    /// Asks for a frame (when a picked file has been read).
    wake: Arc<dyn Fn() + Send + Sync>,
    dialog: bool,
}

impl Web {
    pub fn new(wake: Arc<dyn Fn() + Send + Sync>) -> Web {
        Web {
            shared: Rc::default(),
            wake,
            dialog: false,
        }
    }

    /// The page's handle on the recordings this platform is asked for.
    pub fn recordings(&self) -> Recordings {
        Recordings {
            shared: Rc::clone(&self.shared),
            wake: Arc::clone(&self.wake),
        }
    }

    fn push(&self, e: Event) {
        self.shared.borrow_mut().events.push(e);
        (self.wake)();
    }

    /// Shows the browser's file picker; the chosen file is read, then announced (as the
    /// design chosen with Open…, or as the text of the file the app asked for).
    fn pick(&self, purpose: Pick) -> Result<(), String> {
        let purpose = Rc::new(purpose);
        let document = web_sys::window()
            .and_then(|w| w.document())
            .ok_or("no document")?;
        let input: web_sys::HtmlInputElement = document
            .create_element("input")
            .map_err(js_err)?
            .dyn_into()
            .map_err(|_| "not an input element")?;
        input.set_type("file");
        input.set_accept(match *purpose {
            Pick::Open => ".toml,text/plain",
            Pick::Read(_) => ".csv,.toml,text/plain",
        });
        let chosen = {
            let (shared, wake, input2, purpose) = (
                Rc::clone(&self.shared),
                Arc::clone(&self.wake),
                input.clone(),
                Rc::clone(&purpose),
            );
            Closure::<dyn FnMut()>::new(move || {
                let file = input2.files().and_then(|f| f.get(0));
                let (shared, wake, purpose) =
                    (Rc::clone(&shared), Arc::clone(&wake), Rc::clone(&purpose));
                wasm_bindgen_futures::spawn_local(async move {
                    let event = match (file, &*purpose) {
                        (None, _) => nothing_picked(&purpose),
                        (Some(file), _) => {
                            let picked = PathBuf::from(file.name());
                            let text = wasm_bindgen_futures::JsFuture::from(file.text())
                                .await
                                .map(|t| t.as_string().unwrap_or_default())
                                .map_err(js_err);
                            if let Ok(text) = &text {
                                shared
                                    .borrow_mut()
                                    .files
                                    .insert(picked.clone(), text.clone());
                            }
                            match (&*purpose, text) {
                                (Pick::Open, Ok(_)) => Event::Chosen {
                                    kind: DialogKind::Open,
                                    chosen: Ok(Some(picked)),
                                },
                                (Pick::Open, Err(e)) => Event::Read {
                                    path: picked,
                                    result: Err(PlatformError::Browser(e)),
                                },
                                // The text under the name asked for (the field keeps it).
                                (Pick::Read(path), result) => Event::Read {
                                    path: path.clone(),
                                    result: result.map_err(PlatformError::Browser),
                                },
                            }
                        }
                    };
                    shared.borrow_mut().events.push(event);
                    wake();
                });
            })
        };
        let cancelled = {
            let (shared, wake) = (Rc::clone(&self.shared), Arc::clone(&self.wake));
            Closure::<dyn FnMut()>::new(move || {
                shared.borrow_mut().events.push(nothing_picked(&purpose));
                wake();
            })
        };
        input
            .add_event_listener_with_callback("change", chosen.as_ref().unchecked_ref())
            .map_err(js_err)?;
        input
            .add_event_listener_with_callback("cancel", cancelled.as_ref().unchecked_ref())
            .map_err(js_err)?;
        // The input lives as long as the page holds it; its listeners with it.
        chosen.forget();
        cancelled.forget();
        input.click();
        Ok(())
    }
}

/// What the app hears when the picker was closed without a file.
fn nothing_picked(purpose: &Pick) -> Event {
    match purpose {
        Pick::Open => Event::Chosen {
            kind: DialogKind::Open,
            chosen: Ok(None),
        },
        Pick::Read(path) => Event::Read {
            path: path.clone(),
            result: Err(PlatformError::NothingPicked),
        },
    }
}

/// A JavaScript error as text.
fn js_err(e: JsValue) -> String {
    e.as_string().unwrap_or_else(|| format!("{e:?}"))
}

/// Offers `bytes` to the user as a download named `name`.
pub fn download(name: &str, bytes: &[u8]) -> Result<(), String> {
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
    let blob = web_sys::Blob::new_with_u8_array_sequence(&parts).map_err(js_err)?;
    download_blob(name, &blob)
}

/// Draws the SVG document `svg` at `w` × `h` pixels with the browser (an image on a canvas;
/// plotters cannot draw text on wasm32) and downloads it as the PNG `name`; `done` hears how
/// it went (later: the image loads and the PNG is encoded asynchronously).
fn rasterise(
    svg: &[u8],
    (w, h): (u32, u32),
    name: &str,
    done: impl FnOnce(Result<(), String>) + 'static,
) -> Result<(), String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(svg));
    let options = web_sys::BlobPropertyBag::new();
    options.set_type("image/svg+xml");
    let blob =
        web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options).map_err(js_err)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(js_err)?;
    let image = web_sys::HtmlImageElement::new().map_err(js_err)?;
    let canvas: web_sys::HtmlCanvasElement = document
        .create_element("canvas")
        .map_err(js_err)?
        .dyn_into()
        .map_err(|_| "not a canvas")?;
    canvas.set_width(w);
    canvas.set_height(h);
    let done = Rc::new(RefCell::new(Some(done)));
    let finish = {
        let (done, url) = (Rc::clone(&done), url.clone());
        move |result: Result<(), String>| {
            let _ = web_sys::Url::revoke_object_url(&url);
            if let Some(done) = done.borrow_mut().take() {
                done(result);
            }
        }
    };
    let finish = Rc::new(finish);
    let loaded = {
        let (image2, finish, name) = (image.clone(), Rc::clone(&finish), name.to_string());
        Closure::once_into_js(move || {
            let drawn = (|| -> Result<(), String> {
                let ctx: web_sys::CanvasRenderingContext2d = canvas
                    .get_context("2d")
                    .map_err(js_err)?
                    .ok_or("no 2D canvas")?
                    .dyn_into()
                    .map_err(|_| "not a 2D context")?;
                ctx.draw_image_with_html_image_element(&image2, 0.0, 0.0)
                    .map_err(js_err)?;
                let finish = Rc::clone(&finish);
                let encoded = Closure::once_into_js(move |png: Option<web_sys::Blob>| {
                    let result = png
                        .ok_or_else(|| "the browser could not encode the PNG".to_string())
                        .and_then(|png| download_blob(&name, &png));
                    finish(result);
                });
                canvas
                    .to_blob_with_type(encoded.unchecked_ref(), "image/png")
                    .map_err(js_err)
            })();
            if let Err(e) = drawn {
                finish(Err(e));
            }
        })
    };
    let failed = {
        let finish = Rc::clone(&finish);
        Closure::once_into_js(move || finish(Err("the browser could not draw the SVG".into())))
    };
    image.set_onload(Some(loaded.unchecked_ref()));
    image.set_onerror(Some(failed.unchecked_ref()));
    image.set_src(&url);
    Ok(())
}

/// Offers `blob` to the user as a download named `name`.
fn download_blob(name: &str, blob: &web_sys::Blob) -> Result<(), String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let url = web_sys::Url::create_object_url_with_blob(blob).map_err(js_err)?;
    let a: web_sys::HtmlAnchorElement = document
        .create_element("a")
        .map_err(js_err)?
        .dyn_into()
        .map_err(|_| "not an anchor element")?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    web_sys::Url::revoke_object_url(&url).map_err(js_err)?;
    Ok(())
}

/// The last part of a path, as a download's name.
fn file_name(path: &std::path::Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "peri.txt".into())
}

impl Platform for Web {
    fn read(&mut self, path: PathBuf) {
        // A page reads only the files the user hands it: one picked before under this name,
        // else the picker asks for it now.
        let text = self.shared.borrow().files.get(&path).cloned();
        if let Some(text) = text {
            self.push(Event::Read {
                path,
                result: Ok(text),
            });
        } else if let Err(e) = self.pick(Pick::Read(path.clone())) {
            self.push(Event::Read {
                path,
                result: Err(PlatformError::Browser(e)),
            });
        }
    }

    fn write(&mut self, path: PathBuf, content: Content) {
        // No thread to make the bytes on: they are made now, in this frame.
        let result = content()
            .map_err(PlatformError::from)
            .and_then(|bytes| download(&file_name(&path), &bytes).map_err(PlatformError::Browser));
        self.push(Event::Wrote { path, result });
    }

    fn write_svg_as_png(
        &mut self,
        path: PathBuf,
        svg: Content,
        (w, h): (u32, u32),
    ) -> Option<(PathBuf, Content)> {
        let (name, asked) = (file_name(&path), path.clone());
        let result = svg().map_err(PlatformError::from).and_then(|bytes| {
            let (shared, wake) = (Rc::clone(&self.shared), Arc::clone(&self.wake));
            rasterise(&bytes, (w, h), &name, move |result| {
                shared.borrow_mut().events.push(Event::Wrote {
                    path,
                    result: result.map_err(PlatformError::Browser),
                });
                wake();
            })
            .map_err(PlatformError::Browser)
        });
        if let Err(e) = result {
            self.push(Event::Wrote {
                path: asked,
                result: Err(e),
            });
        }
        None
    }

    fn dialog(&mut self, kind: DialogKind, current: &str) -> bool {
        if self.dialog {
            return false;
        }
        match kind {
            DialogKind::Open => match self.pick(Pick::Open) {
                Ok(()) => self.dialog = true,
                Err(e) => self.push(Event::Chosen {
                    kind,
                    chosen: Err(PlatformError::Browser(e)),
                }),
            },
            // A download is the browser's save dialog: the name is the file's.
            DialogKind::Save => {
                let name = PathBuf::from(current.trim());
                let name = if name.as_os_str().is_empty() {
                    PathBuf::from("peri.toml")
                } else {
                    PathBuf::from(file_name(&name))
                };
                self.push(Event::Chosen {
                    kind,
                    chosen: Ok(Some(name)),
                });
            }
        }
        true
    }

    fn dialog_open(&self) -> bool {
        self.dialog
    }

    fn record(&mut self, spec: RecordSpec) -> Result<(), PlatformError> {
        let mut s = self.shared.borrow_mut();
        if s.recording.is_some() || s.record_request.is_some() {
            return Err(PlatformError::Busy {
                what: "a recording",
            });
        }
        spec.check_download()
            .map_err(PlatformError::RecordRefused)?;
        s.record_request = Some(spec);
        drop(s);
        (self.wake)();
        Ok(())
    }

    fn recording(&self) -> Option<RecordingProgress> {
        let s = self.shared.borrow();
        s.recording.clone().or_else(|| {
            s.record_request.as_ref().map(|r| RecordingProgress {
                frames: Progress::default(),
                out: r.out.clone(),
            })
        })
    }

    fn cancel_recording(&mut self) {
        self.shared.borrow_mut().cancel = true;
    }

    fn record_note(&self) -> Option<&'static str> {
        Some(
            "here a recording is a GIF download; MP4 (ffmpeg) and PNG frames are made by the desktop app",
        )
    }

    fn fit(&mut self, job: FitJob) -> Result<(), PlatformError> {
        // Seconds of model evaluations in one call of the fit's solver, which cannot be cut
        // into slices: it runs in a worker (another instance of this module, no shared
        // memory, so no cross-origin isolation is needed), which the page can stop.
        if self.shared.borrow().fit.is_some() {
            return Err(PlatformError::Busy { what: "a fit" });
        }
        let options = web_sys::WorkerOptions::new();
        options.set_type(web_sys::WorkerType::Module);
        let worker = web_sys::Worker::new_with_options("fit-worker.js", &options)
            .map_err(|e| PlatformError::Browser(js_err(e)))?;
        let on_message = {
            let (shared, wake) = (Rc::clone(&self.shared), Arc::clone(&self.wake));
            Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |e: web_sys::MessageEvent| {
                let data = e.data();
                let field = |k: &str| js_sys::Reflect::get(&data, &k.into()).ok();
                let mut s = shared.borrow_mut();
                if let Some(p) = field("progress").filter(|v| v.is_object()) {
                    let p = js_sys::Array::from(&p);
                    let n = |i| p.get(i).as_f64().unwrap_or(0.0) as usize;
                    if let Some(run) = &mut s.fit {
                        run.progress = Progress {
                            done: n(0),
                            total: n(1),
                        };
                    }
                } else {
                    let answer = field("answer")
                        .and_then(|a| a.as_string())
                        .unwrap_or_default();
                    s.fit_ended(FitJob::outcome_from_json(&answer));
                }
                drop(s);
                wake();
            })
        };
        let on_error = {
            let (shared, wake) = (Rc::clone(&self.shared), Arc::clone(&self.wake));
            Closure::<dyn FnMut(web_sys::ErrorEvent)>::new(move |e: web_sys::ErrorEvent| {
                shared
                    .borrow_mut()
                    .fit_ended(Err(FitJobError::Worker(e.message())));
                wake();
            })
        };
        // The page's garbage collector owns the handlers from here on.
        worker.set_onmessage(Some(on_message.into_js_value().unchecked_ref()));
        worker.set_onerror(Some(on_error.into_js_value().unchecked_ref()));
        worker
            .post_message(&JsValue::from_str(&job.to_json()))
            .map_err(|e| PlatformError::Browser(js_err(e)))?;
        self.shared.borrow_mut().fit = Some(FitRun {
            worker,
            progress: Progress::default(),
            source: job.source,
            measured: job.measured,
        });
        Ok(())
    }

    fn fitting(&self) -> Option<Progress> {
        self.shared.borrow().fit.as_ref().map(|f| f.progress)
    }

    fn cancel_fit(&mut self) {
        self.shared
            .borrow_mut()
            .fit_ended(Err(FitJobError::Fit(FitError::Cancelled)));
        (self.wake)();
    }

    fn poll(&mut self) -> Vec<Event> {
        let events = std::mem::take(&mut self.shared.borrow_mut().events);
        if events.iter().any(|e| matches!(e, Event::Chosen { .. })) {
            self.dialog = false;
        }
        events
    }

    fn local_time(&self) -> crate::io::LocalTime {
        crate::io::local_time_now()
    }

    fn simulation(&self, inputs: Inputs, model: Model) -> Sim {
        let wake = Arc::clone(&self.wake);
        Sim::polled_with(inputs, move || wake(), model)
    }
}
