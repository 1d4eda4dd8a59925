//! The window's UI driven like a user with egui_kittest (no window or GPU for the 3D view; the
//! UI itself is rendered for the snapshot images): sliders found by role and label, typed
//! values, a file round trip, playback, recovery from a panic in the simulation thread, the
//! plot panel's tabs, click-to-load with undo, and keys that must not lose work.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use peri::app::Studio;
use peri::app::command::WindowRequest;
use peri::app::platform::{
    Content, DialogKind, Event, FitJob, Platform, PlatformError, Progress, RecordingProgress,
};
use peri::app::playback::Showing;
use peri::desktop::Native;
use peri::figures::{FigureId, Item, MarkKind, Pick};
use peri::model::params::Params;
use peri::record::animation::RecordSpec;
use peri::sim::Sim;
use peri::sim::{Inputs, Model};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Labels of the servo controls.
const PHI_L: &str = "φL  left servo";
const PHI_R: &str = "φR  right servo";
const MU: &str = "μ  feet friction";
const K_B: &str = "k_b  bellows stiffness";

/// UI snapshot images live with the other reference images; `UPDATE_SNAPSHOTS=1` rewrites
/// them. Thresholds set on lavapipe (the CI adapter): a pixel differs beyond egui_kittest's
/// default colour threshold, and at most 0.5 % of the 1280×800 pixels may.
fn snapshot_options() -> egui_kittest::SnapshotOptions {
    egui_kittest::SnapshotOptions::new()
        .output_path(concat!(env!("CARGO_MANIFEST_DIR"), "/screenshots"))
        .max_failed_pixels(5120)
}

fn harness() -> Harness<'static, Studio> {
    harness_with(peri::sim::model())
}

/// The window with its snapshots computed by `model`.
fn harness_with(model: Model) -> Harness<'static, Studio> {
    let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(|| {});
    let studio = Studio::with_model(Params::defaults(), Box::new(Native::new(wake)), model);
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .with_step_dt(1.0 / 60.0)
        .build_ui_state(|ui, st: &mut Studio| st.ui(ui), studio)
}

/// Types `text` into the number box labelled `label` and presses Enter.
fn type_into(h: &mut Harness<'_, Studio>, label: &str, text: &str) {
    let node = h.get_by_role_and_label(Role::TextInput, label);
    node.click();
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.step();
    h.get_by_role_and_label(Role::TextInput, label)
        .type_text(text);
    h.step();
    h.key_press(egui::Key::Enter);
    h.step();
    h.step();
}

/// As [`type_into`], for a field that may be scrolled out of view first.
fn type_into_scrolled(h: &mut Harness<'_, Studio>, label: &str, text: &str) {
    h.get_by_role_and_label(Role::TextInput, label)
        .scroll_to_me();
    // Past the scroll's animation.
    for _ in 0..20 {
        h.step();
    }
    type_into(h, label, text);
}

/// Drags the servo sliders to φL, φR (degrees).
fn set_servos(h: &mut Harness<'_, Studio>, phi_l: f64, phi_r: f64) {
    h.get_by_role_and_label(Role::Slider, PHI_L)
        .set_value_accesskit(phi_l);
    h.step();
    h.get_by_role_and_label(Role::Slider, PHI_R)
        .set_value_accesskit(phi_r);
    h.step();
}

/// Sets the number box (a drag value) showing `from` to `to`, as a screen reader does.
fn set_drag_value(h: &mut Harness<'_, Studio>, from: f64, to: f64) {
    h.get_all_by_role(Role::SpinButton)
        .find(|n| n.accesskit_node().numeric_value() == Some(from))
        .unwrap_or_else(|| panic!("no number box showing {from}"))
        .set_value_accesskit(to);
    h.step();
    h.step();
}

/// Waits for the full figure of the tab shown.
fn figure(h: &mut Harness<'_, Studio>, id: FigureId) -> Arc<peri::figures::Figure> {
    step_until(h, &format!("the {} figure", id.name()), |s| {
        s.sim().figure().is_some_and(|f| {
            f.id == id && !f.coarse && f.version >= s.sim().requested_version() - 1
        })
    });
    h.step();
    h.sim_figure(id)
}

trait FigureOf {
    fn sim_figure(&self, id: FigureId) -> Arc<peri::figures::Figure>;
}

impl FigureOf for Harness<'_, Studio> {
    fn sim_figure(&self, id: FigureId) -> Arc<peri::figures::Figure> {
        let f = self.state().sim().figure().unwrap();
        assert_eq!(f.id, id);
        f.figure.clone().unwrap()
    }
}

/// Clicks the screen at `pos`.
fn click_at(h: &mut Harness<'_, Studio>, pos: egui::Pos2) {
    h.hover_at(pos);
    h.step();
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
    }
    h.step();
    h.step();
}

/// Steps frames until `done` holds or 20 s pass (the simulation thread answers in the
/// background, as it does under the window).
fn step_until(h: &mut Harness<'_, Studio>, what: &str, done: impl Fn(&Studio) -> bool) {
    let end = Instant::now() + Duration::from_secs(20);
    while !done(h.state()) {
        assert!(
            Instant::now() < end,
            "timed out waiting for {what} (status: {:?})",
            h.state().status()
        );
        std::thread::sleep(Duration::from_millis(5));
        h.step();
    }
    h.step();
}

fn heading_deg(h: &Harness<'_, Studio>) -> f64 {
    let node = h.get_by_label_contains("heading ψ =");
    let text = node
        .accesskit_node()
        .label()
        .or_else(|| node.value())
        .unwrap_or_default();
    let value = text
        .split('=')
        .nth(1)
        .and_then(|s| s.trim().split('°').next())
        .unwrap_or_else(|| panic!("no heading in {text:?}"));
    value.trim().parse().unwrap()
}

#[test]
fn dragging_phi_r_past_phi_l_turns_left() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    assert_eq!(heading_deg(&h), 0.0);
    h.get_by_role_and_label(Role::Slider, PHI_L)
        .set_value_accesskit(100.0);
    h.step();
    h.get_by_role_and_label(Role::Slider, PHI_R)
        .set_value_accesskit(200.0);
    h.step();
    assert_eq!(h.state().design().phi_deg(), [100.0, 200.0]);
    step_until(&mut h, "the snapshot for (100°, 200°)", |s| {
        s.snapshot()
            .is_some_and(|x| x.inputs.phi_l_deg == 100.0 && x.inputs.phi_r_deg == 200.0)
    });
    let snap = h.state().snapshot().unwrap();
    assert!(snap.pose.dynamic.heading_rad > 0.0, "φR > φL turns left");
    let shown = heading_deg(&h);
    assert!((shown - snap.pose.dynamic.heading_rad.to_degrees()).abs() < 1e-3);
    assert!(shown > 0.0);
    // The slider shows the value it was given.
    let slider = h.get_by_role_and_label(Role::Slider, PHI_R);
    assert_eq!(slider.accesskit_node().numeric_value(), Some(200.0));
    // The plot panel's turning map, full grid, marked at the servo angles now.
    step_until(&mut h, "the turning map at (100°, 200°)", |s| {
        s.sim().figure().is_some_and(|f| {
            !f.coarse
                && f.figure.as_ref().is_ok_and(|f| {
                    f.panels[0]
                        .marks
                        .iter()
                        .any(|m| m.kind == MarkKind::Current && m.at == [100.0, 200.0])
                })
        })
    });
    h.remove_cursor();
    h.step();
    h.snapshot_options("app_turning_left", &snapshot_options());
}

#[test]
fn an_invalid_typed_value_is_refused_with_the_models_message() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let before = h.state().snapshot().unwrap();
    type_into(&mut h, MU, "5");
    let expected = Params::defaults()
        .with_value("feet.mu", 5.0)
        .unwrap_err()
        .to_string();
    h.get_by_label(&expected);
    assert_eq!(
        *h.state().design().params(),
        Params::defaults(),
        "the model is unchanged"
    );
    assert_eq!(h.state().sim().inputs().params, Params::defaults());
    std::thread::sleep(Duration::from_millis(50));
    h.step();
    assert_eq!(h.state().snapshot().unwrap().version, before.version);
    // Typed text is applied whole, never per keystroke: "1,5" is not 1, "0x10" is not 0, and
    // the message echoes exactly what was typed.
    for (typed, shown) in [
        ("1,5", "\"1,5\": not a number"),
        ("0x10", "\"0x10\": not a number"),
        ("NaN", "\"NaN\": not a number"),
    ] {
        type_into(&mut h, MU, typed);
        h.get_by_label_contains(shown);
        assert_eq!(h.state().design().params().feet.mu, 0.51, "{typed}");
    }
    // A servo angle beyond six cells is refused the same way, and reported as typed.
    type_into(&mut h, PHI_L, "400");
    h.get_by_label_contains("phi_l = 400: allowed 0..=300.000 degrees");
    assert_eq!(h.state().design().phi_deg()[0], 0.0);
    type_into(&mut h, PHI_R, "1e308");
    h.get_by_label_contains("phi_r = 1e308: allowed");
    // Cycles: a whole number in range, else refused as typed.
    for (typed, shown) in [
        ("NaN", "cycles = \"NaN\": not a number"),
        ("-1", "cycles = \"-1\": not a whole number"),
        ("5000", "cycles = 5000: allowed 1..=1000"),
    ] {
        type_into(&mut h, "N  crawl cycles", typed);
        h.get_by_label_contains(shown);
        assert_eq!(h.state().design().cycles(), 3, "{typed}");
    }
    // A valid value clears the message and reaches the model.
    type_into(&mut h, MU, "0.3");
    assert!(h.query_by_label(&expected).is_none());
    step_until(&mut h, "the snapshot with μ = 0.3", |s| {
        s.snapshot().is_some_and(|x| x.inputs.params.feet.mu == 0.3)
    });
}

#[test]
fn a_long_typed_number_keeps_the_panels_on_screen() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    type_into(&mut h, MU, "1e308");
    type_into(&mut h, K_B, &"9".repeat(309));
    h.step();
    // The 3D view's toolbar and the readouts are still there, inside the window.
    let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1280.0, 800.0));
    for label in ["controls", "readouts", "plots"] {
        let r = h.get_by_label(label).rect();
        assert!(screen.contains_rect(r), "{label} at {r:?}");
    }
    let heading = h.get_by_label_contains("heading ψ =").rect();
    assert!(
        heading.left() > 700.0 && screen.contains_rect(heading),
        "{heading:?}"
    );
}

#[test]
fn esc_in_a_text_field_cancels_typing_and_never_closes() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let node = h.get_by_role_and_label(Role::TextInput, MU);
    node.click();
    h.step();
    h.get_by_role_and_label(Role::TextInput, MU).type_text("7");
    h.step();
    h.key_press(egui::Key::Escape);
    h.step();
    h.key_press(egui::Key::Escape);
    h.step();
    assert!(
        h.state_mut().take_window_requests().is_empty(),
        "Esc asks nothing of the window"
    );
    assert_eq!(
        h.state().design().params().feet.mu,
        0.51,
        "the edit was cancelled"
    );
    // Ctrl+Q with unsaved changes asks first; Cancel keeps the window.
    h.get_by_role_and_label(Role::Slider, MU)
        .set_value_accesskit(0.3);
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.step();
    h.step();
    h.get_by_label("Save changes?");
    assert!(h.state_mut().take_window_requests().is_empty());
    h.get_by_label("Cancel").click();
    h.step();
    h.step();
    assert!(!h.state().view().confirm_close());
    assert!(h.query_by_label("Save changes?").is_none());
    // Discard closes.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.step();
    h.step();
    h.get_by_label("Discard and close").click();
    h.step();
    assert_eq!(h.state_mut().take_window_requests(), [WindowRequest::Quit]);
}

