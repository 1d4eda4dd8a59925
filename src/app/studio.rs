//! The window's UI: controls on the left, readouts on the right, the 3D view in the middle with
//! the plot panel below it, a status bar, and the F1 / F3 overlays. Each frame the panels read
//! the newest snapshot and edit their part of the state; side effects come back as
//! [`Command`]s, carried out after the layout. Everything here runs without a GPU (the view
//! host, [`super::host`], draws the 3D view under the UI where [`Studio::view_area`] says), so
//! it is tested with `egui_kittest`.

use super::command::{Command, WindowRequest};
use super::controls::{self, PanelContext};
use super::diag::Diagnostics;
use super::platform::Platform;
use super::playback::Showing;
use super::state::{Design, Forms, Jobs, Refused, Status, ViewState};
use super::{plots, readouts, view};
use crate::model::params::Params;
use crate::scene::SceneData;
use crate::sim::{FigureRequest, Inputs, Model, Sim, SimError, Snapshot};
use std::sync::Arc;
use web_time::Instant;

/// Every shortcut, as listed in the F1 overlay.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause the crawl"),
    (
        "← / →",
        "step back / forward (drive tab: a cycle left / right)",
    ),
    ("Up arrow", "drive tab: a straight cycle"),
    ("Backspace", "drive tab: take back the last cycle driven"),
    ("Delete", "drive tab: delete the obstacle selected"),
    ("Home", "rewind"),
    ("R", "reset the view"),
    ("F1", "this help"),
    ("F3", "diagnostics: frame time, model time, latency"),
    ("Ctrl+P", "screenshot of the 3D view (PNG)"),
    ("Ctrl+S", "save the parameters (TOML)"),
    ("Ctrl+O", "open parameters (TOML)"),
    ("Ctrl+L", "reload the parameter file"),
    (
        "Ctrl+Z",
        "undo the last design loaded (from a plot, a file or a reset)",
    ),
    ("Esc", "cancel typing, close an overlay"),
    ("Ctrl+Q", "close (asks to save unsaved changes)"),
    ("left drag", "orbit"),
    ("right drag / Shift+drag", "pan"),
    ("wheel", "zoom"),
    ("double-click", "frame the robot"),
];

/// Where the UI left room for the 3D view: the rectangle (points) and its size in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewArea {
    pub rect: egui::Rect,
    pub px: (u32, u32),
}

/// The state of Peri Studio.
pub struct Studio {
    pub(crate) sim: Sim,
    pub(crate) design: Design,
    pub(crate) view: ViewState,
    /// The forms of the controls panel.
    pub(crate) forms: Forms,
    pub(crate) jobs: Jobs,
    /// Files, dialogs, recordings, the local time.
    pub(crate) platform: Box<dyn Platform>,
    /// The last message for the status bar.
    status: Option<Status>,
    /// The graphics adapter, for the status bar and F1.
    pub(crate) adapter: String,
    /// The site address "Copy link" puts before a design's fragment.
    pub(crate) link_base: String,
    pub(crate) diag: Diagnostics,
    /// Requests for the window, taken after each frame.
    pub(super) window: Vec<WindowRequest>,
    /// Text for the clipboard, put there at the end of the frame (the clipboard is egui's:
    /// the desktop's or the browser's).
    pub(super) clipboard: Option<String>,
    /// The last screenshot's time stamp and how many were taken in that second.
    pub(super) last_shot: (String, u32),
    /// Screenshots being written: where, and their size in pixels.
    pub(super) shots_writing: Vec<(std::path::PathBuf, (u32, u32))>,
    /// Where the last layout left room for the 3D view.
    view_area: Option<ViewArea>,
    /// The scale bar's label and where it goes in the 3D view (points), from the last scene.
    scale_label: Option<(egui::Pos2, String)>,
    /// On a route, the caption of the frame shown (cycle, primitive, step), from the last
    /// scene.
    route_caption: Option<String>,
    /// What was last asked of the simulation thread.
    sent: Inputs,
    sent_figure: Option<FigureRequest>,
    sent_as_built: bool,
    sent_drive: Option<crate::sim::drive::DriveRequest>,
    /// Newest snapshot seen (to notice new ones).
    shown_version: u64,
    /// Panics of the simulation thread already reported.
    panics_seen: usize,
}

