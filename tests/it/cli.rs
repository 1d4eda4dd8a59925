//! Every subcommand end to end through the real binary: output shape, exact values where the
//! model fixes them, determinism, and bad input (message and exit code 2).

use crate::common::{peri, peri_json, rejects};
use predicates::prelude::*;
use std::io::Write;

fn stdout(args: &[&str]) -> String {
    String::from_utf8(
        peri()
            .args(args)
            .assert()
            .success()
            .get_output()
            .stdout
            .clone(),
    )
    .unwrap()
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("peri-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::File::create(&path)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    path
}

#[test]
fn cell_prints_the_derived_numbers() {
    let v = peri_json(&["cell"]);
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(
        keys,
        [
            "theta2_deg",
            "twist_per_cell_deg",
            "deployed_height_mm",
            "stroke_mm",
            "a0_mm",
            "b0_mm",
            "edge_mm",
            "snap_height_mm",
            "peak_force_n",
            "min_force_n",
            "barrier_mj"
        ]
    );
    assert_eq!(v["theta2_deg"], 35.0);
    assert_eq!(v["twist_per_cell_deg"], 50.0);
    assert_eq!(v["deployed_height_mm"], 17.920466);
    assert_eq!(v["stroke_mm"], 5.920466);
    assert_eq!(v["a0_mm"], 19.102573);
    assert_eq!(v["b0_mm"], 24.170949);
    // The free-twist numbers of docs/model.md §2 scale with k = 2.71 N/mm.
    assert!((v["peak_force_n"].as_f64().unwrap() / 2.71 - 0.184).abs() < 5e-4);
    assert!((v["min_force_n"].as_f64().unwrap() / 2.71 + 0.248).abs() < 5e-4);
    assert!((v["snap_height_mm"].as_f64().unwrap() - 12.0 - 3.342).abs() < 5e-4);
}

#[test]
fn cell_curve_has_rows_from_zero_to_the_stroke() {
    let v = peri_json(&["cell", "--curve", "--samples", "50"]);
    let curve = v["curve"].as_array().unwrap();
    assert_eq!(curve.len(), 51);
    assert_eq!(
        curve[0],
        serde_json::json!({"s_mm": 0.0, "force_n": 0.0, "twist_deg": 85.0, "energy_mj": 0.0})
    );
    assert_eq!(curve[50]["s_mm"], 5.920466);
    assert_eq!(curve[50]["twist_deg"], 35.0);
    let csv = stdout(&["cell", "--curve", "--samples", "4", "--format", "csv"]);
    assert_eq!(
        csv.lines().next().unwrap(),
        "s_mm,force_n,twist_deg,energy_mj"
    );
    assert_eq!(csv.lines().count(), 6);
    let flat = stdout(&["cell", "--format", "csv"]);
    assert!(flat.starts_with("theta2_deg,twist_per_cell_deg,"), "{flat}");
}

#[test]
fn loop_gives_exact_straight_and_closed_form_poses() {
    assert_eq!(
        stdout(&["loop", "--left", "24,24,24", "--right", "24,24,24"]),
        "{\n  \"x_mm\": 0.0,\n  \"y_mm\": 72.0,\n  \"heading_deg\": 0.0,\n  \"beta_deg\": 0.0,\n  \"residual_mm\": 0.0\n}\n"
    );
    let v = peri_json(&[
        "loop",
        "--left",
        "24,24,24",
        "--right",
        "24,30,24",
        "--spacing-mm",
        "44",
    ]);
    let psi = 2.0 * (6.0f64 / 88.0).asin();
    assert!((v["heading_deg"].as_f64().unwrap() - psi.to_degrees()).abs() < 1e-6);
    assert!((v["beta_deg"].as_f64().unwrap() - psi.to_degrees() / 2.0).abs() < 1e-6);
    assert_eq!(v["residual_mm"], 0.0);
}

#[test]
fn pose_has_both_models_and_mirrors() {
    let a = peri_json(&["pose", "--phi-l", "100", "--phi-r", "200"]);
    let b = peri_json(&["pose", "--phi-l", "200", "--phi-r", "100"]);
    for model in ["dynamic", "kinematic"] {
        let (p, q) = (&a[model], &b[model]);
        assert_eq!(p["x_mm"].as_f64().unwrap(), -q["x_mm"].as_f64().unwrap());
        assert_eq!(p["y_mm"], q["y_mm"]);
        assert!(
            p["heading_deg"].as_f64().unwrap() > 0.0,
            "φR > φL turns left"
        );
        assert_eq!(p["left"]["links_mm"].as_array().unwrap().len(), 3);
        assert_eq!(p["right"]["cells_mm"].as_array().unwrap().len(), 6);
        assert_eq!(p["left"], q["right"]);
    }
    // Kinematic cells: 100° deploys cells 3 and 4 fully, nothing else.
    let cells: Vec<f64> = a["kinematic"]["left"]["cells_mm"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(cells, [0.0, 0.0, 5.920466, 5.920466, 0.0, 0.0]);
    let straight = peri_json(&["pose", "--phi-l", "150", "--phi-r", "150"]);
    assert_eq!(straight["dynamic"]["heading_deg"], 0.0);
    assert_eq!(straight["dynamic"]["x_mm"], 0.0);
}

#[test]
fn gait_rows_have_the_table_1_angles() {
    let csv = stdout(&["gait", "--preset", "left", "--format", "csv"]);
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "step,phi_l_deg,phi_r_deg,dyn_x_mm,dyn_y_mm,dyn_heading_deg,kin_x_mm,kin_y_mm,kin_heading_deg"
    );
    let angles: Vec<(String, String)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[1].to_string(), f[2].to_string())
        })
        .collect();
    assert_eq!(
        angles,
        [
            ("0.0", "0.0"),
            ("25.0", "50.0"),
            ("50.0", "100.0"),
            ("75.0", "150.0"),
            ("100.0", "200.0")
        ]
        .map(|(a, b)| (a.to_string(), b.to_string()))
    );
    let v = peri_json(&["gait", "--preset", "forward"]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 5);
    assert_eq!(rows[4]["kin_y_mm"], 23.681864, "four full strokes");
    assert_eq!(rows[0]["dyn_y_mm"], 0.0);
}

