//! `peri fit`: parameters recovered from measurements the model itself made, and refusals.

use crate::common::{peri, peri_json, rejects};
use peri::model::params::Params;
use peri::model::robot::{GAIT_STEPS, Gait, Robot};
use serde_json::Value;
use std::path::{Path, PathBuf};

const KT: &str = "drive.stiffness_nmm_per_rad";
const Y0: &str = "bellows.preload_mm";

/// The true design of the synthetic measurements: k_t and y0 moved off their defaults (11.5
/// N·mm/rad, 31.5 mm) inside the band where every forward cell snaps.
const TRUE_KT: f64 = 11.2;
const TRUE_Y0: f64 = 33.0;

fn truth() -> Params {
    Params::defaults()
        .with_value(KT, TRUE_KT)
        .and_then(|p| p.with_value(Y0, TRUE_Y0))
        .unwrap()
}

/// Deterministic pseudo-noise in [−1, 1) (a 64-bit LCG, fixed seed).
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Steps 1–4 of the forward, left and right gaits of `p` (dynamic model) as measurement CSV,
/// each coordinate moved by up to ±`noise_mm`.
fn measurements(p: &Params, noise_mm: f64) -> String {
    let robot = Robot::new(p);
    let mut noise = Noise(0x5045_5249);
    let mut text = String::from("gait,step,x_mm,y_mm\n");
    for g in Gait::ALL {
        let poses = robot.gait(g).unwrap();
        for (k, pose) in poses.iter().enumerate().skip(1).take(GAIT_STEPS) {
            let x = pose.dynamic.x_mm + noise_mm * noise.next();
            let y = pose.dynamic.y_mm + noise_mm * noise.next();
            text += &format!("{},{k},{x},{y}\n", g.name());
        }
    }
    text
}

fn temp(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn fit_json(measurements: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["fit", "--measurements", measurements.to_str().unwrap()];
    args.extend_from_slice(extra);
    peri_json(&args)
}

fn row<'a>(v: &'a Value, key: &str) -> &'a Value {
    v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["key"] == key)
        .unwrap_or_else(|| panic!("no row {key}: {v}"))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn noise_free_measurements_give_back_the_true_values() {
    let dir = tempfile::tempdir().unwrap();
    let m = temp(&dir, "m.csv", &measurements(&truth(), 0.0));
    let out = dir.path().join("fitted.toml");
    let v = fit_json(&m, &["--out", out.to_str().unwrap()]);
    // Default free parameters: k_t and y0, from the defaults.
    assert_eq!(v["rows"].as_array().unwrap().len(), 2);
    let (kt, y0) = (row(&v, KT), row(&v, Y0));
    assert_eq!(num(&kt["start"]), 11.5);
    assert_eq!(num(&y0["start"]), 31.5);
    assert!((num(&kt["fitted"]) - TRUE_KT).abs() < 1e-3, "{kt}");
    assert!((num(&y0["fitted"]) - TRUE_Y0).abs() < 1e-2, "{y0}");
    assert!(num(&v["rms_after_mm"]) < 1e-3, "{}", v["rms_after_mm"]);
    assert!(num(&v["rms_before_mm"]) > 0.1);
    assert!(num(&v["max_dyn_error_pct_after"]) < 0.01);
    assert!(num(&v["max_dyn_error_pct_before"]) > 1.0);
    // 12 measurements, 24 residuals, 2 parameters.
    assert_eq!(
        (v["residuals"].as_u64(), v["dof"].as_u64()),
        (Some(24), Some(22))
    );
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 12);
    for s in steps {
        assert!(num(&s["after_error_mm"]) < 1e-3, "{s}");
    }
    // k_t and y0 trade off against each other: a strong correlation, flagged.
    let r = num(&v["correlation"]["matrix"][0][1]);
    assert!(r.abs() > 0.9 && r.abs() <= 1.0, "{r}");
    assert_eq!(
        v["correlation"]["matrix"][1][0],
        v["correlation"]["matrix"][0][1]
    );
    let weak = v["weakly_identifiable"].as_array().unwrap();
    assert_eq!(weak.len(), 1);
    assert_eq!(
        (&weak[0]["a"], &weak[0]["b"]),
        (&Value::from(KT), &Value::from(Y0))
    );
    // The starting design and 4096 scan points, at most 3 refinements, within the budget.
    assert_eq!(v["scan_points"], 4097);
    let refined = v["refined"].as_array().unwrap().len();
    assert!((1..=3).contains(&refined), "{refined}");
    let win = v["winning_start"]["index"].as_u64().unwrap();
    assert!(win < 4097);
    assert!(v["evaluations"].as_u64().unwrap() <= v["budget"].as_u64().unwrap());
    assert_eq!(
        v["budget"],
        peri::model::fit::max_evaluations(2) as u64,
        "{}",
        v["budget"]
    );
    // The measurements are explained.
    assert_eq!(v["verdict"], "explained");
    assert_eq!(v["noise"], "estimated");
    assert!(num(&v["noise_mm"]) > 0.1, "{}", v["noise_mm"]);
    assert!(num(&v["wall_s"]) >= 0.0);

    // The written design loads everywhere `--params` does, with the fitted values.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("# Peri Studio design: "), "{text}");
    assert!(text.contains("# Fitted by `peri fit` to 12 measured positions"));
    let p = Params::from_toml_str(&text).unwrap();
    assert!((p.value_of(KT).unwrap() - num(&kt["fitted"])).abs() < 1e-6);
    assert!((p.value_of(Y0).unwrap() - num(&y0["fitted"])).abs() < 1e-6);
    assert_eq!(p.feet.mu, 0.51);
    let s = peri_json(&[
        "--params",
        out.to_str().unwrap(),
        "--format",
        "json",
        "sweep",
        "--param",
        "feet.mu",
        "--from",
        "0.51",
        "--to",
        "0.51",
        "--steps",
        "1",
    ]);
    assert_eq!(s["rows"].as_array().unwrap().len(), 1);
    peri()
        .args(["--params", out.to_str().unwrap(), "summary"])
        .assert()
        .success();
    // Validating the fitted design against the same file: errors near zero.
    let val = peri_json(&[
        "--params",
        out.to_str().unwrap(),
        "validate",
        "--measurements",
        m.to_str().unwrap(),
    ]);
    assert!(num(&val["max_dyn_error_pct"]) < 0.01);
    crate::common::assert_no_live_temporaries_in(dir.path());
}

