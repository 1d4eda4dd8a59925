//! The window's state and its egui UI: controls on the left, readouts on the right, the 3D view
//! in the middle, a status bar, and the F1 / F3 overlays. Everything here runs without a GPU
//! (the 3D view shows whatever texture the window hands it), so it is tested with
//! `egui_kittest`.

use super::controls;
use super::diag::Diagnostics;
use super::playback::{Playback, Showing};
use super::readouts;
use super::recorder::{RecordForm, Recording};
use super::view::{self, ViewOptions};
use crate::model::params::Params;
use crate::model::robot::Gait;
use crate::scene::SceneData;
use crate::scene::camera::{Camera, CameraPreset};
use crate::sim::{Inputs, Sim, SimError, Snapshot};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Something only the window can do (it owns the GPU and the event loop).
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Save the 3D view at its current size as a PNG.
    Screenshot(PathBuf),
    /// Close the window.
    Quit,
}

/// Every shortcut, as listed in the F1 overlay.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause the crawl"),
    ("← / →", "step back / forward"),
    ("Home", "rewind"),
    ("R", "reset the view"),
    ("F1", "this help"),
    ("F3", "diagnostics: frame time, model time, latency"),
    ("Ctrl+P", "screenshot of the 3D view (PNG)"),
    ("Ctrl+S", "save the parameters (TOML)"),
    ("Ctrl+O", "open parameters (TOML)"),
    ("Ctrl+L", "reload the parameter file"),
    ("Ctrl+Q / Esc", "close"),
    ("left drag", "orbit"),
    ("right drag / Shift+drag", "pan"),
    ("wheel", "zoom"),
    ("double-click", "frame the robot"),
];

/// The UI state of Peri Studio.
pub struct Studio {
    pub sim: Sim,
    /// The parameters the controls show (always valid: refused values are not taken).
    pub params: Params,
    /// Servo angles φL, φR of the sliders, degrees.
    pub phi_deg: [f64; 2],
    /// Move both servo sliders together.
    pub lock_servos: bool,
    pub gait: Gait,
    pub cycles: usize,
    /// Values typed into a control that were refused, and why (key: `section.key`, `phi_l`,
    /// `phi_r`, `cycles`).
    pub refused: BTreeMap<String, (f64, String)>,
    pub view: ViewOptions,
    pub camera: Camera,
    pub camera_preset: CameraPreset,
    /// Frame the robot on the next frame (after a preset change, R, double-click).
    pub reframe: bool,
    pub playback: Playback,
    /// Parameter file for open / save / reload.
    pub file_path: String,
    /// The last message for the status bar, and whether it is an error.
    pub status: Option<(String, bool)>,
    pub show_help: bool,
    pub show_diag: bool,
    /// The side panels are shown (each can be collapsed from the view's toolbar).
    pub show_controls: bool,
    pub show_readouts: bool,
    /// The graphics adapter, for the status bar and F1.
    pub adapter: String,
    /// The window draws the 3D view itself, under the UI (otherwise the UI shows a
    /// placeholder there); where it goes (points) and its size (physical pixels).
    pub window_draws_view: bool,
    pub scene_rect: Option<egui::Rect>,
    pub scene_px: Option<(u32, u32)>,
    /// The scene of the current frame, rebuilt in place.
    pub scene: SceneData,
    pub diag: Diagnostics,
    /// Actions for the window to carry out after this frame.
    pub actions: Vec<Action>,
    /// The recording form and the recording in progress, if any.
    pub record_form: RecordForm,
    pub recording: Option<Recording>,
    /// A native file dialog open on its own thread, if any.
    pub dialog: Option<controls::Dialog>,
    /// Asks the window for a frame (from other threads).
    pub wake: Arc<dyn Fn() + Send + Sync>,
    /// Newest snapshot seen (to notice new ones).
    pub shown_version: u64,
    /// Panics of the simulation thread already reported.
    panics_seen: usize,
}

impl Studio {
    /// A studio on `params`, with its simulation thread; `wake` asks the window for a frame.
    pub fn new(params: Params, wake: impl Fn() + Send + Sync + 'static) -> Studio {
        let inputs = Inputs {
            params: params.clone(),
            ..Inputs::default()
        };
        let (gait, cycles) = (inputs.gait, inputs.cycles);
        let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(wake);
        let w = Arc::clone(&wake);
        let sim = Sim::spawn(inputs, move || w());
        Studio {
            sim,
            params,
            phi_deg: [0.0, 0.0],
            lock_servos: false,
            gait,
            cycles,
            refused: BTreeMap::new(),
            view: ViewOptions::default(),
            camera: Camera::framing(CameraPreset::Iso, &crate::scene::Bounds::EMPTY, 1.6),
            camera_preset: CameraPreset::Iso,
            reframe: true,
            playback: Playback::default(),
            file_path: "peri-design.toml".into(),
            status: None,
            show_help: false,
            show_diag: false,
            show_controls: true,
            show_readouts: true,
            adapter: String::new(),
            window_draws_view: false,
            scene_rect: None,
            scene_px: None,
            scene: SceneData::default(),
            diag: Diagnostics::default(),
            actions: Vec::new(),
            record_form: RecordForm::default(),
            recording: None,
            dialog: None,
            wake,
            shown_version: 0,
            panics_seen: 0,
        }
    }

    /// The newest snapshot.
    pub fn snapshot(&self) -> Option<Arc<Snapshot>> {
        self.sim.latest()
    }

    /// Sends the controls' state to the simulation thread.
    pub fn request(&mut self) {
        let inputs = Inputs {
            params: self.params.clone(),
            phi_l_deg: self.phi_deg[0],
            phi_r_deg: self.phi_deg[1],
            gait: self.gait,
            cycles: self.cycles,
        };
        self.sim.request(|i| *i = inputs);
    }

