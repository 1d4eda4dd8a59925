//! The left panel: servo angles, the prominent friction and bellows sliders, every other
//! parameter grouped by section (from the parameter table: symbol and words, range, unit,
//! reset value), the gait, playback, recording and the parameter file.
//!
//! A slider applies as it is dragged; a number typed into the box beside it is applied whole
//! when committed, or refused as typed with the message under the control.

use super::command::Command;
use super::numfield::{Typed, WholeError, format_value, number_box, parse_whole, shown, text_box};
use super::platform::{DialogKind, Progress, RecordingProgress};
use super::playback::{SPEEDS, Showing};
use super::state::{Design, Forms, Refused, ViewState};
use crate::model::params::{Field, PARAMS, ParamSpec};
use crate::model::robot::{Gait, Robot};
use crate::model::timeline::{Cycles, EXPLORE_CYCLES};
use crate::sim::SimError;
use egui::{RichText, Slider, SliderClamping, Ui};

/// The parameters shown as prominent sliders at the top; the rest are under "All parameters".
const PROMINENT: [&str; 2] = ["feet.mu", "bellows.stiffness_n_per_m"];

/// Width of a number box, points.
const BOX_WIDTH: f32 = 64.0;

/// What the panel reads besides the state it edits.
pub struct PanelContext {
    /// The model's error for the newest request.
    pub error: Option<SimError>,
    /// Length of the crawl played back, s.
    pub duration_s: f64,
    /// The recording in progress.
    pub recording: Option<RecordingProgress>,
    /// What recordings cannot be made here (see `Platform::record_note`).
    pub record_note: Option<&'static str>,
    pub dialog_open: bool,
    /// The fit in progress: evaluations done, the most it will make.
    pub fitting: Option<Progress>,
    /// Cycles of the drive tab's route (recorded while the 3D view shows it).
    pub route_cycles: usize,
}

pub fn ui(
    ui: &mut Ui,
    d: &mut Design,
    v: &mut ViewState,
    forms: &mut Forms,
    cx: &PanelContext,
    out: &mut Vec<Command>,
) {
    ui.heading("Servos");
    servos(ui, d, v, cx);
    ui.separator();
    ui.heading("Design");
    for name in PROMINENT {
        if let Some(spec) = ParamSpec::find(name) {
            param_slider(ui, d, cx, spec);
        }
    }
    egui::CollapsingHeader::new("All parameters")
        .default_open(false)
        .show(ui, |ui| {
            let mut section = "";
            for spec in PARAMS
                .iter()
                .filter(|s| !PROMINENT.contains(&s.name().as_str()))
            {
                if spec.section != section {
                    section = spec.section;
                    ui.add_space(4.0);
                    ui.label(RichText::new(format!("[{section}]")).strong());
                }
                match spec.field {
                    Field::Order { .. } => snap_order(ui, d, cx, spec),
                    _ => param_slider(ui, d, cx, spec),
                }
            }
        });
    ui.horizontal_wrapped(|ui| {
        if ui
            .button("Reset to defaults")
            .on_hover_text("every parameter back to the built-in defaults (Ctrl+Z: undo)")
            .clicked()
        {
            out.push(Command::ResetDefaults);
        }
        if d.can_undo()
            && ui
                .button("Undo")
                .on_hover_text("bring back the design before the last load (Ctrl+Z)")
                .clicked()
        {
            out.push(Command::Undo);
        }
        if ui
            .selectable_label(forms.fit.open, "Fit…")
            .on_hover_text(
                "Fit to measurements…: parameters fitted to measured positions, as `peri fit`",
            )
            .clicked()
        {
            forms.fit.open = !forms.fit.open;
        }
    });
    if forms.fit.open || cx.fitting.is_some() {
        fit_form(ui, forms, cx, out);
    }
    ui.separator();
    ui.heading("Gait and playback");
    gait(ui, d, v, cx);
    ui.separator();
    ui.heading("Record");
    let route = (v.playback.showing == super::playback::Showing::Route).then_some(cx.route_cycles);
    record(ui, d, forms, cx, route, out);
    ui.separator();
    ui.heading("Parameter file");
    file(ui, d, cx, out);
    export(ui, d, forms, out);
}

