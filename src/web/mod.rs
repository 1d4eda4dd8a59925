//! Peri Studio in a browser: the same [`Studio`] (panels, plots, the wgpu 3D view) on a
//! `<canvas id="peri">`, started by `web/index.html` through [`start`].
//!
//! The shell is eframe's web runner, not winit's web backend with egui-winit as natively.
//! eframe's runner is made for egui in a page: it follows the canvas's size and the device
//! pixel ratio, gives text fields the browser's IME and clipboard through its hidden text
//! agent (egui-winit on the web has known problems with both), schedules frames with
//! `requestAnimationFrame` only when egui asks for one, and picks WebGPU where the browser
//! offers an adapter, else WebGL2 (egui-wgpu's detection). eframe 0.37 matches our egui 0.37
//! and is a dependency only of the wasm32 build, so the desktop window is unchanged.
//!
//! The model has no thread here: each frame runs its pending work first, for at most
//! [`PUMP_BUDGET`] ([`Studio::pump`]), then lays out the UI, then draws the 3D view into a
//! texture on eframe's device that the UI shows under itself where the layout left room.
//! While work remains (a map, a sweep), timer tasks of the same budget run it between frames
//! too ([`pump_between_frames`]): the page's thread is mostly idle while the browser's GPU
//! process draws a frame, and input is still handled between two tasks.
//!
//! On a software rasteriser (SwiftShader, where a browser has no GPU) the frame rate is set by
//! the pixels the browser's GPU process shades, not by this page's thread: while the scene
//! moves, the 3D view is drawn at half its size without multisampling (a quarter of the
//! pixels) and shown stretched; once it has been still for
//! [`SETTLE`](crate::app::host::SETTLE) it is drawn again at full size with multisampling. There, eframe's painter (patched, `vendor/eframe`) also
//! draws each frame again only where it changed, over the last frame, which it keeps.

mod platform;

pub use platform::{Recordings, Web, download};

use crate::app::Studio;
use crate::app::command::WindowRequest;
use crate::app::host::{HostOptions, Picture, ViewHost};
use crate::app::platform::PlatformError;
use crate::app::state::Status;
use crate::model::params::Params;
use crate::record::animation::RecordError;
use crate::record::stepped::SteppedGif;
use crate::render::{GpuContext, Headless};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// The model's share of a frame: with the UI's own work (a few ms) a frame stays under 50 ms
/// unless one stage (a snapshot, a figure pass) takes longer by itself.
pub const PUMP_BUDGET: Duration = Duration::from_millis(25);

/// Listens for the address bar's fragment changing without a reload (`location.hash = …`, a
/// link within the page, Back and Forward): `hashchange` and `popstate` put the new fragment
/// in `into` and wake the page. The listeners live as long as the page.
fn follow_navigation(into: &Rc<RefCell<Option<String>>>, ctx: &egui::Context) {
    let Some(window) = web_sys::window() else {
        return;
    };
    for event in ["hashchange", "popstate"] {
        let (into, ctx) = (Rc::clone(into), ctx.clone());
        let listener = Closure::<dyn FnMut()>::new(move || {
            let hash = web_sys::window()
                .and_then(|w| w.location().hash().ok())
                .unwrap_or_default();
            *into.borrow_mut() = Some(hash);
            ctx.request_repaint();
        });
        let _ = window.add_event_listener_with_callback(event, listener.as_ref().unchecked_ref());
        listener.forget();
    }
}

/// The page's entry point (wasm-bindgen calls it when the module is loaded).
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        web_sys::console::error_1(&format!("Peri Studio: {info}").into());
        show_message(&format!("Peri Studio stopped: {info}"));
    }));
    if web_sys::window().is_none() {
        // A worker (`web/fit-worker.js`): it only runs fits, through `peri_fit`.
        return;
    }
    wasm_bindgen_futures::spawn_local(async {
        if let Err(e) = run().await {
            show_message(&format!("Peri Studio cannot start in this browser: {e}"));
        }
    });
}

/// Starts the app on the page's canvas. Why it cannot (here or in `WebApp::new`) is only ever
/// shown in the page's message, made of the browser's and eframe's errors as text: it stays
/// text.
async fn run() -> Result<(), String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let canvas: web_sys::HtmlCanvasElement = document
        .get_element_by_id("peri")
        .ok_or("the page has no <canvas id=\"peri\">")?
        .dyn_into()
        .map_err(|_| "#peri is not a canvas")?;
    let options = eframe::WebOptions {
        // The UI has flat colours; the native window does not dither either.
        dithering: false,
        ..Default::default()
    };
    eframe::WebRunner::new()
        .start(
            canvas,
            options,
            Box::new(|cc| Ok(Box::new(WebApp::new(cc)?) as Box<dyn eframe::App>)),
        )
        .await
        .map_err(|e| e.as_string().unwrap_or_else(|| format!("{e:?}")))?;
    hide_message();
    Ok(())
}