    /// The model's error for the newest request, if any.
    pub fn sim_error(&self) -> Option<SimError> {
        self.sim
            .error()
            .filter(|e| e.version >= self.sim.requested_version())
    }

    /// Sets a status-bar message.
    pub fn say(&mut self, message: impl Into<String>, error: bool) {
        self.status = Some((message.into(), error));
    }

    /// The whole UI, once per frame.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let now = Instant::now();
        // egui's frame interval while frames follow each other (so a pause in repainting does
        // not make playback jump).
        let wall_s = ui.input(|i| i.stable_dt as f64).min(0.1);
        let snapshot = self.snapshot();
        if let Some(s) = &snapshot
            && s.version != self.shown_version
        {
            self.shown_version = s.version;
            self.diag.snapshot_shown(s);
        }
        let panics = self.sim.panics();
        if panics.len() > self.panics_seen {
            self.panics_seen = panics.len();
            let last = panics.last().cloned().unwrap_or_default();
            self.say(
                format!(
                    "the simulation failed ({last}); it was restarted with the last good \
                     parameters"
                ),
                true,
            );
        }
        if let Some(r) = &mut self.recording
            && let Some(outcome) = r.finished()
        {
            self.recording = None;
            match outcome {
                Ok(m) => self.say(m, false),
                Err(m) => self.say(m, true),
            }
        }
        controls::poll_dialog(self);
        let duration = snapshot.as_ref().map_or(0.0, |s| view::crawl_duration_s(s));
        self.keys(ui, duration);
        if self.playback.tick(wall_s, duration) {
            ui.ctx().request_repaint();
        }
        if self.playback.playing {
            ui.ctx().request_repaint();
        }

        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::left("controls")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| controls::ui(self, ui, duration));
            });
        egui::Panel::right("readouts")
            .resizable(true)
            .default_size(330.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .show(ui, |ui| readouts::ui(self, ui, snapshot.as_deref()));
            });
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| view::ui(self, ui, snapshot.as_deref()));

        if self.show_help {
            self.help(ui.ctx());
        }
        if self.show_diag {
            self.diag.ui(ui.ctx());
        }
        self.diag.frame_done(now);
    }

    fn keys(&mut self, ui: &mut egui::Ui, duration: f64) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let cmd = |k| KeyboardShortcut::new(Modifiers::COMMAND, k);
        let (save, open, reload, shot, quit) = ui.input_mut(|i| {
            (
                i.consume_shortcut(&cmd(Key::S)),
                i.consume_shortcut(&cmd(Key::O)),
                i.consume_shortcut(&cmd(Key::L)),
                i.consume_shortcut(&cmd(Key::P)),
                i.consume_shortcut(&cmd(Key::Q)),
            )
        });
        // Plain keys act only when no text field has the keyboard.
        let typing = ui.ctx().egui_wants_keyboard_input();
        let pressed = |k| !typing && ui.input(|i| i.key_pressed(k) && i.modifiers.is_none());
        if save {
            controls::save(self);
        }
        if open || reload {
            controls::open(self);
        }
        if shot {
            self.actions.push(Action::Screenshot(screenshot_path()));
        }
        if quit || ui.input(|i| i.key_pressed(Key::Escape)) && !typing {
            self.actions.push(Action::Quit);
        }
        if pressed(Key::Space) {
            self.playback.toggle(duration);
        }
        if pressed(Key::ArrowRight) {
            self.playback.step(true, duration);
        }
        if pressed(Key::ArrowLeft) {
            self.playback.step(false, duration);
        }
        if pressed(Key::Home) {
            self.playback.rewind();
        }
        if pressed(Key::R) {
            self.reframe = true;
        }
        if ui.input(|i| i.key_pressed(Key::F1)) {
            self.show_help = !self.show_help;
        }
        if ui.input(|i| i.key_pressed(Key::F3)) {
            self.show_diag = !self.show_diag;
        }
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let t = match self.playback.showing {
                Showing::Pose => format!(
                    "pose φL = {:.1}°, φR = {:.1}°",
                    self.phi_deg[0], self.phi_deg[1]
                ),
                Showing::Crawl => format!(
                    "crawl t = {:.3} s ({}×{})",
                    self.playback.t_s,
                    self.playback.speed,
                    if self.playback.playing {
                        ""
                    } else {
                        ", paused"
                    }
                ),
            };
            ui.label(t);
            ui.separator();
            match &self.status {
                Some((m, true)) => {
                    ui.colored_label(ui.visuals().error_fg_color, m);
                }
                Some((m, false)) => {
                    ui.label(m);
                }
                None => {
                    ui.label("F1: help");
                }
            }
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                ui.label(format!("adapter: {}", self.adapter));
            });
        });
    }

    fn help(&mut self, ctx: &egui::Context) {
        let mut open = true;
        egui::Window::new("Peri Studio — help (F1)")
            .open(&mut open)
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                    for (k, what) in SHORTCUTS {
                        ui.monospace(*k);
                        ui.label(*what);
                        ui.end_row();
                    }
                });
                ui.separator();
                ui.label(format!("graphics adapter: {}", self.adapter));
                ui.label(
                    "Drag the servo sliders to see both servos driven from rest; play a gait \
                     to watch the crawl. Cells: blue folded, orange driven, green handed over.",
                );
            });
        self.show_help &= open;
    }
}

/// A fresh file name for a screenshot in the working directory.
fn screenshot_path() -> PathBuf {
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis());
    PathBuf::from(format!("peri-screenshot-{stamp}.png"))
}