#[test]
fn gait_cycles_compose_the_same_motion() {
    let v = peri_json(&["gait", "--preset", "left", "--cycles", "4"]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    let h: Vec<f64> = rows
        .iter()
        .map(|r| r["heading_deg"].as_f64().unwrap())
        .collect();
    for (k, hk) in h.iter().enumerate() {
        assert!(
            (hk - (k + 1) as f64 * h[0]).abs() < 1e-5,
            "heading adds up: {h:?}"
        );
    }
    assert_eq!(rows[0]["cycle"], 1);
    let f = peri_json(&["gait", "--preset", "forward", "--cycles", "3"]);
    let y: Vec<f64> = f["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["y_mm"].as_f64().unwrap())
        .collect();
    assert!((y[2] - 3.0 * y[0]).abs() < 1e-5 && y[0] > 0.0);
}

#[test]
fn trace_columns_and_end_state() {
    let csv = stdout(&[
        "trace", "--phi-l", "50", "--phi-r", "100", "--dt-ms", "2", "--format", "csv",
    ]);
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,phi_l_deg,phi_r_deg,y_l_mm,y_r_mm,v_l_mm_s,v_r_mm_s,active_l,active_r,stuck_l,stuck_r,x_mm,y_mm,heading_deg,torque_l_nmm,torque_r_nmm"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows[0][0], "0.0");
    assert_eq!(rows[1][0], "0.002");
    let last = rows.last().unwrap();
    assert_eq!((last[1].as_str(), last[2].as_str()), ("50.0", "100.0"));
    assert_eq!(
        (last[9].as_str(), last[10].as_str()),
        ("true", "true"),
        "ends at rest"
    );
    // After 50° the left tower works on the second cell of the order (cell 4).
    assert_eq!(last[7], "4");
    let v = peri_json(&["trace", "--preset", "forward", "--dt-ms", "10"]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.last().unwrap()["phi_l_deg"], 200.0);
}

#[test]
fn output_is_deterministic() {
    for args in [
        &[
            "trace", "--preset", "left", "--dt-ms", "0.5", "--format", "csv",
        ][..],
        &[
            "sweep", "--param", "feet.mu", "--from", "0.1", "--to", "1.0", "--steps", "8",
        ][..],
        &["gait", "--preset", "right"][..],
    ] {
        assert_eq!(stdout(args), stdout(args), "{args:?}");
    }
}

#[test]
fn sweep_rows_and_pareto_marks() {
    let v = peri_json(&[
        "sweep",
        "--param",
        "bellows.stiffness_n_per_m",
        "--from",
        "0",
        "--to",
        "50",
        "--steps",
        "6",
    ]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    let keys: Vec<&str> = rows[0]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        keys,
        [
            "value",
            "forward_mm",
            "heading_deg",
            "radius_mm",
            "curvature_per_m",
            "pareto"
        ]
    );
    assert_eq!(rows[5]["value"], 50.0);
    assert!(rows.iter().any(|r| r["pareto"] == true));
    // A design with the largest forward locomotion is never dominated.
    let best = rows
        .iter()
        .max_by(|a, b| {
            a["forward_mm"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["forward_mm"].as_f64().unwrap())
        })
        .unwrap();
    assert_eq!(best["pareto"], true);
}

#[test]
fn validate_reports_both_models() {
    let kin = peri_json(&["gait", "--preset", "forward"]);
    let mut text = String::from("gait,step,x_mm,y_mm\n");
    for r in kin["rows"].as_array().unwrap() {
        text += &format!(
            "forward,{},{},{}\n",
            r["step"], r["kin_x_mm"], r["kin_y_mm"]
        );
    }
    let path = temp_file("kin.csv", &text);
    let v = peri_json(&["validate", "--measurements", path.to_str().unwrap()]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 5);
    // Measurements equal to the kinematic model: its error is zero, the dynamic one is not.
    assert!(v["max_kin_error_pct"].as_f64().unwrap() < 1e-4);
    assert!(v["max_dyn_error_pct"].as_f64().unwrap() > 1.0);
    assert_eq!(rows[0]["gait"], "forward");
    let csv = stdout(&[
        "validate",
        "--measurements",
        path.to_str().unwrap(),
        "--format",
        "csv",
    ]);
    assert!(csv.starts_with("gait,step,dyn_error_pct,kin_error_pct\n"));
}

#[test]
fn params_file_and_set_change_the_model() {
    let path = temp_file("p.toml", "[cell]\nradius_mm = 12.0\n");
    let v = peri_json(&["cell", "--params", path.to_str().unwrap()]);
    assert_eq!(v["edge_mm"], 12.0);
    let v = peri_json(&["cell", "--set", "cell.radius_mm=10"]);
    assert_eq!(v["edge_mm"], 10.0);
}

#[test]
fn bad_input_is_rejected_with_exit_code_2() {
    rejects(
        &["cell", "--set", "feet.muu=1"],
        &["feet.muu", "did you mean `mu`"],
    );
    rejects(
        &["cell", "--set", "feet.mu=-1"],
        &["feet.mu", "-1", "allowed"],
    );
    rejects(
        &["cell", "--set", "cell.folded_twist_deg=130"],
        &["cell.folded_twist_deg", "130", "θ2"],
    );
    rejects(
        &["cell", "--set", "drive.snap_order=[1,1,2,3,4,5]"],
        &["drive.snap_order", "permutation"],
    );
    rejects(&["cell", "--set", "nonsense"], &["--set", "nonsense"]);
    rejects(&["cell", "--samples", "0"], &["--samples"]);
    rejects(
        &["pose", "--phi-l", "400", "--phi-r", "0"],
        &["--phi-l", "400", "0..=300"],
    );
    rejects(
        &["pose", "--phi-l", "-5", "--phi-r", "0"],
        &["--phi-l", "-5"],
    );
    rejects(
        &["pose", "--phi-l", "nan", "--phi-r", "0"],
        &["--phi-l", "NaN"],
    );
    rejects(&["pose", "--phi-l", "10"], &["--phi-r"]);
    rejects(&["gait", "--preset", "backwards"], &["backwards"]);
    rejects(
        &["gait", "--preset", "left", "--cycles", "0"],
        &["invalid value '0' for '--cycles <N>'", "allowed 1..=1000"],
    );
    rejects(
        &["gait", "--preset", "left", "--cycles", "1001"],
        &[
            "invalid value '1001' for '--cycles <N>'",
            "allowed 1..=1000",
        ],
    );
    rejects(
        &["gait", "--preset", "left", "--cycles", "x"],
        &[
            "'x' for '--cycles <N>'",
            "expected a whole number, allowed 1..=1000",
        ],
    );
    rejects(&["trace", "--preset", "left", "--dt-ms", "0"], &["--dt-ms"]);
    rejects(
        &["trace", "--preset", "left", "--dt-ms", "1e-9"],
        &["--dt-ms", "too fine"],
    );
    rejects(&["trace"], &["--preset"]);
    rejects(
        &["loop", "--left", "24,24", "--right", "24,24,24"],
        &["--left", "2 values"],
    );
    rejects(
        &["loop", "--left", "24,x,24", "--right", "24,24,24"],
        &["--left", "`x`"],
    );
    rejects(
        &["loop", "--left", "24,-1,24", "--right", "24,24,24"],
        &["--left", "positive"],
    );
    rejects(
        &[
            "loop",
            "--left",
            "24,24,24",
            "--right",
            "24,24,24",
            "--spacing-mm",
            "0",
        ],
        &["--spacing-mm"],
    );
    rejects(
        &[
            "sweep", "--param", "feet.nu", "--from", "0", "--to", "1", "--steps", "3",
        ],
        &["feet.nu", "feet.mu"],
    );
    rejects(
        &[
            "sweep", "--param", "feet.mu", "--from", "-1", "--to", "1", "--steps", "3",
        ],
        &["feet.mu", "-1"],
    );
    rejects(
        &[
            "sweep", "--param", "feet.mu", "--from", "0", "--to", "1", "--steps", "0",
        ],
        &["--steps"],
    );
    rejects(
        &[
            "sweep",
            "--param",
            "drive.snap_order",
            "--from",
            "0",
            "--to",
            "1",
            "--steps",
            "2",
        ],
        &["snap_order"],
    );
    rejects(
        &["validate", "--measurements", "/nonexistent/m.csv"],
        &["/nonexistent/m.csv"],
    );
    let bad = temp_file(
        "bad.csv",
        "gait,step,x_mm,y_mm\nforward,1,0,1\nforward,2,zero,3\n",
    );
    rejects(
        &["validate", "--measurements", bad.to_str().unwrap()],
        &["line 3, column 3 (x_mm)", "zero"],
    );
    let flat = temp_file("flat.csv", "gait,step,x_mm,y_mm\nforward,0,0,0\n");
    rejects(
        &["validate", "--measurements", flat.to_str().unwrap()],
        &["forward expansion y_mm of at least 0.001 mm"],
    );
    // A denormal expansion would scale errors to infinity; a huge coordinate is no measurement.
    let tiny = temp_file("tiny.csv", "gait,step,x_mm,y_mm\nforward,1,0,1e-320\n");
    rejects(
        &["validate", "--measurements", tiny.to_str().unwrap()],
        &["forward expansion y_mm of at least 0.001 mm"],
    );
    let huge = temp_file("huge.csv", "gait,step,x_mm,y_mm\nforward,1,0,1e308\n");
    rejects(
        &["validate", "--measurements", huge.to_str().unwrap()],
        &["line 2, column 4 (y_mm)", "\"1e308\"", "within ±10000"],
    );
    let toml = temp_file("bad.toml", "[cell]\nsides = \n");
    rejects(
        &["cell", "--params", toml.to_str().unwrap()],
        &["bad.toml", "line 2"],
    );
    rejects(
        &["cell", "--params", "/nonexistent.toml"],
        &["/nonexistent.toml"],
    );
    rejects(&["cell", "--format", "xml"], &["xml"]);
    rejects(&["frobnicate"], &["frobnicate"]);
}

#[test]
fn help_lists_the_subcommands() {
    peri().arg("--help").assert().success().stdout(
        predicate::str::contains("cell")
            .and(predicate::str::contains("sweep"))
            .and(predicate::str::contains("validate")),
    );
}

#[test]
fn no_subcommand_prints_an_overview() {
    let out = stdout(&["summary"]);
    assert!(
        out.contains("Forward gait") && out.contains("Design metrics"),
        "{out}"
    );
    assert_eq!(
        out.lines()
            .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
            .count(),
        4,
        "four gait steps:\n{out}"
    );
    // `peri` alone opens the window; without a display it says so in one line, prints the same
    // overview and succeeds.
    let a = peri()
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .assert()
        .success();
    let o = a.get_output();
    assert_eq!(String::from_utf8_lossy(&o.stdout), out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("DISPLAY") && err.contains("WAYLAND_DISPLAY") && err.contains("peri render"),
        "{err}"
    );
}

#[test]
fn geometry_that_cannot_be_driven_is_input_for_every_command() {
    // n = 3, θ1 = 45°: six cells turn only 180° of the gaits' 200°.
    let geometry = ["--set", "cell.sides=3", "--set", "cell.folded_twist_deg=45"];
    for cmd in [
        &[
            "sweep", "--param", "feet.mu", "--from", "0.1", "--to", "1", "--steps", "3",
        ][..],
        &["gait", "--preset", "forward"],
        &["cell"],
        &[],
    ] {
        let args: Vec<&str> = geometry.iter().chain(cmd).copied().collect();
        rejects(&args, &["cell.folded_twist_deg", "cell.sides", "200"]);
    }
}

#[test]
fn trace_is_bounded_by_the_simulated_duration_not_the_servo_time() {
    // The forward gait's servo turns for 0.278 s but the plates rest at 0.326 s: at 1.5e-4 ms
    // the servo time alone needs 1.85 M rows, the real motion 2.17 M (over the 2 M limit).
    rejects(
        &["trace", "--preset", "forward", "--dt-ms", "1.5e-4"],
        &["--dt-ms", "0.326 s simulated", "2000000 rows"],
    );
    rejects(
        &["trace", "--preset", "forward", "--dt-ms", "1e-5"],
        &["--dt-ms", "servo time"],
    );
}

#[test]
fn an_unclosable_loop_is_an_error_with_its_residual() {
    rejects(
        &["loop", "--left", "1,1,1", "--right", "100,100,100"],
        &["does not close", "residual of 4.91", "mm"],
    );
}

#[test]
fn non_finite_servo_angles_are_named() {
    for v in ["-inf", "inf", "nan", "-1"] {
        rejects(
            &["pose", "--phi-l", v, "--phi-r", "100"],
            &["--phi-l", "allowed 0..=300"],
        );
        rejects(
            &["trace", "--phi-l", "100", "--phi-r", v],
            &["--phi-r", "allowed 0..=300"],
        );
    }
}

#[test]
fn a_one_point_sweep_must_not_ignore_to() {
    rejects(
        &[
            "sweep", "--param", "feet.mu", "--from", "0.2", "--to", "0.9", "--steps", "1",
        ],
        &["--steps = 1", "--to = 0.9"],
    );
    let v = peri_json(&[
        "sweep", "--param", "feet.mu", "--from", "0.2", "--to", "0.2", "--steps", "1",
    ]);
    assert_eq!(v["rows"].as_array().unwrap().len(), 1);
}

#[test]
fn a_set_value_is_one_number_and_overflow_is_out_of_range() {
    rejects(
        &["--set", "feet.mu=5\n[feet]\nmu=99", "cell"],
        &["feet.mu", "expected a number"],
    );
    rejects(
        &["--set", "feet.mu=1e999", "cell"],
        &["feet.mu", "out of range"],
    );
    for bad in ["feet.mu=0.3#junk", "feet.mu=0x1", "feet.mu=1_00"] {
        rejects(&["--set", bad, "cell"], &["feet.mu", "expected a number"]);
    }
}

#[test]
fn physical_ranges_refuse_the_values_that_used_to_hang() {
    for (set, key) in [
        ("drive.speed_rpm=1e-6", "drive.speed_rpm"),
        ("plate.mass_kg=1e-12", "plate.mass_kg"),
        ("cell.radius_mm=1e-300", "cell.radius_mm"),
    ] {
        rejects(
            &["--set", set, "gait", "--preset", "left"],
            &[key, "allowed"],
        );
    }
}

#[test]
fn validate_reports_the_physical_line_of_a_bad_row() {
    for (ending, name) in [("\n", "lf.csv"), ("\r\n", "crlf.csv"), ("\r", "cr.csv")] {
        let text = [
            "gait,step,x_mm,y_mm",
            "forward,1,0,1",
            "",
            "",
            "",
            "forward,2,0,nope",
        ]
        .join(ending);
        let path = temp_file(name, &text);
        rejects(
            &["validate", "--measurements", path.to_str().unwrap()],
            &[name, "line 6, column 4 (y_mm)", "nope"],
        );
    }
    // A step outside the gait, after a CRLF header.
    let path = temp_file("step.csv", "gait,step,x_mm,y_mm\r\n\r\nleft,5,0,1\r\n");
    rejects(
        &["validate", "--measurements", path.to_str().unwrap()],
        &["line 3, column 2 (step)", "`5`", "0..=4"],
    );
}

#[test]
fn oversized_inputs_are_refused_quickly() {
    let start = std::time::Instant::now();
    rejects(
        &["validate", "--measurements", "/dev/zero"],
        &["--measurements", "/dev/zero", "16 MiB"],
    );
    rejects(
        &["cell", "--params", "/dev/zero"],
        &["--params", "/dev/zero", "16 MiB"],
    );
    assert!(
        start.elapsed() < std::time::Duration::from_secs(20),
        "took {:?}",
        start.elapsed()
    );
    // A regular file over the limit is refused from its length.
    let big = temp_file("big.csv", "");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(peri::cli::input::MAX_INPUT_BYTES + 1)
        .unwrap();
    rejects(
        &["validate", "--measurements", big.to_str().unwrap()],
        &["--measurements", "big.csv", "16 MiB"],
    );
}

#[test]
fn unreadable_inputs_are_bad_input() {
    let dir = std::env::temp_dir();
    let dir = dir.to_str().unwrap();
    rejects(
        &["validate", "--measurements", dir],
        &["--measurements", dir, "directory"],
    );
    rejects(&["cell", "--params", dir], &["--params", dir, "directory"]);
    rejects(
        &["validate", "--measurements", "/nonexistent/m.csv"],
        &["--measurements", "/nonexistent/m.csv", "no such file"],
    );
    let latin1 = temp_file("latin1.csv", "");
    std::fs::write(&latin1, b"gait,step,x_mm,y_mm\nforward,1,0,1\n\xe9\n").unwrap();
    rejects(
        &["validate", "--measurements", latin1.to_str().unwrap()],
        &["--measurements", "latin1.csv", "not UTF-8", "line 3"],
    );
}

#[test]
fn a_full_stderr_is_not_a_panic() {
    let bin = assert_cmd::cargo::cargo_bin("peri");
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let run = |args: &[&str], stdout_full: bool| {
        let mut c = std::process::Command::new(&bin);
        c.args(args);
        if stdout_full {
            c.stdout(full()).stderr(std::process::Stdio::piped());
        } else {
            c.stderr(full()).stdout(std::process::Stdio::piped());
        }
        c.output().unwrap()
    };
    // The error message cannot be written: still the input error's exit code, no panic.
    let o = run(&["--set", "feet.mu=99", "cell"], false);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    // CSV validation prints a summary on stderr.
    let path = temp_file("one.csv", "gait,step,x_mm,y_mm\nforward,2,0,40\n");
    let o = run(
        &[
            "--format",
            "csv",
            "validate",
            "--measurements",
            path.to_str().unwrap(),
        ],
        false,
    );
    assert_eq!(o.status.code(), Some(0));
    assert!(o.stdout.starts_with(b"gait,step,"));
    // A full stdout is a write failure, said on stderr.
    let o = run(&["cell"], true);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        "error: cannot write output: No space left on device (os error 28)\n"
    );
}

#[test]
fn a_closed_pipe_ends_quietly_with_the_sigpipe_status() {
    let bin = assert_cmd::cargo::cargo_bin("peri");
    for args in [
        &[
            "sweep", "--param", "feet.mu", "--from", "0.1", "--to", "1", "--steps", "200",
        ][..],
        &["--format", "csv", "trace", "--preset", "left"][..],
        &["summary"][..],
    ] {
        // The reader is gone before anything is written (`| head -0`).
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = std::process::Command::new(&bin)
            .args(args)
            .stdout(writer)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(141), "{args:?}");
        assert_eq!(String::from_utf8_lossy(&out.stderr), "", "{args:?}");
    }
    // The reader takes one line and stops (`| head -1`).
    let mut child = std::process::Command::new(&bin)
        .args([
            "sweep", "--param", "feet.mu", "--from", "0.1", "--to", "1", "--steps", "200",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(child.stdout.take().unwrap()),
        &mut line,
    )
    .unwrap();
    assert_eq!(line, "{\n");
    let out = child.wait_with_output().unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 141)),
        "{:?}",
        out.status
    );
    assert_eq!(String::from_utf8_lossy(&out.stderr), "");
}

