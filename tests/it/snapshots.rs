//! Rendered frames compared with the reference images in `screenshots/`.
//!
//! The references were made on Mesa's lavapipe (llvmpipe 15, Vulkan, CPU), the adapter CI
//! uses. A pixel counts as different when any channel differs by more than `CHANNEL_TOL`; a
//! frame fails when more than `MAX_DIFF_FRACTION` of its pixels differ. Regenerate with
//! `UPDATE_SNAPSHOTS=1 cargo test --release --test it snapshots::`; on failure `NAME.new.png` and
//! `NAME.diff.png` (differing pixels in red) are written beside the reference.

use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use peri::record::png;
use peri::render::Headless;
use peri::scene::camera::{Camera, CameraPreset};
use peri::scene::compose::gait_scene;
use peri::scene::{SceneData, SceneOptions, SceneState, build_with};
use std::path::PathBuf;

const W: u32 = 640;
const H: u32 = 400;
/// Per-channel tolerance, in 1/255 (set on lavapipe; absorbs rounding differences between
/// Mesa versions and between its Vulkan and GL drivers).
const CHANNEL_TOL: u8 = 8;
/// Largest share of pixels allowed to differ.
const MAX_DIFF_FRACTION: f64 = 0.005;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("screenshots")
}

fn frame(gpu: &mut Headless, state: &SceneState, preset: CameraPreset) -> Vec<u8> {
    frame_with(gpu, state, &SceneOptions::default(), preset)
}

fn frame_with(
    gpu: &mut Headless,
    state: &SceneState,
    options: &SceneOptions,
    preset: CameraPreset,
) -> Vec<u8> {
    let mut data = SceneData::default();
    build_with(state, options, &mut data);
    let cam = Camera::framing(preset, &data.view_bounds(state), W as f32 / H as f32);
    gpu.render(&data, &cam).expect("frame renders")
}

/// (differing pixels, diff image).
fn compare(a: &[u8], b: &[u8]) -> (usize, Vec<u8>) {
    let mut diff = Vec::with_capacity(a.len());
    let mut count = 0;
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let differs = p.iter().zip(q).any(|(x, y)| x.abs_diff(*y) > CHANNEL_TOL);
        count += differs as usize;
        // Differing pixels red, the rest a faded grey copy of the new frame.
        let g = ((p[0] as u16 + p[1] as u16 + p[2] as u16) / 6 + 100) as u8;
        diff.extend_from_slice(&if differs {
            [255, 0, 0, 255]
        } else {
            [g, g, g, 255]
        });
    }
    (count, diff)
}

fn scenes() -> Vec<(String, SceneState, SceneOptions, CameraPreset)> {
    let r = Robot::new(&Params::defaults());
    let mut out = Vec::new();
    for (name, gait, step) in [
        ("rest", Gait::Forward, 0),
        ("forward4", Gait::Forward, 4),
        ("left4", Gait::Left, 4),
        ("right2", Gait::Right, 2),
    ] {
        let s = gait_scene(&r, gait, step, false).unwrap();
        for cam in [CameraPreset::Top, CameraPreset::Iso] {
            let name = format!("{name}_{}", cam.name());
            out.push((name, s.clone(), SceneOptions::default(), cam));
        }
    }
    // The link chain over the towers (`peri render --links`).
    let links = SceneOptions {
        links: true,
        ..SceneOptions::default()
    };
    let s = gait_scene(&r, Gait::Left, 4, false).unwrap();
    out.push(("left4_links_top".into(), s, links, CameraPreset::Top));
    out
}

