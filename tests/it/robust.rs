//! Designs as built: distributions over the tolerances, deterministic and with common random
//! numbers; the probabilities of the events; `peri robust` and the sampled statistics of
//! `peri sweep` and `peri map`.

use crate::common::{peri, peri_json, rejects};
use peri::model::drive::{free_twist_summary, snap_height_mm};
use peri::model::params::Params;
use peri::model::robot::Robot;
use peri::model::robust::{Metric, Stat, Stats, robust, robust_batch};
use peri::model::tolerance::{Tolerance, Tolerances, samples};

fn as_built(p: &Params, n: usize) -> peri::model::robust::Robust {
    robust(p, n, 0, false, &|| {}, &|| false).unwrap().0
}

#[test]
fn the_quick_snap_height_is_the_curves() {
    for (r, h1, twist) in [(11.0, 12.0, 85.0), (10.0, 10.0, 80.0), (12.0, 14.0, 88.0)] {
        let mut p = Params::defaults();
        p.cell.radius_mm = r;
        p.cell.folded_height_mm = h1;
        p.cell.folded_twist_deg = twist;
        let robot = Robot::new(&p);
        let c = robot.tower.cell();
        let quick = snap_height_mm(c);
        let curve = free_twist_summary(c).snap_height_mm;
        assert!(
            (quick - curve).abs() < 1e-9,
            "{r} {h1} {twist}: {quick} vs {curve}"
        );
        assert!(quick > c.h1_mm && quick < c.h2_mm);
    }
}

#[test]
fn without_tolerances_every_sample_is_the_design() {
    let mut p = Params::defaults();
    p.tolerance = Tolerances::exact();
    let r = as_built(&p, 8);
    let nominal = r.nominal.as_ref().unwrap().metrics;
    assert_eq!(r.forward_mm.mean, nominal.forward_mm);
    assert_eq!(r.forward_mm.sd, 0.0);
    assert_eq!(
        (r.curvature_per_m.p10, r.curvature_per_m.p90),
        (nominal.curvature_per_m, nominal.curvature_per_m)
    );
    assert_eq!(
        r.value(Metric::Forward, Stat::Nominal).0,
        nominal.forward_mm
    );
}

#[test]
fn the_distribution_is_the_same_on_every_run_and_thread_count() {
    let p = Params::defaults();
    let a = as_built(&p, 64);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| as_built(&p, 64));
    assert_eq!(a, one);
    // Another seed draws other samples.
    let other = robust(&p, 64, 7, false, &|| {}, &|| false).unwrap().0;
    assert_ne!(a.forward_mm.mean, other.forward_mm.mean);
}

#[test]
fn statistics_follow_from_the_samples() {
    let p = Params::defaults();
    let (r, kept) = robust(&p, 64, 0, true, &|| {}, &|| false).unwrap();
    assert_eq!(kept.len(), 64);
    let d: Vec<f64> = kept
        .iter()
        .filter_map(|s| s.result.as_ref().ok())
        .map(|e| e.metrics.forward_mm)
        .collect();
    assert_eq!(r.forward_mm, Stats::of(&d));
    let s = &r.forward_mm;
    assert!(s.min <= s.p10 && s.p10 <= s.p50 && s.p50 <= s.p90 && s.p90 <= s.max);
    assert!(s.mean_se > 0.0 && s.mean_se < s.sd);
    // The samples are the tolerance module's, in order.
    let designs = samples(&p, &p.tolerance, 64, 0).unwrap();
    assert!(kept.iter().zip(&designs).all(|(k, d)| &k.params == d));
    // Each sample's events are those of its own evaluation.
    for k in kept.iter().take(8) {
        assert_eq!(k.result, Robot::new(&k.params).evaluate());
    }
    let stalls = kept
        .iter()
        .filter(|k| k.result.as_ref().is_ok_and(|e| e.stalled))
        .count();
    assert_eq!(r.stall.p, stalls as f64 / d.len() as f64);
}

