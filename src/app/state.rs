//! The window's state in typed parts: the design being edited, how it is viewed, and the
//! background jobs. Panels get the part they edit; side effects go through
//! [`super::command::Command`]s.

use super::playback::Playback;
use super::recorder::RecordForm;
use super::view::ViewOptions;
use crate::analysis::Inputs;
use crate::figures::FigureId;
use crate::figures::build::{FigureInputs, MapSpec, SweepSpec};
use crate::model::params::Params;
use crate::model::robot::Gait;
use crate::scene::camera::{Camera, CameraPreset};
use std::collections::BTreeMap;

/// What the design is and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// The parameters the controls show (always valid: refused values are not taken).
    pub params: Params,
    /// Servo angles φL, φR of the sliders, degrees.
    pub phi_deg: [f64; 2],
    /// Move both servo sliders together.
    pub lock_servos: bool,
    pub gait: Gait,
    pub cycles: usize,
    /// Values typed into a control that were refused, and why (key: `section.key`, `phi_l`,
    /// `phi_r`, `cycles`): the text exactly as typed, and the message.
    pub refused: BTreeMap<String, (String, String)>,
    /// Parameter file for open / save / reload.
    pub file_path: String,
    /// The file last opened or saved (or the path the window started with): what the file
    /// field goes back to when a save from the close prompt fails.
    pub good_path: String,
    /// The parameters as last opened or saved (or as the window started): differing from
    /// them is unsaved work.
    pub saved: Params,
    /// The design before the last load from a plot or a file (Ctrl+Z brings it back).
    pub undo: Option<Box<Undo>>,
}

/// What one step of undo restores.
#[derive(Debug, Clone, PartialEq)]
pub struct Undo {
    pub params: Params,
    pub phi_deg: [f64; 2],
    /// What was loaded over it, for the status bar.
    pub what: String,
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
    pub fn load(&mut self, params: Params, phi_deg: [f64; 2], what: impl Into<String>) {
        self.undo = Some(Box::new(Undo {
            params: std::mem::replace(&mut self.params, params),
            phi_deg: std::mem::replace(&mut self.phi_deg, phi_deg),
            what: what.into(),
        }));
        self.refused.clear();
    }

    /// Brings back the design before the last load; returns what was undone.
    pub fn undo(&mut self) -> Option<String> {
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
    pub shown: bool,
    pub tab: FigureId,
    pub bellows_sweep: SweepSpec,
    pub friction_sweep: SweepSpec,
    pub map: MapSpec,
    pub turning_steps: usize,
    /// The folder "save as" writes figures into.
    pub save_dir: String,
    /// Where each panel of the figure shown was drawn: its frame on screen and the data
    /// bounds it spans (x, y), to find the data point under a screen position and back.
    pub drawn: Vec<(egui::Rect, [f64; 2], [f64; 2])>,
    /// The measurements of the last fit, for the validation and fit figures.
    pub measurements: Option<Vec<crate::model::validate::Measurement>>,
    /// Ends of a sweep or map axis typed and refused (key: the axis and the end, `map x from`,
    /// `sweep b to`, …, or `map x axis` for an axis chosen that the design leaves no range
    /// of): the text as typed and why.
    pub refused: BTreeMap<String, (String, String)>,
}

impl Default for Plots {
    fn default() -> Self {
        let d = FigureInputs::new(Params::defaults());
        Plots {
            shown: true,
            tab: FigureId::TurningMap,
            bellows_sweep: d.bellows_sweep,
            friction_sweep: d.friction_sweep,
            map: d.map,
            turning_steps: d.turning_steps,
            save_dir: ".".into(),
            drawn: Vec::new(),
            measurements: None,
            refused: BTreeMap::new(),
        }
    }
}

impl Plots {
    /// Where the data point (x, y) of panel `k` of the figure shown is on screen.
    pub fn screen_pos(&self, k: usize, x: f64, y: f64) -> Option<egui::Pos2> {
        let (rect, bx, by) = self.drawn.get(k)?;
        let fx = ((x - bx[0]) / (bx[1] - bx[0])) as f32;
        let fy = ((y - by[0]) / (by[1] - by[0])) as f32;
        Some(egui::pos2(
            rect.left() + fx * rect.width(),
            rect.bottom() - fy * rect.height(),
        ))
    }

    /// The figure settings for the simulation thread (the design is filled in there).
    pub fn settings(&self) -> FigureInputs {
        let mut s = FigureInputs::new(Params::defaults());
        s.bellows_sweep = self.bellows_sweep.clone();
        s.friction_sweep = self.friction_sweep.clone();
        s.map = self.map.clone();
        s.turning_steps = self.turning_steps;
        s.measurements = self.measurements.clone();
        s
    }
}

/// How the design is looked at.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewState {
    pub options: ViewOptions,
    pub camera: Camera,
    pub camera_preset: CameraPreset,
    /// Frame the robot on the next frame (after a preset change, R, double-click).
    pub reframe: bool,
    pub playback: Playback,
    pub show_help: bool,
    pub show_diag: bool,
    /// The side panels are shown (each can be hidden from the view's toolbar).
    pub show_controls: bool,
    pub show_readouts: bool,
    pub plots: Plots,
    /// The close prompt is open (unsaved changes).
    pub confirm_close: bool,
    /// Why the last save from the close prompt failed, shown in it.
    pub close_error: Option<String>,
    /// The widths of the side panels and the height of the plot panel as the user left them
    /// (they open at their defaults).
    pub panel_sizes: PanelSizes,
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
        }
    }
}

/// Background work the window started.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Jobs {
    /// The recording form (what the user chose), kept between recordings.
    pub record_form: RecordForm,
    /// A file being read or written, shown in the status bar until it is done.
    pub file_busy: Option<String>,
    /// The design file being written, and the parameters in it (they become the saved
    /// design once written).
    pub saving: Option<(std::path::PathBuf, Params)>,
    /// Quit once the save in progress has succeeded (the close prompt's "Save").
    pub quit_after_save: bool,
    /// The "Fit to measurements…" form.
    pub fit: FitForm,
    /// The export form: where the files go, the pattern's palette.
    pub export: ExportForm,
}

/// The "Fit to measurements…" form of the parameter section, as `peri fit` takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct FitForm {
    pub open: bool,
    /// The measurement CSV (`gait,step,x_mm,y_mm`).
    pub measurements: String,
    /// Free parameters, comma-separated `section.key`.
    pub free: String,
    /// The measurement file being read for a fit, and the free parameters to fit.
    pub reading: Option<(std::path::PathBuf, Vec<String>)>,
    /// The last fit's outcome (summary or why it failed).
    pub last: Option<(String, bool)>,
}

impl Default for FitForm {
    fn default() -> Self {
        FitForm {
            open: false,
            measurements: "measurements.csv".into(),
            free: crate::model::fit::DEFAULT_FREE.join(","),
            reading: None,
            last: None,
        }
    }
}

/// Where exported files go and how the crease pattern is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportForm {
    pub dir: String,
    pub palette: crate::export::Palette,
}

impl Default for ExportForm {
    fn default() -> Self {
        ExportForm {
            dir: ".".into(),
            palette: crate::export::Palette::OrigamiSimulator,
        }
    }
}