/// "Export…": the current design and servo pose as a crease pattern, FOLD, OBJ or STL file
/// (what `peri export` writes), named after the design file, in a chosen folder.
fn export(ui: &mut Ui, d: &Design, forms: &mut Forms, out: &mut Vec<Command>) {
    use crate::export::{ExportFormat, Palette};
    egui::CollapsingHeader::new("Export…")
        .default_open(false)
        .show(ui, |ui| {
            ui.label(format!(
                "this design, {}",
                crate::export::servo_pose(d.phi_deg)
            ));
            let form = &mut forms.export;
            ui.horizontal(|ui| {
                let label = ui.label("folder");
                ui.add(egui::TextEdit::singleline(&mut form.dir).desired_width(150.0))
                    .labelled_by(label.id)
                    .on_hover_text("the folder the exported files go into");
            });
            // An empty folder would put the files wherever the window was started from.
            let refused = form.dir.trim().is_empty().then_some(EMPTY_EXPORT_FOLDER);
            if let Some(why) = refused {
                ui.add(
                    egui::Label::new(
                        RichText::new(why)
                            .color(ui.visuals().error_fg_color)
                            .small(),
                    )
                    .wrap(),
                );
            }
            ui.horizontal_wrapped(|ui| {
                ui.label("pattern colours");
                ui.radio_value(
                    &mut form.palette,
                    Palette::OrigamiSimulator,
                    "Origami Simulator",
                )
                .on_hover_text("mountain #ff0000, valley #0000ff, fold angle as opacity");
                ui.radio_value(&mut form.palette, Palette::Print, "print")
                    .on_hover_text("dashed lines, cut and score layers, a legend");
            });
            let stem = std::path::Path::new(d.file_path.trim())
                .file_stem()
                .and_then(|s| s.to_str())
                .filter(|s| !s.is_empty())
                .unwrap_or("peri-design")
                .to_string();
            for format in ExportFormat::ALL {
                let name = match format {
                    ExportFormat::PatternSvg => format!("{stem}-pattern.svg"),
                    f => format!("{stem}.{}", f.extension()),
                };
                let path = std::path::Path::new(form.dir.trim()).join(&name);
                let hover =
                    refused.map_or_else(|| format!("write {}", path.display()), String::from);
                if ui.button(format.describe()).on_hover_text(hover).clicked() {
                    out.push(match refused {
                        Some(why) => Command::Refuse(format!("cannot export: {why}")),
                        None => Command::Export {
                            format,
                            palette: form.palette,
                            path: path.display().to_string(),
                        },
                    });
                }
            }
        });
}

/// Why an export with no folder is refused, under the folder field.
const EMPTY_EXPORT_FOLDER: &str =
    "give the folder to export into (`.` is the folder the window was started in)";

/// Shows a refused value's message (or the model's error for this control) under it, wrapped
/// to the panel's width.
fn message(ui: &mut Ui, d: &Design, cx: &PanelContext, key: &str) {
    let msg = d.refused(key).map(|r| r.why.clone()).or_else(|| {
        cx.error
            .as_ref()
            .filter(|e| e.fields.iter().any(|f| f == key))
            .map(|e| e.message.clone())
    });
    if let Some(m) = msg {
        ui.add(
            egui::Label::new(RichText::new(m).color(ui.visuals().error_fg_color).small()).wrap(),
        );
    }
}

/// Was the widget double-clicked (sliders sense drags only, so ask the pointer)?
fn double_clicked(ui: &Ui, r: &egui::Response) -> bool {
    r.hovered()
        && ui.input(|i| {
            i.pointer
                .button_double_clicked(egui::PointerButton::Primary)
        })
}