/// Typed into μ and applied with Enter, the design is unsaved: Ctrl+Q (egui's own quit shortcut
/// as much as the studio's) asks to save, discard or cancel and never closes the window by itself.
#[test]
fn ctrl_q_after_typing_a_value_asks_before_closing() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    type_into(&mut h, MU, "0.7");
    h.step();
    assert_eq!(h.state().design().params().feet.mu, 0.7);
    assert!(h.state().design().unsaved());
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.step();
    let asks_to_close = |h: &Harness<'_, Studio>| {
        h.output()
            .viewport_output
            .values()
            .any(|v| v.commands.contains(&egui::ViewportCommand::Close))
    };
    assert!(!asks_to_close(&h), "Ctrl+Q asked the window to close");
    // egui closes a window on its own quit shortcut (Ctrl+Q) whatever the app would do; the
    // studio has it to itself. (The harness does not deliver that close; the window test
    // `window_e2e::ctrl_q_with_unsaved_changes_asks_before_closing` sees it through X.)
    assert!(
        h.ctx.options(|o| o.quit_shortcuts.is_empty()),
        "egui's own quit shortcut is still on"
    );
    h.step();
    assert!(!asks_to_close(&h));
    h.get_by_label("Save changes?");
    assert!(h.state_mut().take_window_requests().is_empty());
    assert_eq!(
        h.state().design().params().feet.mu,
        0.7,
        "the design is kept"
    );
}

#[test]
fn every_key_press_counts_even_within_one_frame() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    // Straight into the next frame's input (kittest's own key presses run a frame each).
    let press = |key, modifiers| egui::Event::Key {
        key,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers,
    };
    let events = &mut h.input_mut().events;
    events.extend((0..5).map(|_| press(egui::Key::P, egui::Modifiers::COMMAND)));
    events.extend((0..3).map(|_| press(egui::Key::F1, egui::Modifiers::NONE)));
    h.step();
    let shots = h.state_mut().take_window_requests();
    assert_eq!(shots.len(), 5, "{shots:?}");
    let mut names: Vec<String> = shots
        .iter()
        .map(|r| match r {
            WindowRequest::Screenshot(p) => {
                assert!(p.is_absolute());
                p.file_name().unwrap().to_string_lossy().into_owned()
            }
            other => panic!("{other:?}"),
        })
        .collect();
    names.dedup();
    assert_eq!(names.len(), 5, "five different files: {names:?}");
    assert!(names[0].starts_with("peri-screenshot-20"), "{}", names[0]);
    assert!(h.state().view().show_help(), "F1 three times: open");
}

#[test]
fn an_error_caused_by_mu_is_shown_under_mu() {
    // The model, but at μ = 0.42, where the tower does not come to rest.
    let no_rest = || peri::model::tower::TowerError::NoRest {
        settle_s: 30.0,
        hint: "the drive stays just above friction".into(),
    };
    let message = no_rest().to_string();
    let mut h = harness_with(Arc::new(
        move |inputs: &Inputs, superseded: &dyn Fn() -> bool| {
            if inputs.params.feet.mu == 0.42 {
                return Err(no_rest().into());
            }
            peri::analysis::compute(inputs, superseded)
        },
    ));
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    type_into(&mut h, MU, "0.42");
    step_until(&mut h, "the error", |s| s.sim_error().is_some());
    h.step();
    // Under the μ slider and the other parameters the error names (the bellows), not under
    // controls it does not name (the servo speed, the plate mass).
    let mu = h.get_by_role_and_label(Role::Slider, MU).rect();
    let k_b = h.get_by_role_and_label(Role::Slider, K_B).rect();
    let under: Vec<egui::Rect> = h.get_all_by_label(&message).map(|n| n.rect()).collect();
    assert!(
        under
            .iter()
            .any(|m| m.top() > mu.bottom() && m.bottom() < k_b.top()),
        "{under:?}: none between {mu:?} and {k_b:?}"
    );
    assert!(
        under.iter().any(|m| m.top() > k_b.bottom()),
        "and under k_b"
    );
    h.get_by_label("All parameters").click();
    h.step();
    let under: Vec<egui::Rect> = h.get_all_by_label(&message).map(|n| n.rect()).collect();
    for quiet in ["ω  servo speed", "m  plate mass"] {
        let r = h.get_by_role_and_label(Role::Slider, quiet).rect();
        assert!(
            !under
                .iter()
                .any(|m| m.top() >= r.bottom() - 1.0 && m.top() < r.bottom() + 30.0),
            "the message is not under {quiet}"
        );
    }
}

