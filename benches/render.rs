//! Rendering benchmarks: scene build per frame, a 1280×720 MSAA frame with read-back on the
//! available adapter, and GIF encoding throughput. Run with `cargo bench --bench render`.
//! Targets: scene build ≤ 0.5 ms; 1280×720 frame ≤ 40 ms on llvmpipe; a 4 s, 30 fps, 640×400
//! GIF (`peri record`) in ≤ 15 s on 2 cores.

use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use peri::record::encode::{FrameSink, GifSink};
use peri::render::Headless;
use peri::scene::camera::{Camera, CameraPreset};
use peri::scene::compose::gait_scene;
use peri::scene::{SceneData, build};

fn main() {
    divan::main();
}

/// Builds the triangles and lines of one frame (left gait, step 4, with the ghost).
#[divan::bench]
fn scene_build(b: divan::Bencher) {
    let state = gait_scene(&Robot::new(&Params::defaults()), Gait::Left, 4, true).unwrap();
    let mut data = SceneData::default();
    b.bench_local(|| build(divan::black_box(&state), &mut data));
}

/// One 1280×720 frame, 4× MSAA, rendered and read back to the CPU.
#[divan::bench(sample_count = 30)]
fn frame_1280x720(b: divan::Bencher) {
    let mut gpu = Headless::new(1280, 720).expect("a graphics adapter");
    eprintln!("adapter: {}", gpu.ctx.describe());
    let state = gait_scene(&Robot::new(&Params::defaults()), Gait::Left, 4, true).unwrap();
    let mut data = SceneData::default();
    build(&state, &mut data);
    let cam = Camera::framing(
        CameraPreset::Iso,
        &data.robot_bounds.unwrap(),
        1280.0 / 720.0,
    );
    let mut out = vec![0u8; 1280 * 720 * 4];
    b.bench_local(|| gpu.render_into(&data, &cam, &mut out).unwrap());
}

/// Encodes 16 rendered 640×400 frames into a GIF (the batch size `peri record` uses).
#[divan::bench(sample_count = 5)]
fn gif_16_frames_640x400(b: divan::Bencher) {
    let mut gpu = Headless::new(640, 400).expect("a graphics adapter");
    let state = gait_scene(&Robot::new(&Params::defaults()), Gait::Forward, 3, false).unwrap();
    let mut data = SceneData::default();
    build(&state, &mut data);
    let cam = Camera::framing(CameraPreset::Iso, &data.robot_bounds.unwrap(), 1.6);
    let frame = gpu.render(&data, &cam).unwrap();
    let path = std::env::temp_dir().join(format!("peri-bench-{}.gif", std::process::id()));
    b.bench_local(|| {
        let mut sink = Box::new(GifSink::create(&path, 640, 400, 30).unwrap());
        let mut frames = vec![frame.clone(); 16];
        sink.write_batch(&mut frames).unwrap();
        sink.finish().unwrap();
    });
    let _ = std::fs::remove_file(&path);
}
