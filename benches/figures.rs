//! Figure benchmarks (targets in the README's "Performance"): every figure of the defaults as
//! SVG, the design map 64 × 64 and its 16 × 16 first pass, the turning map 32 × 32, a
//! 256-point Pareto sweep, and in the window's path the time from a changed request to the
//! first (coarse) design map published by the simulation thread.
//! Run with `cargo bench --bench figures`.

use peri::figures::{FigureId, FigureInputs, build, file};
use peri::model::params::Params;
use peri::sim::{FigureRequest, Inputs, Sim};
use rayon::prelude::*;
use std::time::Duration;

fn main() {
    divan::main();
}

fn inputs() -> FigureInputs {
    FigureInputs::new(Params::defaults())
}

/// What `peri figures` does: every figure built and drawn as SVG, figures in parallel.
#[divan::bench(sample_count = 10)]
fn all_figures_svg() -> usize {
    let inp = inputs();
    FigureId::ALL
        .par_iter()
        .map(|&id| {
            let f = build(id, &inp, &|| false).unwrap();
            file::svg(&f, file::default_size(&f)).unwrap().len()
        })
        .sum()
}

#[divan::bench(args = [16, 64], sample_count = 10)]
fn design_map(n: usize) {
    let mut inp = inputs();
    inp.map.steps = (n, n);
    build(FigureId::DesignMap, divan::black_box(&inp), &|| false).unwrap();
}

#[divan::bench(sample_count = 20)]
fn turning_map_32() {
    build(FigureId::TurningMap, divan::black_box(&inputs()), &|| false).unwrap();
}

#[divan::bench(sample_count = 20)]
fn pareto_sweep_256() {
    build(
        FigureId::ParetoBellows,
        divan::black_box(&inputs()),
        &|| false,
    )
    .unwrap();
}

/// The window's path: a slider moves (a new design), and the simulation thread computes the
/// snapshot and then the design map's coarse first pass; timed until that pass is published.
#[divan::bench(sample_count = 10)]
fn request_to_coarse_design_map(b: divan::Bencher) {
    let sim = Sim::spawn(Inputs::default(), || {});
    let mut settings = inputs();
    settings.map.steps = (64, 64);
    sim.request_figure(Some(FigureRequest {
        id: FigureId::DesignMap,
        settings,
    }));
    let mut mu = 0.5;
    b.bench_local(|| {
        mu += 1e-4;
        let v = sim.request(|i| i.params.feet.mu = mu);
        // Wait for the first figure of this request (the coarse pass).
        let t0 = std::time::Instant::now();
        while sim.figure().is_none_or(|f| f.version < v) {
            assert!(t0.elapsed() < Duration::from_secs(20));
            std::thread::sleep(Duration::from_micros(200));
        }
    });
}