#[test]
fn save_then_open_round_trips_the_parameters() {
    let dir = std::env::temp_dir().join(format!("peri-app-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("design.toml");
    let mut h = harness();
    type_into(&mut h, "path", &path.display().to_string());
    h.get_by_role_and_label(Role::Slider, K_B)
        .set_value_accesskit(20.0);
    h.step();
    assert_eq!(h.state().design().params().bellows.stiffness_n_per_m, 20.0);
    assert!(h.state().design().unsaved());
    h.get_by_label("Save").click();
    step_until(&mut h, "the save", |s| !s.design().unsaved());
    let text = std::fs::read_to_string(&path).unwrap();
    // The file documents itself, and the CLI reads it.
    assert!(text.starts_with("# Peri Studio design"), "{text}");
    assert!(text.contains("assets/peri.toml"));
    let p = Params::load(Some(("design.toml", &text)), &[]).unwrap();
    assert_eq!(p, *h.state().design().params());
    // Back to the defaults, then open the file again.
    h.get_by_label("Reset to defaults").click();
    h.step();
    assert_eq!(*h.state().design().params(), Params::defaults());
    h.get_by_label("Open").click();
    step_until(&mut h, "the file to open", |s| {
        s.design().params().bellows.stiffness_n_per_m == 20.0
    });
    // A broken file is reported and changes nothing.
    std::fs::write(&path, "[feet]\nmu = 7\n").unwrap();
    h.get_by_label("Open").click();
    step_until(&mut h, "the refusal", |s| {
        s.status().is_some_and(|st| st.text.contains("cannot open"))
    });
    assert_eq!(h.state().design().params().bellows.stiffness_n_per_m, 20.0);
    // A FIFO is refused without blocking the UI (nothing ever writes to it).
    let fifo = dir.join("fifo");
    let c = std::ffi::CString::new(fifo.display().to_string()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    type_into(&mut h, "path", &fifo.display().to_string());
    let t0 = Instant::now();
    h.get_by_label("Open").click();
    h.step();
    assert!(
        t0.elapsed() < Duration::from_secs(2),
        "the UI thread did not wait"
    );
    step_until(&mut h, "the FIFO refusal", |s| {
        s.status()
            .is_some_and(|st| st.text.contains("not a regular file"))
    });
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn play_advances_simulation_time_and_space_pauses() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label("Play").click();
    h.step();
    assert_eq!(h.state().view().playback().showing, Showing::Crawl);
    assert!(h.state().view().playback().playing);
    for _ in 0..10 {
        h.step();
    }
    let t = h.state().view().playback().t_s;
    // 10 frames of 1/60 s at 1×.
    assert!(t > 0.1 && t < 0.25, "t = {t}");
    h.key_press(egui::Key::Space);
    h.step();
    assert!(!h.state().view().playback().playing);
    let paused = h.state().view().playback().t_s;
    h.step();
    assert_eq!(h.state().view().playback().t_s, paused);
    h.key_press(egui::Key::ArrowRight);
    h.step();
    assert!(h.state().view().playback().t_s > paused);
    h.key_press(egui::Key::Home);
    h.step();
    assert_eq!(h.state().view().playback().t_s, 0.0);
}

#[test]
fn a_panic_in_the_simulation_thread_is_reported_and_recovered_from() {
    // The model, but for φR = 123°, where it panics.
    let mut h = harness_with(Arc::new(
        |inputs: &Inputs, superseded: &dyn Fn() -> bool| {
            if inputs.phi_r_deg == 123.0 {
                panic!("the model failed at φR = 123°");
            }
            peri::analysis::compute(inputs, superseded)
        },
    ));
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_role_and_label(Role::Slider, PHI_R)
        .set_value_accesskit(123.0);
    h.step();
    step_until(&mut h, "the panic report", |s| !s.sim().panics().is_empty());
    h.get_by_label_contains("the simulation failed (the model failed at φR = 123°)");
    // The window keeps working: a slider change is computed.
    h.get_by_role_and_label(Role::Slider, PHI_R)
        .set_value_accesskit(50.0);
    h.step();
    step_until(&mut h, "a snapshot after the panic", |s| {
        s.snapshot().is_some_and(|x| x.inputs.phi_r_deg == 50.0)
    });
    assert!(h.state().sim_error().is_none());
}

#[test]
fn f1_lists_every_shortcut_and_the_adapter() {
    let mut h = harness();
    h.state_mut().set_adapter("test adapter");
    h.key_press(egui::Key::F1);
    h.step();
    for (key, _) in peri::app::studio::SHORTCUTS {
        h.get_by_label(key);
    }
    h.get_by_label("graphics adapter: test adapter");
}

/// A platform that writes down the files it is asked to read and write, and does nothing else.
struct Witness {
    asked: Arc<Mutex<Vec<String>>>,
}

impl Platform for Witness {
    fn read(&mut self, path: PathBuf) {
        self.note(format!("read {}", path.display()));
    }
    fn write(&mut self, path: PathBuf, _: Content) {
        self.note(format!("write {}", path.display()));
    }
    fn dialog(&mut self, kind: DialogKind, _: &str) -> bool {
        self.note(format!("dialog {kind:?}"));
        true
    }
    fn dialog_open(&self) -> bool {
        false
    }
    fn record(&mut self, spec: RecordSpec) -> Result<(), PlatformError> {
        self.note(format!("record {}", spec.out.display()));
        Ok(())
    }
    fn recording(&self) -> Option<RecordingProgress> {
        None
    }
    fn cancel_recording(&mut self) {}
    fn fit(&mut self, job: FitJob) -> Result<(), PlatformError> {
        self.note(format!("fit {}", job.source));
        Ok(())
    }
    fn fitting(&self) -> Option<Progress> {
        None
    }
    fn cancel_fit(&mut self) {}
    fn poll(&mut self) -> Vec<Event> {
        Vec::new()
    }
    fn local_time(&self) -> peri::io::LocalTime {
        peri::io::LocalTime::Known {
            year: 2025,
            month: 1,
            day: 2,
            hour: 3,
            minute: 4,
            second: 5,
        }
    }
    fn simulation(&self, inputs: Inputs, model: Model) -> Sim {
        Sim::spawn_with(inputs, || {}, model)
    }
}

impl Witness {
    fn note(&self, what: String) {
        self.asked.lock().unwrap().push(what);
    }
}

/// The window on a [`Witness`] platform, with what it was asked, once the first snapshot is in.
fn witnessed() -> (Harness<'static, Studio>, Arc<Mutex<Vec<String>>>) {
    let asked = Arc::new(Mutex::new(Vec::new()));
    let platform = Witness {
        asked: Arc::clone(&asked),
    };
    let studio = Studio::new(Params::defaults(), Box::new(platform));
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .with_step_dt(1.0 / 60.0)
        .build_ui_state(|ui, st: &mut Studio| st.ui(ui), studio);
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    (h, asked)
}

/// The camera once the window has drawn the scene (which frames the robot where asked).
fn drawn_camera(h: &mut Harness<'_, Studio>) -> peri::scene::camera::Camera {
    h.step();
    h.state_mut()
        .build_scene(&mut peri::scene::SceneData::default());
    h.state().view().camera()
}

/// The middle of the 3D view.
fn view_centre(h: &Harness<'_, Studio>) -> egui::Pos2 {
    h.state().view_area().expect("a 3D view").rect.center()
}

/// Drags over the 3D view with `button` (and `modifiers` held), 60 points right and 30 down.
fn drag_view(h: &mut Harness<'_, Studio>, button: egui::PointerButton, modifiers: egui::Modifiers) {
    let a = view_centre(h);
    h.hover_at(a);
    h.step();
    h.event(egui::Event::ModifiersChanged(modifiers));
    h.event(egui::Event::PointerButton {
        pos: a,
        button,
        pressed: true,
        modifiers,
    });
    h.step();
    for k in 1..=6 {
        h.hover_at(a + egui::vec2(10.0, 5.0) * k as f32);
        h.step();
    }
    h.event(egui::Event::PointerButton {
        pos: a + egui::vec2(60.0, 30.0),
        button,
        pressed: false,
        modifiers,
    });
    h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    h.step();
}

/// Turns the mouse wheel over the 3D view.
fn wheel_view(h: &mut Harness<'_, Studio>) {
    h.hover_at(view_centre(h));
    h.step();
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 120.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Wheel,
        modifiers: egui::Modifiers::NONE,
    });
    // egui spreads a wheel's turn over a few frames.
    for _ in 0..30 {
        h.step();
    }
}

/// What each shortcut of the F1 list does, done through the keyboard and the mouse: every row
/// of the list is checked against its effect, and a row without a check here fails.
#[test]
fn every_listed_shortcut_does_what_f1_says() {
    use egui::{Key, Modifiers, PointerButton};
    let ctrl = |h: &Harness<'_, Studio>, key| h.key_press_modifiers(Modifiers::COMMAND, key);
    let file = "peri-design.toml";
    for (shortcut, what) in peri::app::studio::SHORTCUTS {
        let (mut h, asked) = witnessed();
        let asked = move || std::mem::take(&mut *asked.lock().unwrap());
        let playback = |h: &Harness<'_, Studio>| {
            let p = h.state().view().playback();
            (p.showing, p.playing, p.t_s)
        };
        match *shortcut {
            "Space" => {
                h.key_press(Key::Space);
                h.step();
                let (showing, playing, _) = playback(&h);
                assert!(showing == Showing::Crawl && playing, "{what}");
                h.key_press(Key::Space);
                h.step();
                assert!(!playback(&h).1, "{what}: paused");
            }
            "← / →" => {
                h.key_press(Key::ArrowRight);
                h.step();
                let (showing, playing, t) = playback(&h);
                assert!(showing == Showing::Crawl && !playing && t > 0.0, "{what}");
                h.key_press(Key::ArrowLeft);
                h.step();
                assert_eq!(playback(&h).2, 0.0, "{what}");
            }
            "Home" => {
                for _ in 0..3 {
                    h.key_press(Key::ArrowRight);
                }
                h.step();
                assert!(playback(&h).2 > 0.0);
                h.key_press(Key::Home);
                h.step();
                assert_eq!(playback(&h).2, 0.0, "{what}");
            }
            "R" | "double-click" => {
                let framed = drawn_camera(&mut h);
                wheel_view(&mut h);
                assert_ne!(drawn_camera(&mut h), framed, "the wheel moved nothing");
                if *shortcut == "R" {
                    h.key_press(Key::R);
                } else {
                    let at = view_centre(&h);
                    for _ in 0..2 {
                        for pressed in [true, false] {
                            h.event(egui::Event::PointerButton {
                                pos: at,
                                button: PointerButton::Primary,
                                pressed,
                                modifiers: Modifiers::NONE,
                            });
                        }
                    }
                }
                h.step();
                assert_eq!(drawn_camera(&mut h), framed, "{shortcut}: {what}");
            }
            "F1" => {
                h.key_press(Key::F1);
                h.step();
                h.step();
                h.get_by_label("Peri Studio — help (F1)");
                h.key_press(Key::F1);
                h.step();
                h.step();
                assert!(
                    h.query_by_label("Peri Studio — help (F1)").is_none(),
                    "{what}"
                );
            }
            "F3" => {
                h.key_press(Key::F3);
                h.step();
                h.step();
                h.get_by_label("Diagnostics (F3)");
                h.key_press(Key::F3);
                h.step();
                h.step();
                assert!(h.query_by_label("Diagnostics (F3)").is_none(), "{what}");
            }
            "Ctrl+P" => {
                ctrl(&h, Key::P);
                h.step();
                let shot = std::path::absolute("peri-screenshot-20250102-030405.png").unwrap();
                assert_eq!(
                    h.state_mut().take_window_requests(),
                    [WindowRequest::Screenshot(shot)],
                    "{what}"
                );
            }
            "Ctrl+S" => {
                ctrl(&h, Key::S);
                h.step();
                assert_eq!(asked(), [format!("write {file}")], "{what}");
            }
            "Ctrl+O" | "Ctrl+L" => {
                let key = if *shortcut == "Ctrl+O" {
                    Key::O
                } else {
                    Key::L
                };
                ctrl(&h, key);
                h.step();
                assert_eq!(asked(), [format!("read {file}")], "{shortcut}: {what}");
            }
            "Ctrl+Z" => {
                h.get_by_role_and_label(Role::Slider, MU)
                    .set_value_accesskit(0.3);
                h.step();
                h.get_by_label("Reset to defaults").click();
                h.step();
                assert_eq!(*h.state().design().params(), Params::defaults());
                ctrl(&h, Key::Z);
                h.step();
                assert_eq!(h.state().design().params().feet.mu, 0.3, "{what}");
            }
            "Esc" => {
                // Typing cancelled: the box shows the value again, and nothing is applied.
                h.get_by_role_and_label(Role::TextInput, MU).click();
                h.step();
                h.get_by_role_and_label(Role::TextInput, MU).type_text("7");
                h.step();
                h.key_press(Key::Escape);
                h.step();
                h.step();
                assert_eq!(h.state().design().params().feet.mu, 0.51, "{what}");
                // The overlay on top closed: the close prompt over the help.
                h.get_by_role_and_label(Role::Slider, MU)
                    .set_value_accesskit(0.3);
                h.key_press(Key::F1);
                h.step();
                ctrl(&h, Key::Q);
                h.step();
                h.step();
                h.get_by_label("Save changes?");
                h.key_press(Key::Escape);
                h.step();
                h.step();
                assert!(h.query_by_label("Save changes?").is_none(), "{what}");
                assert!(h.state().view().show_help());
                h.key_press(Key::Escape);
                h.step();
                h.step();
                assert!(!h.state().view().show_help(), "{what}");
                assert!(h.state_mut().take_window_requests().is_empty());
            }
            "Ctrl+Q" => {
                ctrl(&h, Key::Q);
                h.step();
                assert_eq!(h.state_mut().take_window_requests(), [WindowRequest::Quit]);
                h.get_by_role_and_label(Role::Slider, MU)
                    .set_value_accesskit(0.3);
                h.step();
                ctrl(&h, Key::Q);
                h.step();
                h.step();
                h.get_by_label("Save changes?");
                assert!(h.state_mut().take_window_requests().is_empty(), "{what}");
            }
            "left drag" => {
                let before = drawn_camera(&mut h);
                drag_view(&mut h, PointerButton::Primary, Modifiers::NONE);
                let after = drawn_camera(&mut h);
                assert!(
                    after.yaw != before.yaw && after.target == before.target,
                    "{what}: {before:?} → {after:?}"
                );
            }
            "right drag / Shift+drag" => {
                for (button, modifiers) in [
                    (PointerButton::Secondary, Modifiers::NONE),
                    (PointerButton::Primary, Modifiers::SHIFT),
                ] {
                    let before = drawn_camera(&mut h);
                    drag_view(&mut h, button, modifiers);
                    let after = drawn_camera(&mut h);
                    assert!(
                        after.target != before.target && after.yaw == before.yaw,
                        "{what} ({button:?}, {modifiers:?}): {before:?} → {after:?}"
                    );
                }
            }
            "wheel" => {
                let before = drawn_camera(&mut h);
                wheel_view(&mut h);
                let after = drawn_camera(&mut h);
                assert!(
                    after.distance < before.distance && after.target == before.target,
                    "{what}: {before:?} → {after:?}"
                );
            }
            "Up arrow" | "Backspace" => {
                h.get_by_label("drive").click();
                h.step();
                step_until(&mut h, "the drive's primitives", |s| {
                    s.sim().drive().is_some_and(|d| d.actions.is_ok())
                });
                h.key_press(Key::ArrowUp);
                h.key_press(Key::ArrowUp);
                h.step();
                assert_eq!(h.state().view().drive().driven(), [0, 0], "{what}");
                assert_eq!(playback(&h).0, Showing::Route, "{what}");
                if *shortcut == "Backspace" {
                    h.key_press(Key::Backspace);
                    h.step();
                    assert_eq!(h.state().view().drive().driven(), [0], "{what}");
                }
            }
            "Delete" => {
                h.get_by_label("drive").click();
                h.step();
                h.get_by_label("circle").click();
                h.step();
                let f = h.state().view().drive().frame().expect("the top view");
                click_at(&mut h, f.to_screen([0.0, 150.0]));
                assert_eq!(h.state().view().drive().obstacles().len(), 1);
                h.key_press(Key::Delete);
                h.step();
                assert!(h.state().view().drive().obstacles().is_empty(), "{what}");
            }
            other => panic!("the shortcut {other:?} ({what}) has no check of what it does"),
        }
        assert_eq!(
            asked(),
            Vec::<String>::new(),
            "{shortcut} asked the platform"
        );
    }
}