#[test]
fn noisy_measurements_give_the_true_values_within_their_errors() {
    let dir = tempfile::tempdir().unwrap();
    let m = temp(&dir, "m.csv", &measurements(&truth(), 0.05));
    let v = fit_json(&m, &[]);
    for (key, truth, tol) in [(KT, TRUE_KT, 0.15), (Y0, TRUE_Y0, 1.5)] {
        let r = row(&v, key);
        let (fitted, se) = (num(&r["fitted"]), num(&r["std_error"]));
        assert!((fitted - truth).abs() < tol, "{r}");
        assert!(se > 0.0 && (fitted - truth).abs() < 3.0 * se, "{r}");
    }
    // The residuals are of the size of the noise (uniform ±0.05 mm: RMS 0.029 mm).
    let rms = num(&v["rms_after_mm"]);
    assert!(rms > 0.01 && rms < 0.05, "{rms}");
    assert!(num(&v["sigma_mm"]) > 0.01);
}

/// Standard errors are given only where they are defined, and where not the fit says why,
/// naming the parameter: an exactly determined fit (two forward steps, whose x no parameter
/// moves, for two free parameters) and a free parameter that moves no residual.
#[test]
fn undefined_standard_errors_say_why() {
    let dir = tempfile::tempdir().unwrap();
    let all = measurements(&truth(), 0.0);
    let two: String = all.lines().take(3).map(|l| format!("{l}\n")).collect();
    assert!(
        two.ends_with("forward,2,0,") || two.contains("forward,2,"),
        "{two}"
    );
    let m = temp(&dir, "two.csv", &two);
    let v = fit_json(&m, &[]);
    for key in [KT, Y0] {
        assert!(row(&v, key)["std_error"].is_null(), "{v}");
    }
    let note = v["std_error_note"]
        .as_str()
        .unwrap_or_else(|| panic!("{v}"));
    assert!(note.contains("exactly determined"), "{note}");
    assert!(v["correlation"]["matrix"].is_null());

    let m = temp(&dir, "all.csv", &all);
    let v = fit_json(&m, &["--free", "feet.mu,bellows.free_length_mm"]);
    let note = v["std_error_note"]
        .as_str()
        .unwrap_or_else(|| panic!("{v}"));
    assert!(
        note.contains("bellows.free_length_mm") && note.contains("no effect"),
        "{note}"
    );
    assert!(!note.contains("feet.mu"), "{note}");
    // Where they are defined there is no note.
    let v = fit_json(&m, &["--free", "feet.mu"]);
    assert!(v["std_error_note"].is_null(), "{v}");
    assert!(row(&v, "feet.mu")["std_error"].is_number());
}

