//! The simulation thread: snapshots answer requests, bursts are coalesced, errors keep the last
//! good snapshot and name the parameter, a panic is reported and recovered from.

use peri::model::params::Params;
use peri::sim::{Inputs, Model, Sim};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(20);

fn spawn() -> (Sim, Arc<AtomicUsize>) {
    let notified = Arc::new(AtomicUsize::new(0));
    let n = Arc::clone(&notified);
    let sim = Sim::spawn(Inputs::default(), move || {
        n.fetch_add(1, Ordering::SeqCst);
    });
    (sim, notified)
}

/// The model, but for a servo angle φL of 13°, where it panics.
fn panicking_at_13_deg() -> Model {
    Arc::new(|inputs: &Inputs, superseded: &dyn Fn() -> bool| {
        if inputs.phi_l_deg == 13.0 {
            panic!("the model failed at φL = 13°");
        }
        peri::analysis::compute(inputs, superseded)
    })
}

#[test]
fn a_request_is_answered_with_its_snapshot() {
    let (sim, notified) = spawn();
    assert!(sim.wait_for(1, WAIT));
    let rest = sim.latest().unwrap();
    assert_eq!(rest.pose.dynamic.heading_rad, 0.0);
    assert!(notified.load(Ordering::SeqCst) >= 1);
    // φR > φL turns left: heading > 0, and the snapshot says what it was computed from.
    let v = sim.request(|i| {
        i.phi_l_deg = 100.0;
        i.phi_r_deg = 200.0;
    });
    assert!(sim.wait_for(v, WAIT));
    let s = sim.latest().unwrap();
    assert_eq!(s.version, v);
    assert_eq!((s.inputs.phi_l_deg, s.inputs.phi_r_deg), (100.0, 200.0));
    assert!(s.pose.dynamic.heading_rad > 0.0 && s.pose.kinematic.heading_rad > 0.0);
    assert!(s.pose.dynamic.x_mm < 0.0);
    // The same numbers as the CLI's model.
    let robot = peri::model::robot::Robot::new(&Params::defaults());
    let pair = robot
        .pose_pair(100f64.to_radians(), 200f64.to_radians())
        .unwrap();
    assert_eq!(s.pose, pair);
    assert_eq!(s.gait_table, robot.gait(s.inputs.gait).unwrap());
    assert_eq!(s.floor_path.len(), s.inputs.cycles);
    assert!(s.timeline.len() > 100 && s.pose_path_mm.len() > 10);
    assert!(s.torque_nmm.iter().all(|t| t.is_finite()));
}

#[test]
fn a_burst_of_requests_is_coalesced_and_the_latest_wins() {
    let (sim, _) = spawn();
    assert!(sim.wait_for(1, WAIT));
    let mut last = 0;
    for i in 0..2000 {
        last = sim.request(|inp| inp.phi_r_deg = (i % 300) as f64);
    }
    assert!(sim.wait_for(last, WAIT));
    let s = sim.latest().unwrap();
    assert_eq!(s.version, last);
    assert_eq!(s.inputs.phi_r_deg, (1999 % 300) as f64);
    assert!(
        sim.computed() < 1000,
        "{} of 2001 requests computed",
        sim.computed()
    );
}

#[test]
fn an_invalid_request_keeps_the_last_good_snapshot_and_names_the_key() {
    let (sim, _) = spawn();
    assert!(sim.wait_for(1, WAIT));
    let good = sim.latest().unwrap();
    let v = sim.request(|i| i.params.plate.mass_kg = 0.0);
    assert!(sim.wait_for(v, WAIT));
    let e = sim.error().expect("an error");
    assert_eq!(e.version, v);
    assert_eq!(e.fields, ["plate.mass_kg"]);
    // The same message the CLI prints for this value.
    let cli = Params::defaults()
        .with_value("plate.mass_kg", 0.0)
        .unwrap_err();
    assert_eq!(e.message, cli.to_string());
    assert_eq!(sim.latest().unwrap().version, good.version);
    // Out-of-range servo angles name the servo.
    let v = sim.request(|i| {
        i.params = Params::defaults();
        i.phi_l_deg = 400.0;
    });
    assert!(sim.wait_for(v, WAIT));
    assert_eq!(sim.error().unwrap().fields, ["phi_l"]);
    // A good request clears the error.
    let v = sim.request(|i| i.phi_l_deg = 50.0);
    assert!(sim.wait_for(v, WAIT));
    assert!(sim.error().is_none());
    assert_eq!(sim.latest().unwrap().version, v);
}

