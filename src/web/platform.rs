//! The browser's side of [`Platform`]: files come from a file picker and leave as downloads,
//! and there are no threads. A recording is a GIF made in memory a frame at a time by the
//! page ([`crate::record::stepped`], driven through [`Recordings`]) and downloaded; MP4
//! (ffmpeg) and PNG sequences stay on the desktop.

use crate::app::platform::{Content, DialogKind, Event, FitJob, Platform};
use crate::record::animation::RecordSpec;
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
    recording: Option<(usize, usize, PathBuf)>,
    cancel: bool,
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
        s.recording = Some((0, 0, spec.out.clone()));
        s.cancel = false;
        Some(spec)
    }

    /// Whether the user cancelled the recording under way.
    pub fn cancelled(&self) -> bool {
        self.shared.borrow().cancel
    }

    pub fn progress(&self, done: usize, total: usize) {
        if let Some(r) = &mut self.shared.borrow_mut().recording {
            (r.0, r.1) = (done, total);
        }
    }

    /// The recording ended: what the status line says.
    pub fn finish(&self, result: Result<String, String>) {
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

    /// Shows the browser's file picker; the chosen file is read, then announced.
    fn pick(&self) -> Result<(), String> {
        let document = web_sys::window()
            .and_then(|w| w.document())
            .ok_or("no document")?;
        let input: web_sys::HtmlInputElement = document
            .create_element("input")
            .map_err(js_err)?
            .dyn_into()
            .map_err(|_| "not an input element")?;
        input.set_type("file");
        input.set_accept(".toml,.csv,text/plain");
        let chosen = {
            let (shared, wake, input2) = (
                Rc::clone(&self.shared),
                Arc::clone(&self.wake),
                input.clone(),
            );
            Closure::<dyn FnMut()>::new(move || {
                let file = input2.files().and_then(|f| f.get(0));
                let (shared, wake) = (Rc::clone(&shared), Arc::clone(&wake));
                wasm_bindgen_futures::spawn_local(async move {
                    let event = match file {
                        None => Event::Chosen {
                            kind: DialogKind::Open,
                            path: None,
                        },
                        Some(file) => {
                            let path = PathBuf::from(file.name());
                            match wasm_bindgen_futures::JsFuture::from(file.text()).await {
                                Ok(text) => {
                                    let text = text.as_string().unwrap_or_default();
                                    shared.borrow_mut().files.insert(path.clone(), text);
                                    Event::Chosen {
                                        kind: DialogKind::Open,
                                        path: Some(path),
                                    }
                                }
                                Err(e) => Event::Read {
                                    path,
                                    result: Err(js_err(e)),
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
                shared.borrow_mut().events.push(Event::Chosen {
                    kind: DialogKind::Open,
                    path: None,
                });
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

/// A JavaScript error as text.
fn js_err(e: JsValue) -> String {
    e.as_string().unwrap_or_else(|| format!("{e:?}"))
}

/// Offers `bytes` to the user as a download named `name`.
pub fn download(name: &str, bytes: &[u8]) -> Result<(), String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
    let blob = web_sys::Blob::new_with_u8_array_sequence(&parts).map_err(js_err)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(js_err)?;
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
        let text = self.shared.borrow().files.get(&path).cloned();
        let result = text.ok_or_else(|| {
            "in the browser a file is read only once it is picked with Open…".to_string()
        });
        self.push(Event::Read { path, result });
    }

    fn write(&mut self, path: PathBuf, content: Content) {
        // No thread to make the bytes on: they are made now, in this frame.
        let result = content().and_then(|bytes| download(&file_name(&path), &bytes));
        self.push(Event::Wrote { path, result });
    }

    fn dialog(&mut self, kind: DialogKind, current: &str) -> bool {
        if self.dialog {
            return false;
        }
        match kind {
            DialogKind::Open => match self.pick() {
                Ok(()) => self.dialog = true,
                Err(e) => self.push(Event::Read {
                    path: PathBuf::from(current),
                    result: Err(e),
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
                    path: Some(name),
                });
            }
        }
        true
    }

    fn dialog_open(&self) -> bool {
        self.dialog
    }

    fn record(&mut self, spec: RecordSpec) -> Result<(), String> {
        let mut s = self.shared.borrow_mut();
        if s.recording.is_some() || s.record_request.is_some() {
            return Err("a recording is in progress".into());
        }
        spec.check_download()
            .map_err(crate::app::recorder::refusal)?;
        s.record_request = Some(spec);
        drop(s);
        (self.wake)();
        Ok(())
    }

    fn recording(&self) -> Option<(usize, usize, PathBuf)> {
        let s = self.shared.borrow();
        s.recording
            .clone()
            .or_else(|| s.record_request.as_ref().map(|r| (0, 0, r.out.clone())))
    }

    fn cancel_recording(&mut self) {
        self.shared.borrow_mut().cancel = true;
    }

    fn record_note(&self) -> Option<&'static str> {
        Some(
            "here a recording is a GIF download; MP4 (ffmpeg) and PNG frames are made by the desktop app",
        )
    }

    fn fit(&mut self, _job: FitJob) -> Result<(), String> {
        // A fit takes seconds of model evaluations: on the page's only thread it would freeze
        // the page until it is time-sliced like the simulation.
        Err("fitting runs on the desktop for now (`peri fit`)".into())
    }

    fn fitting(&self) -> Option<(usize, usize)> {
        None
    }

    fn cancel_fit(&mut self) {}

    fn poll(&mut self) -> Vec<Event> {
        let events = std::mem::take(&mut self.shared.borrow_mut().events);
        if events.iter().any(|e| matches!(e, Event::Chosen { .. })) {
            self.dialog = false;
        }
        events
    }

    fn local_time(&self) -> (String, String) {
        crate::app::platform::local_time_now()
    }
}