impl Studio {
    /// A studio on `params`, its simulation started by the platform.
    pub fn new(params: Params, platform: Box<dyn Platform>) -> Studio {
        Self::with_model(params, platform, crate::sim::model())
    }

    /// As [`Studio::new`], the simulation computing its snapshots with `model`.
    pub fn with_model(params: Params, platform: Box<dyn Platform>, model: Model) -> Studio {
        let design = Design::new(params);
        let sent = design.inputs();
        let sim = platform.simulation(sent.clone(), model);
        Studio {
            sim,
            design,
            view: ViewState::default(),
            forms: Forms::default(),
            jobs: Jobs::default(),
            platform,
            status: None,
            adapter: String::new(),
            link_base: crate::link::DEFAULT_BASE.to_string(),
            diag: Diagnostics::default(),
            window: Vec::new(),
            clipboard: None,
            last_shot: (String::new(), 0),
            shots_writing: Vec::new(),
            view_area: None,
            scale_label: None,
            route_caption: None,
            sent,
            sent_figure: None,
            sent_as_built: false,
            sent_drive: None,
            shown_version: 0,
            panics_seen: 0,
        }
    }

    /// Shows what a design link holds besides the parameters: its servo angles, gait and
    /// camera.
    pub fn show_link(&mut self, link: &crate::link::Link) {
        self.design.phi_deg = link.phi_deg;
        self.design.gait = link.gait;
        self.view.camera_preset = link.camera;
        self.view.reframe = true;
    }

    /// Opens a design link (the browser's address at start, say): its design, servo angles,
    /// gait and camera, undoable. A refused link loads the defaults and says why, under the
    /// control of the key it refused (and in the status bar).
    /// Whether the link was opened (else the defaults are shown).
    pub fn open_link(&mut self, text: &str) -> bool {
        match crate::link::parse(text) {
            Ok(link) => {
                self.design
                    .load(link.params.clone(), link.phi_deg, "the design link");
                self.show_link(&link);
                self.say(Status::info("opened the design link"));
                true
            }
            Err(e) => {
                let defaults = crate::link::Link::default();
                self.design
                    .load(defaults.params.clone(), defaults.phi_deg, "the defaults");
                self.show_link(&defaults);
                let typed = text
                    .split(['#', '&'])
                    .find(|part| part.split('=').next() == Some(e.key.as_str()))
                    .map_or(String::new(), |part| {
                        part.split_once('=').map_or("", |(_, v)| v).to_string()
                    });
                self.design.clear_refused();
                self.design
                    .refuse(e.key.clone(), Refused::new(typed, e.message.clone()));
                self.say(Status::error(format!("{e}; the defaults are shown")));
                false
            }
        }
    }

    /// Shows the one default design and view (an address without a design link), undoable.
    pub fn open_defaults(&mut self) {
        let defaults = crate::link::Link::default();
        if self.design.params != defaults.params || self.design.phi_deg != defaults.phi_deg {
            self.design
                .load(defaults.params.clone(), defaults.phi_deg, "the defaults");
        }
        self.design.clear_refused();
        self.show_link(&defaults);
    }

    /// The plot panel's figure as JSON (for a page's test hook): its tab's file name, whether
    /// a figure for it is shown and whether that is a coarse pass, and the designs evaluated
    /// by the pass under way (`[done, total]`, or null).
    pub fn figure_state(&self) -> serde_json::Value {
        let tab = self.view.plots.tab;
        let shown = self.sim.figure().filter(|f| f.id == tab);
        let progress = self
            .sim
            .figure_progress()
            .filter(|p| p.id == tab)
            .map(|p| [p.done, p.total]);
        serde_json::json!({
            "tab": tab.name(),
            "shown": shown.as_ref().is_some_and(|f| f.figure.is_ok()),
            "coarse": shown.as_ref().is_some_and(|f| f.coarse),
            "title": shown.as_ref().and_then(|f| f.figure.as_ref().ok()).map(|f| f.title.clone()),
            "progress": progress,
        })
    }

    /// The link to the design as it is now (parameters, servo angles, gait, camera).
    pub fn link(&self) -> String {
        let link = crate::link::Link {
            params: self.design.params.clone(),
            phi_deg: self.design.phi_deg,
            gait: self.design.gait,
            camera: self.view.camera_preset,
        };
        crate::link::url(&self.link_base, &link)
    }