#[test]
fn record_writes_the_current_gait_and_reports_progress_and_errors() {
    let dir = std::env::temp_dir().join(format!("peri-app-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("crawl.gif");
    let mut h = harness();
    // A small, short recording: the form's file, size, rate and slowdown, and one cycle.
    type_into(
        &mut h,
        "file",
        &dir.join("missing/x.gif").display().to_string(),
    );
    for (from, to) in [(960.0, 160.0), (540.0, 100.0), (25.0, 10.0), (3.0, 1.0)] {
        set_drag_value(&mut h, from, to);
    }
    type_into(&mut h, CYCLES, "1");
    h.get_by_label("Record left gait, 1 cycle");
    // A target in a missing directory is refused at once, with `peri record`'s message.
    h.get_by_label_contains("Record left gait").click();
    h.step();
    h.step();
    assert!(h.state().platform().recording().is_none());
    // Named as the form labels it, not as the command line's flag.
    let m = h.state().status().unwrap().text.clone();
    assert!(
        m.starts_with("cannot record: file = ") && !m.contains("--"),
        "{m}"
    );
    type_into(&mut h, "file", &out.display().to_string());
    let f = h.state().forms().record();
    assert_eq!((f.width, f.height, f.fps, f.slowdown), (160, 100, 10, 1.0));
    h.get_by_label_contains("Record left gait").click();
    h.step();
    assert!(h.state().platform().recording().is_some());
    step_until(&mut h, "the recording to finish", |s| {
        s.platform().recording().is_none()
    });
    h.step();
    let status = h.state().status().unwrap().clone();
    assert!(
        !status.is_error() && status.text.starts_with("recorded "),
        "{status:?}"
    );
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    // Only the target is left in the directory (no temporaries).
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["crawl.gif"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_plot_tab_shows_its_figure() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    for id in FigureId::ALL {
        h.get_by_label(id.short()).click();
        h.step();
        assert_eq!(h.state().view().plots().tab(), id);
        let fig = figure(&mut h, id);
        assert_eq!(fig.id, id);
        h.step();
        assert_eq!(
            h.state().view().plots().drawn().len(),
            fig.panels.len(),
            "{}",
            id.name()
        );
    }
    h.get_by_label(FigureId::TurningMap.short()).click();
    figure(&mut h, FigureId::TurningMap);
    // No pointer over a tab: its tooltip would show after a delay (a snapshot of a moment).
    h.remove_cursor();
    h.step();
    h.snapshot_options("app_plot_panel", &snapshot_options());
}

#[test]
fn moving_phi_r_moves_the_turning_map_marker_and_the_paths_plot() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let marker = |f: &peri::figures::Figure| {
        f.panels[0]
            .marks
            .iter()
            .find(|m| m.kind == MarkKind::Current)
            .unwrap()
            .at
    };
    let before = figure(&mut h, FigureId::TurningMap);
    assert_eq!(marker(&before), [0.0, 0.0]);
    h.get_by_role_and_label(Role::Slider, PHI_R)
        .set_value_accesskit(120.0);
    h.step();
    step_until(&mut h, "the marker to move", |s| {
        s.sim()
            .figure()
            .is_some_and(|f| f.figure.as_ref().is_ok_and(|f| marker(f) == [0.0, 120.0]))
    });
    h.get_by_label(FigureId::Paths.short()).click();
    let paths = figure(&mut h, FigureId::Paths);
    let pose = |f: &peri::figures::Figure| {
        f.panels[0]
            .series
            .iter()
            .find(|s| s.name.starts_with("both servos"))
            .unwrap()
            .xy()
            .to_vec()
    };
    let a = pose(&paths);
    h.get_by_role_and_label(Role::Slider, PHI_R)
        .set_value_accesskit(200.0);
    h.step();
    step_until(&mut h, "the paths plot to follow", |s| {
        s.sim().figure().is_some_and(|f| {
            f.id == FigureId::Paths && f.figure.as_ref().is_ok_and(|f| pose(f) != a)
        })
    });
}

#[test]
fn clicking_a_pareto_point_loads_it_and_ctrl_z_restores_the_design() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::ParetoBellows.short()).click();
    let fig = figure(&mut h, FigureId::ParetoBellows);
    let Some(Pick::Sweep {
        key,
        values,
        points,
    }) = fig.panels[0].pick.clone()
    else {
        panic!("no pick")
    };
    assert_eq!(key, "bellows.stiffness_n_per_m");
    // A design far from the current one (10.5 N/m): the last of the sweep.
    let i = values.len() - 1;
    h.step();
    let pos = h
        .state()
        .view()
        .plots()
        .screen_pos(0, points[i][0], points[i][1])
        .unwrap();
    click_at(&mut h, pos);
    step_until(&mut h, "the design to load", |s| {
        s.design().params().bellows.stiffness_n_per_m != 10.5
    });
    let loaded = h.state().design().params().bellows.stiffness_n_per_m;
    // The point clicked (or one within a few pixels of it) is the design loaded.
    let j = values
        .iter()
        .position(|v| *v == loaded)
        .expect("a swept value");
    let at = h
        .state()
        .view()
        .plots()
        .screen_pos(0, points[j][0], points[j][1])
        .unwrap();
    assert!(
        at.distance(pos) <= 12.0,
        "loaded a design {} px from the click",
        at.distance(pos)
    );
    let mut p = Params::defaults();
    p.bellows.stiffness_n_per_m = loaded;
    assert_eq!(
        h.state().design().params(),
        &p,
        "only that parameter changed"
    );
    step_until(&mut h, "the model to follow", |s| {
        s.snapshot()
            .is_some_and(|x| x.inputs.params.bellows.stiffness_n_per_m == loaded)
    });
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.step();
    assert_eq!(*h.state().design().params(), Params::defaults());
}

#[test]
fn clicking_a_turning_map_cell_sets_both_servos() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let fig = figure(&mut h, FigureId::TurningMap);
    let Item::Heatmap(map) = &fig.panels[0].series[0].item else {
        panic!("no heat map")
    };
    let (x, y) = (map.x[5], map.y[20]);
    h.step();
    let pos = h.state().view().plots().screen_pos(0, x, y).unwrap();
    eprintln!("click {pos:?} drawn {:?}", h.state().view().plots().drawn());
    click_at(&mut h, pos);
    step_until(&mut h, "the servos to move", |s| {
        s.design().phi_deg() != [0.0, 0.0]
    });
    assert_eq!(h.state().design().phi_deg(), [x, y]);
    let slider = h.get_by_role_and_label(Role::Slider, PHI_R);
    assert_eq!(slider.accesskit_node().numeric_value(), Some(y));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.step();
    assert_eq!(h.state().design().phi_deg(), [0.0, 0.0]);
}

#[test]
fn dragging_along_the_torque_plot_scrubs_the_playback() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::Torque.short()).click();
    figure(&mut h, FigureId::Torque);
    h.step();
    let expansion = h.state().snapshot().unwrap().timeline.last().unwrap().t_s;
    let (t0, t1) = (0.2 * expansion, 0.6 * expansion);
    let a = h.state().view().plots().screen_pos(0, t0, 0.0).unwrap();
    let b = h.state().view().plots().screen_pos(0, t1, 0.0).unwrap();
    h.hover_at(a);
    h.step();
    h.drag_at(a);
    h.step();
    for k in 1..=4 {
        h.hover_at(a + (b - a) * (k as f32 / 4.0));
        h.step();
    }
    h.drop_at(b);
    h.step();
    let p = &h.state().view().playback();
    assert_eq!(p.showing, Showing::Crawl);
    assert!(!p.playing);
    // Within a pixel of where the drag ended.
    let px = expansion / (b.x - a.x) as f64 * 0.4;
    assert!(
        (p.t_s - t1).abs() <= 2.0 * px,
        "t = {} s, dragged to {t1} s",
        p.t_s
    );
}

