//! Figures: the series each one has, the physics they show where docs/model.md fixes it, and
//! the file backends (SVG parses and is deterministic, PNG has the size asked for, CSV names
//! its units); `peri figures` and `peri map` end to end.

use crate::common::{peri, rejects};
use peri::figures::build::{MapSpec, SweepSpec};
use peri::figures::{
    Figure, FigureError, FigureId, FigureInputs, Item, MarkKind, Pick, build, csv, file,
};
use peri::model::design::{pareto_front, sweep, sweep_values};
use peri::model::params::Params;
use peri::model::robot::{GAIT_STEPS, Gait, Robot};

/// Small grids, so that every figure is computed in well under a second.
fn small() -> FigureInputs {
    let mut i = FigureInputs::new(Params::defaults());
    i.bellows_sweep.steps = 24;
    i.friction_sweep.steps = 24;
    i.events_sweep.steps = 24;
    i.map.steps = (6, 5);
    i.turning_steps = 9;
    i.cycles = 3;
    i
}

fn fig(id: FigureId, inputs: &FigureInputs) -> Figure {
    build(id, inputs, &|| false).unwrap_or_else(|e| panic!("{}: {e}", id.name()))
}

fn series<'a>(f: &'a Figure, panel: usize, name: &str) -> &'a [[f64; 2]] {
    f.panels[panel]
        .series
        .iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("{}: no series {name:?}", f.id.name()))
        .xy()
}