/// The fit worker's work (`web/fit-worker.js`): runs the job (JSON, `FitJob::to_json`),
/// calling `progress(done, total)` after each model evaluation, and returns the outcome as
/// JSON (`FitJob::outcome_json`). The page stops it by terminating the worker.
#[wasm_bindgen]
pub fn peri_fit(job: &str, progress: &js_sys::Function) -> String {
    use crate::app::platform::FitJob;
    let outcome = FitJob::from_json(job).and_then(|job| {
        job.run(&mut |done, total| {
            let _ = progress.call2(
                &JsValue::NULL,
                &(done as f64).into(),
                &(total as f64).into(),
            );
            true
        })
    });
    FitJob::outcome_json(&outcome)
}

/// Shows `text` in the page's `#message` element (plain HTML, readable without WebGL).
pub fn show_message(text: &str) {
    if let Some(el) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id("message"))
    {
        el.set_text_content(Some(text));
        let _ = el.set_attribute("style", "display:block");
    }
}

fn hide_message() {
    if let Some(el) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id("message"))
    {
        let _ = el.set_attribute("style", "display:none");
    }
}

/// The strip under the 3D view's toolbar.
const TOOLBAR_FILL: egui::Color32 = egui::Color32::from_gray(16);

/// The 3D view's scale while the scene moves on a software rasteriser (shown stretched).
const MOVING_SCALE: f32 = 0.5;

/// The address bar follows the design at most this often (Chrome throttles a page that
/// replaces its history entry on every frame, and each replacement costs a few ms).
const ADDRESS_EVERY: Duration = Duration::from_millis(400);

/// The texture egui knows a picture of the view by, and the size it was registered at (it is
/// registered again when the target is resized).
#[derive(Default)]
struct Textures {
    still: Option<(egui::TextureId, (u32, u32))>,
    moving: Option<(egui::TextureId, (u32, u32))>,
}

impl Textures {
    /// The texture id for egui of the picture `host` shows, registering it (again) if its
    /// target was resized.
    fn id(&mut self, host: &mut ViewHost, rs: &egui_wgpu::RenderState) -> egui::TextureId {
        let slot = match host.picture() {
            Picture::Still => &mut self.still,
            Picture::Moving => &mut self.moving,
        };
        let target = host.shown_mut();
        let size = target.size();
        let mut renderer = rs.renderer.write();
        // egui's textures hold sRGB bytes in plain RGBA8 and are shown as they are: the
        // target's gamma view, never its sRGB view (which decodes to linear: too dark).
        let view = target.gamma_view();
        let id = match *slot {
            Some((id, z)) if z == size => id,
            Some((id, _)) => {
                renderer.update_egui_texture_from_wgpu_texture(
                    &rs.device,
                    view,
                    wgpu::FilterMode::Linear,
                    id,
                );
                id
            }
            None => renderer.register_native_texture(&rs.device, view, wgpu::FilterMode::Linear),
        };
        *slot = Some((id, size));
        id
    }
}

/// The studio with its 3D view on eframe's device.
struct WebApp {
    studio: Studio,
    render_state: egui_wgpu::RenderState,
    /// The 3D view, on eframe's device.
    host: ViewHost,
    textures: Textures,
    /// The fragment last written into the address bar (or left there: a refused link's, kept
    /// as the user wrote it until the design changes), and when.
    fragment: String,
    fragment_at: Option<web_time::Instant>,
    /// A fragment the address bar changed to by itself (`location.hash = …`, Back, Forward),
    /// set by the page's `hashchange` and `popstate` listeners, opened on the next frame.
    navigated: Rc<RefCell<Option<String>>>,
    /// Frames drawn, and the longest and the slow ones (over [`SLOW_FRAME`]) of the page's
    /// thread (for the page's `peri_state()`).
    frames: u64,
    longest_frame: Duration,
    slow_frames: u64,
    /// Whether a timer task runs the model's work between frames.
    pumping: Arc<AtomicBool>,
    /// The recordings the studio asks for, and the one being made.
    recordings: Recordings,
    recording: Option<Box<SteppedGif>>,
}