#[test]
fn an_unreachable_display_is_named_plainly() {
    // No X server listens on display 4095 (nor on a name with an ESC in it).
    for (display, shown) in [
        (":4095", "\":4095\""),
        (":40\u{1b}[31m95", "\":40\\u{1b}[31m95\""),
    ] {
        let a = peri()
            .env("DISPLAY", display)
            .env_remove("WAYLAND_DISPLAY")
            .assert()
            .success();
        let o = a.get_output();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains(&format!("cannot open the display DISPLAY = {shown}")),
            "{display}: {err}"
        );
        // winit's own words carry the location in its source: not for the user.
        assert!(!err.contains(".rs:") && !err.contains("cargo"), "{err}");
        assert!(!o.stderr.contains(&0x1b), "{err}");
        assert!(err.contains("peri render"), "{err}");
    }
}

/// A stiff bellows (K y0 > μN) settles the assembled robot before any servo turns: that state
/// is the rest of every command. `pose` at (0°, 0°), `gait` step 0 and a trace's first sample
/// all say (0, 0); the settled stretch shows in the cells (2.446 mm at 50 N/m, 9.9 at 600).
#[test]
fn a_stiff_bellows_settles_once_and_every_command_starts_there() {
    for (kb, stretch) in [("50", 2.4455), ("600", 9.9012)] {
        let set = format!("bellows.stiffness_n_per_m={kb}");
        let pose = peri_json(&["--set", &set, "pose", "--phi-l", "0", "--phi-r", "0"]);
        let d = &pose["dynamic"];
        assert_eq!(
            (d["x_mm"].as_f64(), d["y_mm"].as_f64()),
            (Some(0.0), Some(0.0)),
            "{kb}: {d}"
        );
        let cell = d["left"]["cells_mm"][2].as_f64().unwrap();
        assert!(
            (cell - stretch).abs() < 1e-3,
            "{kb}: the first cell of the order: {cell}"
        );
        let gait = peri_json(&["--set", &set, "gait", "--preset", "left"]);
        let step0 = &gait["rows"][0];
        assert_eq!(
            (step0["dyn_x_mm"].as_f64(), step0["dyn_y_mm"].as_f64()),
            (Some(0.0), Some(0.0)),
            "{kb}: {step0}"
        );
        let trace = peri_json(&["--set", &set, "trace", "--preset", "forward"]);
        let first = &trace["rows"][0];
        assert_eq!(
            (first["y_mm"].as_f64(), first["v_l_mm_s"].as_f64()),
            (Some(0.0), Some(0.0))
        );
        // Each step of a gait is its expansion from the settled rest: the pose at the gait's
        // own first angles, driven straight there, is that step (one servo move either way).
        let one = peri_json(&["--set", &set, "pose", "--phi-l", "25", "--phi-r", "50"]);
        let step1 = &gait["rows"][1];
        assert_eq!(
            one["dynamic"]["y_mm"].as_f64(),
            step1["dyn_y_mm"].as_f64(),
            "{kb}"
        );
        assert_eq!(
            one["dynamic"]["x_mm"].as_f64(),
            step1["dyn_x_mm"].as_f64(),
            "{kb}"
        );
    }
}

