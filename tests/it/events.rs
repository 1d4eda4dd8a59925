//! The event audit: each tower-run step's events, the jumps of D and κ along a sweep and the
//! events that change across them, and the `events` figure (docs/model.md §7, "Where the
//! metrics jump").

use crate::common::{peri, rejects};
use peri::figures::build::SweepSpec;
use peri::figures::{FigureError, FigureId, FigureInputs, Item, MarkKind, build};
use peri::model::design::sweep_values;
use peri::model::events::{
    EventKind, Jump, LOOP_CLOSED_MM, Metric, Run, design_events, find_jumps,
};
use peri::model::params::Params;
use peri::model::robot::{DesignMetrics, Robot};

const KT: &str = "drive.stiffness_nmm_per_rad";
const MU: &str = "feet.mu";

fn robot(key: &str, v: f64) -> Robot {
    Robot::new(&Params::defaults().with_value(key, v).unwrap())
}

/// The jumps along `n` designs from `a` to `b` of `key`, the rest at the defaults.
fn jumps(key: &str, a: f64, b: f64, n: usize) -> (Vec<Option<DesignMetrics>>, Vec<Jump>) {
    let p = Params::defaults();
    let values = sweep_values(a, b, n);
    let metrics: Vec<Option<DesignMetrics>> = values
        .iter()
        .map(|&v| robot(key, v).metrics().ok())
        .collect();
    let j = find_jumps(&p, key, &values, &metrics, &|| false).unwrap();
    (metrics, j)
}

fn discontinuities(j: &[Jump], metric: Metric) -> Vec<&Jump> {
    j.iter()
        .filter(|j| j.metric == metric && j.discontinuous)
        .collect()
}

#[test]
fn default_forward_step_one_snaps_cell_3_and_carries_momentum_into_cell_4() {
    // docs/model.md §10: cell 3 is frozen at 4.39 mm when the servo reaches 50°, and the plate
    // slides on, extending cell 4.
    let e = design_events(&Robot::new(&Params::defaults())).unwrap();
    assert_eq!(e.fast.len(), 4);
    assert_eq!(e.slow.len(), 4);
    let s1 = &e.fast[0];
    assert_eq!(s1.hand_overs.len(), 1, "{s1:?}");
    let h = s1.hand_overs[0];
    assert_eq!(h.cell, 3);
    assert!((h.ext_mm - 4.39).abs() < 0.01, "{h:?}");
    assert!(h.snapped && h.sliding, "{h:?}");
    assert_eq!(s1.active_cell, 4);
    assert!(!s1.held_at_stop, "the plate slides on past the servo stop");
    // Order 3, 4, 2, 5, 1, 6: after four 50° steps cell 1 is active, nothing fully deployed.
    assert_eq!(e.fast[3].active_cell, 1);
    assert!(e.fast.iter().all(|s| !s.deployed));
    let cells: Vec<usize> = e
        .fast
        .iter()
        .flat_map(|s| s.hand_overs.iter().map(|h| h.cell))
        .collect();
    assert_eq!(cells, [3, 4, 2, 5]);
    // The slow tower's 25° steps hand over only at 50° and 100°.
    let per_step: Vec<usize> = e.slow.iter().map(|s| s.hand_overs.len()).collect();
    assert_eq!(per_step, [0, 1, 0, 1]);
    // The defaults' left gait closes its loop at every step.
    assert!(e.loop_residual_mm.iter().all(|&r| r <= LOOP_CLOSED_MM));
}

#[test]
fn a_fully_deployed_tower_is_reported() {
    // A tower driven through all six cells' range has every cell handed over.
    let r = Robot::new(&Params::defaults());
    let max = r.tower.max_phi();
    let e = peri::model::events::run_events(&r, &[max]).unwrap();
    assert!(e[0].deployed && e[0].active_cell == 0, "{:?}", e[0]);
    assert_eq!(e[0].hand_overs.len(), 6);
}