/// A slider without its own value box, a number box that applies on commit, and the unit.
/// Returns the value to set, if any: dragged, reset by a double-click, or typed (a refused
/// typed value is recorded under `key`).
#[allow(clippy::too_many_arguments)]
fn slider_row(
    ui: &mut Ui,
    d: &mut Design,
    label: egui::Id,
    key: &str,
    value: f64,
    range: std::ops::RangeInclusive<f64>,
    unit: &str,
    reset: f64,
    configure: impl FnOnce(Slider<'_>) -> Slider<'_>,
    hover: &str,
) -> Option<f64> {
    let mut set = None;
    ui.horizontal(|ui| {
        let mut v = value;
        // Room for the box and the unit: a row never asks for more than the panel has (the
        // panel would widen to fit it, frame after frame).
        let slider_width = (ui.available_width() - BOX_WIDTH - 90.0).clamp(80.0, 220.0);
        ui.spacing_mut().slider_width = slider_width;
        let r = ui
            .add(configure(
                // Never: a slider must not round or clamp a value it did not set (a typed
                // 33.3° or a design loaded from a plot); every value here is in range anyway.
                Slider::new(&mut v, range)
                    .show_value(false)
                    .clamping(SliderClamping::Never),
            ))
            .labelled_by(label)
            .on_hover_text(hover);
        if double_clicked(ui, &r) {
            set = Some(reset);
        } else if r.changed() {
            set = Some(v);
        }
        let text = d
            .refused(key)
            .map_or_else(|| format_value(value), |r| r.typed.clone());
        let (b, typed) = number_box(ui, ui.scope_id().with(key), &text, BOX_WIDTH);
        b.labelled_by(label).on_hover_text(hover);
        ui.label(unit);
        match typed {
            Some(Typed::Value(x)) => set = Some(x),
            Some(Typed::Refused { text, why }) => {
                d.refuse(key, Refused::new(text, format!("{key} = {why}")));
            }
            None => {}
        }
    });
    set
}

fn servos(ui: &mut Ui, d: &mut Design, v: &mut ViewState, cx: &PanelContext) {
    let max = Robot::new(&d.params).tower.max_phi().to_degrees();
    for (i, (key, label)) in [("phi_l", "φL  left servo"), ("phi_r", "φR  right servo")]
        .into_iter()
        .enumerate()
    {
        let label = ui.label(label).id;
        let hover = format!(
            "{key}: servo angle, 0..={max:.0}° (six cells of {:.1}° each); double-click: 0°",
            max / 6.0
        );
        let value = d.phi_deg[i];
        if let Some(x) = slider_row(ui, d, label, key, value, 0.0..=max, "°", 0.0, |s| s, &hover) {
            set_servo(d, v, i, x);
        }
        message(ui, d, cx, key);
    }
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut d.lock_servos, "move together");
        if ui
            .button("φR = 2 φL")
            .on_hover_text("turns left, as the left gait of Table 1")
            .clicked()
        {
            set_servo(d, v, 1, 2.0 * d.phi_deg[0]);
        }
        if ui
            .button("φL = 2 φR")
            .on_hover_text("turns right, as the right gait of Table 1")
            .clicked()
        {
            set_servo(d, v, 0, 2.0 * d.phi_deg[1]);
        }
    });
}

/// Sets servo `i` (0 left, 1 right) to `deg` if the model accepts it (and the other one too
/// when they move together); else records the model's message under it.
pub fn set_servo(d: &mut Design, v: &mut ViewState, i: usize, deg: f64) {
    let key = ["phi_l", "phi_r"][i];
    let robot = Robot::new(&d.params);
    match robot.servo_rad(key, deg) {
        Ok(_) => {
            d.accept(key);
            let delta = deg - d.phi_deg[i];
            d.phi_deg[i] = deg;
            if d.lock_servos {
                let other = d.phi_deg[1 - i] + delta;
                if robot.servo_rad(key, other).is_ok() {
                    d.phi_deg[1 - i] = other;
                }
            }
            v.playback.showing = Showing::Pose;
            v.playback.playing = false;
        }
        Err(e) => {
            d.refuse(key, Refused::new(format_value(deg), e.to_string()));
        }
    }
}

