//! The window's state in typed parts: the design being edited, how it is viewed, the forms
//! of the controls panel, and the work under way. Panels get the part they edit; side effects
//! go through [`super::command::Command`]s. Outside the app they are read through methods; the
//! UI is what changes them.

use super::playback::Playback;
use super::recorder::RecordForm;
use super::view::ViewOptions;
use crate::analysis::Inputs;
use crate::figures::FigureId;
use crate::figures::build::{FigureInputs, MapSpec, SweepSpec};
use crate::model::params::Params;
use crate::model::robot::Gait;
use crate::model::validate::Measurement;
use crate::scene::camera::{Camera, CameraPreset};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A message of the status bar.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    pub text: String,
    pub kind: StatusKind,
}

/// Whether a message tells what happened or why something did not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    Info,
    Error,
}

impl Status {
    pub fn info(text: impl Into<String>) -> Status {
        Status {
            text: text.into(),
            kind: StatusKind::Info,
        }
    }

    pub fn error(text: impl Into<String>) -> Status {
        Status {
            text: text.into(),
            kind: StatusKind::Error,
        }
    }

    pub fn is_error(&self) -> bool {
        self.kind == StatusKind::Error
    }
}

/// A value typed into a control and refused: the text exactly as typed (shown in the control
/// until it is edited), and why, shown under it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refused {
    pub typed: String,
    pub why: String,
}

impl Refused {
    pub fn new(typed: impl Into<String>, why: impl Into<String>) -> Refused {
        Refused {
            typed: typed.into(),
            why: why.into(),
        }
    }
}

/// What the design is and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// The parameters the controls show (always valid: refused values are not taken).
    pub(crate) params: Params,
    /// Servo angles φL, φR of the sliders, degrees.
    pub(crate) phi_deg: [f64; 2],
    /// Move both servo sliders together.
    pub(crate) lock_servos: bool,
    pub(crate) gait: Gait,
    pub(crate) cycles: usize,
    /// Values typed into a control that were refused (key: `section.key`, `phi_l`, `phi_r`,
    /// `cycles`).
    refused: BTreeMap<String, Refused>,
    /// Parameter file for open / save / reload.
    pub(crate) file_path: String,
    /// The file last opened or saved (or the path the window started with): what the file
    /// field goes back to when a save from the close prompt fails.
    pub(crate) good_path: String,
    /// The parameters as last opened or saved (or as the window started): differing from
    /// them is unsaved work.
    pub(crate) saved: Params,
    /// The design before the last load from a plot or a file (Ctrl+Z brings it back).
    undo: Option<Box<Undo>>,
}

/// What one step of undo restores.
#[derive(Debug, Clone, PartialEq)]
struct Undo {
    params: Params,
    phi_deg: [f64; 2],
    /// What was loaded over it, for the status bar.
    what: String,
}