#[test]
fn a_panic_is_reported_and_the_thread_goes_on_with_the_last_good_inputs() {
    let sim = Sim::spawn_with(Inputs::default(), || {}, panicking_at_13_deg());
    let v = sim.request(|i| i.phi_r_deg = 150.0);
    assert!(sim.wait_for(v, WAIT));
    sim.request(|i| i.phi_l_deg = 13.0);
    let deadline = std::time::Instant::now() + WAIT;
    while sim.panics().is_empty() && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
    }
    assert_eq!(sim.panics(), ["the model failed at φL = 13°"]);
    // The thread recomputes the last good inputs and keeps answering.
    let v = sim.request(|i| i.phi_l_deg = 75.0);
    assert!(sim.wait_for(v, WAIT));
    let s = sim.latest().unwrap();
    assert_eq!((s.inputs.phi_l_deg, s.inputs.phi_r_deg), (75.0, 150.0));
    assert!(sim.error().is_none());
}

/// Without a thread (the browser's mode): nothing happens until the caller pumps, and then the
/// same snapshots come out as from the thread.
#[test]
fn a_polled_sim_answers_only_when_pumped_with_the_threads_snapshots() {
    let polled = Sim::polled(Inputs::default(), || {});
    assert!(polled.is_polled());
    assert!(polled.latest().is_none());
    let v = polled.request(|i| {
        i.phi_l_deg = 100.0;
        i.phi_r_deg = 200.0;
    });
    assert!(polled.latest().is_none(), "computed without being pumped");
    while polled.pump(Duration::from_millis(5)) {}
    let p = polled.latest().expect("a snapshot once pumped");
    assert_eq!(p.version, v);
    assert!(!polled.pump(Duration::from_millis(5)), "nothing left to do");

    let (threaded, _) = spawn();
    assert!(!threaded.pump(Duration::from_millis(5)));
    let v = threaded.request(|i| {
        i.phi_l_deg = 100.0;
        i.phi_r_deg = 200.0;
    });
    assert!(threaded.wait_for(v, WAIT));
    assert_eq!(threaded.latest().unwrap().answer, p.answer);
}

/// Latest wins when polled too: a burst between two frames is one computation.
#[test]
fn a_polled_sim_coalesces_a_burst_between_pumps() {
    let sim = Sim::polled_with(Inputs::default(), || {}, panicking_at_13_deg());
    let mut last = 0;
    for i in 0..500 {
        last = sim.request(|inp| inp.phi_r_deg = (i % 300) as f64);
    }
    assert!(sim.wait_for(last, WAIT));
    assert_eq!(sim.computed(), 1);
    assert_eq!(sim.latest().unwrap().inputs.phi_r_deg, (499 % 300) as f64);
    // Errors and panics are reported as from the thread.
    let v = sim.request(|i| i.params.plate.mass_kg = 0.0);
    assert!(sim.wait_for(v, WAIT));
    assert_eq!(sim.error().unwrap().fields, ["plate.mass_kg"]);
    sim.request(|i| {
        i.params = Params::defaults();
        i.phi_l_deg = 13.0;
    });
    while sim.pump(Duration::from_millis(5)) {}
    assert_eq!(sim.panics(), ["the model failed at φL = 13°"]);
}