#[test]
fn every_figure_has_named_finite_series() {
    let inputs = small();
    for id in FigureId::ALL {
        let f = fig(id, &inputs);
        assert_eq!(f.id, id);
        assert!(!f.title.is_empty() && !f.caption.is_empty());
        assert!(!f.panels.is_empty(), "{}", id.name());
        for p in &f.panels {
            assert!(!p.x.label.is_empty() && !p.y.label.is_empty());
            assert!(
                !p.series.is_empty(),
                "{}: {} has no series",
                id.name(),
                p.title
            );
            for s in &p.series {
                assert!(!s.name.is_empty());
                match &s.item {
                    Item::Heatmap(h) => {
                        assert_eq!(h.values.len(), h.x.len() * h.y.len());
                        assert!(h.values.iter().all(|v| v.is_finite()), "{}", s.name);
                        assert!(h.range.0 < h.range.1);
                    }
                    _ => {
                        assert!(!s.xy().is_empty(), "{}: {} is empty", id.name(), s.name);
                        assert!(
                            s.xy().iter().all(|p| p[0].is_finite() && p[1].is_finite()),
                            "{}: {} has a non-finite point",
                            id.name(),
                            s.name
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn the_free_twist_curve_is_zero_at_the_stable_states_and_the_snap() {
    let f = fig(FigureId::FreeTwist, &small());
    let force = series(&f, 0, "F_zt");
    assert!(force.windows(2).all(|w| w[1][0] > w[0][0]), "x increases");
    let stroke = Robot::new(&Params::defaults()).tower.cell().stroke_mm();
    assert!(force[0][1].abs() < 1e-9 && force[0][0] == 0.0);
    let last = force[force.len() - 1];
    assert!(
        (last[0] - stroke).abs() < 1e-9 && last[1].abs() < 1e-6,
        "{last:?}"
    );
    // Positive, then negative: one sign change, at the snap mark (docs/model.md §2: 3.342 mm).
    let changes: Vec<usize> = (1..force.len())
        .filter(|&i| force[i - 1][1] > 0.0 && force[i][1] <= 0.0)
        .collect();
    assert_eq!(changes.len(), 1);
    let snap = f.panels[0]
        .marks
        .iter()
        .find(|m| m.kind == MarkKind::Unstable)
        .unwrap();
    assert!((snap.at[0] - 3.342).abs() < 1e-3, "{:?}", snap.at);
    let i = changes[0];
    assert!(force[i - 1][0] <= snap.at[0] && snap.at[0] <= force[i][0]);
    // The energy is largest at the snap: its barrier mark is the curve's maximum.
    let e = series(&f, 1, "E");
    let top = e.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
    let barrier = f.panels[1]
        .marks
        .iter()
        .find(|m| m.kind == MarkKind::Unstable)
        .unwrap();
    assert!(barrier.at[1] >= top - 1e-9);
}

#[test]
fn kinematic_expansion_exceeds_the_dynamic_at_step_four_of_the_forward_gait() {
    let f = fig(FigureId::GaitExpansion, &small());
    let dyn_steps = series(&f, 0, "dynamic, stop-and-stare steps");
    let kin_steps = series(&f, 0, "kinematic steps");
    assert_eq!(dyn_steps.len(), GAIT_STEPS + 1);
    assert_eq!(dyn_steps[GAIT_STEPS][0], 200.0);
    assert!(kin_steps[GAIT_STEPS][1] >= dyn_steps[GAIT_STEPS][1]);
    // The step points are the gait's own numbers.
    let table = Robot::new(&Params::defaults()).gait(Gait::Forward).unwrap();
    assert_eq!(dyn_steps[GAIT_STEPS][1], table[GAIT_STEPS].dynamic.y_mm);
    // The dynamic line ends where the last step's point is.
    let line = series(&f, 0, "dynamic");
    assert!((line[line.len() - 1][1] - table[GAIT_STEPS].dynamic.y_mm).abs() < 1e-9);
    // Hand-overs every Δθ = 50° below 200°.
    let hand: Vec<f64> = f.panels[0]
        .marks
        .iter()
        .filter(|m| m.kind == MarkKind::HandOver)
        .map(|m| m.at[0])
        .collect();
    assert_eq!(hand.len(), 3);
    for (h, want) in hand.iter().zip([50.0, 100.0, 150.0]) {
        assert!((h - want).abs() < 1e-9);
    }
}

#[test]
fn the_pareto_set_is_exactly_the_non_dominated_designs() {
    let inputs = small();
    for id in [FigureId::ParetoBellows, FigureId::ParetoFriction] {
        let f = fig(id, &inputs);
        let spec: &SweepSpec = if id == FigureId::ParetoBellows {
            &inputs.bellows_sweep
        } else {
            &inputs.friction_sweep
        };
        let values = sweep_values(spec.range.0, spec.range.1, spec.steps);
        let points = sweep(&Params::defaults(), &spec.key, &values).unwrap();
        let dk: Vec<(f64, f64)> = points
            .iter()
            .map(|p| (p.metrics.forward_mm, p.metrics.curvature_per_m))
            .collect();
        let front = pareto_front(&dk);
        // Brute force: a point is on the front iff no other has both coordinates ≥ and one >.
        for (i, a) in dk.iter().enumerate() {
            let dominated = dk
                .iter()
                .any(|b| b.0 >= a.0 && b.1 >= a.1 && (b.0 > a.0 || b.1 > a.1));
            assert_eq!(front[i], !dominated);
        }
        let mut shown: Vec<[f64; 2]> = series(&f, 0, "non-dominated").to_vec();
        let mut want: Vec<[f64; 2]> = dk
            .iter()
            .zip(&front)
            .filter(|(_, f)| **f)
            .map(|(p, _)| [p.0, p.1])
            .collect();
        shown.sort_by(|a, b| a[0].total_cmp(&b[0]));
        want.sort_by(|a, b| a[0].total_cmp(&b[0]));
        assert_eq!(shown, want);
        assert_eq!(
            series(&f, 0, "designs").len() + shown.len(),
            spec.steps,
            "every swept design is drawn"
        );
        match &f.panels[0].pick {
            Some(Pick::Sweep {
                key,
                values: v,
                points,
            }) => {
                assert_eq!(key, &spec.key);
                assert_eq!(v, &values);
                assert_eq!(points.len(), values.len());
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn the_turning_map_is_antisymmetric_and_zero_on_the_diagonal() {
    let f = fig(FigureId::TurningMap, &small());
    let h = f.panels[0].heatmap().unwrap();
    let n = h.x.len();
    assert_eq!(h.y.len(), n);
    assert!((h.x[n - 1] - 300.0).abs() < 1e-9, "0–300° at the defaults");
    for i in 0..n {
        assert_eq!(h.value_at(i, i), 0.0, "equal servos do not turn");
        for j in 0..n {
            assert!(
                (h.value_at(i, j) + h.value_at(j, i)).abs() < 1e-9,
                "swapping φL and φR mirrors the heading"
            );
        }
    }
    // φR > φL turns left (ψ > 0): above the diagonal.
    assert!(h.value_at(0, n - 1) > 0.0);
    assert_eq!(f.panels[0].pick, Some(Pick::Servos));
}

#[test]
fn the_design_map_marks_the_pareto_designs_of_its_grid() {
    let inputs = small();
    let f = fig(FigureId::DesignMap, &inputs);
    let d = f.panels[0].heatmap().unwrap();
    let k = f.panels[1].heatmap().unwrap();
    let pts: Vec<(f64, f64)> = d
        .values
        .iter()
        .copied()
        .zip(k.values.iter().copied())
        .collect();
    assert_eq!(d.outlined, pareto_front(&pts));
    assert!(d.outlined.iter().any(|b| *b));
    // Each cell is the design with those two values.
    let p = Params::defaults()
        .with_value("bellows.stiffness_n_per_m", d.x[2])
        .unwrap()
        .with_value("feet.mu", d.y[3])
        .unwrap();
    let m = Robot::new(&p).metrics().unwrap();
    assert_eq!(d.value_at(2, 3), m.forward_mm);
    assert_eq!(k.value_at(2, 3), m.curvature_per_m);
}

#[test]
fn a_bad_map_spec_is_refused_naming_the_field() {
    let p = Params::defaults();
    let base = MapSpec::default();
    let cases = [
        (
            MapSpec {
                x_key: "feet.nope".into(),
                ..base.clone()
            },
            "x_key",
        ),
        (
            MapSpec {
                y_key: base.x_key.clone(),
                ..base.clone()
            },
            "y_key",
        ),
        (
            MapSpec {
                x_range: (5.0, 5.0),
                ..base.clone()
            },
            "x_range",
        ),
        (
            MapSpec {
                y_range: (f64::NAN, 1.0),
                ..base.clone()
            },
            "y_range",
        ),
        (
            MapSpec {
                steps: (0, 4),
                ..base.clone()
            },
            "steps",
        ),
        (
            MapSpec {
                steps: (1000, 1000),
                ..base.clone()
            },
            "steps",
        ),
        (
            MapSpec {
                x_range: (0.0, 5000.0),
                ..base.clone()
            },
            "bellows.stiffness_n_per_m",
        ),
    ];
    for (spec, field) in cases {
        let e = spec.check(&p).expect_err(field);
        assert!(e.fields().iter().any(|f| f == field), "{field}: {e}");
    }
}

#[test]
fn a_cancelled_map_gives_up() {
    let e = build(FigureId::DesignMap, &small(), &|| true).unwrap_err();
    assert_eq!(e, FigureError::Cancelled);
    let e = build(FigureId::TurningMap, &small(), &|| true).unwrap_err();
    assert_eq!(e, FigureError::Cancelled);
}

#[test]
fn the_sensitivity_chart_has_two_bars_per_parameter_that_moves() {
    let f = fig(FigureId::Sensitivity, &small());
    for p in &f.panels {
        assert!(p.categories.len() >= 10, "{:?}", p.categories);
        let minus = &p.series[0];
        let plus = &p.series[1];
        assert!(minus.name.contains("−10 %") && plus.name.contains("+10 %"));
        // Largest effect drawn highest: the rows are sorted by the larger bar.
        let size = |row: usize| {
            [minus.xy(), plus.xy()]
                .iter()
                .flat_map(|s| s.iter())
                .filter(|b| b[1].round() as usize == row)
                .map(|b| b[0].abs())
                .fold(0.0, f64::max)
        };
        for row in 1..p.categories.len() {
            assert!(size(row) >= size(row - 1));
        }
    }
}

#[test]
fn svg_is_deterministic_and_parses_as_xml() {
    let inputs = small();
    for id in [
        FigureId::FreeTwist,
        FigureId::TurningMap,
        FigureId::Sensitivity,
    ] {
        let f = fig(id, &inputs);
        let size = file::default_size(&f);
        let a = file::svg(&f, size).unwrap();
        let b = file::svg(&fig(id, &inputs), size).unwrap();
        assert_eq!(a, b, "{}: same inputs, same bytes", id.name());
        let elements = crate::common::xml_elements(&a, id.name());
        assert!(elements > 50, "{}: {elements} elements", id.name());
        assert!(a.contains(&format!("width=\"{}\"", size.0)));
        assert!(a.contains(&f.title));
    }
}

#[test]
fn png_has_the_requested_size_and_is_not_blank() {
    let f = fig(FigureId::Paths, &small());
    let bytes = file::png(&f, (640, 420)).unwrap();
    let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (640, 420));
    let white = img.pixels().filter(|p| p.0 == [255, 255, 255]).count();
    let total = 640 * 420;
    assert!(white < total * 98 / 100, "mostly blank: {white} of {total}");
    // The gait colours are drawn.
    let blue = img.pixels().filter(|p| p.0 == [0x1f, 0x77, 0xb4]).count();
    assert!(blue > 100, "{blue} pixels of the forward gait's colour");
}

#[test]
fn csv_has_a_header_with_units_and_every_point() {
    let f = fig(FigureId::FreeTwist, &small());
    let text = csv::to_string(&f);
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "panel,series,extension_mm,force_n,energy_mj"
    );
    let points: usize = f
        .panels
        .iter()
        .map(|p| p.series.iter().map(|s| s.xy().len()).sum::<usize>() + p.marks.len())
        .sum();
    assert_eq!(lines.count(), points);
    // A heat map writes one row per cell with its value column.
    let t = csv::to_string(&fig(FigureId::TurningMap, &small()));
    let header = t.lines().next().unwrap();
    assert!(
        header.starts_with("panel,series,servo_l_deg,servo_r_deg,heading_deg"),
        "{header}"
    );
    assert!(header.contains("residual_mm"));
}

#[test]
fn peri_figures_writes_every_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("figs");
    let a = peri()
        .args(["figures", "--out"])
        .arg(&out)
        .assert()
        .success();
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("wrote 16 figures (svg)"), "{err}");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = FigureId::ALL
        .iter()
        .map(|f| format!("{}.svg", f.name()))
        .collect();
    want.sort();
    assert_eq!(
        names, want,
        "one file per figure, nothing else (no temporaries)"
    );
    // CSV and PNG of a selection, into the same (now non-empty) directory.
    peri()
        .args([
            "figures",
            "--format",
            "csv",
            "--only",
            "pareto_bellows,turning_map",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(out.join("pareto_bellows.csv")).unwrap();
    assert!(text.starts_with("panel,series,forward_mm,curvature_per_m,bellows.stiffness_n_per_m"));
    peri()
        .args([
            "figures",
            "--format",
            "png",
            "--size",
            "800x500",
            "--only",
            "free_twist",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let img = image::open(out.join("free_twist.png")).unwrap();
    assert_eq!((img.width(), img.height()), (800, 500));
}

#[test]
fn peri_figures_refuses_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f");
    let o = out.to_str().unwrap();
    rejects(
        &["figures", "--out", o, "--only", "nope"],
        &["--only", "\"nope\"", "free_twist"],
    );
    rejects(
        &["figures", "--out", o, "--format", "json"],
        &["--format = json", "svg, png or csv"],
    );
    rejects(
        &["figures", "--out", o, "--size", "50x50"],
        &["--size", "200..=8192"],
    );
    rejects(
        &["figures", "--out", o, "--cycles", "0"],
        &["invalid value '0' for '--cycles <N>'", "allowed 1..=1000"],
    );
    rejects(
        &["figures", "--out", o, "--phi-l", "400"],
        &["--phi-l = 400"],
    );
    rejects(
        &["figures", "--out", "/nonexistent/dir/figs"],
        &["does not exist"],
    );
    let file = dir.path().join("plain");
    std::fs::write(&file, "x").unwrap();
    rejects(
        &["figures", "--out", file.to_str().unwrap()],
        &["not a directory"],
    );
    rejects(
        &["figures", "--out", o, "--measurements", "/dev/zero"],
        &["--measurements /dev/zero"],
    );
    assert!(!out.exists(), "a refused run creates nothing");
    // An image format for a table command is refused before any work.
    rejects(
        &[
            "--format", "svg", "sweep", "--param", "feet.mu", "--from", "0.1", "--to", "1",
            "--steps", "3",
        ],
        &["only `peri figures`"],
    );
}

#[test]
fn peri_map_agrees_with_peri_sweep_on_a_shared_line() {
    let map: serde_json::Value = serde_json::from_slice(
        &peri()
            .args([
                "map",
                "--x",
                "bellows.stiffness_n_per_m",
                "--x-range",
                "0:40",
                "--y",
                "feet.mu",
                "--y-range",
                "0.51:0.71",
                "--steps",
                "5,3",
            ])
            .assert()
            .success()
            .get_output()
            .stdout,
    )
    .unwrap();
    let sweep: serde_json::Value = serde_json::from_slice(
        &peri()
            .args([
                "sweep",
                "--param",
                "bellows.stiffness_n_per_m",
                "--from",
                "0",
                "--to",
                "40",
                "--steps",
                "5",
            ])
            .assert()
            .success()
            .get_output()
            .stdout,
    )
    .unwrap();
    let rows = map["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 15);
    assert_eq!(map["x"], "bellows.stiffness_n_per_m");
    let line: Vec<_> = rows.iter().filter(|r| r["y"] == 0.51).collect();
    assert_eq!(line.len(), 5);
    for (m, s) in line.iter().zip(sweep["rows"].as_array().unwrap()) {
        assert_eq!(m["x"], s["value"]);
        for k in ["forward_mm", "heading_deg", "radius_mm", "curvature_per_m"] {
            assert_eq!(m[k], s[k], "{k}");
        }
    }
    let csv_out = peri()
        .args(["map", "--steps", "2,2", "--format", "csv"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(csv_out).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "x,y,forward_mm,heading_deg,radius_mm,curvature_per_m,pareto"
    );
    assert_eq!(text.lines().count(), 5);
}

#[test]
fn peri_map_without_ranges_spans_the_parameter_tables_ranges() {
    use crate::common::peri_json;
    use peri::model::params::ParamSpec;
    let ends = |v: &serde_json::Value, axis: &str| {
        let vals: Vec<f64> = v["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r[axis].as_f64().unwrap())
            .collect();
        (
            vals.iter().copied().fold(f64::INFINITY, f64::min),
            vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let explored = |key: &str| {
        let e = ParamSpec::find(key).unwrap().explore().unwrap();
        (e.min, e.max)
    };
    // The default map: its axes, each over the table's exploration range.
    let m = MapSpec::default();
    let v = peri_json(&["map", "--steps", "3,2"]);
    assert_eq!(
        (v["x"].as_str(), v["y"].as_str()),
        (Some(m.x_key.as_str()), Some(m.y_key.as_str()))
    );
    assert_eq!(ends(&v, "x"), explored(&m.x_key));
    assert_eq!(ends(&v, "y"), explored(&m.y_key));
    assert_eq!(v["rows"].as_array().unwrap().len(), 6);
    // Another parameter: its own range, narrowed to what the design allows (R explores 5–30
    // mm; the default cell allows 6–22 mm).
    let v = peri_json(&["map", "--x", "cell.radius_mm", "--steps", "2,2"]);
    let allowed = ParamSpec::find("cell.radius_mm")
        .unwrap()
        .bounds(&Params::defaults())
        .unwrap();
    let e = explored("cell.radius_mm");
    assert_eq!(ends(&v, "x"), (e.0.max(allowed.0), e.1.min(allowed.1)));
    assert_eq!(ends(&v, "y"), explored(&m.y_key));
    // --help shows the defaults.
    let help = peri().args(["map", "--help"]).output().unwrap();
    // Words, not lines: clap wraps the help to the terminal.
    let help = String::from_utf8_lossy(&help.stdout)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    for want in [
        "[default: bellows.stiffness_n_per_m]",
        "0:50 for bellows.stiffness_n_per_m]",
        "0.1:1 for feet.mu]",
        "[default: 64,64]",
    ] {
        assert!(help.contains(want), "{want} not in {help}");
    }
}

#[test]
fn peri_map_refuses_bad_arguments() {
    rejects(
        &["map", "--x", "feet.nope"],
        &["--x", "\"feet.nope\"", "not a numeric parameter"],
    );
    rejects(
        &["map", "--x", "feet.mu"],
        &["--y", "feet.mu is on both axes"],
    );
    rejects(&["map", "--x-range", "5:5"], &["--x-range", "5:5"]);
    rejects(&["map", "--x-range", "a:b"], &["--x-range", "not a number"]);
    rejects(&["map", "--y-range", "0.1"], &["--y-range", "no `:`"]);
    rejects(&["map", "--steps", "0,4"], &["--steps", "2 or more"]);
    rejects(
        &["map", "--steps", "1000,1000"],
        &["--steps", "at most 65536"],
    );
    rejects(&["map", "--steps", "x"], &["--steps", "not a whole number"]);
    rejects(
        &["map", "--x-range", "0:5000"],
        &["bellows.stiffness_n_per_m", "out of range"],
    );
    rejects(
        &["map", "--x", "drive.snap_order"],
        &["not a numeric parameter"],
    );
}

#[test]
fn the_validation_figure_shows_each_models_error_at_the_measured_steps() {
    use peri::model::validate::{Measurement, compare};
    let measured = vec![
        Measurement {
            gait: Gait::Forward,
            step: 1,
            x_mm: 0.0,
            y_mm: 6.0,
        },
        Measurement {
            gait: Gait::Forward,
            step: 4,
            x_mm: 0.0,
            y_mm: 14.8,
        },
        Measurement {
            gait: Gait::Left,
            step: 4,
            x_mm: -6.5,
            y_mm: 10.9,
        },
    ];
    let mut inputs = small();
    inputs.measurements = Some(measured.clone());
    let f = fig(FigureId::Validation, &inputs);
    let errors = compare(&Robot::new(&Params::defaults()), &measured).unwrap();
    assert_eq!(
        series(&f, 1, "forward, dynamic"),
        [
            [1.0, errors[0].dyn_error_pct],
            [4.0, errors[1].dyn_error_pct]
        ]
    );
    assert_eq!(
        series(&f, 1, "left, kinematic"),
        [[4.0, errors[2].kin_error_pct]]
    );
    assert_eq!(series(&f, 0, "left, measured"), [[4.0, 10.9]]);
    // A gait without measurements has no error series.
    assert!(
        f.panels[1]
            .series
            .iter()
            .all(|s| !s.name.starts_with("right"))
    );
    // Bad measurements are an input error naming them.
    inputs.measurements = Some(vec![Measurement {
        gait: Gait::Left,
        step: 9,
        x_mm: 0.0,
        y_mm: 1.0,
    }]);
    let e = build(FigureId::Validation, &inputs, &|| false).unwrap_err();
    assert_eq!(e.fields(), ["measurements"]);
}

/// Runs `peri args` and sends it SIGTERM `after` the first temporary appears in `watch`;
/// returns its exit code and stderr.
fn terminated(args: &[&str], watch: &std::path::Path, after_ms: u64) -> (Option<i32>, String) {
    use std::os::unix::process::CommandExt;
    let mut command = std::process::Command::new(assert_cmd::cargo::cargo_bin("peri"));
    // SAFETY: only an async-signal-safe call between fork and exec: SIGTERM's default action
    // back, whatever this test run inherited.
    unsafe {
        command.pre_exec(|| {
            libc::signal(libc::SIGTERM, libc::SIG_DFL);
            Ok(())
        });
    }
    let child = command
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let partial = || {
        std::fs::read_dir(watch)
            .map(|d| {
                d.flatten()
                    .any(|e| e.file_name().to_string_lossy().contains(".partial-"))
            })
            .unwrap_or(false)
    };
    let t0 = std::time::Instant::now();
    while !partial() && t0.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    std::thread::sleep(std::time::Duration::from_millis(after_ms));
    // SAFETY: a signal to our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn svgs(dir: &std::path::Path) -> usize {
    std::fs::read_dir(dir).map_or(0, |d| {
        d.flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".svg"))
            .count()
    })
}

fn partials(dir: &std::path::Path) -> Vec<String> {
    walk(dir)
        .into_iter()
        .filter(|n| n.contains(".partial-"))
        .collect()
}

fn walk(dir: &std::path::Path) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        out.push(e.file_name().to_string_lossy().into_owned());
        if e.path().is_dir() {
            out.extend(walk(&e.path()));
        }
    }
    out
}

/// `figures` interrupted writes all of its figures or none, and says which, into a new folder
/// and into an existing one (whose other files it leaves alone); `report` likewise writes its
/// folder and its Markdown both or neither.
#[test]
fn an_interrupted_figures_or_report_run_writes_everything_or_nothing_and_says_so() {
    for after_ms in [0, 40, 150] {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("figs");
        let (code, err) = terminated(
            &["figures", "--out", out.to_str().unwrap()],
            d.path(),
            after_ms,
        );
        match code {
            Some(143) if err.contains("no output written") => assert!(!out.exists(), "{err}"),
            Some(143) => {
                assert!(err.contains("written whole"), "{err}");
                assert_eq!(svgs(&out), 14);
            }
            Some(0) => assert_eq!(svgs(&out), 14),
            other => panic!("{other:?}: {err}"),
        }
        assert!(partials(d.path()).is_empty(), "{:?}", walk(d.path()));

        std::fs::create_dir(&out).ok();
        std::fs::write(out.join("mine.txt"), "keep").unwrap();
        let before = svgs(&out);
        let (code, err) = terminated(&["figures", "--out", out.to_str().unwrap()], &out, after_ms);
        let now = svgs(&out);
        match code {
            Some(143) if err.contains("no output written") => assert_eq!(now, before, "{err}"),
            Some(143) | Some(0) => assert_eq!(now, 14, "{err}"),
            other => panic!("{other:?}: {err}"),
        }
        assert_eq!(
            std::fs::read_to_string(out.join("mine.txt")).unwrap(),
            "keep"
        );
        assert!(partials(d.path()).is_empty(), "{:?}", walk(d.path()));

        let md = d.path().join("rep.md");
        let (code, err) = terminated(
            &["report", "--out", md.to_str().unwrap()],
            d.path(),
            after_ms,
        );
        let folder = d.path().join("rep");
        match code {
            Some(143) if err.contains("no output written") => {
                assert!(!md.exists() && !folder.exists(), "{err}")
            }
            Some(143) | Some(0) => assert!(md.exists() && svgs(&folder) == 6, "{err}"),
            other => panic!("{other:?}: {err}"),
        }
        assert!(partials(d.path()).is_empty(), "{:?}", walk(d.path()));
    }
}

#[test]
fn the_tolerance_figure_is_a_histogram_of_d_and_kappa_as_built() {
    use peri::figures::build::tolerance::BINS;
    use peri::model::robust::{DEFAULT_SAMPLES, robust};
    let f = fig(FigureId::Tolerance, &small());
    let (r, _) = robust(
        &Params::defaults(),
        DEFAULT_SAMPLES,
        0,
        false,
        &|| {},
        &|| false,
    )
    .unwrap();
    let nominal = Robot::new(&Params::defaults()).metrics().unwrap();
    assert_eq!(f.panels.len(), 2);
    assert!(f.title.contains("P(stall)"), "{}", f.title);
    assert!(f.caption.contains("snaps within its step"), "{}", f.caption);
    for (k, stats, at) in [
        (0, &r.forward_mm, nominal.forward_mm),
        (1, &r.curvature_per_m, nominal.curvature_per_m),
    ] {
        let p = &f.panels[k];
        let bars = series(&f, k, "samples as built");
        // A step outline: 0, then two points per bin, then 0; the counts add up to the samples.
        assert_eq!(bars.len(), 2 * BINS + 2);
        let total: f64 = bars[1..bars.len() - 1]
            .iter()
            .step_by(2)
            .map(|b| b[1])
            .sum();
        assert_eq!(total as usize, stats.n);
        assert!(
            (bars[0][0] - stats.min).abs() < 1e-9
                && (bars[bars.len() - 1][0] - stats.max).abs() < 1e-9
        );
        let vline = |label: &str| {
            p.marks
                .iter()
                .find(|m| m.vertical && m.label == label)
                .unwrap_or_else(|| panic!("no {label} mark in {}", p.title))
                .at[0]
        };
        assert_eq!(vline("as designed"), at);
        // The percentiles' lines say their values, in the panel's unit.
        let unit = if p.title.starts_with('D') {
            "mm"
        } else {
            "1/m"
        };
        for (name, v) in [("P10", stats.p10), ("P50", stats.p50), ("P90", stats.p90)] {
            assert_eq!(vline(&format!("{name} = {v:.2} {unit}")), v);
        }
    }
    // In `peri figures` output, as SVG and CSV.
    let out = std::env::temp_dir().join(format!("peri-fig-tol-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    for format in ["svg", "csv"] {
        peri()
            .args([
                "figures",
                "--only",
                "tolerance",
                "--format",
                format,
                "--out",
            ])
            .arg(&out)
            .assert()
            .success();
        assert!(
            out.join(format!("tolerance.{format}")).is_file(),
            "{format}"
        );
    }
    let csv = std::fs::read_to_string(out.join("tolerance.csv")).unwrap();
    assert!(csv.contains("samples as built"), "{csv}");
    let _ = std::fs::remove_dir_all(&out);
}
