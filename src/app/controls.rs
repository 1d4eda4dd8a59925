//! The left panel: servo angles, the prominent friction and bellows sliders, every other
//! parameter (from the parameter table: range, unit, reset value), the gait, playback and the
//! parameter file.

use super::playback::{SPEEDS, Showing};
use super::studio::Studio;
use crate::cli::input::read_text;
use crate::model::params::{Field, PARAMS, ParamSpec, Params};
use crate::model::robot::Gait;
use crate::sim::MAX_CYCLES;
use egui::{RichText, Slider, SliderClamping, Ui};

/// The parameters shown as prominent sliders at the top; the rest are under "All parameters".
const PROMINENT: [&str; 2] = ["feet.mu", "bellows.stiffness_n_per_m"];

pub fn ui(st: &mut Studio, ui: &mut Ui, duration_s: f64) {
    ui.heading("Servos");
    servos(st, ui);
    ui.separator();
    ui.heading("Design");
    for name in PROMINENT {
        if let Some(spec) = ParamSpec::find(name) {
            param_slider(st, ui, spec);
        }
    }
    egui::CollapsingHeader::new("All parameters")
        .default_open(false)
        .show(ui, |ui| {
            for spec in PARAMS
                .iter()
                .filter(|s| !PROMINENT.contains(&s.name().as_str()))
            {
                match spec.field {
                    Field::Order { .. } => snap_order(st, ui, spec),
                    _ => param_slider(st, ui, spec),
                }
            }
        });
    if ui
        .button("Reset to defaults")
        .on_hover_text("every parameter back to the built-in defaults")
        .clicked()
    {
        st.params = Params::defaults();
        st.refused.clear();
        st.request();
        st.say("parameters reset to the defaults", false);
    }
    ui.separator();
    ui.heading("Gait and playback");
    gait(st, ui, duration_s);
    ui.separator();
    ui.heading("Record");
    record(st, ui);
    ui.separator();
    ui.heading("Parameter file");
    file(st, ui);
}