#[test]
fn the_figure_shown_is_saved_as_svg_png_and_csv() {
    let dir = std::env::temp_dir().join(format!("peri-app-fig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::FreeTwist.short()).click();
    let fig = figure(&mut h, FigureId::FreeTwist);
    type_into(&mut h, "in", &dir.display().to_string());
    for ext in ["svg", "png", "csv"] {
        h.get_by_label(ext).click();
        h.step();
        let path = dir.join(format!("free_twist.{ext}"));
        step_until(&mut h, &format!("{ext} written"), |_| path.exists());
        step_until(&mut h, "the save to finish", |s| {
            s.jobs().file_busy().is_none()
        });
    }
    // The same bytes as the file backend (the CLI's) makes of the same figure.
    let svg = std::fs::read_to_string(dir.join("free_twist.svg")).unwrap();
    let size = peri::figures::file::default_size(&fig);
    assert_eq!(svg, peri::figures::file::svg(&fig, size).unwrap());
    let csv = std::fs::read_to_string(dir.join("free_twist.csv")).unwrap();
    assert_eq!(csv, peri::figures::csv::to_string(&fig));
    let png = image::open(dir.join("free_twist.png")).unwrap();
    assert_eq!((png.width(), png.height()), size);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_writes_the_current_design_and_pose_in_four_formats() {
    use peri::export::{ExportFormat, Palette, servo_file};
    let dir = std::env::temp_dir().join(format!("peri-app-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut h = harness();
    set_servos(&mut h, 100.0, 200.0);
    type_into(&mut h, "path", "bench.toml");
    // The export form is at the foot of the controls: scrolled into view, then clicked.
    let click = |h: &mut Harness<'_, Studio>, label: &str| {
        h.get_by_label(label).scroll_to_me();
        // Past the scroll's animation.
        for _ in 0..20 {
            h.step();
        }
        h.get_by_label(label).click();
        h.step();
    };
    click(&mut h, "Export…");
    // Past the header's opening animation.
    for _ in 0..20 {
        h.step();
    }
    type_into_scrolled(&mut h, "folder", &dir.display().to_string());
    h.get_by_label("this design, both servos from rest to φL = 100°, φR = 200°");
    click(&mut h, "print");
    assert_eq!(h.state().forms().export().palette(), Palette::Print);
    let files = [
        (ExportFormat::PatternSvg, "bench-pattern.svg"),
        (ExportFormat::Fold, "bench.fold"),
        (ExportFormat::Obj, "bench.obj"),
        (ExportFormat::Stl, "bench.stl"),
    ];
    for (format, name) in files {
        click(&mut h, format.describe());
        let path = dir.join(name);
        step_until(&mut h, name, |_| path.exists());
        step_until(&mut h, "the export to finish", |s| {
            s.jobs().file_busy().is_none()
        });
        // The same bytes as `peri export` makes of this design and pose: every sheet of a
        // print pattern (two of A4 here), the first at the path given.
        let want = servo_file(format, Palette::Print, &Params::defaults(), [100.0, 200.0]).unwrap();
        if format == ExportFormat::PatternSvg {
            let all = peri::export::servo_files(
                format,
                Palette::Print,
                Default::default(),
                &Params::defaults(),
                [100.0, 200.0],
            )
            .unwrap();
            assert_eq!(all.files.len(), 2);
            assert_eq!(
                std::fs::read(dir.join("bench-pattern-2.svg")).unwrap(),
                all.files[1]
            );
        }
        assert!(std::fs::read(&path).unwrap() == want, "{name} differs");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn copy_link_puts_the_design_on_the_clipboard_and_the_link_opens_it_again() {
    use peri::link::{Link, parse};
    let mut h = harness();
    h.get_by_role_and_label(Role::Slider, K_B)
        .set_value_accesskit(20.0);
    h.step();
    set_servos(&mut h, 100.0, 200.0);
    // The left gait, the camera from the top.
    for label in ["left", "top"] {
        h.query_all_by_label(label)
            .find(|n| n.accesskit_node().role() != Role::Label)
            .unwrap_or_else(|| panic!("no {label:?} to click"))
            .click();
        h.step();
    }
    h.get_by_label("Copy link").scroll_to_me();
    for _ in 0..20 {
        h.step();
    }
    h.get_by_label("Copy link").click();
    h.step();
    let copied: Vec<String> = h
        .output()
        .platform_output
        .commands
        .iter()
        .filter_map(|c| match c {
            egui::OutputCommand::CopyText(t) => Some(t.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(copied.len(), 1, "{copied:?}");
    let url = &copied[0];
    assert!(
        url.starts_with("http://localhost:8000/#bellows.stiffness_n_per_m=20&"),
        "{url}"
    );
    let link = parse(url).unwrap();
    let s = h.state();
    assert_eq!(
        link,
        Link {
            params: s.design().params().clone(),
            phi_deg: [100.0, 200.0],
            gait: peri::model::robot::Gait::Left,
            camera: peri::scene::camera::CameraPreset::Top,
        }
    );
    assert!(s.status().is_some_and(|st| st.text.contains(url.as_str())));
    // Opened in another window: the same design, pose, gait and camera.
    let mut other = harness();
    assert!(other.state_mut().open_link(url));
    assert_eq!(other.state().link(), *url);
}

#[test]
fn a_bad_link_shows_the_defaults_and_the_refusal_under_its_control() {
    let mut h = harness();
    h.state_mut()
        .open_link("http://localhost:8000/#feet.mu=0.3&phi_l=100&phi_r=200&gait=right");
    h.step();
    assert_eq!(h.state().design().params().feet.mu, 0.3);
    assert_eq!(h.state().design().phi_deg(), [100.0, 200.0]);
    assert_eq!(h.state().design().gait(), peri::model::robot::Gait::Right);
    h.state_mut().open_link("#feet.mu=7&phi_l=100");
    h.step();
    assert_eq!(*h.state().design().params(), Params::defaults());
    assert_eq!(h.state().design().phi_deg(), [0.0, 0.0]);
    // Under μ: the parameter table's message, as `--set feet.mu=7` gives it.
    let why = Params::load(None, &["feet.mu=7".to_string()])
        .unwrap_err()
        .to_string();
    h.get_by_label(&why);
    assert!(
        h.state()
            .status()
            .is_some_and(|st| st.is_error() && st.text.contains("feet.mu"))
    );
}

#[test]
fn a_heat_map_is_one_texture_of_its_cells_and_its_colour_bar_another() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let fig = figure(&mut h, FigureId::TurningMap);
    h.step();
    let maps: Vec<_> = fig
        .panels
        .iter()
        .flat_map(|p| &p.series)
        .filter_map(|s| match &s.item {
            Item::Heatmap(m) => Some((s.name.clone(), [m.x.len(), m.y.len()])),
            _ => None,
        })
        .collect();
    assert_eq!(maps.len(), 2, "the turning map has two panels");
    let textures: Vec<_> = h
        .ctx
        .tex_manager()
        .read()
        .allocated()
        .map(|(_, meta)| (meta.name.clone(), meta.size, meta.options))
        .collect();
    let nearest = egui::TextureOptions::NEAREST;
    for (name, size) in &maps {
        assert_eq!(size, &[32, 32], "{name}");
        assert!(
            textures.contains(&(name.clone(), *size, nearest)),
            "no {size:?} texture named {name:?} sampled without filtering: {textures:?}"
        );
    }
    let bars = textures
        .iter()
        .filter(|(n, s, o)| n == "colour bar" && *s == [1, 48] && *o == nearest)
        .count();
    assert_eq!(bars, 2, "{textures:?}");
    // Drawn again with the same colours, neither is uploaded again.
    h.step();
    let ids: Vec<_> = h
        .ctx
        .tex_manager()
        .read()
        .allocated()
        .filter(|(_, m)| m.name == "colour bar" || maps.iter().any(|(n, _)| *n == m.name))
        .map(|(id, _)| *id)
        .collect();
    assert_eq!(ids.len(), 4);
    let uploaded: Vec<_> = h.output().textures_delta.set.keys().copied().collect();
    assert!(ids.iter().all(|id| !uploaded.contains(id)), "{uploaded:?}");
}

const CYCLES: &str = "N  crawl cycles";

/// Text egui painted in the last frame, where, inside which clip rectangle and how large (text
/// that is not rotated: labels, tick labels, legends).
fn painted_texts(h: &Harness<'_, Studio>) -> Vec<(String, egui::Rect, egui::Rect, f32)> {
    fn visit(
        s: &egui::Shape,
        clip: egui::Rect,
        out: &mut Vec<(String, egui::Rect, egui::Rect, f32)>,
    ) {
        match s {
            egui::Shape::Vec(v) => v.iter().for_each(|s| visit(s, clip, out)),
            egui::Shape::Text(t) if t.angle == 0.0 && !t.galley.text().trim().is_empty() => {
                let size = t
                    .galley
                    .job
                    .sections
                    .first()
                    .map_or(0.0, |s| s.format.font_id.size);
                let rect = t.galley.rect.translate(t.pos.to_vec2());
                out.push((t.galley.text().to_string(), rect, clip, size));
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for c in &h.output().shapes {
        visit(&c.shape, c.clip_rect, &mut out);
    }
    out
}

/// Chooses `label` in the combo box that shows `current`.
fn choose(h: &mut Harness<'_, Studio>, current: &str, label: &str) {
    h.get_all_by_role(Role::ComboBox)
        .find(|n| n.value().as_deref() == Some(current))
        .unwrap_or_else(|| panic!("no combo box showing {current:?}"))
        .click();
    h.step();
    h.step();
    h.get_all_by_role_and_label(Role::Button, label)
        .next_back()
        .unwrap_or_else(|| panic!("no {label:?} to choose"))
        .click_accesskit();
    h.step();
    // An item chosen through the accessibility tree leaves the list open.
    h.key_press(egui::Key::Escape);
    h.step();
    h.step();
    assert!(
        h.get_all_by_role(Role::ComboBox)
            .any(|n| n.value().as_deref() == Some(label)),
        "{label:?} not chosen"
    );
}

/// Waits for the design map of the axes and ranges now chosen: the figure, or why there is
/// none.
fn design_map(h: &mut Harness<'_, Studio>) -> Result<Arc<peri::figures::Figure>, String> {
    let spec = h.state().view().plots().map().clone();
    let (xs, ys) = (spec.xs(), spec.ys());
    step_until(
        h,
        &format!("the design map of {} × {}", spec.x_key, spec.y_key),
        |s| {
            s.sim().figure().is_some_and(|f| {
                f.id == FigureId::DesignMap
                    && !f.coarse
                    && f.version + 1 >= s.sim().requested_version()
                    && match &f.figure {
                        Ok(fig) => {
                            let same = matches!(&fig.panels[0].pick,
                                Some(Pick::Design { x_key, y_key })
                                    if *x_key == spec.x_key && *y_key == spec.y_key);
                            same && matches!(&fig.panels[0].series[0].item,
                                Item::Heatmap(m) if m.x == xs && m.y == ys)
                        }
                        Err(_) => f.version >= s.sim().requested_version(),
                    }
            })
        },
    );
    let f = h.state().sim().figure().unwrap();
    f.figure.clone().map_err(|e| e.to_string())
}

#[test]
fn sliders_span_the_explored_range_and_typed_values_the_allowed_one() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let range = |h: &Harness<'_, Studio>, label: &str| {
        let n = h.get_by_role_and_label(Role::Slider, label);
        let a = n.accesskit_node();
        (a.min_numeric_value(), a.max_numeric_value())
    };
    // The Pareto sweeps' ranges, not the allowed 0–1000 N/m and 0–2; cycles 1–20, not 1–1000.
    assert_eq!(range(&h, K_B), (Some(0.0), Some(50.0)));
    assert_eq!(range(&h, MU), (Some(0.1), Some(1.0)));
    assert_eq!(range(&h, CYCLES), (Some(1.0), Some(20.0)));
    // Typed values are allowed over the whole allowed range: applied, and kept (the slider
    // shows them at its end, neither clamping them nor widening).
    type_into(&mut h, K_B, "500");
    type_into(&mut h, CYCLES, "100");
    for _ in 0..5 {
        h.step();
    }
    assert_eq!(h.state().design().params().bellows.stiffness_n_per_m, 500.0);
    assert_eq!(h.state().design().cycles(), 100);
    assert_eq!(range(&h, K_B), (Some(0.0), Some(50.0)));
    assert_eq!(range(&h, CYCLES), (Some(1.0), Some(20.0)));
    let k_b = h.get_by_role_and_label(Role::Slider, K_B);
    assert_eq!(k_b.accesskit_node().numeric_value(), Some(500.0));
    type_into(&mut h, CYCLES, "1000");
    assert_eq!(h.state().design().cycles(), 1000);
    // Every slider carries its unit ("–" for a dimensionless one) beside its box.
    for label in [K_B, MU, CYCLES, PHI_L] {
        let r = h.get_by_role_and_label(Role::TextInput, label).rect();
        assert!(
            painted_texts(&h).iter().any(|(t, at, _, _)| !t.is_empty()
                && t.chars().all(|c| !c.is_ascii_digit())
                && (at.center().y - r.center().y).abs() < 4.0
                && at.left() >= r.right()
                && at.left() < r.right() + 20.0),
            "no unit beside {label}"
        );
    }
    // Every parameter's slider spans its exploration range from the table, narrowed to what
    // the others allow (the radius by the spacing and the folded height, say).
    h.get_by_label("All parameters").click();
    for _ in 0..20 {
        h.step();
    }
    let p = h.state().design().params().clone();
    for spec in peri::model::params::PARAMS
        .iter()
        .filter(|s| s.is_numeric())
    {
        let (lo, hi) = spec.explore_in(&p).unwrap();
        h.get_by_role_and_label(Role::Slider, &spec.label())
            .scroll_to_me();
        h.step();
        assert_eq!(
            range(&h, &spec.label()),
            (Some(lo), Some(hi)),
            "{}",
            spec.name()
        );
    }
}

#[test]
fn every_design_map_axis_gives_a_map_at_the_defaults() {
    use peri::model::params::PARAMS;
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::DesignMap.short()).click();
    // A small grid: the axes are what is tested.
    h.state_mut().view_mut().plots_mut().set_map_steps((5, 5));
    h.step();
    h.remove_cursor();
    h.step();
    let k_b = "k_b  bellows stiffness";
    let mu = "μ  feet friction";
    let mut failed = Vec::new();
    for axis in ["x", "y"] {
        for spec in PARAMS.iter().filter(|s| s.is_numeric()) {
            let (current, fixed) = if axis == "x" { (k_b, mu) } else { (mu, k_b) };
            if spec.label() == fixed || spec.label() == current {
                continue;
            }
            choose(&mut h, current, &spec.label());
            let map = design_map(&mut h);
            match &map {
                Ok(fig) => {
                    let Item::Heatmap(m) = &fig.panels[0].series[0].item else {
                        panic!("no heat map")
                    };
                    let along = if axis == "x" { &m.x } else { &m.y };
                    if spec.key == "sides" {
                        // Whole numbers of sides, each once.
                        assert!(along.iter().all(|v| v.fract() == 0.0), "{along:?}");
                        assert!(along.windows(2).all(|w| w[1] > w[0]), "{along:?}");
                        assert!(along.len() >= 2, "{along:?}");
                    }
                }
                Err(e) => failed.push(format!("{axis} = {}: {e}", spec.name())),
            }
            choose(&mut h, &spec.label(), current);
        }
    }
    assert!(failed.is_empty(), "no map for:\n{}", failed.join("\n"));
}

#[test]
fn the_map_axis_ranges_are_typed_and_checked_against_the_design() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::DesignMap.short()).click();
    h.state_mut().view_mut().plots_mut().set_map_steps((5, 5));
    h.step();
    // Away from the tab, whose tooltip would cover the axis row.
    h.remove_cursor();
    h.step();
    choose(&mut h, "k_b  bellows stiffness", "R  cell radius");
    // What the tower spacing (2R ≤ 44 mm) and the folded height (H1 ≤ 2R) allow.
    let (lo, hi) = h.state().view().plots().map().x_range;
    assert!(lo >= 6.0 && hi <= 22.0 && lo < hi, "{lo}…{hi}");
    type_into(&mut h, "x from", "8");
    type_into(&mut h, "x to", "20");
    assert_eq!(h.state().view().plots().map().x_range, (8.0, 20.0));
    let fig = design_map(&mut h).unwrap();
    let Item::Heatmap(m) = &fig.panels[0].series[0].item else {
        panic!("no heat map")
    };
    assert_eq!((m.x[0], *m.x.last().unwrap()), (8.0, 20.0));
    // Beyond what the design allows, or not a range: refused as typed, with why.
    type_into(&mut h, "x to", "30");
    h.get_by_label_contains("x to = 30");
    type_into(&mut h, "x from", "1,5");
    h.get_by_label_contains("\"1,5\": not a number");
    type_into(&mut h, "x from", "21");
    h.get_by_label_contains("x from = 21");
    assert_eq!(h.state().view().plots().map().x_range, (8.0, 20.0));
    // Whole numbers of sides only.
    choose(&mut h, "R  cell radius", "n  sides");
    type_into(&mut h, "x to", "7.5");
    h.get_by_label_contains("x to = 7.5");
    let fig = design_map(&mut h).unwrap();
    let Item::Heatmap(m) = &fig.panels[0].series[0].item else {
        panic!("no heat map")
    };
    assert!(m.x.iter().all(|v| v.fract() == 0.0), "{:?}", m.x);
}

#[test]
fn the_pareto_legend_leaves_the_front_clear() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::ParetoBellows.short()).click();
    let fig = figure(&mut h, FigureId::ParetoBellows);
    h.step();
    let frame = h.state().view().plots().drawn()[0].frame;
    let texts = painted_texts(&h);
    let names: Vec<&str> = fig.panels[0]
        .series
        .iter()
        .map(|s| s.name.as_str())
        .chain(fig.panels[0].marks.iter().map(|m| m.label.as_str()))
        .collect();
    for name in names {
        let (_, at, _, _) = texts
            .iter()
            .find(|(t, ..)| t == name)
            .unwrap_or_else(|| panic!("no legend entry {name:?}"));
        assert!(
            !at.intersects(frame),
            "{name:?} at {at:?} over the plot {frame:?}"
        );
    }
}

#[test]
fn every_sensitivity_bar_is_labelled_and_the_map_has_ticks() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::Sensitivity.short()).click();
    let fig = figure(&mut h, FigureId::Sensitivity);
    for _ in 0..3 {
        h.step();
    }
    let texts = painted_texts(&h);
    for (k, panel) in fig.panels.iter().enumerate() {
        assert_eq!(panel.categories.len(), 12);
        let frame = h.state().view().plots().drawn()[k].frame;
        let mut rows: Vec<egui::Rect> = Vec::new();
        for (row, name) in panel.categories.iter().enumerate() {
            let at = h
                .state()
                .view()
                .plots()
                .screen_pos(k, 0.0, row as f64)
                .unwrap();
            let label = texts.iter().find(|(t, r, clip, _)| {
                t == name
                    && (r.center().y - at.y).abs() < 3.0
                    && r.right() <= frame.left() + 1.0
                    && clip.contains_rect(*r)
            });
            let Some((_, r, _, size)) = label else {
                panic!("panel {k}: row {row} {name:?} is not labelled");
            };
            assert!(*size >= 11.0, "{name:?} in {size} pt");
            assert!(rows.iter().all(|o| !o.intersects(*r)), "{name:?} overlaps");
            rows.push(*r);
        }
    }
    // The design map's x axis (k_b over 0–50 N/m): ticks along it, not a lone "0".
    h.get_by_label(FigureId::DesignMap.short()).click();
    h.state_mut().view_mut().plots_mut().set_map_steps((5, 5));
    figure(&mut h, FigureId::DesignMap);
    h.step();
    let frame = h.state().view().plots().drawn()[0].frame;
    let ticks: Vec<String> = painted_texts(&h)
        .into_iter()
        .filter(|(t, r, _, _)| {
            t.parse::<f64>().is_ok()
                && r.top() >= frame.bottom() - 1.0
                && r.top() < frame.bottom() + 20.0
                && r.center().x >= frame.left() - 10.0
                && r.center().x <= frame.right() + 10.0
        })
        .map(|(t, ..)| t)
        .collect();
    assert!(ticks.len() >= 3, "x ticks {ticks:?}");
}

#[test]
fn the_plot_panel_comes_back_to_its_size_after_a_shrink() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let tabs = |h: &Harness<'_, Studio>| h.get_by_label(FigureId::FreeTwist.short()).rect().top();
    let before = tabs(&h);
    h.set_size(egui::vec2(300.0, 200.0));
    for _ in 0..3 {
        h.step();
    }
    h.set_size(egui::vec2(1280.0, 800.0));
    for _ in 0..3 {
        h.step();
    }
    let after = tabs(&h);
    assert!(
        (after - before).abs() <= 1.0,
        "tabs at y = {before}, after a shrink {after}"
    );
}

#[test]
fn the_toolbar_never_overlaps_itself_in_a_small_window() {
    const TOOLS: [&str; 14] = [
        "controls",
        "readouts",
        "plots",
        "screenshot",
        "top",
        "iso",
        "side",
        "kinematic ghost",
        "front-plate path",
        "floor path (N cycles)",
        "link chain",
        "creases",
        "bellows",
        "follow",
    ];
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    for size in [egui::vec2(300.0, 200.0), egui::vec2(500.0, 300.0)] {
        h.set_size(size);
        for _ in 0..3 {
            h.step();
        }
        // Each tool's text on one line, where its widget is, and no two overlap where they
        // are seen (a scrolled toolbar clips some).
        let texts = painted_texts(&h);
        let mut seen: Vec<(&str, egui::Rect)> = Vec::new();
        for tool in TOOLS {
            let node = h
                .query_all_by_label(tool)
                .find(|n| n.accesskit_node().role() != Role::Label)
                .unwrap_or_else(|| panic!("{size:?}: no {tool:?}"));
            let widget = node.rect();
            // A tool scrolled out of view is not painted at all.
            let Some((_, text, clip, _)) = texts
                .iter()
                .find(|(t, r, _, _)| t == tool && widget.expand(1.0).intersects(*r))
            else {
                continue;
            };
            assert!(
                widget.expand(1.0).contains_rect(*text) && text.height() < 24.0,
                "{size:?}: {tool:?} is not drawn on one line inside its widget: {text:?} in \
                 {widget:?}"
            );
            let visible = widget.intersect(*clip);
            if visible.is_positive() {
                seen.push((tool, visible));
            }
        }
        assert!(seen.len() >= 2, "{size:?}: {seen:?}");
        for (i, (a, ra)) in seen.iter().enumerate() {
            for (b, rb) in &seen[i + 1..] {
                assert!(
                    ra.intersect(*rb).area() < 1.0,
                    "{size:?}: {a:?} {ra:?} overlaps {b:?} {rb:?}"
                );
            }
        }
    }
}

#[test]
fn a_design_map_error_is_shown_whole() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::DesignMap.short()).click();
    h.state_mut().view_mut().plots_mut().set_map_steps((5, 5));
    h.step();
    h.remove_cursor();
    h.step();
    // The cell radius from 12 to 20 mm, then a tower spacing that leaves no room for a radius
    // over 15 mm (2R ≤ l): the map says why it has no designs.
    choose(&mut h, "k_b  bellows stiffness", "R  cell radius");
    type_into(&mut h, "x from", "12");
    type_into(&mut h, "x to", "20");
    assert_eq!(h.state().view().plots().map().x_range, (12.0, 20.0));
    h.get_by_label("All parameters").click();
    for _ in 0..20 {
        h.step();
    }
    type_into_scrolled(&mut h, "l  tower spacing", "30");
    assert_eq!(h.state().design().params().plate.spacing_mm, 30.0);
    step_until(&mut h, "the design map's error", |s| {
        s.sim().figure().is_some_and(|f| {
            f.id == FigureId::DesignMap
                && f.figure.is_err()
                && f.version >= s.sim().requested_version()
        })
    });
    let e = design_map(&mut h).unwrap_err();
    for _ in 0..3 {
        h.step();
    }
    let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1280.0, 800.0));
    let readouts = h.get_by_label_contains("heading ψ =").rect().left();
    let node = h.get_by_label_contains(&e);
    let r = node.rect();
    assert!(screen.contains_rect(r) && r.right() <= readouts, "{r:?}");
    // Painted whole, inside its clip rectangle and left of the readouts.
    let painted = painted_texts(&h);
    let (_, rect, clip, _) = painted
        .iter()
        .find(|(t, ..)| t.contains(&e))
        .unwrap_or_else(|| panic!("{e:?} is not painted"));
    assert!(
        clip.contains_rect(*rect) && rect.right() <= readouts,
        "{rect:?} clipped by {clip:?}"
    );
}