#[test]
fn friction_alone_is_fitted_and_csv_lists_the_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let truth = Params::defaults().with_value("feet.mu", 0.53).unwrap();
    let m = temp(&dir, "m.csv", &measurements(&truth, 0.0));
    let v = fit_json(&m, &["--free", "feet.mu"]);
    assert!(
        (num(&row(&v, "feet.mu")["fitted"]) - 0.53).abs() < 1e-4,
        "{v}"
    );
    assert_eq!(v["scan_points"], 2049);
    assert_eq!(v["correlation"]["matrix"], serde_json::json!([[1.0]]));
    let out = peri()
        .args([
            "fit",
            "--measurements",
            m.to_str().unwrap(),
            "--free",
            "feet.mu",
        ])
        .args(["--format", "csv"])
        .assert()
        .success()
        .get_output()
        .clone();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with("key,unit,start,fitted,std_error,lower,upper\nfeet.mu,,0.51,"),
        "{text}"
    );
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("rms_after_mm = ")
    );
}

#[test]
fn bad_free_lists_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let m = temp(&dir, "m.csv", &measurements(&Params::defaults(), 0.0));
    let m = m.to_str().unwrap();
    let fit = |free: &str| {
        vec!["fit", "--measurements", m, "--free", free]
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let check = |free: &str, needles: &[&str]| {
        let args = fit(free);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        rejects(&args, needles);
    };
    check("", &["--free = \"\"", "no free parameter", KT]);
    check(" , ", &["no free parameter"]);
    check("feet.mu,", &["an empty name"]);
    check(
        "drive.stifness_nmm_per_rad",
        &[
            "`drive.stifness_nmm_per_rad` is not a parameter",
            "did you mean `drive.stiffness_nmm_per_rad`?",
            "feet.mu",
        ],
    );
    check(
        "mu",
        &[
            "`mu` is not a parameter",
            "can be fitted are cell.radius_mm",
        ],
    );
    check(
        "drive.snap_order",
        &["`drive.snap_order` cannot be fitted: it is not a number"],
    );
    check(
        "cell.sides",
        &["`cell.sides` cannot be fitted: it is an integer"],
    );
    check(
        "feet.mu,bellows.preload_mm,feet.mu",
        &["`feet.mu` is named twice"],
    );
}

#[test]
fn bad_measurements_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let one = temp(&dir, "one.csv", "gait,step,x_mm,y_mm\nforward,4,0,15\n");
    let one = one.to_str().unwrap();
    // One measured point (two residuals) for two free parameters.
    rejects(
        &["fit", "--measurements", one],
        &["1 measured point(s) for 2 free parameter(s)", "one.csv"],
    );
    // The same file fits one parameter.
    let v = peri_json(&["fit", "--measurements", one, "--free", "feet.mu"]);
    assert_eq!(v["dof"], 1);
    // parse_measurements' messages.
    let bad = temp(&dir, "bad.csv", "gait,step,x,y\nforward,1,0,5\n");
    rejects(
        &["fit", "--measurements", bad.to_str().unwrap()],
        &["line 1", "expected exactly gait,step,x_mm,y_mm"],
    );
    let bad = temp(&dir, "bad2.csv", "gait,step,x_mm,y_mm\nsideways,1,0,5\n");
    rejects(
        &["fit", "--measurements", bad.to_str().unwrap()],
        &["line 2, column 1 (gait)", "`sideways` is not a gait"],
    );
    let flat = temp(
        &dir,
        "flat.csv",
        "gait,step,x_mm,y_mm\nforward,0,0,0\nleft,0,0,0\n",
    );
    rejects(
        &["fit", "--measurements", flat.to_str().unwrap()],
        &["no measurement has a forward expansion y_mm of at least"],
    );
    // Measurements of 1e308 are not fitted ("RMS inf, converged"): refused, naming the cell.
    let huge = temp(
        &dir,
        "huge.csv",
        "gait,step,x_mm,y_mm\nforward,1,0,1e308\nforward,2,0,1e308\n",
    );
    rejects(
        &["fit", "--measurements", huge.to_str().unwrap()],
        &["line 2, column 4 (y_mm)", "within ±10000"],
    );
    rejects(
        &["fit", "--measurements", "/nonexistent/m.csv"],
        &["--measurements", "/nonexistent/m.csv", "no such file"],
    );
    // A parameter file needs a .toml name and is not written on refusal.
    let out = dir.path().join("fitted.txt");
    rejects(
        &[
            "fit",
            "--measurements",
            one,
            "--free",
            "feet.mu",
            "--out",
            out.to_str().unwrap(),
        ],
        &["--out", "expected a file ending in .toml"],
    );
    assert!(!out.exists());
}

