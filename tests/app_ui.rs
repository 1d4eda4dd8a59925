//! The window's UI driven like a user with egui_kittest (no window or GPU for the 3D view; the
//! UI itself is rendered for the snapshot images): sliders found by role and label, typed
//! values, a file round trip, playback, and recovery from a panic in the simulation thread.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use peri::app::Studio;
use peri::app::playback::Showing;
use peri::model::params::Params;
use std::time::{Duration, Instant};

/// UI snapshot images live with the other reference images; `UPDATE_SNAPSHOTS=1` rewrites
/// them. Thresholds set on lavapipe (the CI adapter): a pixel differs beyond egui_kittest's
/// default colour threshold, and at most 0.5 % of the 1280×800 pixels may.
fn snapshot_options() -> egui_kittest::SnapshotOptions {
    egui_kittest::SnapshotOptions::new()
        .output_path(concat!(env!("CARGO_MANIFEST_DIR"), "/screenshots"))
        .max_failed_pixels(5120)
}

fn harness() -> Harness<'static, Studio> {
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .with_step_dt(1.0 / 60.0)
        .build_ui_state(
            |ui, st: &mut Studio| st.ui(ui),
            Studio::new(Params::defaults(), || {}),
        )
}

/// Steps frames until `done` holds or 20 s pass (the simulation thread answers in the
/// background, as it does under the window).
fn step_until(h: &mut Harness<'_, Studio>, what: &str, done: impl Fn(&Studio) -> bool) {
    let end = Instant::now() + Duration::from_secs(20);
    while !done(h.state()) {
        assert!(Instant::now() < end, "timed out waiting for {what}");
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
    h.get_by_role_and_label(Role::Slider, "φL left servo")
        .set_value_accesskit(100.0);
    h.step();
    h.get_by_role_and_label(Role::Slider, "φR right servo")
        .set_value_accesskit(200.0);
    h.step();
    assert_eq!(h.state().phi_deg, [100.0, 200.0]);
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
    let slider = h.get_by_role_and_label(Role::Slider, "φR right servo");
    assert_eq!(slider.accesskit_node().numeric_value(), Some(200.0));
    h.snapshot_options("app_turning_left", &snapshot_options());
}

#[test]
fn an_invalid_typed_value_is_refused_with_the_models_message() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    let before = h.state().snapshot().unwrap();
    h.get_by_role_and_label(Role::Slider, "mu")
        .set_value_accesskit(5.0);
    h.step();
    h.step();
    let expected = Params::defaults()
        .with_value("feet.mu", 5.0)
        .unwrap_err()
        .to_string();
    h.get_by_label(&expected);
    assert_eq!(
        h.state().params,
        Params::defaults(),
        "the model is unchanged"
    );
    assert_eq!(h.state().sim.inputs().params, Params::defaults());
    std::thread::sleep(Duration::from_millis(50));
    h.step();
    assert_eq!(h.state().snapshot().unwrap().version, before.version);
    // A servo angle beyond six cells is refused the same way.
    h.get_by_role_and_label(Role::Slider, "φL left servo")
        .set_value_accesskit(400.0);
    h.step();
    h.get_by_label_contains("phi_l = 400: allowed 0..=300.000 degrees");
    assert_eq!(h.state().phi_deg[0], 0.0);
    // A valid value clears the message and reaches the model.
    h.get_by_role_and_label(Role::Slider, "mu")
        .set_value_accesskit(0.3);
    h.step();
    assert!(h.query_by_label(&expected).is_none());
    step_until(&mut h, "the snapshot with μ = 0.3", |s| {
        s.snapshot().is_some_and(|x| x.inputs.params.feet.mu == 0.3)
    });
}