#[test]
fn export_refuses_an_empty_folder() {
    let mut h = harness();
    type_into(&mut h, "path", "peri-empty-folder-check.toml");
    let click = |h: &mut Harness<'_, Studio>, label: &str| {
        h.get_by_label(label).scroll_to_me();
        for _ in 0..20 {
            h.step();
        }
        h.get_by_label(label).click();
        h.step();
    };
    click(&mut h, "Export…");
    for _ in 0..20 {
        h.step();
    }
    type_into_scrolled(&mut h, "folder", "  ");
    let stray = std::path::Path::new("peri-empty-folder-check.fold");
    click(&mut h, peri::export::ExportFormat::Fold.describe());
    h.step();
    std::thread::sleep(Duration::from_millis(300));
    h.step();
    let wrote = stray.exists();
    let _ = std::fs::remove_file(stray);
    assert!(!wrote, "written into the working directory");
    assert!(h.state().jobs().file_busy().is_none());
    // Under the field: what is expected.
    let field = h
        .get_all_by_role_and_label(Role::TextInput, "folder")
        .next()
        .unwrap()
        .rect();
    let under: Vec<egui::Rect> = h
        .get_all_by_label_contains("folder to export into")
        .map(|n| n.rect())
        .collect();
    assert!(
        under
            .iter()
            .any(|m| m.top() >= field.bottom() - 1.0 && m.top() < field.bottom() + 30.0),
        "{under:?}: none under {field:?}"
    );
}