    /// Runs the model's pending work on this thread for up to `budget` where the simulation
    /// has no thread of its own (a snapshot is not cut short; a map or sweep stops at the
    /// budget and goes on next time); returns whether work remains. With the thread
    /// (natively) it does nothing.
    pub fn pump(&self, budget: std::time::Duration) -> bool {
        self.sim.pump(budget)
    }

    /// Without a thread: a handle that runs the model's work between frames.
    pub fn pumper(&self) -> Option<crate::sim::Pumper> {
        self.sim.pumper()
    }

    /// The newest snapshot.
    pub fn snapshot(&self) -> Option<Arc<Snapshot>> {
        self.sim.latest()
    }

    /// The model's error for the newest request, if any.
    pub fn sim_error(&self) -> Option<SimError> {
        self.sim
            .error()
            .filter(|e| e.version >= self.sim.requested_version())
    }

    /// Sets the status bar's message.
    pub fn say(&mut self, status: Status) {
        self.status = Some(status);
    }

    /// The status bar's last message.
    pub fn status(&self) -> Option<&Status> {
        self.status.as_ref()
    }

    /// The simulation's handle: what it was asked, what it published.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    pub fn design(&self) -> &Design {
        &self.design
    }

    pub fn view(&self) -> &ViewState {
        &self.view
    }

    pub fn view_mut(&mut self) -> &mut ViewState {
        &mut self.view
    }

    pub fn forms(&self) -> &Forms {
        &self.forms
    }

    pub fn jobs(&self) -> &Jobs {
        &self.jobs
    }

    pub fn platform(&self) -> &dyn Platform {
        self.platform.as_ref()
    }

    /// Names the graphics adapter (in the status bar and F1).
    pub fn set_adapter(&mut self, name: impl Into<String>) {
        self.adapter = name.into();
    }

    /// Where the last frame's layout left room for the 3D view.
    pub fn view_area(&self) -> Option<ViewArea> {
        self.view_area
    }

    /// What the window is asked to do after this frame.
    pub fn take_window_requests(&mut self) -> Vec<WindowRequest> {
        std::mem::take(&mut self.window)
    }

    /// Builds this frame's scene into `scene` (reusing its buffers) from the newest snapshot,
    /// and moves the camera where the view asks (follow, framing). Returns whether the scale
    /// bar's label moved (the UI draws it, so it needs another frame).
    pub fn build_scene(&mut self, scene: &mut SceneData) -> bool {
        let Some(s) = self.snapshot() else {
            return false;
        };
        let Some(area) = self.view_area else {
            return false;
        };
        self.view.camera.aspect = area.px.0 as f32 / area.px.1.max(1) as f32;
        let drive = self.sim.drive();
        let frame = view::build(&mut self.view, &s, drive.as_deref(), scene);
        let caption = frame.map(|f| f.caption());
        let caption_moved = caption != self.route_caption;
        self.route_caption = caption;
        let scale = area.px.0 as f32 / area.rect.width().max(1.0);
        let label = scene
            .scale_label
            .as_ref()
            .filter(|(_, t)| !t.is_empty())
            .and_then(|(at, text)| {
                let p = self.view.camera.to_pixels(*at, area.px)?;
                Some((area.rect.min + egui::vec2(p.x, p.y) / scale, text.clone()))
            });
        let moved = label != self.scale_label;
        self.scale_label = label;
        moved || caption_moved
    }

    /// The whole UI, once per frame: what the platform finished, the panels, then the
    /// commands they gave, then what the design now asks of the simulation thread.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let now = Instant::now();
        // egui closes the window on Ctrl+Q by itself, unsaved changes or not; Ctrl+Q is this
        // studio's own shortcut (Command::Close: it asks first).
        if ui.ctx().options(|o| !o.quit_shortcuts.is_empty()) {
            ui.ctx().options_mut(|o| o.quit_shortcuts.clear());
        }
        for e in self.platform.poll() {
            self.handle(e);
        }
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
            self.say(Status::error(format!(
                "the simulation failed ({last}); it was restarted with the last good parameters"
            )));
        }
        let drive = self.sim.drive();
        let duration = match self.view.playback.showing {
            Showing::Route => self.view.drive.duration_s(drive.as_deref()),
            _ => snapshot.as_ref().map_or(0.0, |s| s.crawl_duration_s()),
        };
        let mut commands = Vec::new();
        self.keys(ui, duration, &mut commands);
        // The clock advances once per frame: a pass egui discards and runs again (a layout
        // that changed) sees the same frame interval again.
        let first_pass = ui.ctx().current_pass_index() == 0;
        if (first_pass && self.view.playback.tick(wall_s, duration)) || self.view.playback.playing {
            ui.ctx().request_repaint();
        }
        let context = PanelContext {
            error: self.sim_error(),
            duration_s: duration,
            recording: self.platform.recording(),
            record_note: self.platform.record_note(),
            dialog_open: self.platform.dialog_open(),
            fitting: self.platform.fitting(),
            route_cycles: drive
                .as_deref()
                .and_then(|d| self.view.drive.order(d))
                .map_or(0, |(_, o)| o.len()),
        };
        if context.recording.is_some() || context.fitting.is_some() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }

        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        // Bounded widths: no value or message can push the rest of the window off screen.
        // A small window shrinks them all (the middle keeps a share too); each takes the size
        // it was given again when the window grows back.
        let width = ui.available_width();
        let side = 240f32.min(width * 0.3);
        let side = egui::Rangef::new(side, (width * 0.4).max(side));
        if self.view.show_controls {
            let size = self.view.panel_sizes.controls;
            let shown = size
                .panel(egui::Panel::left("controls"), width, side)
                .resizable(true)
                .show(ui, |ui| {
                    egui::ScrollArea::both()
                        .auto_shrink([false, true])
                        .show(ui, |ui| {
                            controls::ui(
                                ui,
                                &mut self.design,
                                &mut self.view,
                                &mut self.forms,
                                &context,
                                &mut commands,
                            )
                        });
                });
            let w = shown.response.rect.width();
            self.view.panel_sizes.controls.shown(width, w);
        }
        let route_now = (self.view.playback.showing == Showing::Route)
            .then(|| {
                let (a, order) = drive.as_deref().and_then(|d| self.view.drive.order(d))?;
                let crawl = super::drive::route_crawl(&a, &order);
                let f = crawl.frame(crawl.frame_at(self.view.playback.t_s))?;
                let b = f.robot.back;
                Some(readouts::RouteNow {
                    cycle: f.cycle,
                    cycles: order.len(),
                    primitive: a.prims[order[f.cycle - 1]].label(),
                    back: [b.x_mm, b.y_mm, b.heading_rad.to_degrees()],
                    front_mm: f.front_mm,
                    expanding: f.robot.expanding,
                })
            })
            .flatten();
        let as_built = readouts::AsBuilt {
            shown: self.sim.as_built(),
            progress: self.sim.as_built_progress(),
            samples: self.sim.as_built_samples(),
            polled: self.sim.is_polled(),
        };
        if self.view.as_built && as_built.progress.is_some() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        if self.view.show_readouts {
            let size = self.view.panel_sizes.readouts;
            let shown = size
                .panel(egui::Panel::right("readouts"), width, side)
                .resizable(true)
                .show(ui, |ui| {
                    // Both ways: content wider than a narrow panel scrolls (egui would move
                    // a right panel's edge into the middle to make room for it). Full width:
                    // the panel keeps its size whatever it shows (it shrank to narrow content).
                    egui::ScrollArea::both()
                        .auto_shrink([false, true])
                        .show(ui, |ui| {
                            readouts::ui(
                                ui,
                                snapshot.as_deref(),
                                context.error.as_ref(),
                                &mut self.view.as_built,
                                &as_built,
                                route_now.as_ref(),
                            )
                        });
                });
            let w = shown.response.rect.width();
            self.view.panel_sizes.readouts.shown(width, w);
        }
        let live_front = route_now.as_ref().map(|r| r.front_mm);
        if self.sim.planning() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        if self.view.plots.shown {
            let height = ui.available_height();
            let least = 160f32.min(height * 0.5);
            let range = egui::Rangef::new(least, (height * 0.75).max(least));
            let size = self.view.panel_sizes.plots;
            let shown = size
                .panel(egui::Panel::bottom("plots"), height, range)
                .resizable(true)
                .show(ui, |ui| {
                    let shown = plots::DriveShown {
                        snapshot: drive.as_deref(),
                        planning: self.sim.planning(),
                        live: live_front,
                    };
                    plots::ui(
                        ui,
                        &mut self.view,
                        &self.design,
                        snapshot.as_deref(),
                        (self.sim.figure().as_deref(), self.sim.figure_progress()),
                        &shown,
                        &mut commands,
                    )
                });
            let h = shown.response.rect.height();
            self.view.panel_sizes.plots.shown(height, h);
        }
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| {
                let area = view::ui(ui, &mut self.view, &mut commands);
                if let Some((at, text)) = &self.scale_label
                    && area.rect.contains(*at)
                {
                    // The scale bar's length, beside it (the renderer draws no text).
                    ui.painter().text(
                        *at,
                        egui::Align2::LEFT_CENTER,
                        text,
                        egui::FontId::proportional(13.0),
                        egui::Color32::BLACK,
                    );
                }
                if let Some(caption) = &self.route_caption {
                    // The route's caption: which cycle, which primitive, which step.
                    let at = area.rect.left_bottom() + egui::vec2(8.0, -8.0);
                    let galley = ui.painter().layout(
                        caption.clone(),
                        egui::FontId::proportional(13.0),
                        egui::Color32::BLACK,
                        area.rect.width().max(40.0) - 16.0,
                    );
                    let rect = egui::Align2::LEFT_BOTTOM
                        .anchor_size(at, galley.size())
                        .expand(3.0);
                    ui.painter()
                        .rect_filled(rect, 2.0, egui::Color32::from_white_alpha(200));
                    ui.painter().galley(
                        rect.min + egui::vec2(3.0, 3.0),
                        galley,
                        egui::Color32::BLACK,
                    );
                }
                self.view_area = Some(area);
            });

        if self.view.show_help {
            self.help(ui.ctx());
        }
        if self.view.show_diag {
            self.diag.ui(ui.ctx());
        }
        if self.view.confirm_close {
            self.close_prompt(ui.ctx(), &mut commands);
        }
        for c in commands {
            self.execute(c);
        }
        if let Some(text) = self.clipboard.take() {
            ui.ctx().copy_text(text);
        }
        self.send();
        self.diag.frame_done(now);
    }

    /// Asks the simulation thread for what the design and the plot panel now show, if that
    /// changed.
    fn send(&mut self) {
        let inputs = self.design.inputs();
        if inputs != self.sent {
            self.sim.request(|i| *i = inputs.clone());
            self.sent = inputs;
        }
        let drive = self
            .view
            .drive
            .request(self.view.playback.showing == Showing::Route);
        if drive != self.sent_drive {
            self.sim.request_drive(drive.clone());
            self.sent_drive = drive;
        }
        let figure = (self.view.plots.shown && !self.view.drive.shown).then(|| FigureRequest {
            id: self.view.plots.tab,
            settings: self.view.plots.settings(),
        });
        if self.view.as_built != self.sent_as_built {
            self.sim.request_as_built(self.view.as_built);
            self.sent_as_built = self.view.as_built;
        }
        if figure != self.sent_figure {
            self.sim.request_figure(figure.clone());
            self.sent_figure = figure;
        }
    }

    /// Shortcuts, one per key event (two presses in one frame are two presses).
    fn keys(&mut self, ui: &mut egui::Ui, duration: f64, out: &mut Vec<Command>) {
        use egui::{Event, Key};
        // Plain keys act only when no text field has the keyboard.
        let typing = ui.ctx().egui_wants_keyboard_input();
        let events: Vec<(Key, egui::Modifiers)> = ui.input(|i| {
            i.events
                .iter()
                .filter_map(|e| match e {
                    Event::Key {
                        key,
                        pressed: true,
                        modifiers,
                        ..
                    } => Some((*key, *modifiers)),
                    _ => None,
                })
                .collect()
        });
        for (key, m) in events {
            if m.command && !m.shift && !m.alt {
                match key {
                    Key::S => out.push(Command::Save(self.design.file_path.clone())),
                    Key::O | Key::L => out.push(Command::Open(self.design.file_path.clone())),
                    Key::P => out.push(Command::Screenshot),
                    Key::Q => out.push(Command::Close),
                    Key::Z if !typing => out.push(Command::Undo),
                    _ => {}
                }
                continue;
            }
            match key {
                Key::F1 => self.view.show_help = !self.view.show_help,
                Key::F3 => self.view.show_diag = !self.view.show_diag,
                // Esc never closes the window: it cancels typing (the text field handles
                // that itself) or closes the topmost overlay.
                Key::Escape if !typing => {
                    if self.view.confirm_close {
                        self.view.confirm_close = false;
                    } else if self.view.show_help {
                        self.view.show_help = false;
                    } else {
                        self.view.show_diag = false;
                    }
                }
                _ if typing || !m.is_none() => {}
                // The drive tab shown: the arrows drive, Backspace takes a cycle back.
                Key::ArrowUp if self.view.drive.shown => out.push(Command::Drive(0)),
                Key::ArrowLeft if self.view.drive.shown => {
                    out.push(Command::Drive(self.view.drive.turn as i32))
                }
                Key::ArrowRight if self.view.drive.shown => {
                    out.push(Command::Drive(-(self.view.drive.turn as i32)))
                }
                Key::Backspace if self.view.drive.shown => out.push(Command::UndoDrive),
                Key::Delete if self.view.drive.shown => {
                    let d = &mut self.view.drive;
                    if let Some(i) = d.selected.take()
                        && i < d.obstacles.len()
                    {
                        d.obstacles.remove(i);
                    }
                }
                Key::Space => self.view.playback.toggle(duration),
                Key::ArrowRight => self.view.playback.step(true, duration),
                Key::ArrowLeft => self.view.playback.step(false, duration),
                Key::Home => self.view.playback.rewind(),
                Key::R => self.view.reframe = true,
                _ => {}
            }
        }
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let p = &self.view.playback;
            let t = match p.showing {
                Showing::Pose => format!(
                    "pose φL = {:.1}°, φR = {:.1}°",
                    self.design.phi_deg[0], self.design.phi_deg[1]
                ),
                Showing::Crawl => format!(
                    "crawl t = {:.3} s ({}×{})",
                    p.t_s,
                    p.speed,
                    if p.playing { "" } else { ", paused" }
                ),
                Showing::Route => format!(
                    "route t = {:.3} s ({}×{})",
                    p.t_s,
                    p.speed,
                    if p.playing { "" } else { ", paused" }
                ),
            };
            ui.label(t);
            if self.design.unsaved() {
                ui.separator();
                ui.label("unsaved changes")
                    .on_hover_text("the parameters differ from the file last opened or saved");
            }
            ui.separator();
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                ui.add(egui::Label::new(format!("adapter: {}", self.adapter)).truncate());
                ui.with_layout(egui::Layout::left_to_right(egui::Align::Center), |ui| {
                    let status = match (&self.jobs.file_busy, &self.status) {
                        (Some(busy), _) => Status::info(busy.as_str()),
                        (None, Some(s)) => s.clone(),
                        (None, None) => Status::info("F1: help"),
                    };
                    let mut rich = egui::RichText::new(&status.text);
                    if status.is_error() {
                        rich = rich.color(ui.visuals().error_fg_color);
                    }
                    ui.add(egui::Label::new(rich).truncate());
                });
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
                     to watch the crawl; click a point of the turning map, the design map or a \
                     Pareto front to load it. Cells: blue folded, orange driven, green handed \
                     over.",
                );
            });
        self.view.show_help &= open;
    }

    /// Save, discard or cancel, when closing a design that differs from its file.
    fn close_prompt(&mut self, ctx: &egui::Context, out: &mut Vec<Command>) {
        egui::Modal::new(egui::Id::unique("close prompt")).show(ctx, |ui| {
            ui.heading("Save changes?");
            ui.label(format!(
                "The parameters differ from {}.",
                if self.design.saved == Params::defaults() {
                    "the defaults the window started with".to_string()
                } else {
                    "the file last opened or saved".to_string()
                }
            ));
            ui.horizontal(|ui| {
                let label = ui.label("save to");
                ui.add(egui::TextEdit::singleline(&mut self.design.file_path).desired_width(220.0))
                    .labelled_by(label.id);
            });
            if let Some(why) = &self.view.close_error {
                // Wrapped to the prompt's width, whatever the path.
                ui.set_max_width(320.0);
                ui.add(
                    egui::Label::new(
                        egui::RichText::new(why.as_str()).color(ui.visuals().error_fg_color),
                    )
                    .wrap(),
                );
            }
            ui.horizontal(|ui| {
                if ui.button("Save and close").clicked() {
                    self.jobs.quit_after_save = true;
                    out.push(Command::Save(self.design.file_path.clone()));
                }
                if ui.button("Discard and close").clicked() {
                    out.push(Command::Quit);
                }
                if ui.button("Cancel").clicked() {
                    self.view.confirm_close = false;
                    self.view.close_error = None;
                }
            });
        });
    }
}