/// An existing FIFO (or device) at `--out` is refused, not replaced by a regular file; a name of
/// 250 bytes is written (its temporary's name still fits); `--help` and `--version` on a full
/// stdout fail with 1 as every other output does.
#[test]
fn outputs_refuse_fifos_take_long_names_and_fail_on_a_full_stdout() {
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("design.fold");
    let made = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a plain system call with a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(made.as_ptr(), 0o644) }, 0);
    rejects(
        &[
            "export",
            "--format",
            "fold",
            "--out",
            fifo.to_str().unwrap(),
        ],
        &["--out", "not a regular file"],
    );
    let toml = d.path().join("fitted.toml");
    let made = std::ffi::CString::new(toml.to_str().unwrap()).unwrap();
    // SAFETY: as above.
    assert_eq!(unsafe { libc::mkfifo(made.as_ptr(), 0o644) }, 0);
    let m = d.path().join("m.csv");
    std::fs::write(
        &m,
        "gait,step,x_mm,y_mm\nforward,1,0,6.8\nforward,2,0,10.1\n",
    )
    .unwrap();
    rejects(
        &[
            "fit",
            "--measurements",
            m.to_str().unwrap(),
            "--free",
            "feet.mu",
            "--out",
            toml.to_str().unwrap(),
        ],
        &["--out", "not a regular file"],
    );
    for f in [&fifo, &toml] {
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::symlink_metadata(f).unwrap().file_type().is_fifo());
    }
    let long = d.path().join(format!("{}.fold", "a".repeat(250)));
    peri()
        .args(["export", "--format", "fold", "--out"])
        .arg(&long)
        .assert()
        .success();
    assert!(long.is_file());
    for args in [
        &["--help"][..],
        &["--version"],
        &["cell", "--help"],
        &["cell"],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let status = std::process::Command::new(assert_cmd::cargo::cargo_bin("peri"))
            .args(args)
            .stdout(full)
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(1), "{args:?}");
    }
}
