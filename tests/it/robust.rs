//! Designs as built: distributions over the tolerances, deterministic and with common random
//! numbers; the probabilities of the events; `peri robust` and the sampled statistics of
//! `peri sweep` and `peri map`.

use crate::common::{peri, peri_json, rejects};
use peri::model::design::turning_map;
use peri::model::drive::{free_twist_summary, snap_height_mm};
use peri::model::params::Params;
use peri::model::robot::Robot;
use peri::model::robust::{
    BatchMemo, Metric, Stat, Stats, TurningBuilt, TurningMemo, check_turning, robust, robust_batch,
    robust_batch_resumable, turning_as_built,
};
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

/// Servo angles of a small turning map: 0 to the full range in `n` steps.
fn turning_angles(p: &Params, n: usize) -> Vec<f64> {
    let max = Robot::new(p).tower.max_phi();
    peri::model::design::sweep_values(0.0, max, n)
}

fn turning_built(p: &Params, n: usize, samples: usize) -> TurningBuilt {
    turning_as_built(
        p,
        &turning_angles(p, n),
        samples,
        0,
        &TurningMemo::default(),
        &|| {},
        &|| false,
    )
    .unwrap()
}

#[test]
fn a_turning_map_without_tolerances_is_its_nominal_map_in_every_statistic() {
    let mut p = Params::defaults();
    p.tolerance = Tolerances::exact();
    let angles = turning_angles(&p, 6);
    let nominal = turning_map(&Robot::new(&p), &angles, &|| false)
        .unwrap()
        .unwrap();
    let b = turning_built(&p, 6, 8);
    assert_eq!(b.heading_deg.len(), 36);
    for (k, &h) in nominal.heading_rad.iter().enumerate() {
        let want = h.to_degrees();
        for stat in [
            Stat::Mean,
            Stat::P10,
            Stat::P50,
            Stat::P90,
            Stat::MeanMinusSd,
        ] {
            let got = b.value(k, stat);
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "cell {k}, {}: {got} vs {want}",
                stat.name()
            );
        }
        let sd = b.value(k, Stat::Sd);
        assert!((0.0..1e-9).contains(&sd), "cell {k}: σ = {sd}");
        assert_eq!(b.residual_max_mm[k], nominal.residual_mm[k], "cell {k}");
        assert_eq!(b.failed[k].p, 0.0);
        // Every robot built is the design: it stalls in all of them or in none.
        assert!([0.0, 1.0].contains(&b.value(k, Stat::PStall)), "cell {k}");
    }
}

#[test]
fn the_turning_map_as_built_scatters_and_its_mean_is_not_the_nominal_heading() {
    let p = Params::defaults();
    let angles = turning_angles(&p, 6);
    let nominal = turning_map(&Robot::new(&p), &angles, &|| false)
        .unwrap()
        .unwrap();
    let b = turning_built(&p, 6, 16);
    let mut differs = 0;
    for k in 0..36 {
        let s = &b.heading_deg[k];
        // A sample whose servo range ends short of the cell's angle cannot be driven there.
        assert_eq!(
            s.n as f64,
            16.0 * (1.0 - b.failed[k].p),
            "cell {k}: the samples that ran"
        );
        assert!(s.n >= 8, "cell {k}: {} samples ran", s.n);
        assert!(s.sd >= 0.0, "cell {k}: σ = {}", s.sd);
        assert!(s.p10 <= s.p50 && s.p50 <= s.p90, "cell {k}: {s:?}");
        let stall = b.value(k, Stat::PStall);
        assert!((0.0..=1.0).contains(&stall), "cell {k}: {stall}");
        if (s.mean - nominal.heading_rad[k].to_degrees()).abs() > 1e-6 {
            differs += 1;
        }
    }
    // Off the diagonal the towers differ and so do the robots built.
    assert!(differs > 10, "{differs} of 36 cells differ from nominal");
    assert!(b.heading_deg.iter().any(|s| s.sd > 0.01));
    // The heading of the mirrored cell is the mirrored heading, in every robot built.
    let m = angles.len();
    for ir in 0..m {
        for il in 0..m {
            let (a, c) = (&b.heading_deg[ir * m + il], &b.heading_deg[il * m + ir]);
            assert!((a.mean + c.mean).abs() < 1e-6, "({il}, {ir})");
        }
    }
}