#[test]
fn frames_match_the_reference_images() {
    let mut gpu = Headless::new(W, H).expect("a graphics adapter (install mesa-vulkan-drivers)");
    eprintln!("adapter: {}", gpu.ctx.describe());
    let update = std::env::var("UPDATE_SNAPSHOTS").is_ok_and(|v| v == "1");
    let mut failures = Vec::new();
    for (name, state, options, cam) in scenes() {
        let got = frame_with(&mut gpu, &state, &options, cam);
        let reference = dir().join(format!("{name}.png"));
        if update {
            png::save(&reference, W, H, &got).unwrap();
            continue;
        }
        let new = dir().join(format!("{name}.new.png"));
        let diff_path = dir().join(format!("{name}.diff.png"));
        let Ok((w, h, want)) = png::load(&reference) else {
            png::save(&new, W, H, &got).unwrap();
            failures.push(format!(
                "{name}: no reference {} (run with UPDATE_SNAPSHOTS=1)",
                reference.display()
            ));
            continue;
        };
        assert_eq!((w, h), (W, H), "{name}: reference size");
        let (count, diff) = compare(&got, &want);
        let limit = (MAX_DIFF_FRACTION * (W * H) as f64) as usize;
        if count > limit {
            png::save(&new, W, H, &got).unwrap();
            png::save(&diff_path, W, H, &diff).unwrap();
            failures.push(format!(
                "{name}: {count} pixels differ (limit {limit}); see {}",
                diff_path.display()
            ));
        } else {
            let _ = std::fs::remove_file(&new);
            let _ = std::fs::remove_file(&diff_path);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn rendering_is_deterministic_sized_and_not_blank() {
    let mut gpu = Headless::new(W, H).unwrap();
    let r = Robot::new(&Params::defaults());
    let s = gait_scene(&r, Gait::Left, 4, true).unwrap();
    let a = frame(&mut gpu, &s, CameraPreset::Iso);
    let b = frame(&mut gpu, &s, CameraPreset::Iso);
    assert_eq!(a, b, "same scene, same bytes");
    assert_eq!(a.len(), (W * H * 4) as usize);
    let first = &a[..4];
    let distinct = a.chunks_exact(4).filter(|p| p != &first).count();
    assert!(
        distinct > (W * H / 10) as usize,
        "the robot covers a good part of the frame"
    );
    let other = frame(
        &mut gpu,
        &gait_scene(&r, Gait::Forward, 4, true).unwrap(),
        CameraPreset::Iso,
    );
    let (count, _) = compare(&a, &other);
    assert!(
        count > 1000,
        "different poses, different images ({count} pixels differ)"
    );
    let top = frame(&mut gpu, &s, CameraPreset::Top);
    assert_ne!(top, a, "different cameras, different images");
}

#[test]
fn steady_frames_upload_nothing_new() {
    let mut gpu = Headless::new(320, 200).unwrap();
    let s = gait_scene(&Robot::new(&Params::defaults()), Gait::Forward, 2, false).unwrap();
    let mut data = SceneData::default();
    // With the link chain, so that the overlay's buffers are checked too.
    let links = SceneOptions {
        links: true,
        ..SceneOptions::default()
    };
    build_with(&s, &links, &mut data);
    let cam = Camera::framing(CameraPreset::Iso, &data.robot_bounds.unwrap(), 1.6);
    gpu.render(&data, &cam).unwrap();
    let after_first = gpu.renderer.stats;
    for _ in 0..3 {
        gpu.render(&data, &cam).unwrap();
    }
    assert_eq!(
        gpu.renderer.stats, after_first,
        "no uniform write, buffer or target allocation at steady state"
    );
    let mut moved = cam;
    moved.orbit(0.1, 0.0);
    gpu.render(&data, &moved).unwrap();
    assert_eq!(
        gpu.renderer.stats.uniform_writes,
        after_first.uniform_writes + 1,
        "the uniform is written on change"
    );
}

/// Pixels inside the scale bar that are not the bar's black, sampled over its middle: along
/// its whole length, across its middle half (at least a pixel from its edges, so that
/// anti-aliased edges do not count). The bar must be at least 4 pixels wide on screen.
fn light_pixels_in_the_bar(
    rgba: &[u8],
    data: &SceneData,
    cam: &Camera,
    size: (u32, u32),
) -> Vec<String> {
    let [a, b, c, d] = data
        .scale_bar
        .unwrap()
        .map(|p| cam.to_pixels(p, size).unwrap());
    let wide = (d - a).length().min((c - b).length());
    assert!(wide >= 4.0, "{size:?}: the bar is {wide} px wide");
    let mut light = Vec::new();
    for i in 0..=400 {
        for j in 0..=4 {
            let (u, v) = (0.02 + 0.96 * i as f32 / 400.0, 0.3 + 0.4 * j as f32 / 4.0);
            // A point of the quadrilateral: the bar's outer edge a–b, its inner edge d–c.
            let p = (a.lerp(b, u)).lerp(d.lerp(c, u), v);
            let (x, y) = (p.x as u32, p.y as u32);
            let i = (y * size.0 + x) as usize * 4;
            let px = &rgba[i..i + 3];
            if px.iter().any(|&ch| ch > 40) {
                light.push(format!("({x}, {y}): {px:?}"));
            }
        }
    }
    light
}

#[test]
fn the_scale_bar_is_solid_at_every_size() {
    let s = gait_scene(&Robot::new(&Params::defaults()), Gait::Forward, 4, false).unwrap();
    let mut data = SceneData::default();
    build_with(&s, &SceneOptions::default(), &mut data);
    // Nine strokes 0.15 mm apart used to read as one bar at 1920x1080 only: hatched above it,
    // hairlines at 8192x8192.
    for size in [(1280, 720), (3840, 2160), (8192, 8192)] {
        let mut gpu = Headless::new(size.0, size.1).unwrap();
        for preset in [CameraPreset::Iso, CameraPreset::Top] {
            let cam = peri::cli::render::camera(preset, &data, &s, size);
            let rgba = gpu.render(&data, &cam).unwrap();
            let light = light_pixels_in_the_bar(&rgba, &data, &cam, size);
            assert!(
                light.is_empty(),
                "{preset:?} at {size:?}: {} light pixels inside the bar, e.g. {:?}",
                light.len(),
                &light[..light.len().min(5)]
            );
        }
    }
}