/// One numeric parameter: its label (symbol and words), a slider over its exploration range
/// from the table (narrowed to what the others allow), a box for values typed anywhere in the
/// allowed range, its unit; double-click resets the default.
///
/// A typed value beyond the exploration range is applied and the slider shows it at its end
/// (its range does not follow the value: a slider that widened as one typed would move under
/// the pointer); dragging it brings the value back into the range.
fn param_slider(ui: &mut Ui, d: &mut Design, cx: &PanelContext, spec: &ParamSpec) {
    let name = spec.name();
    let (Some((lo, hi)), Some(current), Some(default), Some(explore)) = (
        spec.explore_in(&d.params),
        spec.get(&d.params),
        spec.default_value(),
        spec.explore(),
    ) else {
        return;
    };
    let hover = format!(
        "{name}: {}\nallowed {} — {}\nthe slider spans {}…{} {}; type a value for the rest\n\
         default {} {}; double-click the slider to reset",
        spec.doc,
        spec.range_text(),
        spec.range_why,
        format_value(lo),
        format_value(hi),
        spec.unit,
        format_value(default),
        spec.unit
    );
    let label = ui
        .add(egui::Label::new(spec.label()).wrap())
        .on_hover_text(&hover)
        .id;
    let integer = matches!(spec.field, Field::Integer { .. });
    let set = slider_row(
        ui,
        d,
        label,
        &name,
        current,
        lo..=hi,
        unit_text(spec.unit),
        default,
        |s| {
            let s = s.logarithmic(explore.log && lo > 0.0);
            if integer { s.integer() } else { s }
        },
        &hover,
    );
    if let Some(v) = set {
        set_param(d, &name, v);
    }
    message(ui, d, cx, &name);
    if matches!(spec.field, Field::Real { .. }) {
        tolerance_row(ui, d, cx, spec);
    }
}

/// Width of a tolerance box, points.
const TOLERANCE_WIDTH: f32 = 96.0;

/// The accessible name of the tolerance box of the parameter `section.key`.
pub fn tolerance_label(name: &str) -> String {
    format!("tolerance of {name}")
}

/// A real parameter's fabrication tolerance under its slider: its text (`10%`, `0.2 mm`,
/// `10% uniform`), applied whole when committed through the parser of parameter files, or
/// refused as typed with the parser's message under it.
fn tolerance_row(ui: &mut Ui, d: &mut Design, cx: &PanelContext, spec: &ParamSpec) {
    let name = spec.name();
    let Some(tol) = d.params.tolerance.get(&name) else {
        return;
    };
    let key = format!("{}.{name}", crate::model::tolerance::SECTION);
    let hover = format!(
        "{key}: how far {name} may lie from its value in a robot as built — relative (10%), \
         absolute ({}), optionally uniform (10% uniform; normal is the default); 0: exact",
        match spec.unit {
            "" => "0.05".to_string(),
            unit => format!("0.2 {unit}"),
        }
    );
    ui.horizontal(|ui| {
        ui.add_space(12.0);
        ui.label(RichText::new("± as built").small())
            .on_hover_text(&hover);
        let text = d
            .refused(&key)
            .map_or_else(|| tol.text(spec), |r| r.typed.clone());
        let (b, typed) = text_box(ui, ui.scope_id().with(&key), &text, TOLERANCE_WIDTH);
        let b = b.on_hover_text(&hover);
        let accessible = tolerance_label(&name);
        ui.ctx()
            .accesskit_node_builder(b.id, |n| n.set_label(accessible));
        if let Some(typed) = typed {
            set_tolerance(d, spec, &typed);
        }
    });
    message(ui, d, cx, &key);
}

/// Sets the tolerance of `spec` from its text if the parser of parameter files reads it;
/// else keeps the design and records the parser's message under the control.
pub fn set_tolerance(d: &mut Design, spec: &ParamSpec, text: &str) {
    let name = spec.name();
    let key = format!("{}.{name}", crate::model::tolerance::SECTION);
    let mut t = d.params.tolerance.clone();
    match t.set_text(&name, text) {
        Ok(()) => {
            d.params.tolerance = t;
            d.accept(&key);
        }
        Err(e) => {
            d.refuse(key, Refused::new(text, e.to_string()));
        }
    }
}

/// A unit as shown beside a value: "–" for a dimensionless one (as the parameter table writes
/// it), so that every value carries one.
pub fn unit_text(unit: &str) -> &str {
    if unit.is_empty() { "–" } else { unit }
}

/// Sets one numeric parameter if the gate accepts it as it is (a whole number where one is
/// expected); else keeps the design and records the gate's message next to the control.
pub fn set_param(d: &mut Design, name: &str, v: f64) {
    match d.params.with_value(name, v) {
        Ok(p) => {
            d.params = p;
            d.accept(name);
        }
        Err(e) => {
            d.refuse(name, Refused::new(format_value(v), e.to_string()));
        }
    }
}