/// Runs resumable work again and again, each attempt giving up after `pieces` more pieces of
/// work, until it finishes: its result, the attempts it took and how often it reported progress.
fn resume_until_done<T, E: std::fmt::Display>(
    pieces: usize,
    run: impl Fn(&(dyn Fn() + Sync), &(dyn Fn() -> bool + Sync)) -> Result<T, E>,
) -> (T, usize, usize) {
    use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
    let (asked, done) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let mut attempts = 0;
    loop {
        attempts += 1;
        assert!(attempts < 1000, "no progress");
        let budget = asked.load(Relaxed) + pieces;
        let r = run(
            &|| {
                done.fetch_add(1, Relaxed);
            },
            &|| asked.fetch_add(1, Relaxed) >= budget,
        );
        match r {
            Ok(v) => return (v, attempts, done.load(Relaxed)),
            Err(e) => assert!(e.to_string().contains("abandoned"), "{e}"),
        }
    }
}

#[test]
fn a_turning_map_as_built_cut_short_goes_on_to_the_same_map() {
    let p = Params::defaults();
    let angles = turning_angles(&p, 5);
    let whole = turning_built(&p, 5, 8);
    let memo = TurningMemo::default();
    // Each attempt gives up after a few pieces of work.
    let (cut, attempts, done) = resume_until_done(7, |done, cancel| {
        turning_as_built(&p, &angles, 8, 0, &memo, done, cancel)
    });
    assert!(attempts > 2, "it was cut short ({attempts} attempts)");
    assert_eq!(cut, whole);
    assert_eq!(done, 8, "once per sample");
}

#[test]
fn a_batch_as_built_cut_short_goes_on_to_the_same_designs() {
    let p = Params::defaults();
    let designs: Vec<Params> = [12.0, 16.0]
        .iter()
        .map(|&k| p.with_value("drive.stiffness_nmm_per_rad", k).unwrap())
        .collect();
    let whole = robust_batch(&designs, 8, 0, &|| {}, &|| false).unwrap();
    let memo = BatchMemo::default();
    let (cut, attempts, evaluated) = resume_until_done(3, |done, cancel| {
        robust_batch_resumable(&designs, 8, 0, &memo, done, cancel)
    });
    assert!(attempts > 2, "it was cut short ({attempts} attempts)");
    assert_eq!(cut, whole);
    // Nothing was evaluated twice: 2 designs × (8 samples + the nominal).
    assert_eq!(evaluated, 18);
}

#[test]
fn a_turning_map_too_large_to_finish_is_refused_before_any_work() {
    let e = check_turning(256 * 256, 256).unwrap_err().to_string();
    assert!(e.contains("samples") && e.contains("loop solves"), "{e}");
    assert!(check_turning(32 * 32, 256).is_ok());
    // The map itself refuses before any work: no sample is asked for.
    let p = Params::defaults();
    let angles = turning_angles(&p, 256);
    let e = turning_as_built(
        &p,
        &angles,
        4096,
        0,
        &TurningMemo::default(),
        &|| panic!("no work"),
        &|| panic!("no work"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`samples` = 4096"), "{e}");
    // On the command line, naming the flag, with exit code 2.
    rejects(
        &[
            "figures",
            "--out",
            "never-written",
            "--only",
            "turning_map",
            "--stat",
            "mean",
            "--samples",
            "20000",
        ],
        &["--samples", "loop solves", "1024 cells × 20001"],
    );
    assert!(!std::path::Path::new("never-written").exists());
}

#[test]
fn peri_figures_draws_the_turning_map_as_built_and_says_its_statistic() {
    let dir = tempfile::tempdir().unwrap();
    let draw = |stat: &str| {
        let out = dir.path().join(stat);
        peri()
            .args([
                "figures",
                "--out",
                out.to_str().unwrap(),
                "--only",
                "turning_map",
                "--stat",
                stat,
                "--samples",
                "4",
                "--format",
                "csv",
            ])
            .assert()
            .success();
        std::fs::read_to_string(out.join("turning_map.csv")).unwrap()
    };
    let text = draw("p10");
    assert!(
        text.contains("heading ψ, P10 as built (4 samples)"),
        "{}",
        &text[..300]
    );
    assert!(text.contains("loop residual, largest of 4 samples"));
    let text = draw("p-stall");
    assert!(text.contains("probability of a stall (4 samples)"));
    assert!(text.contains("p_stall"));
    let text = draw("sd");
    assert!(text.contains("heading ψ, σ as built (4 samples)"));
}