#[test]
fn a_failed_save_from_the_close_prompt_keeps_the_last_good_path() {
    let dir = std::env::temp_dir().join(format!("peri-app-prompt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.toml").display().to_string();
    let bad = dir.join("missing/bad.toml").display().to_string();
    let mut h = harness();
    type_into(&mut h, "path", &good);
    h.get_by_label("Save").click();
    step_until(&mut h, "the first save", |s| {
        s.jobs().file_busy().is_none() && std::path::Path::new(&good).exists()
    });
    h.get_by_role_and_label(Role::Slider, MU)
        .set_value_accesskit(0.3);
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.step();
    h.step();
    // Typed into the prompt's field (the design's file path).
    type_into(&mut h, "save to", &bad);
    h.step();
    h.get_by_label("Save and close").click();
    h.step();
    step_until(&mut h, "the failed save", |s| {
        s.jobs().file_busy().is_none()
    });
    h.step();
    assert!(h.state_mut().take_window_requests().is_empty(), "closed");
    assert_eq!(h.state().design().file_path(), good);
    // The prompt stays, saying why.
    h.get_by_label("Save changes?");
    let prompt = h.get_by_label("Save changes?").rect();
    let button = h.get_by_label("Save and close").rect();
    assert!(
        h.get_all_by_label_contains(&format!("cannot save {bad}"))
            .any(|n| n.rect().top() > prompt.bottom() && n.rect().bottom() < button.top()),
        "the prompt does not say why"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_typed_tolerance_is_applied_whole_or_refused_as_typed() {
    use peri::app::controls::tolerance_label;
    use peri::model::params::ParamSpec;
    use peri::model::tolerance::Tolerance;
    const K_T: &str = "drive.stiffness_nmm_per_rad";
    let dir = std::env::temp_dir().join(format!("peri-app-ui-tol-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("design.toml");
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    type_into(&mut h, "path", &path.display().to_string());
    h.get_by_label("All parameters").click();
    for _ in 0..20 {
        h.step();
    }
    let label = tolerance_label(K_T);
    let spec = ParamSpec::find(K_T).unwrap();
    let tol = |h: &Harness<'_, Studio>| h.state().design().params().tolerance.get(K_T);
    let shown = |h: &Harness<'_, Studio>| {
        h.get_by_role_and_label(Role::TextInput, &label)
            .value()
            .unwrap_or_default()
    };
    assert_eq!(tol(&h), Some(Tolerance::rel(0.1)));
    assert_eq!(shown(&h), "10%");
    assert!(!h.state().design().unsaved());
    // Applied whole, through the parser of parameter files.
    type_into_scrolled(&mut h, &label, "5% uniform");
    assert_eq!(tol(&h), Some(Tolerance::rel(0.05).uniform()));
    assert_eq!(shown(&h), "5% uniform");
    assert!(h.state().design().unsaved(), "a tolerance is an edit");
    type_into_scrolled(&mut h, &label, "0.5");
    assert_eq!(tol(&h), Some(Tolerance::abs(0.5)));
    assert_eq!(shown(&h), "0.5 N·mm/rad");
    // Refused as typed, with the parser's message naming the field, the value and what is
    // allowed; the tolerance is kept.
    for bad in ["1,5%", "100%", "10% gaussian", "-1"] {
        type_into_scrolled(&mut h, &label, bad);
        let expected = Tolerance::parse(spec, bad).unwrap_err().to_string();
        assert!(expected.contains(&format!("tolerance.{K_T}")), "{expected}");
        h.get_by_label(&expected);
        assert_eq!(shown(&h), bad);
        assert_eq!(tol(&h), Some(Tolerance::abs(0.5)), "{bad}");
    }
    // A good value clears the message.
    type_into_scrolled(&mut h, &label, "5% uniform");
    assert_eq!(tol(&h), Some(Tolerance::rel(0.05).uniform()));
    assert!(h.query_by_label_contains("tolerance.drive").is_none());
    // Saved in the parameter file and in the design link.
    h.get_by_label("Save").scroll_to_me();
    for _ in 0..20 {
        h.step();
    }
    h.get_by_label("Save").click();
    step_until(&mut h, "the save", |s| !s.design().unsaved());
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("[tolerance]"), "{text}");
    assert!(
        text.contains(&format!("\"{K_T}\" = \"5% uniform\"")),
        "{text}"
    );
    let p = Params::load(Some(("design.toml", &text)), &[]).unwrap();
    assert_eq!(p, *h.state().design().params());
    let link = h.state().link();
    assert!(link.contains(&format!("tolerance.{K_T}=")), "{link}");
    assert_eq!(peri::link::parse(&link).unwrap().params, p);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn as_built_shows_the_distributions_beside_the_nominal_metrics_once_computed() {
    use peri::app::controls::tolerance_label;
    use peri::app::readouts::{AS_BUILT_LABEL, AS_DESIGNED_LABEL, as_built_line};
    use peri::model::robust::robust;
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    assert!(h.query_by_label_contains("· as built").is_none());
    h.get_by_label(AS_BUILT_LABEL).click();
    h.step();
    assert!(h.state().view().as_built());
    if h.state().sim().as_built().is_none() {
        h.get_by_label_contains("as built: computing…");
    }
    let full = |s: &Studio| {
        s.sim()
            .as_built()
            .is_some_and(|r| !r.coarse && r.params == *s.design().params())
    };
    step_until(&mut h, "the distributions as built", full);
    h.step();
    let r = h.state().sim().as_built().unwrap();
    assert_eq!(r.samples, peri::model::robust::DEFAULT_SAMPLES);
    // The numbers of `peri robust`.
    let (expected, _) =
        robust(&Params::defaults(), r.samples, 0, false, &|| {}, &|| false).unwrap();
    assert_eq!(r.robust.as_ref().unwrap(), &expected);
    let m = h.state().snapshot().unwrap().metrics;
    let d = as_built_line("D", m.forward_mm, &expected.forward_mm, "mm", 1);
    assert!(
        d.starts_with("D 15.7 mm · as built 23.0 mm, P10–P90 12.3–29.2 mm"),
        "{d}"
    );
    let psi = as_built_line(
        "ψ",
        m.heading_rad.to_degrees(),
        &expected.heading_deg,
        "°",
        1,
    );
    let kappa = as_built_line("κ", m.curvature_per_m, &expected.curvature_per_m, "1/m", 2);
    for line in [&d, &psi, &kappa] {
        h.get_by_label(line);
    }
    h.get_by_label_contains("P(stall)");
    h.get_by_label_contains("from 256 samples");
    // A wider tolerance: computed again, for the new design.
    type_into(&mut h, &tolerance_label("feet.mu"), "30%");
    assert_ne!(*h.state().design().params(), Params::defaults());
    step_until(&mut h, "the distributions with μ ± 30 %", full);
    h.step();
    let wider = h.state().sim().as_built().unwrap();
    let wider = wider.robust.as_ref().unwrap();
    assert!(wider.forward_mm.sd > expected.forward_mm.sd);
    assert!(h.query_by_label(&d).is_none());
    h.get_by_label(&as_built_line(
        "D",
        m.forward_mm,
        &wider.forward_mm,
        "mm",
        1,
    ));
    // As designed: the nominal metrics alone.
    h.get_by_label(AS_DESIGNED_LABEL).click();
    h.step();
    h.step();
    assert!(!h.state().view().as_built());
    assert!(h.query_by_label_contains("· as built").is_none());
}

#[test]
fn the_design_map_shows_a_statistic_as_built_when_chosen() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label(FigureId::DesignMap.short()).click();
    h.state_mut().view_mut().plots_mut().set_map_steps((3, 3));
    h.step();
    h.remove_cursor();
    h.step();
    let title = |f: &peri::figures::Figure| f.panels[0].title.clone();
    assert_eq!(title(&design_map(&mut h).unwrap()), "forward locomotion D");
    choose(&mut h, "as designed", "P10 as built");
    assert_eq!(
        h.state().view().plots().stat().stat,
        peri::model::robust::Stat::P10
    );
    let want = "forward locomotion D, P10 as built (16 samples)";
    step_until(&mut h, want, |s| {
        s.sim().figure().is_some_and(|f| {
            f.id == FigureId::DesignMap
                && f.figure
                    .as_ref()
                    .is_ok_and(|fig| fig.panels[0].title == want)
        })
    });
    // The map's values are the P10 of each design as built.
    let fig = design_map(&mut h).unwrap();
    let Item::Heatmap(m) = &fig.panels[0].series[0].item else {
        panic!("no heat map")
    };
    let spec = h.state().view().plots().map().clone();
    let p = h.state().design().params().clone();
    let first = p
        .with_value(&spec.x_key, m.x[0])
        .and_then(|q| q.with_value(&spec.y_key, m.y[0]))
        .unwrap();
    let r = peri::model::robust::robust(&first, 16, 0, false, &|| {}, &|| false)
        .unwrap()
        .0;
    assert_eq!(m.values[0], r.forward_mm.p10);
}

#[test]
fn the_turning_map_shows_a_statistic_as_built_and_its_cells_still_load() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let fig = figure(&mut h, FigureId::TurningMap);
    assert_eq!(fig.panels[0].title, "heading ψ");
    choose(&mut h, "as designed", "mean as built");
    let want = "heading ψ, mean as built (16 samples)";
    step_until(&mut h, want, |s| {
        s.sim().figure().is_some_and(|f| {
            f.id == FigureId::TurningMap
                && !f.coarse
                && f.figure
                    .as_ref()
                    .is_ok_and(|fig| fig.panels[0].title == want)
        })
    });
    h.step();
    let fig = h.sim_figure(FigureId::TurningMap);
    assert!(
        fig.title.contains("mean as built (16 samples)"),
        "{}",
        fig.title
    );
    // The map's values are each cell's mean heading over the design's 16 samples.
    let Item::Heatmap(map) = &fig.panels[0].series[0].item else {
        panic!("no heat map")
    };
    let p = h.state().design().params().clone();
    let angles: Vec<f64> = map.x.iter().map(|d| d.to_radians()).collect();
    let built = peri::model::robust::turning_as_built(
        &p,
        &angles,
        16,
        0,
        &Default::default(),
        &|| {},
        &|| false,
    )
    .unwrap();
    let n = map.x.len();
    let k = 20 * n + 5;
    assert!((map.values[k] - built.heading_deg[k].mean).abs() < 1e-9);
    // A cell still loads its servo angles, and undo brings back the ones before.
    let (x, y) = (map.x[5], map.y[20]);
    let pos = h.state().view().plots().screen_pos(0, x, y).unwrap();
    click_at(&mut h, pos);
    step_until(&mut h, "the servos to move", |s| {
        s.design().phi_deg() != [0.0, 0.0]
    });
    assert_eq!(h.state().design().phi_deg(), [x, y]);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.step();
    assert_eq!(h.state().design().phi_deg(), [0.0, 0.0]);
}

/// Clicks the button labelled `label`, scrolled into view first.
fn click_scrolled(h: &mut Harness<'_, Studio>, label: &str) {
    h.get_by_label(label).scroll_to_me();
    for _ in 0..20 {
        h.step();
    }
    h.get_by_label(label).click();
    h.step();
}

/// Opens the drive tab and waits for the design's primitives.
fn open_drive(h: &mut Harness<'_, Studio>) -> Arc<peri::sim::drive::Actions> {
    h.get_by_label("drive").click();
    h.step();
    step_until(h, "the drive's primitives", |s| {
        s.sim().drive().is_some_and(|d| d.actions.is_ok())
    });
    h.step();
    h.state().sim().drive().unwrap().actions.clone().unwrap()
}

/// The pose the route shown ends at, composed from its primitives.
fn route_end(h: &Harness<'_, Studio>) -> (usize, peri::model::robot::FloorPose) {
    let snap = h.state().sim().drive().unwrap();
    let (a, order) = h.state().view().drive().order(&snap).unwrap();
    let end = order
        .iter()
        .fold(peri::model::robot::FloorPose::IDENTITY, |p, &k| {
            p.compose(&a.prims[k].motion)
        });
    (order.len(), end)
}

#[test]
fn clicking_the_top_view_sets_the_goal_and_plan_draws_the_route_peri_plan_finds() {
    let mut h = harness();
    open_drive(&mut h);
    // A click on the floor sets the goal there; a drag from it turns its heading.
    let f = h.state().view().drive().frame().unwrap();
    let at = f.to_screen([0.0, 120.0]);
    click_at(&mut h, at);
    let g = h.state().view().drive().goal().expect("a goal");
    let one_point = 1.0 / f.scale;
    assert!(
        g.x_mm.abs() <= one_point && (g.y_mm - 120.0).abs() <= one_point,
        "{g:?}"
    );
    let to = at - egui::vec2(60.0, 0.0);
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    for k in 1..=6 {
        h.event(egui::Event::PointerMoved(at + (to - at) * (k as f32 / 6.0)));
        h.step();
    }
    h.event(egui::Event::PointerButton {
        pos: to,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    let g = h.state().view().drive().goal().unwrap();
    assert!((g.heading_deg - 90.0).abs() < 1e-6, "dragged left: {g:?}");
    // The exact goal typed, then Plan: the route drawn is the one `peri plan` finds.
    type_into(&mut h, "goal x, mm", "40");
    type_into(&mut h, "goal y, mm", "250");
    type_into(&mut h, "goal heading, ° (anticlockwise from +Y)", "-20");
    h.get_by_label("Plan").click();
    h.step();
    step_until(&mut h, "the plan", |s| {
        s.sim().drive().is_some_and(|d| d.plan.is_some())
    });
    let snap = h.state().sim().drive().unwrap();
    let planned = snap.plan.as_ref().unwrap().plan.clone().expect("a plan");
    assert_eq!(h.state().view().playback().showing, Showing::Route);
    let (n, end) = route_end(&h);
    assert_eq!(n, planned.cycles.len());
    assert_eq!(end, *planned.poses.last().unwrap());
    let cli = crate::common::peri_json(&["plan", "--goal", "40,250,-20", "--format", "json"]);
    let rows = cli["rows"].as_array().unwrap();
    assert_eq!(rows.len(), n, "{cli}");
    let last = rows.last().unwrap();
    let r6 = |x: f64| (x * 1e6).round() / 1e6;
    assert_eq!(last["x_mm"].as_f64().unwrap(), r6(end.x_mm));
    assert_eq!(last["y_mm"].as_f64().unwrap(), r6(end.y_mm));
    assert_eq!(
        last["heading_deg"].as_f64().unwrap(),
        r6(end.heading_rad.to_degrees())
    );
    // The plan reaches the goal within its tolerances.
    assert!((end.x_mm - 40.0).hypot(end.y_mm - 250.0) <= 10.0);
    assert!((end.heading_rad.to_degrees() + 20.0).abs() <= 10.0);
    h.get_by_label_contains(&format!("planned: {n} cycles"));
}

#[test]
fn the_drive_keys_move_the_body_by_exactly_one_primitive_each_within_the_frame() {
    let mut h = harness();
    let actions = open_drive(&mut h);
    let turns = peri::sim::drive::DRIVE_TURNS as i32;
    let mut pose = peri::model::robot::FloorPose::IDENTITY;
    let mut driven = 0;
    for (key, turn) in [
        (egui::Key::ArrowUp, 0),
        (egui::Key::ArrowLeft, turns),
        (egui::Key::ArrowRight, -turns),
        (egui::Key::ArrowLeft, turns),
    ] {
        let before = h
            .state()
            .view()
            .drive()
            .duration_s(h.state().sim().drive().as_deref());
        h.key_press(key);
        h.step();
        // In the frame of the key press: the cycle is added, and playback plays it from its
        // first frame.
        driven += 1;
        let p = h.state().view().playback();
        assert_eq!((p.showing, p.playing), (Showing::Route, true), "{key:?}");
        assert!(
            p.t_s >= before && p.t_s <= before + 1.0 / 60.0 + 1e-6,
            "{key:?}: t = {} s, the new cycle starts at {before} s",
            p.t_s
        );
        let k = actions.pick(turn).unwrap();
        pose = pose.compose(&actions.prims[k].motion);
        assert_eq!(route_end(&h), (driven, pose), "{key:?}");
        if turn != 0 {
            assert_eq!(
                actions.prims[k].heading_rad().signum(),
                turn.signum() as f64,
                "{key:?} turns its way"
            );
        }
    }
    // Backspace takes the last cycle back.
    h.key_press(egui::Key::Backspace);
    h.step();
    let (n, end) = route_end(&h);
    assert_eq!(n, 3);
    let back = [0, turns, -turns]
        .iter()
        .fold(peri::model::robot::FloorPose::IDENTITY, |p, &t| {
            p.compose(&actions.prims[actions.pick(t).unwrap()].motion)
        });
    assert_eq!(end, back);
    // The route plays to its end and stops there.
    h.key_press(egui::Key::Space);
    for _ in 0..600 {
        h.step();
        if !h.state().view().playback().playing {
            break;
        }
    }
    let p = h.state().view().playback();
    let total = h
        .state()
        .view()
        .drive()
        .duration_s(h.state().sim().drive().as_deref());
    assert!(
        !p.playing && (p.t_s - total).abs() < 1e-9,
        "{p:?} of {total}"
    );
    // The readouts give where the body is: at the end, the pose after the last cycle.
    h.step();
    h.get_by_label_contains("cycle 3 of 3: ");
    h.get_by_label(&format!("{:.1}, {:.1}", back.x_mm, back.y_mm));
    h.get_by_label(&format!("{:.1}", back.heading_rad.to_degrees()));
}

#[test]
fn a_plan_saved_from_the_window_crawls_on_the_command_line_opens_again_and_records() {
    let dir = std::env::temp_dir().join(format!("peri-app-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (plan_path, sched_path) = (dir.join("plan.json"), dir.join("schedule.csv"));
    let mut h = harness();
    open_drive(&mut h);
    let f = h.state().view().drive().frame().unwrap();
    click_at(&mut h, f.to_screen([0.0, 100.0]));
    type_into(&mut h, "goal x, mm", "0");
    type_into(&mut h, "goal y, mm", "220");
    // An obstacle on the way: a circle added with its tool, then typed to size.
    click_scrolled(&mut h, "circle");
    let f = h.state().view().drive().frame().unwrap();
    click_at(&mut h, f.to_screen([0.0, 140.0]));
    assert_eq!(h.state().view().drive().obstacles().len(), 1);
    type_into_scrolled(&mut h, "radius, mm", "8");
    click_scrolled(&mut h, "Plan");
    step_until(&mut h, "the plan", |s| {
        s.sim().drive().is_some_and(|d| d.plan.is_some())
    });
    let planned = h.state().sim().drive().unwrap().plan.clone().unwrap();
    let cycles = planned.plan.as_ref().expect("a plan").cycles.clone();
    type_into_scrolled(&mut h, "plan file", &plan_path.display().to_string());
    click_scrolled(&mut h, "save plan");
    step_until(&mut h, "the plan file", |s| {
        s.status().is_some_and(|m| m.text.contains("plan.json"))
    });
    assert!(
        !h.state().status().unwrap().is_error(),
        "{:?}",
        h.state().status()
    );
    type_into_scrolled(&mut h, "schedule file", &sched_path.display().to_string());
    click_scrolled(&mut h, "save schedule");
    step_until(&mut h, "the schedule file", |s| {
        s.status().is_some_and(|m| m.text.contains("schedule.csv"))
    });
    assert!(
        !h.state().status().unwrap().is_error(),
        "{:?}",
        h.state().status()
    );
    // The command line crawls both to the poses the window planned.
    crate::common::peri()
        .args(["crawl", "--plan"])
        .arg(&plan_path)
        .assert()
        .success();
    let crawled = crate::common::peri_json(&[
        "crawl",
        "--schedule",
        sched_path.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(crawled["rows"].as_array().unwrap().len(), cycles.len());
    // Opened again (after the goal and obstacles were cleared): the same goal, obstacles and
    // cycles.
    click_scrolled(&mut h, "clear obstacles");
    type_into_scrolled(&mut h, "goal y, mm", "300");
    click_scrolled(&mut h, "open plan");
    step_until(&mut h, "the plan opened", |s| {
        s.status().is_some_and(|m| m.text.starts_with("opened"))
    });
    let d = h.state().view().drive();
    assert_eq!(d.obstacles().len(), 1);
    assert_eq!(d.goal().unwrap().y_mm, 220.0);
    let snap = h.state().sim().drive().unwrap();
    assert_eq!(d.order(&snap).unwrap().1, cycles);
    h.get_by_label("plan file: every cycle ends where the file expects");
    // Recorded from the window: the route, not the gait.
    let out = dir.join("route.gif");
    type_into_scrolled(&mut h, "file", &out.display().to_string());
    for (from, to) in [(960.0, 96.0), (540.0, 60.0), (25.0, 5.0), (3.0, 1.0)] {
        set_drag_value(&mut h, from, to);
    }
    h.get_by_label(&format!(
        "Record the route, {}",
        peri::app::controls::cycles_text(cycles.len())
    ))
    .click();
    h.step();
    step_until(&mut h, "the recording", |s| {
        s.platform().recording().is_none()
    });
    assert!(
        !h.state().status().unwrap().is_error(),
        "{:?}",
        h.state().status()
    );
    assert_eq!(&std::fs::read(&out).unwrap()[..6], b"GIF89a");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_radius_typed_on_the_turning_map_draws_its_cycles_and_a_click_loads_the_best() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    figure(&mut h, FigureId::TurningMap);
    type_into(&mut h, "cycles of radius, mm", "-150");
    let has_contour = |s: &Studio| {
        s.sim().figure().is_some_and(|f| {
            f.id == FigureId::TurningMap
                && !f.coarse
                && f.figure.as_ref().is_ok_and(|fig| {
                    fig.panels[0]
                        .series
                        .iter()
                        .any(|x| x.name == "cycles of radius 150 mm (right)")
                })
        })
    };
    step_until(&mut h, "the radius contour", has_contour);
    h.step();
    let fig = h.sim_figure(FigureId::TurningMap);
    let dots = fig.panels[0]
        .series
        .iter()
        .find_map(|x| match &x.item {
            Item::Points { points, .. } if x.name.starts_with("cycles of radius") => {
                Some(points.clone())
            }
            _ => None,
        })
        .unwrap();
    assert!(dots.len() > 10, "{} dots", dots.len());
    // A right turn: φL above φR along the contour (but for small loops where the heading is
    // not monotone, near the cells' snaps).
    let right = dots.iter().filter(|p| p[0] > p[1]).count();
    assert!(
        right * 5 >= dots.len() * 4,
        "{right} of {} dots",
        dots.len()
    );
    let best = fig.panels[0]
        .marks
        .iter()
        .find(|m| m.kind == MarkKind::Stable)
        .expect("the best cycle marked");
    // The one `peri inverse` gives on the same table.
    let cli = crate::common::peri_json(&[
        "inverse",
        "--radius-mm",
        "150",
        "--right",
        "--grid",
        "24",
        "--format",
        "json",
    ]);
    let row = &cli["rows"][0];
    let r6 = |x: f64| (x * 1e6).round() / 1e6;
    assert_eq!(row["phi_l_deg"].as_f64().unwrap(), r6(best.at[0]));
    assert_eq!(row["phi_r_deg"].as_f64().unwrap(), r6(best.at[1]));
    // A click on it loads its exact angles.
    let pos = h
        .state()
        .view()
        .plots()
        .screen_pos(0, best.at[0], best.at[1])
        .unwrap();
    click_at(&mut h, pos);
    step_until(&mut h, "the servos to move", |s| {
        s.design().phi_deg() != [0.0, 0.0]
    });
    assert_eq!(h.state().design().phi_deg(), best.at);
    // What is not a radius is refused as typed, with why.
    type_into(&mut h, "cycles of radius, mm", "0.5");
    h.get_by_label_contains("radius = 0.5: allowed 1..=1e6 mm");
}

#[test]
fn recording_a_route_without_cycles_is_refused_and_records_nothing() {
    let mut h = harness();
    open_drive(&mut h);
    // The drive tab's route shown, with no cycle yet: "Record" names the route, and refuses.
    h.key_press(egui::Key::ArrowUp);
    h.step();
    h.key_press(egui::Key::Backspace);
    h.step();
    assert_eq!(h.state().view().playback().showing, Showing::Route);
    h.get_by_label("Record the route, 0 cycles").click();
    h.step();
    assert!(h.state().platform().recording().is_none());
    let m = h.state().status().unwrap().clone();
    assert!(
        m.is_error() && m.text.contains("the route has no cycles yet"),
        "{m:?}"
    );
}

#[test]
fn a_route_of_the_design_before_a_change_is_not_saved_or_recorded() {
    let mut h = harness();
    open_drive(&mut h);
    h.key_press(egui::Key::ArrowUp);
    h.step();
    // μ changed and "save plan" pressed in the same frame: the primitives of the new design
    // are not computed yet, so the route (the old design's) is refused, not written.
    h.get_by_role_and_label(Role::Slider, MU)
        .set_value_accesskit(0.3);
    h.get_by_label("save plan").click();
    h.step();
    let m = h.state().status().unwrap().clone();
    assert!(
        m.is_error()
            && m.text
                .contains("the design as it is now are still being computed"),
        "{m:?}"
    );
    // Once they are, the same route (re-simulated for the new design) is saved.
    step_until(&mut h, "the new design's primitives", |s| {
        s.sim()
            .drive()
            .is_some_and(|d| d.actions.as_ref().is_ok_and(|a| a.params.feet.mu == 0.3))
    });
    let dir = std::env::temp_dir().join(format!("peri-app-stale-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plan.json");
    type_into_scrolled(&mut h, "plan file", &path.display().to_string());
    click_scrolled(&mut h, "save plan");
    step_until(&mut h, "the plan file", |s| {
        s.status().is_some_and(|m| m.text.starts_with("saved"))
    });
    assert!(!h.state().status().unwrap().is_error());
    crate::common::peri()
        .args(["--set", "feet.mu=0.3", "crawl", "--plan"])
        .arg(&path)
        .assert()
        .success();
    std::fs::remove_dir_all(&dir).ok();
}