impl WebApp {
    fn new(cc: &eframe::CreationContext<'_>) -> Result<WebApp, String> {
        let rs = cc
            .wgpu_render_state
            .clone()
            .ok_or("no WebGPU or WebGL2 device")?;
        let ctx = GpuContext {
            adapter: rs.adapter.clone(),
            device: rs.device.clone(),
            queue: rs.queue.clone(),
            info: rs.adapter.get_info(),
        };
        let adapter = ctx.describe();
        let view3d = Headless::with_context(ctx, 64, 64).map_err(|e| e.to_string())?;
        let egui_ctx = cc.egui_ctx.clone();
        let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(move || egui_ctx.request_repaint());
        let platform = Box::new(Web::new(Arc::clone(&wake)));
        let recordings = platform.recordings();
        let mut studio = Studio::new(Params::defaults(), platform);
        studio.adapter = adapter;
        // A design link: the page's address says which design to show; "Copy link" gives
        // this page's address with the design's fragment.
        let location = web_sys::window().map(|w| w.location());
        let href = location
            .as_ref()
            .and_then(|l| l.href().ok())
            .unwrap_or_default();
        studio.link_base = href.split('#').next().unwrap_or_default().to_string();
        let hash = location.and_then(|l| l.hash().ok()).unwrap_or_default();
        let navigated = Rc::new(RefCell::new(None));
        follow_navigation(&navigated, &cc.egui_ctx);
        let mut app = WebApp {
            studio,
            render_state: rs,
            host: ViewHost::new(
                view3d,
                HostOptions {
                    moving_scale: MOVING_SCALE,
                    gamma_view: true,
                    moving_on_cpu: true,
                },
            ),
            textures: Textures::default(),
            fragment: String::new(),
            fragment_at: None,
            navigated,
            frames: 0,
            longest_frame: Duration::ZERO,
            slow_frames: 0,
            pumping: Arc::default(),
            recordings,
            recording: None,
        };
        app.open_fragment(&hash);
        Ok(app)
    }

    /// Opens the design a fragment of the address bar names (an empty one: the defaults). A
    /// refused link shows the defaults and says why, and its text stays in the address bar as
    /// the user wrote it until the design changes.
    fn open_fragment(&mut self, hash: &str) {
        let fragment = hash.trim_start_matches('#');
        let refused = if fragment.is_empty() {
            self.studio.open_defaults();
            false
        } else {
            !self.studio.open_link(fragment)
        };
        self.fragment = if refused {
            // What the page would write now: equal, so nothing is written until it changes.
            let link = self.studio.link();
            link.split_once('#').map_or("", |(_, f)| f).to_string()
        } else {
            fragment.to_string()
        };
    }

    /// Keeps the address bar's fragment on the design, replacing the history entry rather
    /// than adding one per edit (Back leaves the page, not the last slider move), at most once
    /// per [`ADDRESS_EVERY`] (the last edit of a drag is written when that time is up).
    fn follow_address(&mut self, ctx: &egui::Context) {
        let navigated = self.navigated.borrow_mut().take();
        if let Some(hash) = navigated
            && hash.trim_start_matches('#') != self.fragment
        {
            self.open_fragment(&hash);
            return;
        }
        let link = self.studio.link();
        let fragment = link.split_once('#').map_or("", |(_, f)| f);
        if fragment == self.fragment {
            return;
        }
        let now = web_time::Instant::now();
        if let Some(wait) = self
            .fragment_at
            .and_then(|at| (at + ADDRESS_EVERY).checked_duration_since(now))
        {
            ctx.request_repaint_after(wait);
            return;
        }
        self.fragment_at = Some(now);
        if let Some(history) = web_sys::window().and_then(|w| w.history().ok()) {
            let url = format!("#{fragment}");
            let _ = history.replace_state_with_url(&JsValue::NULL, "", Some(&url));
        }
        self.fragment = fragment.to_string();
    }