#[test]
fn kappa_does_not_jump_where_the_loops_closing_root_passes_90_degrees() {
    // Near k_t = 13.74036 and 14.50147 N·mm/rad the left gait's loop at step 4 closes with its
    // middle links turning through 90° (Δ2 ≈ 0.46 mm). κ jumped there by +7.3 and −7.8 1/m
    // while refused roots fell back to a far pose; the nearest admissible pose joins the
    // closing branch, so κ is continuous.
    for (a, b) in [(13.70, 13.78), (14.46, 14.54)] {
        let (m, j) = jumps(KT, a, b, 17);
        assert!(discontinuities(&j, Metric::Curvature).is_empty(), "{j:#?}");
        assert!(discontinuities(&j, Metric::Forward).is_empty(), "{j:#?}");
        // κ is steep there (the closing root's middle links stand nearly sideways), but no
        // neighbour step comes near the former jumps.
        let k: Vec<f64> = m.iter().map(|m| m.unwrap().curvature_per_m).collect();
        assert!(k.windows(2).all(|w| (w[1] - w[0]).abs() < 2.0), "{k:?}");
    }
    // At 13.74036 itself the closing root sits at β = 90°: just below it the loop closes.
    let below = design_events(&robot(KT, 13.740355)).unwrap();
    assert!(below.loop_residual_mm[3] <= LOOP_CLOSED_MM);
    let beta = below.loop_beta_rad[3].to_degrees();
    assert!(beta > 89.9 && beta <= 90.0, "{beta}");
}

#[test]
fn the_kappa_jump_near_mu_0_2623_is_the_slow_tower_stalling_at_the_servo_stop() {
    let (_, j) = jumps(MU, 0.2615, 0.2630, 13);
    let k = discontinuities(&j, Metric::Curvature);
    assert_eq!(k.len(), 1, "{j:#?}");
    let jump = k[0];
    assert!((jump.at() - 0.262309).abs() < 1e-5, "{}", jump.at());
    assert!(
        jump.size() < -2.0,
        "κ falls by about 2.7 1/m: {}",
        jump.size()
    );
    let lead = jump.leading().unwrap();
    assert_eq!(lead.kind, EventKind::Stall, "{:?}", jump.changes);
    assert_eq!((lead.run, lead.step), (Some(Run::Slow), 3));
    let below = design_events(&robot(MU, jump.below)).unwrap();
    let above = design_events(&robot(MU, jump.above)).unwrap();
    // Below, the plate still slides when the servo stops at 75°; a little more friction and
    // the feet hold it there.
    assert!(!below.slow[2].held_at_stop && above.slow[2].held_at_stop);
    // The fast tower (and so D) does the same on both sides.
    let changes = below.changes(&above);
    assert!(
        changes.iter().all(|c| c.run == Some(Run::Slow)),
        "{changes:?}"
    );
    assert!(discontinuities(&j, Metric::Forward).is_empty());
}

#[test]
fn a_smooth_stretch_has_no_jumps() {
    // Soft drives, where every cell stalls: D and κ change slowly.
    let (metrics, j) = jumps(KT, 1.2, 2.8, 64);
    assert!(metrics.iter().all(Option::is_some));
    assert!(j.is_empty(), "{j:#?}");
}

#[test]
fn a_steep_stretch_of_d_is_continuous() {
    // D falls by more than 2 mm within a few hundredths of N·mm/rad, but without a jump.
    let (metrics, j) = jumps(KT, 13.40, 13.50, 12);
    let d: Vec<f64> = metrics.iter().map(|m| m.unwrap().forward_mm).collect();
    let drop = d.iter().cloned().fold(f64::MIN, f64::max) - d.last().unwrap();
    assert!(drop > 2.0, "{d:?}");
    assert!(discontinuities(&j, Metric::Forward).is_empty(), "{j:#?}");
    assert!(
        j.iter()
            .any(|j| j.metric == Metric::Forward && !j.discontinuous),
        "the steep stretch is found and told apart: {j:#?}"
    );
}

fn events_inputs(key: &str, range: (f64, f64), steps: usize) -> FigureInputs {
    let mut i = FigureInputs::new(Params::defaults());
    i.events_sweep = SweepSpec {
        key: key.into(),
        range,
        steps,
    };
    i
}