impl Design {
    pub fn new(params: Params) -> Design {
        let d = Inputs::default();
        Design {
            saved: params.clone(),
            params,
            phi_deg: [0.0, 0.0],
            lock_servos: false,
            gait: d.gait,
            cycles: d.cycles,
            refused: BTreeMap::new(),
            file_path: "peri-design.toml".into(),
            good_path: "peri-design.toml".into(),
            undo: None,
        }
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Servo angles φL, φR, degrees.
    pub fn phi_deg(&self) -> [f64; 2] {
        self.phi_deg
    }

    pub fn gait(&self) -> Gait {
        self.gait
    }

    /// Crawl cycles played and recorded.
    pub fn cycles(&self) -> usize {
        self.cycles
    }

    /// The parameter file the file field names.
    pub fn file_path(&self) -> &str {
        &self.file_path
    }

    /// What was typed into the control `key` and refused, if it was.
    pub fn refused(&self, key: &str) -> Option<&Refused> {
        self.refused.get(key)
    }

    /// Every refused value, by the key of its control.
    pub fn refusals(&self) -> impl Iterator<Item = (&str, &Refused)> {
        self.refused.iter().map(|(k, r)| (k.as_str(), r))
    }

    /// Records a value typed into the control `key` and refused.
    pub(crate) fn refuse(&mut self, key: impl Into<String>, refused: Refused) {
        self.refused.insert(key.into(), refused);
    }

    /// The control `key` took a value: what it refused before is gone.
    pub(crate) fn accept(&mut self, key: &str) {
        self.refused.remove(key);
    }

    /// Forgets every refused value (a design loaded over them).
    pub(crate) fn clear_refused(&mut self) {
        self.refused.clear();
    }

    /// Whether there is a design to go back to (Ctrl+Z).
    pub fn can_undo(&self) -> bool {
        self.undo.is_some()
    }

    /// What the simulation thread is asked to compute for this design.
    pub fn inputs(&self) -> Inputs {
        Inputs {
            params: self.params.clone(),
            phi_l_deg: self.phi_deg[0],
            phi_r_deg: self.phi_deg[1],
            gait: self.gait,
            cycles: self.cycles,
        }
    }

    /// The design differs from the file it was last opened from or saved to.
    pub fn unsaved(&self) -> bool {
        self.params != self.saved
    }

    /// Replaces parameters and servo angles, keeping what was there for one step of undo.
    pub(crate) fn load(&mut self, params: Params, phi_deg: [f64; 2], what: impl Into<String>) {
        self.undo = Some(Box::new(Undo {
            params: std::mem::replace(&mut self.params, params),
            phi_deg: std::mem::replace(&mut self.phi_deg, phi_deg),
            what: what.into(),
        }));
        self.refused.clear();
    }

    /// Brings back the design before the last load; returns what was undone.
    pub(crate) fn undo(&mut self) -> Option<String> {
        let u = self.undo.take()?;
        self.params = u.params;
        self.phi_deg = u.phi_deg;
        self.refused.clear();
        Some(u.what)
    }
}

/// The plot panel: which figure, and the settings of its sweeps and maps.
#[derive(Debug, Clone, PartialEq)]
pub struct Plots {
    pub(crate) shown: bool,
    pub(crate) tab: FigureId,
    pub(crate) bellows_sweep: SweepSpec,
    pub(crate) friction_sweep: SweepSpec,
    /// The event audit's sweep (fewer designs than `peri figures`' by default).
    pub(crate) events_sweep: SweepSpec,
    pub(crate) map: MapSpec,
    pub(crate) turning_steps: usize,
    /// The radius drawn on the turning map, mm (positive left, negative right), if any.
    pub(crate) turning_radius_mm: Option<f64>,
    /// Which number of each design the Pareto fronts and the design map show, and of each cell
    /// the turning map: as designed, or a statistic as built (fewer samples than `peri`'s
    /// default, to stay live).
    pub(crate) stat: crate::model::robust::StatSpec,
    /// The folder "save as" writes figures into.
    pub(crate) save_dir: String,
    /// Where each panel of the figure shown was drawn.
    pub(crate) drawn: Vec<DrawnPanel>,
    /// The measurements of the last fit, for the validation and fit figures.
    pub(crate) measurements: Option<Vec<Measurement>>,
    /// The objective's landscape of the last fit, for the fit figure.
    pub(crate) landscape: Option<crate::model::fit::Landscape>,
    /// Ends of a sweep or map axis typed and refused (key: the axis and the end, `map x from`,
    /// `sweep b to`, …, or `map x axis` for an axis chosen that the design leaves no range
    /// of).
    pub(crate) refused: BTreeMap<String, Refused>,
}

/// Where a panel of a figure was drawn: its frame on screen and the data bounds it spans
/// along x and y, to find the data point under a screen position and back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawnPanel {
    pub frame: egui::Rect,
    pub x: [f64; 2],
    pub y: [f64; 2],
}

/// Samples per design of the window's fronts and maps as built (in a browser page, which
/// computes them between frames on its one thread, [`PAGE_STAT_SAMPLES`]).
pub const LIVE_STAT_SAMPLES: usize = if cfg!(target_arch = "wasm32") {
    PAGE_STAT_SAMPLES
} else {
    16
};

/// Samples per design of a browser page's fronts and maps as built.
pub const PAGE_STAT_SAMPLES: usize = 8;

impl Default for Plots {
    fn default() -> Self {
        let d = FigureInputs::new(Params::defaults());
        Plots {
            shown: true,
            tab: FigureId::TurningMap,
            bellows_sweep: d.bellows_sweep,
            friction_sweep: d.friction_sweep,
            events_sweep: SweepSpec {
                steps: SweepSpec::LIVE_EVENT_STEPS,
                ..d.events_sweep
            },
            map: d.map,
            turning_steps: d.turning_steps,
            turning_radius_mm: None,
            stat: crate::model::robust::StatSpec {
                samples: LIVE_STAT_SAMPLES,
                ..d.stat
            },
            save_dir: ".".into(),
            drawn: Vec::new(),
            measurements: None,
            landscape: None,
            refused: BTreeMap::new(),
        }
    }
}

impl Plots {
    /// Whether the panel is shown.
    pub fn shown(&self) -> bool {
        self.shown
    }

    /// The figure whose tab is chosen.
    pub fn tab(&self) -> FigureId {
        self.tab
    }

    /// The design map's axes, ranges and grid.
    pub fn map(&self) -> &MapSpec {
        &self.map
    }

    /// The statistic the fronts and the design map show.
    pub fn stat(&self) -> crate::model::robust::StatSpec {
        self.stat
    }

    /// Sets the design map's grid, designs per axis (a coarser map is quicker).
    pub fn set_map_steps(&mut self, steps: (usize, usize)) {
        self.map.steps = steps;
    }