#[test]
fn a_wider_tolerance_scatters_more() {
    let mut p = Params::defaults();
    let mut t = Tolerances::exact();
    t.set("drive.stiffness_nmm_per_rad", Tolerance::rel(0.02))
        .unwrap();
    p.tolerance = t.clone();
    let narrow = as_built(&p, 64);
    t.set("drive.stiffness_nmm_per_rad", Tolerance::rel(0.2))
        .unwrap();
    p.tolerance = t;
    let wide = as_built(&p, 64);
    assert!(
        wide.forward_mm.max - wide.forward_mm.min > narrow.forward_mm.max - narrow.forward_mm.min,
        "{:?} vs {:?}",
        wide.forward_mm,
        narrow.forward_mm
    );
}

#[test]
fn a_batch_is_each_design_alone_with_the_same_offsets() {
    let p = Params::defaults();
    let designs: Vec<Params> = [12.0, 13.7, 16.0]
        .iter()
        .map(|&k| p.with_value("drive.stiffness_nmm_per_rad", k).unwrap())
        .collect();
    let batch = robust_batch(&designs, 16, 0, &|| {}, &|| false).unwrap();
    for (d, b) in designs.iter().zip(&batch) {
        assert_eq!(&as_built(d, 16), b);
    }
    // Cancelled, it says so.
    let e = robust_batch(&designs, 16, 0, &|| {}, &|| true).unwrap_err();
    assert!(e.to_string().contains("abandoned"), "{e}");
}

