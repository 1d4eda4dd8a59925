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

/// The window's whole UI (controls, readouts and plot panel of the default design, 1280×800 points at
/// scale 1) drawn by egui-wgpu into a 1280×800 target, waited for. The window draws this only
/// on its first frame and after a resize; later frames draw the changed rectangles
/// (`desktop::compositor`). ~42 ms on llvmpipe with 2 cores.
#[divan::bench(sample_count = 20)]
fn ui_pass_1280x800(b: divan::Bencher) {
    let gpu = Headless::new(64, 64).expect("a graphics adapter");
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    let egui_ctx = egui::Context::default();
    let wake: std::sync::Arc<dyn Fn() + Send + Sync> = std::sync::Arc::new(|| {});
    let platform = Box::new(peri::desktop::Native::new(wake));
    let mut studio = peri::app::Studio::new(Params::defaults(), platform);
    let format = wgpu::TextureFormat::Bgra8Unorm;
    let options = egui_wgpu::RendererOptions {
        dithering: false,
        ..Default::default()
    };
    let mut renderer = egui_wgpu::Renderer::new(device, format, options);
    let input = || egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(1280.0, 800.0),
        )),
        ..Default::default()
    };
    let mut jobs = Vec::new();
    for _ in 0..40 {
        let out = egui_ctx.run_ui(input(), |ui| studio.ui(ui));
        for (id, deltas) in &out.textures_delta.set {
            for delta in deltas {
                renderer.update_texture(device, queue, *id, delta);
            }
        }
        jobs = egui_ctx.tessellate(out.shapes, out.pixels_per_point);
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let verts: usize = jobs
        .iter()
        .map(|j| match &j.primitive {
            egui::epaint::Primitive::Mesh(m) => m.indices.len() / 3,
            _ => 0,
        })
        .sum();
    eprintln!("{} jobs, {verts} triangles", jobs.len());
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("ui target"),
        size: wgpu::Extent3d {
            width: 1280,
            height: 800,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: [1280, 800],
        pixels_per_point: 1.0,
    };
    b.bench_local(|| {
        let mut encoder = device.create_command_encoder(&Default::default());
        let user = renderer.update_buffers(device, queue, &mut encoder, &jobs, &screen);
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        resolve_target: None,
                        depth_slice: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    ..Default::default()
                })
                .forget_lifetime();
            renderer.render(&mut pass, &jobs, &screen);
        }
        queue.submit(user.into_iter().chain([encoder.finish()]));
        device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    });
}