/// The recording form: the current gait and N cycles through `peri record`'s own code.
fn record(st: &mut Studio, ui: &mut Ui) {
    use crate::scene::camera::CameraChoice;
    let f = &mut st.record_form;
    ui.horizontal(|ui| {
        let label = ui.label("file");
        ui.add(egui::TextEdit::singleline(&mut f.out).desired_width(170.0))
            .labelled_by(label.id)
            .on_hover_text("FILE.gif, FILE.mp4 (needs ffmpeg) or DIR/ for numbered PNG files");
    });
    ui.horizontal(|ui| {
        ui.add(
            egui::DragValue::new(&mut f.width)
                .range(16..=8192)
                .suffix(" px"),
        )
        .on_hover_text("width");
        ui.label("×");
        ui.add(
            egui::DragValue::new(&mut f.height)
                .range(16..=8192)
                .suffix(" px"),
        )
        .on_hover_text("height");
        ui.add(
            egui::DragValue::new(&mut f.fps)
                .range(1..=120)
                .suffix(" fps"),
        )
        .on_hover_text("frames per second (a GIF takes 1, 2, 4, 5, 10, 20, 25 or 50)");
    });
    ui.horizontal(|ui| {
        egui::ComboBox::from_label("camera")
            .selected_text(f.camera.name())
            .show_ui(ui, |ui| {
                for c in CameraChoice::ALL {
                    ui.selectable_value(&mut f.camera, c, c.name());
                }
            });
        ui.add(
            egui::DragValue::new(&mut f.slowdown)
                .range(0.01..=1000.0)
                .speed(0.1)
                .prefix("slowdown ")
                .suffix("×"),
        )
        .on_hover_text("play this many times slower than real time");
    });
    ui.checkbox(&mut f.overlay, "caption (time, φL, φR, cycle, step)");
    match &st.recording {
        Some(r) => {
            let (done, total) = r.progress();
            let frac = if total > 0 {
                done as f32 / total as f32
            } else {
                0.0
            };
            ui.add(
                egui::ProgressBar::new(frac)
                    .text(format!("{done}/{total} frames to {}", r.out.display())),
            );
            if ui.button("Cancel recording").clicked() {
                r.cancel();
            }
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        None => {
            if ui
                .button(format!(
                    "Record {} gait, {} cycles",
                    st.gait.name(),
                    st.cycles
                ))
                .clicked()
            {
                start_recording(st);
            }
        }
    }
}

/// Starts a recording of the current gait and cycles with the form's settings.
pub fn start_recording(st: &mut Studio) {
    let f = &st.record_form;
    let spec = crate::record::animation::RecordSpec {
        params: st.params.clone(),
        gait: st.gait,
        cycles: st.cycles,
        fps: f.fps,
        width: f.width,
        height: f.height,
        camera: f.camera,
        slowdown: f.slowdown,
        overlay: f.overlay,
        out: std::path::PathBuf::from(f.out.trim()),
    };
    match super::recorder::Recording::start(spec, std::sync::Arc::clone(&st.wake)) {
        Ok(r) => {
            st.say(format!("recording {}…", r.out.display()), false);
            st.recording = Some(r);
        }
        Err(e) => st.say(format!("cannot record: {e}"), true),
    }
}

/// Shows a refused value's message (or the model's error for this control) under it.
fn message(st: &Studio, ui: &mut Ui, key: &str) {
    let msg = st.refused.get(key).map(|(_, m)| m.clone()).or_else(|| {
        st.sim_error()
            .filter(|e| e.fields.iter().any(|f| f == key))
            .map(|e| e.message)
    });
    if let Some(m) = msg {
        ui.label(RichText::new(m).color(ui.visuals().error_fg_color).small());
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

fn servos(st: &mut Studio, ui: &mut Ui) {
    let max = crate::model::robot::Robot::new(&st.params)
        .tower
        .max_phi()
        .to_degrees();
    for (i, (key, label)) in [("phi_l", "φL left servo"), ("phi_r", "φR right servo")]
        .into_iter()
        .enumerate()
    {
        let mut v = st.refused.get(key).map_or(st.phi_deg[i], |r| r.0);
        let r = ui
            .add(
                Slider::new(&mut v, 0.0..=max)
                    .text(label)
                    .suffix("°")
                    .clamping(SliderClamping::Never)
                    .step_by(0.5),
            )
            .on_hover_text(format!(
                "servo angle, 0..={max:.0}° (six cells of {:.1}° each); double-click: 0°",
                max / 6.0
            ));
        let v = if double_clicked(ui, &r) {
            Some(0.0)
        } else {
            r.changed().then_some(v)
        };
        if let Some(v) = v {
            set_servo(st, i, v);
        }
        message(st, ui, key);
    }
    ui.horizontal(|ui| {
        ui.checkbox(&mut st.lock_servos, "move together");
        if ui
            .button("φR = 2 φL")
            .on_hover_text("turns left, as the left gait of Table 1")
            .clicked()
        {
            set_servo(st, 1, 2.0 * st.phi_deg[0]);
        }
        if ui
            .button("φL = 2 φR")
            .on_hover_text("turns right, as the right gait of Table 1")
            .clicked()
        {
            set_servo(st, 0, 2.0 * st.phi_deg[1]);
        }
    });
}

/// Sets servo `i` (0 left, 1 right) to `deg` if the model accepts it (and the other one too
/// when they move together); else shows the model's message.
pub fn set_servo(st: &mut Studio, i: usize, deg: f64) {
    let key = ["phi_l", "phi_r"][i];
    let robot = crate::model::robot::Robot::new(&st.params);
    match robot.servo_rad(key, deg) {
        Ok(_) => {
            st.refused.remove(key);
            let delta = deg - st.phi_deg[i];
            st.phi_deg[i] = deg;
            if st.lock_servos {
                let other = st.phi_deg[1 - i] + delta;
                if robot.servo_rad(key, other).is_ok() {
                    st.phi_deg[1 - i] = other;
                }
            }
            st.playback.showing = Showing::Pose;
            st.playback.playing = false;
            st.request();
        }
        Err(e) => {
            st.refused.insert(key.into(), (deg, e));
        }
    }
}

/// A slider for one numeric parameter: its range from the table (given the others), its unit,
/// typed values outside refused with the model's message, double-click resets the default.
fn param_slider(st: &mut Studio, ui: &mut Ui, spec: &ParamSpec) {
    let name = spec.name();
    let (Some((lo, hi)), Some(current), Some(default)) = (
        spec.bounds(&st.params),
        spec.get(&st.params),
        spec.default_value(),
    ) else {
        return;
    };
    let mut v = st.refused.get(&name).map_or(current, |r| r.0);
    let unit = if spec.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", spec.unit)
    };
    let mut slider = Slider::new(&mut v, lo..=hi)
        .text(spec.key)
        .suffix(unit.clone())
        .clamping(SliderClamping::Never)
        .logarithmic(lo > 0.0 && hi / lo >= 100.0);
    if matches!(spec.field, Field::Integer { .. }) {
        slider = slider.integer();
    }
    let r = ui.add(slider).on_hover_text(format!(
        "{}: {}\nallowed {} — {}\ndefault {default}{unit}; double-click to reset",
        name,
        spec.doc,
        spec.range_text(),
        spec.range_why
    ));
    let v = if double_clicked(ui, &r) {
        Some(default)
    } else {
        r.changed().then_some(v)
    };
    if let Some(v) = v {
        set_param(st, &name, v);
    }
    message(st, ui, &name);
}

/// Sets one numeric parameter if the gate accepts it; else keeps the model as it is and shows
/// the gate's message next to the control.
pub fn set_param(st: &mut Studio, name: &str, v: f64) {
    match st.params.with_value(name, v) {
        Ok(p) => {
            st.params = p;
            st.refused.remove(name);
            st.request();
        }
        Err(e) => {
            st.refused.insert(name.to_string(), (v, e.to_string()));
        }
    }
}

/// The snap order as six numbers; a change that is not a permutation is refused.
fn snap_order(st: &mut Studio, ui: &mut Ui, spec: &ParamSpec) {
    let Field::Order { get, set, .. } = spec.field else {
        return;
    };
    let mut order = get(&st.params);
    ui.horizontal(|ui| {
        let label = ui.label("snap_order");
        let label_id = label.id;
        label.on_hover_text(format!(
            "{}: {} ({})",
            spec.name(),
            spec.doc,
            spec.range_text()
        ));
        let mut changed = false;
        for (k, c) in order.iter_mut().enumerate() {
            changed |= ui
                .add(egui::DragValue::new(c).range(1..=6).speed(0.05))
                .labelled_by(label_id)
                .on_hover_text(format!("cell deployed {}{}", k + 1, ordinal(k + 1)))
                .changed();
        }
        if changed {
            let mut p = st.params.clone();
            set(&mut p, order);
            match p.validate() {
                Ok(()) => {
                    st.params = p;
                    st.refused.remove(&spec.name());
                    st.request();
                }
                Err(e) => {
                    st.refused.insert(spec.name(), (0.0, e.to_string()));
                }
            }
        }
    });
    message(st, ui, &spec.name());
}

fn ordinal(n: usize) -> &'static str {
    match n {
        1 => "st",
        2 => "nd",
        3 => "rd",
        _ => "th",
    }
}

fn gait(st: &mut Studio, ui: &mut Ui, duration_s: f64) {
    ui.horizontal(|ui| {
        for g in Gait::ALL {
            if ui
                .selectable_label(st.gait == g, g.name())
                .on_hover_text(gait_help(g))
                .clicked()
            {
                st.gait = g;
                st.playback.showing = Showing::Crawl;
                st.playback.t_s = 0.0;
                st.request();
            }
        }
    });
    let mut cycles = st.cycles;
    let r = ui.add(
        Slider::new(&mut cycles, 1..=20)
            .text("crawl cycles N")
            .clamping(SliderClamping::Never),
    );
    if r.changed() {
        if (1..=MAX_CYCLES).contains(&cycles) {
            st.cycles = cycles;
            st.refused.remove("cycles");
            st.request();
        } else {
            st.refused.insert(
                "cycles".into(),
                (
                    cycles as f64,
                    format!("cycles = {cycles}: allowed 1..={MAX_CYCLES}"),
                ),
            );
        }
    }
    message(st, ui, "cycles");
    ui.horizontal(|ui| {
        let play = if st.playback.playing && st.playback.showing == Showing::Crawl {
            "Pause"
        } else {
            "Play"
        };
        if ui.button(play).on_hover_text("Space").clicked() {
            st.playback.toggle(duration_s);
        }
        if ui
            .button("Step back")
            .on_hover_text("step back (←)")
            .clicked()
        {
            st.playback.step(false, duration_s);
        }
        if ui
            .button("Step")
            .on_hover_text("step forward (→)")
            .clicked()
        {
            st.playback.step(true, duration_s);
        }
        if ui.button("Rewind").on_hover_text("rewind (Home)").clicked() {
            st.playback.rewind();
        }
    });
    let mut t = st.playback.t_s;
    if ui
        .add(
            Slider::new(&mut t, 0.0..=duration_s.max(1e-3))
                .text("time")
                .suffix(" s"),
        )
        .changed()
    {
        st.playback.t_s = t;
        st.playback.showing = Showing::Crawl;
    }
    ui.add(
        Slider::new(&mut st.playback.speed, SPEEDS)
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

fn file(st: &mut Studio, ui: &mut Ui) {
    ui.horizontal(|ui| {
        let label = ui.label("path");
        ui.add(egui::TextEdit::singleline(&mut st.file_path).desired_width(180.0))
            .labelled_by(label.id);
    });
    ui.horizontal(|ui| {
        if ui
            .button("Open")
            .on_hover_text("open the path above (Ctrl+O)")
            .clicked()
        {
            open(st);
        }
        if ui
            .button("Save")
            .on_hover_text("save to the path above (Ctrl+S)")
            .clicked()
        {
            save(st);
        }
        if ui.button("Reload").on_hover_text("Ctrl+L").clicked() {
            open(st);
        }
    });
    ui.horizontal(|ui| {
        let idle = st.dialog.is_none();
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
                st.dialog = Some(Dialog::start(kind, &st.file_path, st.wake.clone()));
            }
        }
        if !idle {
            ui.spinner();
        }
    });
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogKind {
    Open,
    Save,
}

/// A native file dialog (the `rfd` crate: the XDG desktop portal) on its own thread, so the
/// window keeps drawing while it is open. Where no portal answers, it returns nothing and the
/// path field stays the way to name a file.
pub struct Dialog {
    kind: DialogKind,
    rx: std::sync::mpsc::Receiver<Option<std::path::PathBuf>>,
}

impl Dialog {
    fn start(
        kind: DialogKind,
        current: &str,
        wake: std::sync::Arc<dyn Fn() + Send + Sync>,
    ) -> Dialog {
        let (tx, rx) = std::sync::mpsc::channel();
        let current = std::path::PathBuf::from(current.trim());
        std::thread::spawn(move || {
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
            let chosen = match kind {
                DialogKind::Open => d.pick_file(),
                DialogKind::Save => d.save_file(),
            };
            let _ = tx.send(chosen);
            wake();
        });
        Dialog { kind, rx }
    }
}

/// Takes the answer of an open file dialog: opens or saves the chosen file.
pub fn poll_dialog(st: &mut Studio) {
    let Some(d) = &st.dialog else { return };
    let answer = match d.rx.try_recv() {
        Ok(a) => a,
        Err(std::sync::mpsc::TryRecvError::Empty) => return,
        Err(std::sync::mpsc::TryRecvError::Disconnected) => None,
    };
    let kind = d.kind;
    st.dialog = None;
    match answer {
        Some(path) => {
            st.file_path = path.display().to_string();
            match kind {
                DialogKind::Open => open(st),
                DialogKind::Save => save(st),
            }
        }
        None => st.say(
            "no file chosen (where no file dialog can be shown, type the path and use Open / Save)",
            false,
        ),
    }
}

/// Reads the parameter file over the defaults, as `peri --params` does.
pub fn open(st: &mut Studio) {
    let path = std::path::PathBuf::from(st.file_path.trim());
    let loaded = read_text("file", &path)
        .map_err(|e| e.to_string())
        .and_then(|text| {
            Params::load(Some((&path.display().to_string(), &text)), &[]).map_err(|e| e.to_string())
        });
    match loaded {
        Ok(p) => {
            st.params = p;
            st.refused.clear();
            st.request();
            st.say(format!("opened {}", path.display()), false);
        }
        Err(e) => st.say(format!("cannot open: {e}"), true),
    }
}

/// Writes the parameters as TOML, atomically (the format `peri --params` reads).
pub fn save(st: &mut Studio) {
    let path = std::path::PathBuf::from(st.file_path.trim());
    let text = st.params.to_toml_string();
    match crate::record::atomic::write_file(&path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())
    }) {
        Ok(()) => st.say(format!("saved {}", path.display()), false),
        Err(e) => st.say(format!("cannot save {}: {e}", path.display()), true),
    }
}