#[test]
fn save_then_open_round_trips_the_parameters() {
    let dir = std::env::temp_dir().join(format!("peri-app-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("design.toml");
    let mut h = harness();
    h.state_mut().file_path = path.display().to_string();
    h.get_by_role_and_label(Role::Slider, "stiffness_n_per_m")
        .set_value_accesskit(20.0);
    h.step();
    assert_eq!(h.state().params.bellows.stiffness_n_per_m, 20.0);
    h.get_by_label("Save").click();
    h.step();
    let text = std::fs::read_to_string(&path).unwrap();
    // The CLI reads the saved file.
    let p = Params::load(Some(("design.toml", &text)), &[]).unwrap();
    assert_eq!(p, h.state().params);
    // Back to the defaults, then open the file again.
    h.get_by_label("Reset to defaults").click();
    h.step();
    assert_eq!(h.state().params, Params::defaults());
    h.get_by_label("Open").click();
    h.step();
    assert_eq!(h.state().params.bellows.stiffness_n_per_m, 20.0);
    // A broken file is reported and changes nothing.
    std::fs::write(&path, "[feet]\nmu = 7\n").unwrap();
    h.get_by_label("Open").click();
    h.step();
    h.step();
    assert_eq!(h.state().params.bellows.stiffness_n_per_m, 20.0);
    h.get_by_label_contains("cannot open");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn play_advances_simulation_time_and_space_pauses() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.get_by_label("Play").click();
    h.step();
    assert_eq!(h.state().playback.showing, Showing::Crawl);
    assert!(h.state().playback.playing);
    for _ in 0..10 {
        h.step();
    }
    let t = h.state().playback.t_s;
    // 10 frames of 1/60 s at 1×.
    assert!(t > 0.1 && t < 0.25, "t = {t}");
    h.key_press(egui::Key::Space);
    h.step();
    assert!(!h.state().playback.playing);
    let paused = h.state().playback.t_s;
    h.step();
    assert_eq!(h.state().playback.t_s, paused);
    h.key_press(egui::Key::ArrowRight);
    h.step();
    assert!(h.state().playback.t_s > paused);
    h.key_press(egui::Key::Home);
    h.step();
    assert_eq!(h.state().playback.t_s, 0.0);
}

#[test]
fn a_panic_in_the_simulation_thread_is_reported_and_recovered_from() {
    let mut h = harness();
    step_until(&mut h, "the first snapshot", |s| s.snapshot().is_some());
    h.state().sim.inject_panic();
    step_until(&mut h, "the panic report", |s| !s.sim.panics().is_empty());
    h.get_by_label_contains("the simulation failed (injected test panic)");
    // The window keeps working: a slider change is computed.
    h.get_by_role_and_label(Role::Slider, "φR right servo")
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
    h.state_mut().adapter = "test adapter".into();
    h.key_press(egui::Key::F1);
    h.step();
    for (key, _) in peri::app::studio::SHORTCUTS {
        h.get_by_label(key);
    }
    h.get_by_label("graphics adapter: test adapter");
}

#[test]
fn record_writes_the_current_gait_and_reports_progress_and_errors() {
    let dir = std::env::temp_dir().join(format!("peri-app-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("crawl.gif");
    let mut h = harness();
    {
        let st = h.state_mut();
        st.record_form.out = out.display().to_string();
        st.record_form.width = 160;
        st.record_form.height = 100;
        st.record_form.fps = 10;
        st.record_form.slowdown = 1.0;
        st.cycles = 1;
    }
    // A target in a missing directory is refused at once, with `peri record`'s message.
    h.state_mut().record_form.out = dir.join("missing/x.gif").display().to_string();
    h.get_by_label_contains("Record left gait").click();
    h.step();
    h.step();
    assert!(h.state().recording.is_none());
    h.get_by_label_contains("cannot record");
    h.state_mut().record_form.out = out.display().to_string();
    h.get_by_label_contains("Record left gait").click();
    h.step();
    assert!(h.state().recording.is_some());
    step_until(&mut h, "the recording to finish", |s| s.recording.is_none());
    h.step();
    let (text, ok) = h.state().status.clone().unwrap();
    assert!(!ok && text.starts_with("recorded "), "{text}");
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