    /// The panels of the figure shown, as last drawn.
    pub fn drawn(&self) -> &[DrawnPanel] {
        &self.drawn
    }

    /// The measurements the fit and validation figures compare with (those of the last fit).
    pub fn measurements(&self) -> Option<&[Measurement]> {
        self.measurements.as_deref()
    }

    /// The objective's landscape of the last fit.
    pub fn landscape(&self) -> Option<&crate::model::fit::Landscape> {
        self.landscape.as_ref()
    }

    /// Where the data point (x, y) of panel `k` of the figure shown is on screen.
    pub fn screen_pos(&self, k: usize, x: f64, y: f64) -> Option<egui::Pos2> {
        let DrawnPanel {
            frame,
            x: bx,
            y: by,
        } = self.drawn.get(k)?;
        let fx = ((x - bx[0]) / (bx[1] - bx[0])) as f32;
        let fy = ((y - by[0]) / (by[1] - by[0])) as f32;
        Some(egui::pos2(
            frame.left() + fx * frame.width(),
            frame.bottom() - fy * frame.height(),
        ))
    }

    /// The figure settings for the simulation thread (the design is filled in there).
    pub fn settings(&self) -> FigureInputs {
        let mut s = FigureInputs::new(Params::defaults());
        s.bellows_sweep = self.bellows_sweep.clone();
        s.friction_sweep = self.friction_sweep.clone();
        s.events_sweep = self.events_sweep.clone();
        s.map = self.map.clone();
        s.turning_steps = self.turning_steps;
        s.turning_radius_mm = self.turning_radius_mm;
        s.stat = self.stat;
        s.measurements = self.measurements.clone();
        s.landscape = self.landscape.clone();
        s
    }
}

/// How the design is looked at.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewState {
    pub(crate) options: ViewOptions,
    pub(crate) camera: Camera,
    pub(crate) camera_preset: CameraPreset,
    /// Frame the robot on the next frame (after a preset change, R, double-click).
    pub(crate) reframe: bool,
    pub(crate) playback: Playback,
    pub(crate) show_help: bool,
    pub(crate) show_diag: bool,
    /// The side panels are shown (each can be hidden from the view's toolbar).
    pub(crate) show_controls: bool,
    pub(crate) show_readouts: bool,
    pub(crate) plots: Plots,
    /// The close prompt is open (unsaved changes).
    pub(crate) confirm_close: bool,
    /// Why the last save from the close prompt failed, shown in it.
    pub(crate) close_error: Option<String>,
    /// The widths of the side panels and the height of the plot panel as the user left them
    /// (they open at their defaults).
    pub(crate) panel_sizes: PanelSizes,
    /// The readouts show the design as built beside the design as designed.
    pub(crate) as_built: bool,
    /// The drive tab: goal, obstacles, plan, cycles driven.
    pub(crate) drive: super::drive::DriveState,
}

impl ViewState {
    /// Whether the readouts show the design as built.
    pub fn as_built(&self) -> bool {
        self.as_built
    }

    pub fn options(&self) -> &ViewOptions {
        &self.options
    }

    pub fn camera(&self) -> Camera {
        self.camera
    }

    pub fn camera_preset(&self) -> CameraPreset {
        self.camera_preset
    }

    pub fn playback(&self) -> &Playback {
        &self.playback
    }

    /// Whether the F1 overlay is shown.
    pub fn show_help(&self) -> bool {
        self.show_help
    }

    /// Whether the F3 overlay is shown.
    pub fn show_diag(&self) -> bool {
        self.show_diag
    }

    /// Whether the close prompt is open.
    pub fn confirm_close(&self) -> bool {
        self.confirm_close
    }

    pub fn plots(&self) -> &Plots {
        &self.plots
    }

    pub fn plots_mut(&mut self) -> &mut Plots {
        &mut self.plots
    }

    pub fn drive(&self) -> &super::drive::DriveState {
        &self.drive
    }

    pub fn drive_mut(&mut self) -> &mut super::drive::DriveState {
        &mut self.drive
    }
}

/// The side panels' widths and the plot panel's height as chosen, and what the window last
/// gave them: a window too small for a panel shrinks it, and it takes its chosen size again
/// when the window grows back (egui would keep the shrunk size).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanelSizes {
    pub controls: PanelSize,
    pub readouts: PanelSize,
    pub plots: PanelSize,
}

impl Default for PanelSizes {
    fn default() -> Self {
        PanelSizes {
            controls: PanelSize::new(300.0),
            readouts: PanelSize::new(320.0),
            plots: PanelSize::new(360.0),
        }
    }
}

/// One resizable panel's size along its axis, points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanelSize {
    /// What the user chose (dragged to), or the default.
    pub chosen: f32,
    /// The room the panel had (the window's width or height) and the size it was shown at, in
    /// the last frame.
    pub last: Option<(f32, f32)>,
}