#[test]
fn the_fit_figure_shows_the_residuals() {
    use peri::figures::{FigureId, FigureInputs, build};
    use peri::model::validate::parse_measurements;
    let measured = parse_measurements("m.csv", &measurements(&truth(), 0.0)).unwrap();
    let mut inputs = FigureInputs::new(Params::defaults());
    inputs.measurements = Some(measured.clone());
    let at_defaults = build(FigureId::Fit, &inputs, &|| false).unwrap();
    assert_eq!(at_defaults.panels.len(), 3);
    let residuals = |f: &peri::figures::Figure| -> Vec<f64> {
        f.panels[2]
            .series
            .iter()
            .flat_map(|s| s.xy().iter().map(|p| p[1]))
            .collect()
    };
    assert_eq!(residuals(&at_defaults).len(), 12);
    assert!(residuals(&at_defaults).iter().any(|r| *r > 0.1));
    // The same RMS as `peri fit` reports before fitting.
    assert!(
        at_defaults
            .caption
            .contains("12 measured positions: RMS residual"),
        "{}",
        at_defaults.caption
    );
    inputs.params = truth();
    let at_truth = build(FigureId::Fit, &inputs, &|| false).unwrap();
    assert!(residuals(&at_truth).iter().all(|r| *r < 1e-9));
    // Measured points lie on the model's lines at the true design.
    let y = &at_truth.panels[0];
    let line = y
        .series
        .iter()
        .find(|s| s.name == "left, model")
        .unwrap()
        .xy();
    let pts = y
        .series
        .iter()
        .find(|s| s.name == "left, measured")
        .unwrap()
        .xy();
    for p in pts {
        assert!((line[p[0] as usize][1] - p[1]).abs() < 1e-9);
    }
    // Without measurements: the model alone.
    inputs.measurements = None;
    assert_eq!(
        build(FigureId::Fit, &inputs, &|| false)
            .unwrap()
            .panels
            .len(),
        2
    );
}