#[test]
fn the_events_figure_marks_and_labels_the_jumps() {
    let f = build(
        FigureId::Events,
        &events_inputs(MU, (0.2615, 0.2630), 13),
        &|| false,
    )
    .unwrap();
    assert_eq!(f.panels.len(), 3, "D, κ and the bar chart of κ's jumps");
    let k = &f.panels[1];
    assert!(k.y.label.contains("(1/m)") && k.x.label.contains("μ"));
    let marks: Vec<f64> = k
        .marks
        .iter()
        .filter(|m| m.kind == MarkKind::Jump)
        .map(|m| m.at[0])
        .collect();
    assert_eq!(marks.len(), 1);
    assert!((marks[0] - 0.262309).abs() < 1e-5, "{marks:?}");
    let stall = k
        .series
        .iter()
        .find(|s| s.name == "jump: stall at the servo stop")
        .expect("the jump's ends, named by its event");
    assert_eq!(stall.xy().len(), 2);
    assert!(f.panels[0].marks.iter().all(|m| m.kind != MarkKind::Jump));
    let bars = &f.panels[2];
    assert_eq!(bars.categories.len(), 1);
    assert!(
        bars.categories[0].starts_with("μ = 0.2623")
            && bars.categories[0].contains("stall (slow 3)"),
        "{:?}",
        bars.categories
    );
    assert!(matches!(bars.series[0].item, Item::HBars { .. }));
    assert!(
        f.caption.contains("0 jumps of D and 1 of κ"),
        "{}",
        f.caption
    );
}

#[test]
fn the_events_figure_refuses_what_is_not_a_sweep() {
    let err = |i: &FigureInputs| match build(FigureId::Events, i, &|| false) {
        Err(FigureError::Input { message, fields }) => (message, fields),
        other => panic!("{other:?}"),
    };
    let (m, f) = err(&events_inputs("cell.sides", (4.0, 8.0), 8));
    assert_eq!(f, ["key"]);
    assert!(m.contains("not a real parameter") && m.contains(KT), "{m}");
    let (m, f) = err(&events_inputs(MU, (0.5, 0.2), 8));
    assert_eq!(f, ["range"], "{m}");
    let (m, f) = err(&events_inputs(MU, (0.2, 0.5), 1));
    assert_eq!(f, ["steps"], "{m}");
    let (m, f) = err(&events_inputs(MU, (0.2, 5.0), 8));
    assert_eq!(f, [MU], "{m}");
}

#[test]
fn peri_figures_writes_the_events_figure_with_its_marks() {
    let dir = tempfile::tempdir().unwrap();
    peri()
        .args([
            "figures",
            "--only",
            "events",
            "--format",
            "csv",
            "--events-key",
            MU,
            "--events-range",
            "0.172:0.19",
            "--events-steps",
            "48",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .success();
    let text = std::fs::read_to_string(dir.path().join("events.csv")).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.contains("feet.mu"), "{header}");
    assert!(header.contains("curvature_per_m") && header.contains("forward_mm"));
    // The κ jump of this stretch is the slow tower's stall at μ = 0.1737051.
    let mu: Vec<f64> = text
        .lines()
        .filter(|l| l.starts_with("κ over μ,mark: jump"))
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert_eq!(mu.len(), 1, "{text}");
    assert!((mu[0] - 0.1737051).abs() < 1e-6, "{mu:?}");
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("jumps of κ,"))
        .collect();
    assert_eq!(rows.len(), 1);
    assert!(
        rows[0].contains("jump: stall at the servo stop"),
        "{rows:?}"
    );
    assert!(
        !text.contains("D over μ,mark: jump"),
        "D does not jump here"
    );
    // And the whole default sweep is one of `peri figures`' files (checked with the others in
    // tests/it/figures.rs); refusals name the flag.
    let out = dir.path().join("refused");
    let out = out.to_str().unwrap();
    rejects(
        &[
            "figures",
            "--only",
            "events",
            "--events-key",
            "plate.colour",
            "--out",
            out,
        ],
        &["--events-key", "plate.colour", "allowed"],
    );
    rejects(
        &[
            "figures",
            "--only",
            "events",
            "--events-steps",
            "1",
            "--out",
            out,
        ],
        &["--events-steps", "1", "allowed 2..="],
    );
    assert!(!dir.path().join("refused").exists(), "nothing written");
}