/// The snap order as six numbers; a change that is not a permutation is refused.
fn snap_order(ui: &mut Ui, d: &mut Design, cx: &PanelContext, spec: &ParamSpec) {
    let Field::Order { get, set, .. } = spec.field else {
        return;
    };
    let mut order = get(&d.params);
    ui.add(egui::Label::new(spec.label()).wrap())
        .on_hover_text(format!(
            "{}: {} ({})",
            spec.name(),
            spec.doc,
            spec.range_text()
        ));
    ui.horizontal(|ui| {
        let mut changed = false;
        for (k, c) in order.iter_mut().enumerate() {
            changed |= ui
                .add(egui::DragValue::new(c).range(1..=6).speed(0.05))
                .on_hover_text(format!("cell deployed {}{}", k + 1, ordinal(k + 1)))
                .changed();
        }
        if changed {
            let mut p = d.params.clone();
            set(&mut p, order);
            match p.validate() {
                Ok(()) => {
                    d.params = p;
                    d.accept(&spec.name());
                }
                Err(e) => {
                    d.refuse(
                        spec.name(),
                        Refused::new(format!("{order:?}"), e.to_string()),
                    );
                }
            }
        }
    });
    message(ui, d, cx, &spec.name());
}

fn ordinal(n: usize) -> &'static str {
    match n {
        1 => "st",
        2 => "nd",
        3 => "rd",
        _ => "th",
    }
}

fn gait(ui: &mut Ui, d: &mut Design, v: &mut ViewState, cx: &PanelContext) {
    ui.horizontal(|ui| {
        for g in Gait::ALL {
            if ui
                .selectable_label(d.gait == g, g.name())
                .on_hover_text(gait_help(g))
                .clicked()
            {
                d.gait = g;
                v.playback.showing = Showing::Crawl;
                v.playback.t_s = 0.0;
            }
        }
    });
    let label = ui.label("N  crawl cycles").id;
    ui.horizontal(|ui| {
        let mut n = d.cycles;
        // The slider spans the cycles one watches or records; up to Cycles::MAX are typed (the
        // slider shows those at its end, unclamped).
        let slider_width = (ui.available_width() - BOX_WIDTH - 90.0).clamp(80.0, 220.0);
        ui.spacing_mut().slider_width = slider_width;
        let r = ui
            .add(
                Slider::new(&mut n, EXPLORE_CYCLES)
                    .show_value(false)
                    .clamping(SliderClamping::Never),
            )
            .labelled_by(label)
            .on_hover_text(format!(
                "the slider spans {}–{} cycles; type up to {}",
                EXPLORE_CYCLES.start(),
                EXPLORE_CYCLES.end(),
                Cycles::MAX
            ));
        if r.changed() {
            d.cycles = n;
            d.accept("cycles");
        }
        let text = d
            .refused("cycles")
            .map_or_else(|| d.cycles.to_string(), |r| r.typed.clone());
        let (b, typed) = number_box(ui, ui.scope_id().with("cycles"), &text, BOX_WIDTH);
        b.labelled_by(label);
        ui.label("cycles");
        let typed = typed.map(|t| match t {
            Typed::Value(x) => parse_whole(&format_value(x)).map_err(|why| (format_value(x), why)),
            Typed::Refused { text, why } => Err((text, WholeError::Number(why))),
        });
        match typed.map(|t| t.map(|n| (n, Cycles::try_from(n)))) {
            Some(Ok((_, Ok(n)))) => {
                d.cycles = n.get();
                d.accept("cycles");
            }
            Some(Ok((n, Err(e)))) => {
                d.refuse("cycles", Refused::new(n.to_string(), e.to_string()));
            }
            Some(Err((text, why))) => {
                d.refuse("cycles", Refused::new(text, format!("cycles = {why}")));
            }
            None => {}
        }
    });
    message(ui, d, cx, "cycles");
    let p = &mut v.playback;
    ui.horizontal_wrapped(|ui| {
        let play = if p.playing && p.showing == Showing::Crawl {
            "Pause"
        } else {
            "Play"
        };
        if ui.button(play).on_hover_text("Space").clicked() {
            p.toggle(cx.duration_s);
        }
        if ui
            .button("Step back")
            .on_hover_text("step back (←)")
            .clicked()
        {
            p.step(false, cx.duration_s);
        }
        if ui
            .button("Step")
            .on_hover_text("step forward (→)")
            .clicked()
        {
            p.step(true, cx.duration_s);
        }
        if ui.button("Rewind").on_hover_text("rewind (Home)").clicked() {
            p.rewind();
        }
    });
    let mut t = p.t_s;
    if ui
        .add(
            Slider::new(&mut t, 0.0..=cx.duration_s.max(1e-3))
                .text("time")
                .suffix(" s"),
        )
        .changed()
    {
        p.t_s = t;
        p.showing = Showing::Crawl;
    }
    ui.add(
        Slider::new(&mut p.speed, SPEEDS)
            .logarithmic(true)
            .text("speed")
            .suffix("×"),
    )
    .on_hover_text("simulation seconds per real second (the servo turns at its real speed at 1×)");
}