/// A figure comes after the snapshot, coarse pass first; a pass over many designs is sliced:
/// each pump evaluates some designs and stops at its budget, the next goes on from the designs
/// kept (the progress only grows), and the figure is the one built in one go.
#[test]
fn a_polled_sim_slices_a_map_over_many_pumps() {
    use peri::figures::FigureId;
    use peri::figures::build::{FigureInputs, build};
    use peri::sim::FigureRequest;
    let sim = Sim::polled(Inputs::default(), || {});
    let mut settings = FigureInputs::new(Params::defaults());
    settings.map.steps = (40, 40);
    let v = sim.request_figure(Some(FigureRequest {
        id: FigureId::DesignMap,
        settings: settings.clone(),
    }));
    // The snapshot is a stage of its own: a spent budget runs it alone.
    assert!(sim.pump(Duration::ZERO));
    assert_eq!(sim.latest().unwrap().version, v);
    assert!(sim.figure().is_none());
    let budget = Duration::from_millis(10);
    let (mut pumps, mut last, mut coarse_seen) = (0, (0, 0), false);
    while sim.pump(budget) {
        pumps += 1;
        let f = sim.figure();
        coarse_seen |= f.as_ref().is_some_and(|f| f.coarse);
        if let Some(p) = sim.figure_progress() {
            assert_eq!((p.id, p.version), (FigureId::DesignMap, v));
            assert!(p.done <= p.total, "{p:?}");
            if p.total == last.1 {
                assert!(p.done >= last.0, "progress went back: {last:?} then {p:?}");
            }
            last = (p.done, p.total);
        }
        assert!(pumps < 100_000, "the map never finished");
    }
    assert!(coarse_seen, "the coarse pass was published first");
    assert!(
        pumps >= 10,
        "1600 designs in {budget:?} slices took only {pumps} pumps"
    );
    assert!(sim.figure_progress().is_none(), "no pass left under way");
    let f = sim.figure().unwrap();
    assert!(!f.coarse && f.version == v);
    assert!(f.compute_s > 0.0);
    let whole = build(FigureId::DesignMap, &settings, &|| false).unwrap();
    assert_eq!(
        *f.figure.clone().unwrap(),
        whole,
        "sliced ≠ built in one go"
    );
    // Asked again, it comes from the cache.
    let v = sim.request(|i| i.phi_l_deg = 120.0);
    assert!(sim.wait_for_figure(v, WAIT));
    assert_eq!(sim.figure().unwrap().compute_s, 0.0);
}

#[test]
fn every_entry_refuses_the_same_cycles_with_the_same_words() {
    use peri::analysis::compute;
    use peri::figures::{FigureId, FigureInputs, build};
    use peri::model::timeline::Cycles;
    assert_eq!(Cycles::new(Cycles::MIN).map(Cycles::get), Ok(1));
    assert_eq!(Cycles::new(Cycles::MAX).map(Cycles::get), Ok(1000));
    assert_eq!(Cycles::try_from(u64::MAX).unwrap_err().value, u64::MAX);
    for n in [0, Cycles::MAX + 1, usize::MAX] {
        let want = format!("cycles = {n}: allowed 1..=1000");
        assert_eq!(Cycles::new(n).unwrap_err().to_string(), want);
        let inputs = Inputs {
            cycles: n,
            ..Inputs::default()
        };
        let e = compute(&inputs, &|| false).unwrap_err();
        assert_eq!(
            (e.message.as_str(), e.fields.as_slice()),
            (want.as_str(), &["cycles".to_string()][..])
        );
        let mut fi = FigureInputs::new(Params::defaults());
        fi.cycles = n;
        let e = build(FigureId::FloorPath, &fi, &|| false).unwrap_err();
        assert_eq!(e.to_string(), want);
        assert_eq!(e.fields(), ["cycles"]);
    }
}