#[test]
fn peri_robust_prints_the_distributions_and_writes_the_samples() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("samples.csv");
    let v = peri_json(&[
        "robust",
        "--samples",
        "32",
        "--samples-out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(v["samples"], 32);
    assert_eq!(v["tolerances"]["drive.stiffness_nmm_per_rad"], "10%");
    let r = as_built(&Params::defaults(), 32);
    let close = |a: &serde_json::Value, b: f64| (a.as_f64().unwrap() - b).abs() < 1e-6;
    assert!(close(&v["forward_mm"]["mean"], r.forward_mm.mean));
    assert!(close(&v["curvature_per_m"]["p90"], r.curvature_per_m.p90));
    assert!(close(
        &v["nominal"]["forward_mm"],
        r.nominal.as_ref().unwrap().metrics.forward_mm
    ));
    assert_eq!(
        v["snap"][0]["cell"], 3,
        "the first cell of the default order"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap();
    assert!(
        head.starts_with("sample,cell.radius_mm,") && head.ends_with(",stalled,loop_open,error")
    );
    assert_eq!(lines.count(), 32);
}

#[test]
fn peri_robust_refuses_bad_input_before_any_work() {
    rejects(&["robust", "--samples", "1"], &["--samples", "2..=65536"]);
    rejects(&["robust", "--samples", "100000"], &["--samples", "65536"]);
    rejects(
        &["robust", "--samples-out", "out.txt"],
        &["--samples-out", ".csv"],
    );
    rejects(
        &["robust", "--samples-out", "/no/such/dir/s.csv"],
        &["--samples-out", "does not exist"],
    );
    rejects(
        &["robust", "--set", "tolerance.feet.mu=150%"],
        &["tolerance.feet.mu"],
    );
}

#[test]
fn a_sweep_as_built_is_the_batch_with_its_front() {
    let v = peri_json(&[
        "sweep",
        "--param",
        "drive.stiffness_nmm_per_rad",
        "--from",
        "12",
        "--to",
        "16",
        "--steps",
        "3",
        "--stat",
        "p10",
        "--samples",
        "16",
    ]);
    assert_eq!(v["stat"], "p10");
    let p = Params::defaults();
    let designs: Vec<Params> = [12.0, 14.0, 16.0]
        .iter()
        .map(|&k| p.with_value("drive.stiffness_nmm_per_rad", k).unwrap())
        .collect();
    let batch = robust_batch(&designs, 16, 0, &|| {}, &|| false).unwrap();
    let rows = v["rows"].as_array().unwrap();
    for (row, b) in rows.iter().zip(&batch) {
        assert!((row["forward_mm"].as_f64().unwrap() - b.forward_mm.p10).abs() < 1e-6);
        assert!((row["forward_mm_p90"].as_f64().unwrap() - b.forward_mm.p90).abs() < 1e-6);
        assert!((row["p_stall"].as_f64().unwrap() - b.stall.p).abs() < 1e-6);
    }
    assert!(rows.iter().any(|r| r["pareto"] == true));
    // --samples alone means the mean; with --stat nominal it is refused.
    let mean = peri_json(&[
        "sweep",
        "--param",
        "feet.mu",
        "--from",
        "0.5",
        "--to",
        "0.5",
        "--steps",
        "1",
        "--samples",
        "8",
    ]);
    assert_eq!(mean["stat"], "mean");
    rejects(
        &[
            "sweep",
            "--param",
            "feet.mu",
            "--from",
            "0.5",
            "--to",
            "0.5",
            "--steps",
            "1",
            "--samples",
            "8",
            "--stat",
            "nominal",
        ],
        &["--samples", "--stat nominal"],
    );
    rejects(
        &[
            "sweep", "--param", "feet.mu", "--from", "0.5", "--to", "0.5", "--steps", "1",
            "--stat", "p11",
        ],
        &["--stat", "p11"],
    );
}

#[test]
fn a_map_as_built_has_a_row_per_design_in_csv() {
    let out = peri()
        .args([
            "map",
            "--steps",
            "3,2",
            "--stat",
            "mean",
            "--samples",
            "8",
            "--format",
            "csv",
        ])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x,y,forward_mm,heading_deg,radius_mm,curvature_per_m,pareto,forward_mm_se,\
         forward_mm_p10,forward_mm_p90,curvature_per_m_se,curvature_per_m_p10,\
         curvature_per_m_p90,p_stall,failed"
    );
    assert_eq!(lines.count(), 6);
}

#[test]
fn the_pareto_figure_as_built_has_bands_and_says_its_statistic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f");
    peri()
        .args([
            "figures",
            "--out",
            out.to_str().unwrap(),
            "--only",
            "pareto_friction",
            "--stat",
            "p10",
            "--samples",
            "8",
            "--format",
            "csv",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(out.join("pareto_friction.csv")).unwrap();
    assert!(
        text.contains("Pareto front over μ, P10 as built (8 samples)"),
        "{}",
        &text[..200]
    );
    for band in [
        "D P10 as built",
        "D P90 as built",
        "κ P10 as built",
        "κ P90 as built",
    ] {
        assert!(text.contains(band), "no {band}");
    }
    // The D line is the P10: below (or on) the P90 band everywhere.
    let col = |series: &str| -> Vec<f64> {
        text.lines()
            .filter(|l| {
                l.contains(&format!(",{series},")) || l.contains(&format!(",\"{series}\","))
            })
            .map(|l| l.split(',').nth_back(2).unwrap().parse::<f64>().unwrap())
            .collect()
    };
    let (d, hi) = (col("D, P10 as built"), col("D P90 as built"));
    assert!(!d.is_empty() && d.len() == hi.len());
    assert!(d.iter().zip(&hi).all(|(a, b)| a <= b));
    // As designed, no bands.
    let plain = dir.path().join("g");
    peri()
        .args([
            "figures",
            "--out",
            plain.to_str().unwrap(),
            "--only",
            "pareto_friction",
            "--format",
            "csv",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(plain.join("pareto_friction.csv")).unwrap();
    assert!(!text.contains("as built"));
}

#[test]
fn the_design_map_as_built_says_its_statistic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f");
    peri()
        .args([
            "figures",
            "--out",
            out.to_str().unwrap(),
            "--only",
            "design_map",
            "--stat",
            "p-stall",
            "--samples",
            "2",
            "--format",
            "csv",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(out.join("design_map.csv")).unwrap();
    assert!(
        text.contains("forward locomotion D, P(stall) (2 samples)"),
        "{}",
        &text[..300]
    );
}

#[test]
fn a_batch_too_large_to_finish_is_refused_before_any_work() {
    rejects(
        &[
            "map",
            "--steps",
            "256,256",
            "--stat",
            "mean",
            "--samples",
            "65536",
        ],
        &["--samples", "16777216 evaluations", "65536 designs × 65537"],
    );
}