    /// What the page's `peri_state()` returns (tests and the console): frames drawn (with the
    /// longest and the slow ones), the servo angles, the heading of the pose the newest
    /// snapshot shows, the design's link, the status line, the refused keys and the figure
    /// shown (with the progress of a pass under way).
    fn publish_state(&self) {
        let snap = self.studio.snapshot();
        let refused: serde_json::Map<String, serde_json::Value> = self
            .studio
            .design
            .refusals()
            .map(|(k, r)| (k.to_string(), r.why.clone().into()))
            .collect();
        let state = serde_json::json!({
            "frames": self.frames,
            "phi_deg": self.studio.design.phi_deg,
            "snapshot_phi_deg": snap.as_ref().map(|s| [s.inputs.phi_l_deg, s.inputs.phi_r_deg]),
            "heading_deg": snap.as_ref().map(|s| s.pose.dynamic.heading_rad.to_degrees()),
            "link": self.studio.link(),
            "status": self.studio.status().map(|s| s.text.clone()),
            "refused": refused,
            "adapter": self.studio.adapter,
            "view_rect": self.studio.view_area().map(|a| {
                [a.rect.min.x, a.rect.min.y, a.rect.max.x, a.rect.max.y]
            }),
            "longest_frame_ms": self.longest_frame.as_secs_f64() * 1e3,
            "slow_frames": self.slow_frames,
            "figure": self.studio.figure_state(),
            "drive": self.studio.drive_state(),
        });
        if let Some(w) = web_sys::window() {
            let _ = js_sys::Reflect::set(&w, &"peri_state_json".into(), &state.to_string().into());
        }
    }

    /// Draws the 3D view at the size the layout left for it, under the UI (into the shape
    /// reserved at `slot`).
    fn view(&mut self, ctx: &egui::Context, slot: egui::layers::ShapeIdx) {
        let now = web_time::Instant::now();
        let frame = self.host.frame(&mut self.studio, now);
        if frame.again {
            ctx.request_repaint();
        }
        // Wake to draw the still view, asked again every frame until then: eframe forgets a
        // delayed repaint when it runs a frame for another reason first (a resize, a click).
        if let Some(at) = frame.wake_at {
            ctx.request_repaint_after(at.saturating_duration_since(now));
        }
        let Some(rect) = frame.rect else {
            return;
        };
        let id = self.textures.id(&mut self.host, &self.render_state);
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        // The toolbar above the view on the dark strip it had when the page was cleared dark
        // (the page is now cleared to the panels' colour, see `unfilled_panels`).
        let strip = egui::Rect::from_min_max(
            egui::pos2(rect.left(), ctx.content_rect().top()),
            egui::pos2(rect.right(), rect.top()),
        );
        ctx.layer_painter(egui::LayerId::background()).set(
            slot,
            egui::Shape::Vec(vec![
                egui::Shape::rect_filled(strip, 0.0, TOOLBAR_FILL),
                egui::Shape::image(id, rect, uv, egui::Color32::WHITE),
            ]),
        );
    }

    /// Makes the recording asked for, a little each frame: the GIF is downloaded when its
    /// last frame is in (each frame waits for its read-back from the GPU).
    fn record(&mut self, ctx: &egui::Context) {
        if let Some(spec) = self.recordings.take_request() {
            let host = &self.host;
            match SteppedGif::new(spec, |w, h| host.sibling(w, h)) {
                Ok(r) => self.recording = Some(Box::new(r)),
                Err(e) => self.recordings.finish(Err(PlatformError::RecordRefused(e))),
            }
        }
        let Some(r) = &mut self.recording else {
            return;
        };
        if self.recordings.cancelled() {
            self.recording = None;
            self.recordings.finish(crate::app::recorder::outcome(
                Err(RecordError::Cancelled),
                "",
            ));
            return;
        }
        match r.step(RECORD_BUDGET) {
            Ok(None) => {
                let (done, total) = r.progress();
                self.recordings.progress(done, total);
                ctx.request_repaint();
            }
            Ok(Some((bytes, summary))) => {
                let name = summary
                    .out
                    .file_name()
                    .map_or("peri-crawl.gif".into(), |n| {
                        n.to_string_lossy().into_owned()
                    });
                let result = download(&name, &bytes)
                    .map_err(|e| {
                        PlatformError::Recording(RecordError::Failure(format!(
                            "cannot download {name}: {e}"
                        )))
                    })
                    .and_then(|()| {
                        crate::app::recorder::outcome(Ok(summary), "recorded and downloaded")
                    });
                self.recording = None;
                self.recordings.finish(result);
            }
            Err(e) => {
                self.recording = None;
                self.recordings
                    .finish(crate::app::recorder::outcome(Err(e), ""));
            }
        }
    }