impl PanelSize {
    pub fn new(default: f32) -> PanelSize {
        PanelSize {
            chosen: default,
            last: None,
        }
    }

    /// The panel for this frame, given the room the window gives it and the size range it may
    /// take there: the chosen size (within the range) wherever the room changed since the last
    /// frame, else the size it has (it may be being dragged).
    pub fn panel(&self, panel: egui::Panel, room: f32, range: egui::Rangef) -> egui::Panel {
        let panel = panel.default_size(self.chosen).size_range(range);
        match self.last {
            Some((last_room, _)) if last_room == room => panel,
            _ => panel.exact_size(range.clamp(self.chosen)),
        }
    }

    /// Takes the size the panel was shown at: a change within the same room is the user's.
    pub fn shown(&mut self, room: f32, size: f32) {
        if let Some((last_room, last_size)) = self.last
            && last_room == room
            && (size - last_size).abs() > 0.5
        {
            self.chosen = size;
        }
        self.last = Some((room, size));
    }
}

impl Default for ViewState {
    fn default() -> Self {
        ViewState {
            options: ViewOptions::default(),
            camera: Camera::framing(CameraPreset::Iso, &crate::scene::Bounds::EMPTY, 1.6),
            camera_preset: CameraPreset::DEFAULT,
            reframe: true,
            playback: Playback::default(),
            show_help: false,
            show_diag: false,
            show_controls: true,
            show_readouts: true,
            plots: Plots::default(),
            confirm_close: false,
            close_error: None,
            panel_sizes: PanelSizes::default(),
            as_built: false,
            drive: Default::default(),
        }
    }
}

/// Work under way that the window started and waits for.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Jobs {
    /// A file being read or written, shown in the status bar until it is done.
    pub(crate) file_busy: Option<String>,
    /// The design file being written.
    pub(crate) saving: Option<Saving>,
    /// Quit once the save in progress has succeeded (the close prompt's "Save").
    pub(crate) quit_after_save: bool,
    /// The measurement file being read for a fit.
    pub(crate) fit_reading: Option<FitReading>,
    /// The plan file being read.
    pub(crate) plan_reading: Option<PathBuf>,
}

impl Jobs {
    /// The file being read or written, as the status bar says it ("saving FILE…").
    pub fn file_busy(&self) -> Option<&str> {
        self.file_busy.as_deref()
    }
}

/// A design file being written, and the parameters in it (they become the saved design once
/// written).
#[derive(Debug, Clone, PartialEq)]
pub struct Saving {
    pub path: PathBuf,
    pub params: Params,
}

/// A measurement file being read for a fit, and the free parameters to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReading {
    pub path: PathBuf,
    pub free: Vec<String>,
    /// The measurements' noise, mm, where stated.
    pub noise_mm: Option<f64>,
}

/// The forms of the controls panel: what the user chose, kept between uses.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Forms {
    pub(crate) record: RecordForm,
    pub(crate) fit: FitForm,
    pub(crate) export: ExportForm,
}

impl Forms {
    pub fn record(&self) -> &RecordForm {
        &self.record
    }

    pub fn fit(&self) -> &FitForm {
        &self.fit
    }

    pub fn export(&self) -> &ExportForm {
        &self.export
    }
}

/// The "Fit to measurements…" form of the parameter section, as `peri fit` takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct FitForm {
    pub(crate) open: bool,
    /// The measurement CSV (`gait,step,x_mm,y_mm`).
    pub(crate) measurements: String,
    /// Free parameters, comma-separated `section.key`.
    pub(crate) free: String,
    /// The measurements' noise as typed, mm (empty: estimated from the measurements).
    pub(crate) noise: String,
    /// The last fit's outcome: its summary, or why it failed.
    pub(crate) last: Option<Status>,
}

impl FitForm {
    /// The last fit's outcome: its summary, or why it failed.
    pub fn last(&self) -> Option<&Status> {
        self.last.as_ref()
    }
}

impl Default for FitForm {
    fn default() -> Self {
        FitForm {
            open: false,
            measurements: "measurements.csv".into(),
            free: crate::model::fit::DEFAULT_FREE.join(","),
            noise: String::new(),
            last: None,
        }
    }
}

/// Where exported files go and how the crease pattern is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportForm {
    pub(crate) dir: String,
    pub(crate) palette: crate::export::Palette,
}

impl ExportForm {
    /// The colours of the crease pattern.
    pub fn palette(&self) -> crate::export::Palette {
        self.palette
    }
}

impl Default for ExportForm {
    fn default() -> Self {
        ExportForm {
            dir: ".".into(),
            palette: crate::export::Palette::OrigamiSimulator,
        }
    }
}