mod window {
    //! The window's "Fit to measurements…": the form, the job off the UI thread, the fitted
    //! design loaded with one step of undo, cancel.
    use super::*;
    use egui::accesskit::Role;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    use peri::app::Studio;
    use peri::app::command::Command;
    use peri::app::platform::{Event, FitJob, FitJobError, Platform, PlatformError};
    use peri::app::state::StatusKind;
    use peri::desktop::Native;
    use peri::figures::FigureId;
    use peri::model::fit::FitError;
    use peri::model::validate::parse_measurements;
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    fn harness() -> Harness<'static, Studio> {
        let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(|| {});
        let studio = Studio::new(Params::defaults(), Box::new(Native::new(wake)));
        Harness::builder()
            .with_size(egui::vec2(1280.0, 800.0))
            .with_step_dt(1.0 / 60.0)
            .build_ui_state(|ui, st: &mut Studio| st.ui(ui), studio)
    }

    fn step_until(h: &mut Harness<'_, Studio>, what: &str, done: impl Fn(&Studio) -> bool) {
        // A guard against a hang, not a timing requirement: the fit and its landscape take
        // seconds, more on a busy machine.
        let end = Instant::now() + Duration::from_secs(300);
        while !done(h.state()) {
            assert!(Instant::now() < end, "timed out waiting for {what}");
            std::thread::sleep(Duration::from_millis(5));
            h.step();
        }
        h.step();
    }

    #[test]
    fn the_fit_button_loads_the_fitted_design_with_undo() {
        let dir = tempfile::tempdir().unwrap();
        let m = temp(&dir, "m.csv", &measurements(&truth(), 0.0));
        let mut h = harness();
        h.get_by_label("Fit…").click();
        h.step();
        let field = h.get_by_role_and_label(Role::TextInput, "measured");
        field.click();
        h.step();
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
        h.step();
        h.get_by_role_and_label(Role::TextInput, "measured")
            .type_text(&m.display().to_string());
        h.step();
        h.key_press(egui::Key::Enter);
        h.step();
        h.get_by_label("Fit").click();
        step_until(&mut h, "the fit", |s| s.forms().fit().last().is_some());
        let s = h.state();
        let last = s.forms().fit().last().unwrap().clone();
        let summary = last.text;
        assert_eq!(last.kind, StatusKind::Info, "{summary}");
        assert!(
            summary.contains("k_t = 11.2000") && summary.contains("y0 = 33.0000"),
            "{summary}"
        );
        assert!(summary.contains("weakly identifiable"), "{summary}");
        assert!(
            summary.contains("the fit explains the measurements"),
            "{summary}"
        );
        // The landscape over k_t and y0, with the search and the result in it.
        let l = s.view().plots().landscape().expect("a landscape");
        assert_eq!((l.x.len(), l.y.len()), (48, 48));
        assert!(l.rms_mm.iter().flatten().any(|v| *v > 1.0));
        assert!(!l.paths.is_empty() && !l.scan.is_empty());
        assert!((l.result[0] - TRUE_KT).abs() < 1e-3, "{:?}", l.result);
        assert!((s.design().params().drive.stiffness_nmm_per_rad - TRUE_KT).abs() < 1e-3);
        assert!((s.design().params().bellows.preload_mm - TRUE_Y0).abs() < 1e-2);
        assert!(s.status().unwrap().text.contains("Ctrl+Z: undo"));
        // The fit figure shows the fitted design against the measurements: residuals near 0.
        assert_eq!(s.view().plots().tab(), FigureId::Fit);
        assert_eq!(s.view().plots().measurements().map(<[_]>::len), Some(12));
        step_until(&mut h, "the fit figure", |s| {
            s.sim().figure().is_some_and(|f| {
                f.id == FigureId::Fit
                    && f.figure.as_ref().is_ok_and(|fig| {
                        fig.panels.len() == 4
                            && fig.panels[3].heatmap().is_some()
                            && fig.panels[2]
                                .series
                                .iter()
                                .all(|r| r.xy().iter().all(|p| p[1] < 1e-3))
                    })
            })
        });
        h.state_mut().execute(Command::Undo);
        assert_eq!(*h.state().design().params(), Params::defaults());

        // A bad free list and a missing file are said, and nothing loads.
        h.state_mut().execute(Command::Fit {
            measurements: m.display().to_string(),
            free: "cell.sides".into(),
            noise: String::new(),
        });
        let last = h.state().forms().fit().last().unwrap().clone();
        assert!(
            last.is_error() && last.text.contains("`cell.sides` cannot be fitted"),
            "{last:?}"
        );
        h.state_mut().execute(Command::Fit {
            measurements: "/nonexistent/m.csv".into(),
            free: "feet.mu".into(),
            noise: String::new(),
        });
        step_until(&mut h, "the refusal", |s| {
            s.forms()
                .fit()
                .last()
                .is_some_and(|l| l.text.contains("/nonexistent/m.csv"))
        });
        assert!(h.state().forms().fit().last().unwrap().is_error());
        assert_eq!(*h.state().design().params(), Params::defaults());
    }

    #[test]
    fn the_fit_forms_noise_is_applied_whole_or_refused_as_typed() {
        let dir = tempfile::tempdir().unwrap();
        let m = temp(&dir, "m.csv", &measurements(&truth(), 0.0));
        let mut h = harness();
        h.get_by_label("Fit…").click();
        h.step();
        let type_into = |h: &mut Harness<'_, Studio>, label: &str, text: &str| {
            h.get_by_role_and_label(Role::TextInput, label).click();
            h.step();
            h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
            h.step();
            h.get_by_role_and_label(Role::TextInput, label)
                .type_text(text);
            h.step();
            h.key_press(egui::Key::Enter);
            h.step();
        };
        type_into(&mut h, "measured", &m.display().to_string());
        // Not a number, or out of range: refused as typed, naming the field, the value and
        // what is allowed, and no fit starts.
        for (typed, why) in [
            ("1,5", "not a number"),
            ("0", "out of range"),
            ("150", "out of range"),
        ] {
            type_into(&mut h, "noise", typed);
            h.get_by_label("Fit").click();
            h.step();
            let last = h.state().forms().fit().last().unwrap().clone();
            assert!(last.is_error(), "{typed}: {last:?}");
            for needle in [
                "noise",
                typed,
                why,
                "at most 100 mm",
                "1 % of the largest measured travel",
            ] {
                assert!(
                    last.text.contains(needle),
                    "{typed}: no {needle:?} in {:?}",
                    last.text
                );
            }
            assert!(
                h.state().jobs().file_busy().is_none(),
                "{typed}: the measurements are being read for a fit"
            );
            let field = h.get_by_role_and_label(Role::TextInput, "noise");
            assert_eq!(field.value().as_deref(), Some(typed), "kept as typed");
            assert_eq!(*h.state().design().params(), Params::defaults());
        }
        // A number of mm is applied whole: the verdict is against that noise.
        type_into(&mut h, "noise", "0.5");
        h.get_by_label("Fit").click();
        step_until(&mut h, "the fit", |s| {
            s.forms().fit().last().is_some_and(|l| !l.is_error())
        });
        let summary = h.state().forms().fit().last().unwrap().text.clone();
        assert!(
            summary.contains("the fit explains the measurements")
                && summary.contains("the stated measurement noise 0.500 mm"),
            "{summary}"
        );
    }

    #[test]
    fn a_fit_on_its_thread_reports_progress_and_cancels() {
        let text = measurements(&truth(), 0.0);
        let job = FitJob {
            params: Params::defaults(),
            free: vec![KT.into(), Y0.into()],
            measured: parse_measurements("m.csv", &text).unwrap(),
            source: "m.csv".into(),
            noise_mm: None,
        };
        let mut p = Native::new(Arc::new(|| {}));
        p.fit(job.clone()).unwrap();
        assert!(p.fit(job).is_err(), "one fit at a time");
        assert!(p.fitting().is_some());
        p.cancel_fit();
        let end = Instant::now() + Duration::from_secs(30);
        let result = loop {
            assert!(Instant::now() < end, "timed out");
            if let Some(Event::Fitted { result, .. }) = p.poll().into_iter().next() {
                break result;
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        assert!(
            matches!(
                result,
                Err(PlatformError::Fit(FitJobError::Fit(FitError::Cancelled)))
            ),
            "{result:?}"
        );
        assert!(p.fitting().is_none());
    }
}

/// A fit job and its outcome as JSON (what the page posts to its fit worker and hears back):
/// both round-trip exactly, and a broken or invalid answer is refused, not loaded.
#[test]
fn a_fit_job_and_its_outcome_round_trip_as_json() {
    use peri::app::platform::{FitJob, FitJobError, FittedDesign};
    use peri::model::fit::FitError;
    let source = "measured.csv";
    let measured =
        peri::model::validate::parse_measurements(source, &measurements(&truth(), 0.0)).unwrap();
    let job = FitJob {
        params: Params::defaults().with_value("feet.mu", 0.3).unwrap(),
        free: vec![KT.into(), Y0.into()],
        measured,
        source: source.into(),
        noise_mm: Some(0.25),
    };
    assert_eq!(FitJob::from_json(&job.to_json()).unwrap(), job);
    // A job without a noise (an older page's) has the noise estimated.
    let without = job.to_json().replace(",\"noise_mm\":0.25", "");
    assert!(!without.contains("noise_mm"), "{without}");
    assert_eq!(FitJob::from_json(&without).unwrap().noise_mm, None);
    let ok = Ok(FittedDesign {
        params: truth(),
        summary: "k_t = 11.2".to_string(),
        explained: false,
        landscape: Some(Box::new(peri::model::fit::Landscape {
            keys: [KT.into(), Y0.into()],
            log: [true, false],
            x: vec![1.0, 10.0],
            y: vec![20.0, 30.0],
            rms_mm: vec![Some(1.5), None, Some(0.25), Some(3.0)],
            scan: vec![[2.0, 25.0]],
            paths: vec![vec![[2.0, 25.0], [3.0, 26.5]]],
            result: [3.0, 26.5],
        })),
    });
    assert_eq!(FitJob::outcome_from_json(&FitJob::outcome_json(&ok)), ok);
    // A failure comes back as its message.
    let failed = Err(FitJobError::Fit(FitError::NoFree));
    assert_eq!(
        FitJob::outcome_from_json(&FitJob::outcome_json(&failed)),
        Err(FitJobError::Remote(FitError::NoFree.to_string()))
    );
    assert!(
        FitJob::from_json("{")
            .unwrap_err()
            .to_string()
            .starts_with("a fit job:")
    );
    let bad_gait = job.to_json().replace("\"left\"", "\"sideways\"");
    assert!(
        FitJob::from_json(&bad_gait)
            .unwrap_err()
            .to_string()
            .contains("sideways"),
        "{bad_gait}"
    );
    // An answer with a design outside the parameter table is refused.
    let out_of_range = FitJob::outcome_json(&ok).replace("\"mu\":0.51", "\"mu\":7.0");
    assert_ne!(out_of_range, FitJob::outcome_json(&ok));
    let e = FitJob::outcome_from_json(&out_of_range)
        .unwrap_err()
        .to_string();
    assert!(e.contains("feet.mu"), "{e}");
}

/// Six true designs spread over the search ranges of k_t (1–1000 N·mm/rad, logarithmic) and
/// y0 (0–100 mm), away from the defaults (11.5 N·mm/rad, 31.5 mm).
const SIX_TRUTHS: [(f64, f64); 6] = [
    (4.0, 70.0),
    (7.0, 15.0),
    (25.0, 50.0),
    (60.0, 20.0),
    (150.0, 60.0),
    (300.0, 10.0),
];

fn fit_to(truth_kt: f64, truth_y0: f64, noise_mm: f64) -> peri::model::fit::FitReport {
    use peri::model::fit::{DEFAULT_FREE, fit, free_parameters};
    let truth = Params::defaults()
        .with_value(KT, truth_kt)
        .and_then(|p| p.with_value(Y0, truth_y0))
        .unwrap();
    let text = measurements(&truth, noise_mm);
    let measured = peri::model::validate::parse_measurements("m.csv", &text).unwrap();
    let free = free_parameters(&DEFAULT_FREE).unwrap();
    fit(&Params::defaults(), &free, &measured, &mut |_, _| true).unwrap()
}

#[test]
fn six_hidden_truths_are_found_from_noise_free_measurements() {
    for (kt, y0) in SIX_TRUTHS {
        let r = fit_to(kt, y0, 0.0);
        let (_, rms) = r.rms_mm();
        assert!(
            rms <= 0.01,
            "truth ({kt}, {y0}): RMS {rms} mm: {}",
            r.summary()
        );
        for (f, truth) in r.fitted.iter().zip([kt, y0]) {
            assert!(
                (f.value - truth).abs() <= 0.01 * truth,
                "truth ({kt}, {y0}): {} = {}: {}",
                f.spec.symbol,
                f.value,
                r.summary()
            );
        }
        assert!(r.verdict.explained, "{}", r.summary());
        assert!(r.evaluations <= r.budget);
    }
}

#[test]
fn six_hidden_truths_are_found_within_their_errors_from_noisy_measurements() {
    for (kt, y0) in SIX_TRUTHS {
        let r = fit_to(kt, y0, 0.05);
        assert!(r.verdict.explained, "truth ({kt}, {y0}): {}", r.summary());
        for (i, (f, truth)) in r.fitted.iter().zip([kt, y0]).enumerate() {
            let within = f
                .std_error
                .is_some_and(|se| (f.value - truth).abs() <= 2.0 * se);
            let weak = r.weak_pairs.iter().any(|&(a, b, _)| a == i || b == i);
            assert!(
                within || weak,
                "truth ({kt}, {y0}): {} = {} ± {:?}: {}",
                f.spec.symbol,
                f.value,
                f.std_error,
                r.summary()
            );
        }
    }
}

/// The case of a narrow valley cut into pieces by the model's jumps: the RMS residual along
/// k_t at y0 = 33.2 mm is 5.19 mm at 13.5 N·mm/rad, 0.39 mm at 13.6, 0 at 13.7 and 9.06 mm at
/// 13.9; the fit finds the piece that holds the answer.
#[test]
fn a_truth_in_a_narrow_piece_of_the_valley_is_found() {
    let r = fit_to(13.7, 33.2, 0.0);
    assert!(r.rms_mm().1 <= 0.01, "{}", r.summary());
    assert!(
        (r.fitted[0].value - 13.7).abs() <= 0.01 * 13.7,
        "{}",
        r.summary()
    );
    assert!(
        (r.fitted[1].value - 33.2).abs() <= 0.01 * 33.2,
        "{}",
        r.summary()
    );
}

/// Poses the model cannot make (every measured position 1.5 times what the model gives at
/// k_t = 13.7 N·mm/rad, y0 = 33.2 mm): the best fit found is reported, with the verdict that
/// it did not explain them, exit 0.
#[test]
fn measurements_the_model_cannot_explain_get_that_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let design = Params::defaults()
        .with_value(KT, 13.7)
        .and_then(|p| p.with_value(Y0, 33.2))
        .unwrap();
    let text = measurements(&design, 0.0);
    let scaled: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return format!("{l}\n");
            }
            let f: Vec<&str> = l.split(',').collect();
            let x: f64 = f[2].parse().unwrap();
            let y: f64 = f[3].parse().unwrap();
            format!("{},{},{},{}\n", f[0], f[1], 1.5 * x, 1.5 * y)
        })
        .collect();
    let m = temp(&dir, "scaled.csv", &scaled);
    let v = fit_json(&m, &[]);
    assert_eq!(v["verdict"], "not explained", "{v}");
    let text = v["verdict_text"].as_str().unwrap();
    assert!(text.contains("did not explain"), "{text}");
    assert!(num(&v["rms_after_mm"]) > 3.0 * num(&v["noise_mm"]));
    assert!(num(&v["rms_per_noise"]) > 3.0);
    // The CSV form says it on stderr, and the fitted file says it too.
    let out_toml = dir.path().join("best.toml");
    let out = peri()
        .args(["fit", "--measurements", m.to_str().unwrap()])
        .args(["--format", "csv", "--out", out_toml.to_str().unwrap()])
        .assert()
        .success()
        .get_output()
        .clone();
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("verdict: the fit did not explain the measurements"),
        "{err}"
    );
    let toml = std::fs::read_to_string(&out_toml).unwrap();
    assert!(
        toml.contains("# the fit did not explain the measurements"),
        "{toml}"
    );
    // The library's report says it in its summary, first.
    let measured = peri::model::validate::parse_measurements("s.csv", &scaled).unwrap();
    let free = peri::model::fit::free_parameters(&[KT, Y0]).unwrap();
    let r = peri::model::fit::fit(&Params::defaults(), &free, &measured, &mut |_, _| true).unwrap();
    assert!(!r.verdict.explained);
    assert!(
        r.summary()
            .starts_with("the fit did not explain the measurements"),
        "{}",
        r.summary()
    );
}