fn gait_help(g: Gait) -> String {
    let steps: Vec<String> = (1..=4)
        .map(|k| {
            let (l, r) = g.step_deg(k);
            format!("({l:.0}°, {r:.0}°)")
        })
        .collect();
    format!("Table 1, {} gait: {}", g.name(), steps.join(", "))
}

/// "1 cycle", "3 cycles".
pub fn cycles_text(n: usize) -> String {
    if n == 1 {
        "1 cycle".into()
    } else {
        format!("{n} cycles")
    }
}

/// The recording form: the current gait and N cycles through `peri record`'s own code.
/// The record form; `route`: the 3D view shows the drive tab's route, of so many cycles (it is
/// what is recorded).
fn record(
    ui: &mut Ui,
    d: &Design,
    forms: &mut Forms,
    cx: &PanelContext,
    route: Option<usize>,
    out: &mut Vec<Command>,
) {
    use crate::record::limits;
    use crate::scene::camera::CameraChoice;
    let f = &mut forms.record;
    ui.horizontal(|ui| {
        let label = ui.label("file");
        ui.add(egui::TextEdit::singleline(&mut f.out).desired_width(170.0))
            .labelled_by(label.id)
            .on_hover_text(
                cx.record_note
                    .unwrap_or("FILE.gif, FILE.mp4 (needs ffmpeg) or DIR/ for numbered PNG files"),
            );
    });
    if let Some(note) = cx.record_note {
        ui.add(egui::Label::new(RichText::new(note).small().weak()).wrap());
    }
    ui.horizontal_wrapped(|ui| {
        ui.add(
            egui::DragValue::new(&mut f.width)
                .range(limits::SIDE_PX)
                .suffix(" px"),
        )
        .on_hover_text("width");
        ui.label("×");
        ui.add(
            egui::DragValue::new(&mut f.height)
                .range(limits::SIDE_PX)
                .suffix(" px"),
        )
        .on_hover_text("height");
        ui.add(
            egui::DragValue::new(&mut f.fps)
                .range(limits::FPS)
                .suffix(" fps"),
        )
        .on_hover_text("frames per second (a GIF takes 1, 2, 4, 5, 10, 20, 25 or 50)");
    });
    ui.horizontal_wrapped(|ui| {
        egui::ComboBox::from_label("camera")
            .selected_text(f.camera.name())
            .show_ui(ui, |ui| {
                for c in CameraChoice::ALL {
                    ui.selectable_value(&mut f.camera, c, c.name());
                }
            });
        // Down to 0, which the recorder refuses with its message: any slowdown above it is
        // allowed, however small.
        ui.add(
            egui::DragValue::new(&mut f.slowdown)
                .range(0.0..=limits::MAX_SLOWDOWN)
                .speed(0.1)
                .prefix("slowdown ")
                .suffix("×"),
        )
        .on_hover_text("play this many times slower than real time");
    });
    ui.checkbox(&mut f.overlay, "caption (time, φL, φR, cycle, step)");
    match &cx.recording {
        Some(RecordingProgress { frames, out: file }) => {
            ui.add(egui::ProgressBar::new(frames.fraction()).text(format!(
                "{}/{} frames to {}",
                frames.done,
                frames.total,
                shown(&file.display().to_string())
            )));
            if ui.button("Cancel recording").clicked() {
                out.push(Command::CancelRecording);
            }
        }
        None => {
            let what = match route {
                Some(n) => format!("Record the route, {}", cycles_text(n)),
                None => format!("Record {} gait, {}", d.gait.name(), cycles_text(d.cycles)),
            };
            if ui.button(what).clicked() {
                out.push(Command::StartRecording);
            }
        }
    }
}