#[test]
fn the_distributions_as_built_come_coarse_then_full_threaded_or_pumped_in_slices() {
    use peri::model::robust::robust;
    use peri::sim::{AS_BUILT_SAMPLES, AS_BUILT_SAMPLES_POLLED};
    let expect = |n: usize| {
        robust(&Params::defaults(), n, 0, false, &|| {}, &|| false)
            .unwrap()
            .0
    };
    // With the thread: nothing until asked, then 32 samples and 256.
    let (sim, _) = spawn();
    assert!(sim.wait_for(1, WAIT));
    assert!(sim.as_built().is_none(), "not asked for");
    assert_eq!(sim.as_built_samples(), AS_BUILT_SAMPLES);
    sim.request_as_built(true);
    let end = std::time::Instant::now() + WAIT;
    while sim.as_built().is_none_or(|r| r.coarse) {
        assert!(std::time::Instant::now() < end, "no full pass");
        std::thread::sleep(Duration::from_millis(5));
    }
    let r = sim.as_built().unwrap();
    assert_eq!(r.samples, AS_BUILT_SAMPLES[1]);
    assert_eq!(r.robust.as_ref().unwrap(), &expect(AS_BUILT_SAMPLES[1]));
    // Without a thread: slices of 1 ms go on from the samples kept, to the same numbers.
    let polled = Sim::polled(Inputs::default(), || {});
    assert_eq!(polled.as_built_samples(), AS_BUILT_SAMPLES_POLLED);
    polled.request_as_built(true);
    let mut coarse_seen = false;
    let mut pumps = 0;
    while polled.pump(Duration::from_millis(1)) {
        pumps += 1;
        coarse_seen |= polled.as_built().is_some_and(|r| r.coarse);
    }
    assert!(coarse_seen, "a coarse pass first");
    assert!(pumps > 2, "{pumps} pumps");
    let r = polled.as_built().unwrap();
    assert!(!r.coarse);
    assert_eq!(
        r.robust.as_ref().unwrap(),
        &expect(AS_BUILT_SAMPLES_POLLED[1])
    );
    // A new design starts again; the old distribution is not taken for it.
    let mut p = Params::defaults();
    p.feet.mu = 0.4;
    polled.request(|i| i.params = p.clone());
    while polled.pump(Duration::from_millis(5)) {}
    let r = polled.as_built().unwrap();
    assert_eq!(r.params, p);
    assert!(!r.coarse);
}

/// As built, in a page: the fronts, the design map and the turning map as built are computed
/// in slices too, each going on from the evaluations it kept, to the figure built whole.
#[test]
fn a_polled_sim_slices_the_figures_as_built_over_many_pumps() {
    use peri::figures::FigureId;
    use peri::figures::build::{FigureInputs, SweepSpec, build};
    use peri::model::robust::{Stat, StatSpec};
    use peri::sim::FigureRequest;
    let mut settings = FigureInputs::new(Params::defaults());
    settings.stat = StatSpec {
        stat: Stat::Mean,
        samples: 8,
        seed: 0,
    };
    settings.map.steps = (4, 4);
    settings.friction_sweep = SweepSpec {
        steps: 12,
        ..SweepSpec::friction()
    };
    for (id, unit) in [
        (FigureId::TurningMap, "samples"),
        (FigureId::DesignMap, "evaluations"),
        (FigureId::ParetoFriction, "evaluations"),
    ] {
        let sim = Sim::polled(Inputs::default(), || {});
        let v = sim.request_figure(Some(FigureRequest {
            id,
            settings: settings.clone(),
        }));
        assert!(sim.pump(Duration::ZERO), "the snapshot first");
        let (mut pumps, mut part_way) = (0, false);
        while sim.pump(Duration::from_millis(1)) {
            pumps += 1;
            if let Some(p) = sim.figure_progress() {
                assert_eq!((p.id, p.version, p.unit), (id, v, unit), "{p:?}");
                assert!(p.done <= p.total, "{p:?}");
                part_way |= p.done > 0 && p.done < p.total;
            }
            assert!(pumps < 100_000, "{id:?} never finished");
        }
        assert!(part_way, "{id:?} was never seen part-way ({pumps} pumps)");
        let f = sim.figure().unwrap();
        assert!(!f.coarse && f.version == v);
        let whole = build(id, &settings, &|| false).unwrap();
        assert_eq!(*f.figure.clone().unwrap(), whole, "{id:?}: sliced ≠ whole");
        assert!(
            whole.title.contains("mean as built (8 samples)")
                || whole.panels[0].title.contains("mean as built (8 samples)"),
            "{id:?}: {}",
            whole.title
        );
    }
}