/// A stated noise decides the verdict: noisy measurements (±0.05 mm) are explained at their
/// noise, and not at a noise a hundred times smaller; a bad noise is refused, naming the flag.
#[test]
fn the_cli_prints_the_verdict_against_a_stated_noise() {
    let dir = tempfile::tempdir().unwrap();
    let m = temp(&dir, "m.csv", &measurements(&truth(), 0.05));
    let v = fit_json(&m, &["--noise-mm", "0.03"]);
    assert_eq!(v["noise"], "stated");
    assert_eq!(num(&v["noise_mm"]), 0.03);
    assert_eq!(v["verdict"], "explained", "{v}");
    let small = fit_json(&m, &["--noise-mm", "0.0003"]);
    assert_eq!(small["verdict"], "not explained", "{small}");
    let text = small["verdict_text"].as_str().unwrap();
    assert!(
        text.contains("did not explain") && text.contains("the stated measurement noise"),
        "{text}"
    );
    for bad in ["0", "-1", "nan", "1000"] {
        let flag = format!("--noise-mm={bad}");
        rejects(
            &["fit", "--measurements", m.to_str().unwrap(), &flag],
            &["--noise-mm", "must be a number above 0 and at most 100 mm"],
        );
    }
}

/// The scan, the screening and the valley search evaluate in parallel batches whose results
/// keep their order: one thread and two give the same fit, to the last bit.
#[test]
fn the_fit_is_the_same_on_every_thread_count() {
    use peri::model::fit::{fit, free_parameters};
    let measured =
        peri::model::validate::parse_measurements("m.csv", &measurements(&truth(), 0.05)).unwrap();
    let free = free_parameters(&["feet.mu"]).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| fit(&Params::defaults(), &free, &measured, &mut |_, _| true).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.fitted[0].value.to_bits(), two.fitted[0].value.to_bits());
    assert_eq!(one.ssr_after.to_bits(), two.ssr_after.to_bits());
    assert_eq!(one.evaluations, two.evaluations);
    assert_eq!(one.refinements, two.refinements);
}