/// "Fit to measurements…": the measurement file, the free parameters, Fit or the progress
/// with Cancel, and the last fit's outcome.
fn fit_form(ui: &mut Ui, forms: &mut Forms, cx: &PanelContext, out: &mut Vec<Command>) {
    let f = &mut forms.fit;
    ui.label(RichText::new("Fit to measurements").strong());
    ui.horizontal(|ui| {
        let label = ui.label("measured");
        ui.add(egui::TextEdit::singleline(&mut f.measurements).desired_width(170.0))
            .labelled_by(label.id)
            .on_hover_text("CSV with header gait,step,x_mm,y_mm (as `peri validate` reads)");
    });
    ui.horizontal(|ui| {
        let label = ui.label("free");
        ui.add(egui::TextEdit::singleline(&mut f.free).desired_width(170.0))
            .labelled_by(label.id)
            .on_hover_text("parameters to fit, comma-separated section.key (real-valued ones)");
    });
    ui.horizontal(|ui| {
        let label = ui.label("noise");
        ui.add(
            egui::TextEdit::singleline(&mut f.noise)
                .desired_width(80.0)
                .hint_text("1 % of travel"),
        )
        .labelled_by(label.id)
        .on_hover_text(
            "the measurements' noise: the standard deviation of each measured coordinate, as \
             `peri fit --noise-mm`; the fit explains the measurements where its RMS residual is \
             at most 3 times it. Empty: 1 % of the largest measured travel (at least 0.01 mm)",
        );
        ui.label("mm");
    });
    match cx.fitting {
        Some(p) => {
            ui.add(
                egui::ProgressBar::new(p.fraction())
                    .text(format!("{} of at most {} evaluations", p.done, p.total)),
            );
            if ui.button("Cancel fit").clicked() {
                out.push(Command::CancelFit);
            }
        }
        None => {
            if ui
                .button("Fit")
                .on_hover_text("fit, then load the fitted design (Ctrl+Z: undo)")
                .clicked()
            {
                out.push(Command::Fit {
                    measurements: f.measurements.clone(),
                    free: f.free.clone(),
                    noise: f.noise.clone(),
                });
            }
        }
    }
    if let Some(last) = &f.last {
        let text = RichText::new(last.text.as_str()).small();
        ui.label(if last.is_error() {
            text.color(ui.visuals().error_fg_color)
        } else {
            text
        });
    }
}

fn file(ui: &mut Ui, d: &mut Design, cx: &PanelContext, out: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        let label = ui.label("path");
        ui.add(egui::TextEdit::singleline(&mut d.file_path).desired_width(180.0))
            .labelled_by(label.id);
    });
    ui.horizontal_wrapped(|ui| {
        if ui
            .button("Open")
            .on_hover_text("open the path above (Ctrl+O)")
            .clicked()
        {
            out.push(Command::Open(d.file_path.clone()));
        }
        if ui
            .button("Save")
            .on_hover_text("save to the path above (Ctrl+S)")
            .clicked()
        {
            out.push(Command::Save(d.file_path.clone()));
        }
        if ui.button("Reload").on_hover_text("Ctrl+L").clicked() {
            out.push(Command::Open(d.file_path.clone()));
        }
    });
    ui.horizontal_wrapped(|ui| {
        let idle = !cx.dialog_open;
        for (kind, label, hover) in [
            (
                DialogKind::Open,
                "Open…",
                "choose a file in the desktop's file dialog",
            ),
            (
                DialogKind::Save,
                "Save as…",
                "choose where to save in the desktop's file dialog",
            ),
        ] {
            if ui
                .add_enabled(idle, egui::Button::new(label))
                .on_hover_text(hover)
                .clicked()
            {
                out.push(Command::Dialog(kind));
            }
        }
        if !idle {
            ui.spinner();
        }
    });
    if ui
        .button("Copy link")
        .on_hover_text(
            "copy a link to this design — every parameter that differs from the defaults, the \
             servo angles, gait and camera — to the clipboard (open it with `peri --link URL` \
             or in the browser)",
        )
        .clicked()
    {
        out.push(Command::CopyLink);
    }
}