    fn requests(&mut self, ctx: &egui::Context) {
        for request in self.studio.take_window_requests() {
            match request {
                WindowRequest::Quit => self
                    .studio
                    .say(Status::info("a browser tab is closed by the browser")),
                // The page cannot wait for the GPU: the view is drawn and its pixels are
                // picked up on a later frame (and downloaded by the platform's `write`).
                WindowRequest::Screenshot(path) => {
                    self.host.screenshot(&mut self.studio, path);
                    // The next frames pick up its pixels.
                    ctx.request_repaint();
                }
            }
        }
    }
}

impl eframe::App for WebApp {
    /// The panels' own colour: they are not filled in the page (see [`unfilled_panels`]).
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        let theme = if visuals.dark_mode {
            egui::Visuals::dark()
        } else {
            egui::Visuals::light()
        };
        theme.panel_fill.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let t0 = web_time::Instant::now();
        unfilled_panels(ui);
        if self.studio.pump(PUMP_BUDGET) {
            let between = self
                .studio
                .pumper()
                .is_some_and(|pumper| pump_between_frames(pumper, Arc::clone(&self.pumping)));
            if !between {
                ui.ctx().request_repaint();
            }
        }
        let t1 = web_time::Instant::now();
        // The 3D view goes under everything the UI draws: its place is taken first.
        let slot = ui
            .ctx()
            .layer_painter(egui::LayerId::background())
            .add(egui::Shape::Noop);
        self.studio.ui(ui);
        let t2 = web_time::Instant::now();
        let ctx = ui.ctx().clone();
        self.view(&ctx, slot);
        self.requests(&ctx);
        self.record(&ctx);
        self.follow_address(&ctx);
        self.frames += 1;
        self.publish_state();
        let t3 = web_time::Instant::now();
        self.longest_frame = self.longest_frame.max(t3 - t0);
        // A frame over the 50 ms the page may stall is named in the console, with its parts
        // (the model's stage, the UI, the 3D view), so that a slow stage can be found.
        if t3 - t0 > SLOW_FRAME {
            self.slow_frames += 1;
            let ms = |d: Duration| d.as_secs_f64() * 1e3;
            web_sys::console::warn_1(
                &format!(
                    "Peri Studio: slow frame {:.0} ms (model {:.0}, UI {:.0}, 3D view {:.0})",
                    ms(t3 - t0),
                    ms(t1 - t0),
                    ms(t2 - t1),
                    ms(t3 - t2)
                )
                .into(),
            );
        }
    }
}

/// Has egui leave its panels unfilled; the page is cleared to their colour instead
/// ([`WebApp::clear_color`]), so the picture is the same. In software WebGL every fragment and
/// triangle costs the browser's GPU process CPU time; the side and bottom panels cover three
/// quarters of the page, and not filling them took dragging a slider from about 14.5 to 17.5
/// frames/s in headless Chromium on SwiftShader.
fn unfilled_panels(ui: &egui::Ui) {
    if ui.style().visuals.panel_fill != egui::Color32::TRANSPARENT {
        ui.ctx()
            .all_styles_mut(|s| s.visuals.panel_fill = egui::Color32::TRANSPARENT);
    }
}

/// Runs the model's work in timer tasks of [`PUMP_BUDGET`] until none is left (what they
/// publish asks for a frame), unless such a task is already on its way (`pumping`). Returns
/// whether one is (else the frames must go on with the work).
fn pump_between_frames(pumper: crate::sim::Pumper, pumping: Arc<AtomicBool>) -> bool {
    if pumping.swap(true, Ordering::SeqCst) {
        return true;
    }
    fn arm(pumper: crate::sim::Pumper, pumping: Arc<AtomicBool>) -> bool {
        let done = Arc::clone(&pumping);
        let task = Closure::once_into_js(move || {
            if pumper.pump(PUMP_BUDGET) {
                // If no task can be armed, the next frame's pump goes on (a publication
                // asked for one, and the progress bar asks every 100 ms).
                arm(pumper, pumping);
            } else {
                pumping.store(false, Ordering::SeqCst);
            }
        });
        let armed = web_sys::window().is_some_and(|w| {
            w.set_timeout_with_callback_and_timeout_and_arguments_0(task.unchecked_ref(), 0)
                .is_ok()
        });
        if !armed {
            done.store(false, Ordering::SeqCst);
        }
        armed
    }
    arm(pumper, pumping)
}

/// A recording's share of a frame (a frame's encoding is not cut short).
const RECORD_BUDGET: Duration = Duration::from_millis(15);

/// The longest a frame may keep the page's thread.
const SLOW_FRAME: Duration = Duration::from_millis(50);
