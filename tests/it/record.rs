//! The recording library: the follow camera and the captions (CPU only), the spec's checks,
//! and `record` itself on the real adapter (from a thread, with progress and cancel).

use glam::{Vec3, Vec4Swizzles};
use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use peri::record::animation::{RecordError, RecordSpec, record};
use peri::record::encode::OutputKind;
use peri::record::overlay;
use peri::render::GpuContext;
use peri::scene::anim::Crawl;
use peri::scene::camera::{Camera, CameraChoice, CameraPreset};
use peri::scene::{SceneData, SceneState, build};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("peri-record-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

fn spec(out: PathBuf) -> RecordSpec {
    RecordSpec {
        params: Params::defaults(),
        gait: Gait::Left,
        cycles: 1,
        fps: 10,
        width: 80,
        height: 50,
        camera: CameraChoice::Iso,
        slowdown: 1.0,
        overlay: false,
        out,
        route: None,
    }
}

/// The fraction of the image height and width the robot's triangles cover, seen by `cam`.
fn coverage(data: &SceneData, cam: &Camera) -> (f32, f32) {
    let vp = cam.view_proj();
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for v in data.opaque.iter().chain(&data.translucent) {
        let c = vp * Vec3::from_array(v.position).extend(1.0);
        let ndc = c.xyz() / c.w;
        lo = lo.min(ndc);
        hi = hi.max(ndc);
    }
    ((hi.y - lo.y) / 2.0, (hi.x - lo.x) / 2.0)
}

/// Per frame of a crawl: the robot's share of the image height, and whether it is wholly in
/// the image, with a fixed camera or the follow camera.
fn shares(gait: Gait, cycles: usize, choice: CameraChoice, aspect: f32) -> Vec<(f32, bool)> {
    let r = Robot::new(&Params::defaults());
    let crawl = Crawl::new(&r, gait, cycles, 0.04).unwrap();
    let follow = crawl.follow(aspect);
    let fixed = choice
        .preset()
        .map(|p| Camera::framing(p, &crawl.view_bounds(), aspect));
    let mut data = SceneData::default();
    crawl
        .frames()
        .enumerate()
        .map(|(i, f)| {
            build(
                &SceneState {
                    robot: f.robot,
                    ghost: None,
                    trace_mm: Vec::new(),
                },
                &mut data,
            );
            let cam = fixed.unwrap_or_else(|| follow.camera(i));
            let vp = cam.view_proj();
            let inside = data.opaque.iter().chain(&data.translucent).all(|v| {
                let c = vp * Vec3::from_array(v.position).extend(1.0);
                let n = c.xyz() / c.w;
                c.w > 0.0 && n.x.abs() <= 1.0 && n.y.abs() <= 1.0
            });
            (coverage(&data, &cam).0, inside)
        })
        .collect()
}

#[test]
fn the_follow_camera_keeps_the_robot_large_and_in_the_frame() {
    let aspect = 1920.0 / 1080.0;
    for gait in Gait::ALL {
        let follow = shares(gait, 10, CameraChoice::Follow, aspect);
        let fixed = shares(gait, 10, CameraChoice::Iso, aspect);
        assert_eq!(follow.len(), fixed.len());
        let min_follow = follow.iter().map(|s| s.0).fold(1.0, f32::min);
        let min_fixed = fixed.iter().map(|s| s.0).fold(1.0, f32::min);
        let max_fixed = fixed.iter().map(|s| s.0).fold(0.0, f32::max);
        eprintln!(
            "{gait:?}: follow ≥ {min_follow:.3}, fixed iso {min_fixed:.3}..={max_fixed:.3} of \
             the height"
        );
        assert!(
            follow.iter().all(|s| s.0 > 0.35 && s.1),
            "{gait:?}: the robot fills > 35 % of the height and is wholly inside, every frame \
             (least {min_follow})"
        );
        assert!(
            fixed.iter().all(|s| s.1),
            "the fixed camera shows the robot too"
        );
        assert!(
            min_fixed < 0.4,
            "{gait:?}: over 10 cycles the fixed iso camera shows the robot small ({min_fixed})"
        );
        assert!(
            min_follow > 1.2 * max_fixed,
            "{gait:?}: larger in every frame"
        );
    }
}

#[test]
fn the_follow_camera_moves_smoothly_at_one_distance() {
    let r = Robot::new(&Params::defaults());
    let crawl = Crawl::new(&r, Gait::Forward, 10, 0.02).unwrap();
    let follow = crawl.follow(16.0 / 9.0);
    assert_eq!(follow.len(), crawl.len());
    let cams: Vec<Camera> = (0..crawl.len()).map(|i| follow.camera(i)).collect();
    let iso = Camera::framing(CameraPreset::Iso, &crawl.view_bounds(), 16.0 / 9.0);
    assert!(cams.iter().all(|c| c.distance == follow.distance()));
    // The forward gait does not turn: the iso angles throughout.
    assert!(
        cams.iter()
            .all(|c| (c.yaw - iso.yaw).abs() < 1e-5 && c.pitch == iso.pitch)
    );
    assert!(
        follow.distance() < 0.8 * iso.distance,
        "closer than the fixed view: {} vs {}",
        follow.distance(),
        iso.distance
    );
    // The target advances with the robot, without jumps: no step between frames much larger
    // than the typical one.
    let steps: Vec<f32> = cams
        .windows(2)
        .map(|w| (w[1].target - w[0].target).length())
        .collect();
    let mean = steps.iter().sum::<f32>() / steps.len() as f32;
    let max = steps.iter().copied().fold(0.0, f32::max);
    assert!(max < 4.0 * mean, "max step {max} mm, mean {mean} mm");
    let (first, last) = (cams[0].target, cams[cams.len() - 1].target);
    assert!(
        last.y - first.y > 20.0,
        "follows the crawl forward: {first} → {last}"
    );
    // Past the end: the last camera.
    assert_eq!(follow.camera(usize::MAX), cams[cams.len() - 1]);
}

#[test]
fn frames_carry_time_angles_cycle_and_step() {
    let r = Robot::new(&Params::defaults());
    let dt = 0.01;
    let crawl = Crawl::new(&r, Gait::Left, 2, dt).unwrap();
    let t_exp = crawl.expansion_s();
    let per = crawl.frames_per_cycle();
    let frames: Vec<_> = crawl.frames().collect();
    assert_eq!(frames[0].t_s, 0.0);
    assert_eq!((frames[0].cycle, frames[0].step), (1, 0));
    // Time increases, within a cycle strictly (a cycle's last frame, at rest, and the next
    // one's first show the same instant).
    assert!(frames.windows(2).all(|w| w[1].t_s >= w[0].t_s));
    assert!(frames[..per].windows(2).all(|w| w[1].t_s > w[0].t_s));
    let last = frames.last().unwrap();
    assert!(
        (last.t_s - 4.0 * t_exp).abs() < 1e-9,
        "two cycles of 2 × {t_exp} s"
    );
    assert_eq!((frames[per].cycle, last.cycle), (2, 2));
    // The turning point of each cycle: both servos at step 4 (left gait: 100°, 200°).
    let turn = &frames[per / 2];
    assert!(turn.robot.expanding);
    assert_eq!(turn.step, 4);
    assert!((turn.phi_deg[0] - 100.0).abs() < 1e-6 && (turn.phi_deg[1] - 200.0).abs() < 1e-6);
    // Steps rise through 0..=4 while expanding and fall back while contracting.
    let steps: Vec<usize> = frames[..per].iter().map(|f| f.step).collect();
    for k in 0..=4 {
        assert!(steps.contains(&k), "step {k} shown: {steps:?}");
    }
    assert!(steps[..=per / 2].windows(2).all(|w| w[1] >= w[0]));
    assert!(steps[per / 2..].windows(2).all(|w| w[1] <= w[0]));
    let c = turn.caption();
    assert!(
        c.starts_with(&format!(
            "t = {:.3} s  φL = 100.0°  φR = 200.0°  cycle 1  step 4",
            turn.t_s
        )),
        "{c}"
    );
    assert!(
        overlay::can_show(&c),
        "every character of the caption has a glyph"
    );
}

/// A frame with something on every pixel: a gradient.
fn gradient(w: u32, h: u32) -> Vec<u8> {
    let mut v = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            v.extend_from_slice(&[(x * 255 / w) as u8, (y * 255 / h) as u8, 200, 255]);
        }
    }
    v
}

/// Checks a captioned frame against the plain one: changes only inside the box, the box
/// darkened, and text-coloured (near-white) pixels in it.
fn check_caption(plain: &[u8], shown: &[u8], w: u32, rect: overlay::PixelRect, legible: bool) {
    assert!(!rect.is_empty());
    assert!(rect.x + rect.width <= w);
    let (mut inside, mut text) = (0, 0);
    for (i, (a, b)) in plain.chunks_exact(4).zip(shown.chunks_exact(4)).enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        if rect.contains(x, y) {
            inside += 1;
            assert_eq!(a[3], b[3], "alpha kept");
            if b[..3].iter().all(|&c| c >= 200) {
                text += 1;
            }
        } else {
            assert_eq!(a, b, "pixel ({x}, {y}) outside the box {rect:?} unchanged");
        }
    }
    let share = text as f64 / inside as f64;
    assert!(
        !legible || (share > 0.01 && share < 0.5),
        "text pixels: {text} of {inside} in the box"
    );
}

#[test]
fn a_caption_changes_only_its_box_and_draws_text() {
    let text = "t = 0.412 s  φL = 50.0°  φR = 100.0°  cycle 1  step 2  expanding";
    for (w, h) in [(1920, 1080), (640, 400), (400, 300), (160, 100), (7, 5)] {
        let plain = gradient(w, h);
        let mut shown = plain.clone();
        let rect = overlay::caption(&mut shown, w, h, text);
        assert_eq!(rect, overlay::caption_rect(text, w, h));
        assert!(rect.x + rect.width <= w && rect.y + rect.height <= h);
        if w < 320 {
            // Too small to read, but nothing outside the box is touched.
            check_caption(&plain, &shown, w, rect, false);
            continue;
        }
        check_caption(&plain, &shown, w, rect, true);
        // Top-left, a small part of the frame (two lines where one would not fit).
        assert!(rect.x < w / 20 && rect.y < h / 10, "{rect:?}");
        assert!(rect.height < h / 6 && rect.width < w, "{rect:?}");
        // Darkened under the text: a pixel of the box's corner.
        let i = ((rect.y + 1) * w + rect.x + 1) as usize * 4;
        assert!(shown[i + 2] < plain[i + 2], "the box is dark");
        // The same frame twice: the same pixels (a pure function).
        let mut again = plain.clone();
        overlay::caption(&mut again, w, h, text);
        assert_eq!(again, shown);
    }
    // Wrong buffer sizes and empty texts are left alone.
    let mut small = vec![7u8; 10];
    assert!(overlay::caption(&mut small, 100, 100, text).is_empty());
    assert_eq!(small, vec![7u8; 10]);
    let mut g = gradient(64, 64);
    assert!(overlay::caption(&mut g, 64, 64, "").is_empty());
    assert_eq!(g, gradient(64, 64));
}

#[test]
fn the_spec_is_checked_before_any_work() {
    let d = tmpdir("check");
    let base = spec(d.join("x.gif"));
    let plan = base.check().unwrap();
    assert_eq!((plan.kind, plan.frames), (OutputKind::Gif, 9));
    assert!((plan.dt_s - 0.1).abs() < 1e-12);
    // Each refusal: the field it is about, the message as the library words it (with field
    // names) and as `peri record` does (with its flags).
    for (change, field, needle, flags) in [
        (
            (|s: &mut RecordSpec| s.width = 0) as fn(&mut RecordSpec),
            "size",
            "size = 0x50",
            "--size = 0x50",
        ),
        (
            |s| s.height = 9000,
            "size",
            "each side must be 1..=8192",
            "each side must be 1..=8192",
        ),
        (
            |s| s.fps = 0,
            "fps",
            "fps = 0: allowed 1..=120",
            "--fps = 0: allowed 1..=120",
        ),
        (
            |s| s.fps = 30,
            "fps",
            "fps = 30: a GIF stores frame delays in whole hundredths of a second, so for .gif fps \
             must be one of",
            "--fps = 30: a GIF stores frame delays in whole hundredths of a second, so for .gif \
             --fps must be one of",
        ),
        (
            |s| s.cycles = 0,
            "cycles",
            "cycles = 0: allowed 1..=1000",
            "--cycles = 0: allowed 1..=1000",
        ),
        (
            |s| s.cycles = 1001,
            "cycles",
            "cycles = 1001: allowed 1..=1000",
            "--cycles = 1001: allowed 1..=1000",
        ),
        (
            |s| s.slowdown = f64::NAN,
            "slowdown",
            "slowdown = NaN: expected a finite number",
            "--slowdown = NaN: expected a finite number",
        ),
        (
            |s| s.slowdown = -1.0,
            "slowdown",
            "slowdown = -1: allowed (0, 1000]",
            "--slowdown = -1: allowed (0, 1000]",
        ),
        (
            |s| s.out = "x.avi".into(),
            "out",
            "out = x.avi: expected FILE.gif, FILE.mp4 or a directory",
            "--out = x.avi: expected FILE.gif, FILE.mp4 or a directory",
        ),
        (
            |s| s.out = "/nonexistent-dir/x.gif".into(),
            "out",
            "out = /nonexistent-dir/x.gif: cannot write there: the directory /nonexistent-dir \
             does not exist",
            "--out = /nonexistent-dir/x.gif: cannot write there: the directory \
             /nonexistent-dir does not exist",
        ),
        (
            |s| {
                s.cycles = 1000;
                s.fps = 120;
                s.slowdown = 1000.0;
                s.out = std::env::temp_dir().join("x.mp4");
            },
            "cycles",
            "cycles = 1000, fps = 120 and slowdown = 1000 make ",
            "frames, more than the 20000 one recording may have: lower --cycles, --fps or \
             --slowdown",
        ),
        (|s| s.params.feet.mu = -1.0, "params", "mu", "mu"),
    ] {
        let mut s = base.clone();
        change(&mut s);
        let e = s.check().unwrap_err();
        assert!(
            matches!(&e, RecordError::Input(m) if m.field() == Some(field)),
            "{needle}: {e:?}"
        );
        assert_eq!(e.field(), Some(field));
        let text = e.to_string();
        assert!(text.contains(needle), "{needle}: {text}");
        assert!(
            !text.contains("--"),
            "no flags in the library's words: {text}"
        );
        let cli = peri::cli::CliError::from(e.clone());
        assert_eq!(cli.exit_code(), 2);
        assert!(cli.to_string().contains(flags), "{flags}: {cli}");
        // `record` refuses it the same way, before any output exists.
        let cancel = AtomicBool::new(false);
        assert_eq!(record(&s, None, &|_, _| {}, &cancel).unwrap_err(), e);
    }
    assert!(entries(&d).is_empty());
}

#[test]
fn the_recording_limits_are_the_ones_the_spec_is_checked_against() {
    use peri::record::limits::{FPS, MAX_SLOWDOWN, SIDE_PX};
    let d = tmpdir("limits");
    // A PNG sequence takes every frame rate; one frame per cycle keeps the count small.
    let base = RecordSpec {
        slowdown: 0.001,
        ..spec(d.join("frames/"))
    };
    let accepted = |change: &dyn Fn(&mut RecordSpec)| {
        let mut s = base.clone();
        change(&mut s);
        s.check().map(|_| ()).map_err(|e| e.to_string())
    };
    for side in [*SIDE_PX.start(), *SIDE_PX.end()] {
        assert_eq!(accepted(&|s| (s.width, s.height) = (side, side)), Ok(()));
    }
    for fps in [*FPS.start(), *FPS.end()] {
        assert_eq!(accepted(&|s| s.fps = fps), Ok(()));
    }
    for slowdown in [f64::MIN_POSITIVE, MAX_SLOWDOWN] {
        assert_eq!(
            accepted(&|s| {
                s.slowdown = slowdown;
                s.fps = 1;
            }),
            Ok(())
        );
    }
    let refused = |change: &dyn Fn(&mut RecordSpec)| accepted(change).unwrap_err();
    assert_eq!(
        refused(&|s| s.width = SIDE_PX.end() + 1),
        "size = 8193x50: each side must be 1..=8192 pixels"
    );
    assert_eq!(
        refused(&|s| s.height = SIDE_PX.start() - 1),
        "size = 80x0: each side must be 1..=8192 pixels"
    );
    assert_eq!(
        refused(&|s| s.fps = FPS.end() + 1),
        "fps = 121: allowed 1..=120"
    );
    assert_eq!(
        refused(&|s| s.slowdown = 0.0),
        "slowdown = 0: allowed (0, 1000]"
    );
    assert_eq!(
        refused(&|s| s.slowdown = MAX_SLOWDOWN * 1.5),
        "slowdown = 1500: allowed (0, 1000]"
    );
    assert!(entries(&d).is_empty());
}

#[test]
fn record_runs_on_a_thread_with_progress_and_can_be_cancelled() {
    let d = tmpdir("thread");
    // A whole recording from a background thread, reporting its progress.
    let mut s = spec(d.join("follow.gif"));
    s.camera = CameraChoice::Follow;
    s.overlay = true;
    let calls = Arc::new(AtomicUsize::new(0));
    let seen = calls.clone();
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let handle = std::thread::spawn(move || {
        let last = AtomicUsize::new(0);
        record(
            &s,
            None,
            &|done, total| {
                assert_eq!(total, 9);
                assert!(done >= last.swap(done, Ordering::Relaxed) && done <= total);
                seen.fetch_add(1, Ordering::Relaxed);
            },
            &flag,
        )
    });
    let summary = handle.join().unwrap().unwrap();
    assert_eq!((summary.frames, summary.width, summary.height), (9, 80, 50));
    assert_eq!(summary.kind, OutputKind::Gif);
    assert!(!summary.adapter.is_empty());
    assert!(
        calls.load(Ordering::Relaxed) >= 2,
        "(0, 9) and after the batch"
    );
    assert_eq!(entries(&d), ["follow.gif"]);

    // Cancelled part-way, from the progress callback: no file, no temporary (and ffmpeg
    // stopped).
    let outs: &[&str] = if peri::record::encode::ffmpeg_available() {
        &["long.gif", "long/", "long.mp4"]
    } else {
        &["long.gif", "long/"]
    };
    for &out in outs {
        let mut s = spec(d.join(out));
        s.cycles = 20;
        s.slowdown = 4.0;
        s.fps = 25;
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        let started = Arc::new(AtomicUsize::new(0));
        let st = started.clone();
        let handle = std::thread::spawn(move || {
            record(
                &s,
                None,
                &|done, _| {
                    st.store(done, Ordering::Relaxed);
                    if done >= 32 {
                        flag.store(true, Ordering::Relaxed);
                    }
                },
                &cancel,
            )
        });
        let r = handle.join().unwrap();
        assert_eq!(r.unwrap_err(), RecordError::Cancelled, "{out}");
        assert!(started.load(Ordering::Relaxed) >= 32, "it had started");
        assert_eq!(entries(&d), ["follow.gif"], "{out}: nothing left");
    }
    crate::common::assert_no_live_temporaries_in(&d);
    let _ = cancel;
}

#[test]
fn what_a_background_recording_needs_can_be_sent_to_a_thread() {
    fn send<T: Send + 'static>() {}
    send::<RecordSpec>();
    send::<peri::render::GpuContext>();
    send::<Result<peri::record::animation::RecordSummary, RecordError>>();
    send::<peri::scene::camera::Follow>();
}

#[test]
fn recordings_write_the_scale_bars_length_beside_it() {
    let d = tmpdir("label");
    let mut s = spec(d.join("seq/"));
    (s.width, s.height) = (640, 400);
    let cancel = AtomicBool::new(false);
    record(&s, None, &|_, _| {}, &cancel).unwrap();
    // Each frame is the scene drawn with the recording's camera, with the label written in.
    let r = Robot::new(&s.params);
    let crawl = Crawl::new(&r, s.gait, s.cycles, 1.0 / s.fps as f64).unwrap();
    let cam = Camera::framing(CameraPreset::Iso, &crawl.view_bounds(), 640.0 / 400.0);
    let mut gpu = peri::render::Headless::new(640, 400).unwrap();
    let mut state = SceneState {
        robot: crawl.frame(0).unwrap().robot,
        ghost: None,
        trace_mm: Vec::new(),
    };
    let mut data = SceneData::default();
    for (i, f) in crawl.frames().enumerate() {
        state.robot = f.robot;
        state.trace_mm.push(f.front_mm);
        build(&state, &mut data);
        let mut expect = gpu.render(&data, &cam).unwrap();
        let plain = expect.clone();
        let rect = overlay::scale_label(&mut expect, 640, 400, &data, &cam);
        assert!(!rect.is_empty() && expect != plain, "frame {i}: a label");
        let path = d.join(format!("seq/frame_{i:05}.png"));
        let got = image::open(&path).unwrap().to_rgba8().into_raw();
        assert!(got == expect, "frame {i}");
    }
}

#[test]
fn failed_saves_name_the_target_not_a_temporary() {
    use peri::io::atomic::{TempDir, TempFile, write_file};
    let d = tmpdir("save");
    std::fs::write(d.join("afile"), b"keep").unwrap();
    let checks = |what: &str, e: std::io::Error, target: &Path| {
        let text = e.to_string();
        assert!(
            text.starts_with(&format!("cannot write {}: ", target.display())),
            "{what}: {text}"
        );
        assert!(
            !text.contains("partial"),
            "{what}: names a temporary: {text}"
        );
    };
    // In a missing directory, and under a file (not a directory).
    for target in [d.join("missing/x.png"), d.join("afile/x.png")] {
        let e = write_file(&target, |_| Ok(())).unwrap_err();
        checks("write_file", e, &target);
        let e = peri::record::png::save(&target, 1, 1, &[0; 4]).unwrap_err();
        checks("png::save", e, &target);
        checks(
            "TempFile",
            TempFile::beside(&target).err().unwrap(),
            &target,
        );
        checks("TempDir", TempDir::beside(&target).err().unwrap(), &target);
    }
    // The rename onto a target that cannot be there.
    let target = d.join("missing/y.png");
    let tmp = TempFile::beside(&d.join("y.png")).unwrap();
    checks("persist", tmp.persist(&target).unwrap_err(), &target);
    let tmp = TempDir::beside(&d.join("seq")).unwrap();
    checks(
        "TempDir::persist",
        tmp.persist(&target).unwrap_err(),
        &target,
    );
    // A failure while writing names the target too, and leaves nothing.
    let target = d.join("z.png");
    let e = write_file(&target, |_| Err(std::io::Error::other("disk full"))).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("cannot write {}: disk full", target.display())
    );
    assert_eq!(entries(&d), ["afile"]);
}

/// All frames of a GIF, RGBA, with their delays (1/100 s).
fn gif_frames(bytes: &[u8]) -> (u32, u32, Vec<(u16, Vec<u8>)>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = options.read_info(bytes).unwrap();
    let (w, h) = (dec.width() as u32, dec.height() as u32);
    let mut frames = Vec::new();
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!((f.width as u32, f.height as u32), (w, h), "whole frames");
        frames.push((f.delay, f.buffer.to_vec()));
    }
    (w, h, frames)
}

/// The browser's recording, made a step at a time in memory: the same frames as `record`
/// makes for the same spec (every frame, its delay, the picture within the two palettes'
/// difference), spread over many steps (each frame waits for its read-back).
#[test]
fn a_stepped_gif_has_the_frames_record_makes() {
    use peri::record::stepped::SteppedGif;
    use std::time::Duration;
    let d = tmpdir("stepped");
    // A route too (a plan, a drive): its cycles of two kinds on the uniform clock, its
    // obstacle and goal on the floor.
    let route = peri::record::animation::Route {
        schedule: peri::model::plan::Schedule::Staged,
        cycles: vec![[200.0, 200.0], [100.0, 200.0], [200.0, 200.0]],
        obstacles: vec![peri::model::plan::Obstacle::Circle {
            x_mm: 40.0,
            y_mm: 60.0,
            radius_mm: 10.0,
        }],
        goal: Some(([0.0, 120.0], 20.0, 10.0)),
    };
    for (camera, route) in [
        (CameraChoice::Iso, None),
        (CameraChoice::Follow, None),
        (CameraChoice::Top, Some(route)),
    ] {
        let mut s = spec(d.join("whole.gif"));
        (s.width, s.height, s.camera, s.overlay) = (160, 100, camera, true);
        s.route = route;
        let whole = record(&s, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
        let n = whole.frames;
        if s.route.is_none() {
            assert_eq!(n, 9);
        }
        let (w0, h0, reference) = gif_frames(&std::fs::read(&whole.out).unwrap());
        std::fs::remove_file(&whole.out).unwrap();

        let view =
            peri::render::Headless::with_context(GpuContext::headless().unwrap(), 64, 64).unwrap();
        let mut stepped = SteppedGif::new(s.clone(), |w, h| view.sibling(w, h)).unwrap();
        assert_eq!(stepped.progress(), (0, n));
        let mut steps = 0;
        let (bytes, summary) = loop {
            steps += 1;
            assert!(steps < 20_000, "it never finished");
            if let Some(done) = stepped.step(Duration::from_millis(2)).unwrap() {
                break done;
            }
            // A page's next frame comes a few ms later.
            std::thread::sleep(Duration::from_millis(1));
        };
        assert!(steps > n, "{camera:?}: {steps} steps for {n} frames");
        assert_eq!(stepped.progress(), (n, n));
        assert_eq!(
            (summary.frames, summary.width, summary.height),
            (n, 160, 100)
        );
        assert_eq!(summary.kind, OutputKind::Gif);
        let (w, h, frames) = gif_frames(&bytes);
        assert_eq!((w, h), (w0, h0));
        assert_eq!(frames.len(), reference.len(), "{camera:?}");
        for (k, ((delay, px), (delay0, px0))) in frames.iter().zip(&reference).enumerate() {
            assert_eq!((*delay, *delay0), (10, 10), "1/10 s a frame");
            // Two quantisations of one picture: nearly every pixel within a few levels.
            let far = px
                .chunks_exact(4)
                .zip(px0.chunks_exact(4))
                .filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 40))
                .count();
            assert!(
                far * 100 < px.len() / 4,
                "{camera:?} frame {k}: {far} of {} pixels differ",
                px.len() / 4
            );
        }
    }
    // Only a GIF download: MP4 and PNG sequences are the desktop's.
    for out in ["crawl.mp4", "frames/"] {
        let e = SteppedGif::new(spec(PathBuf::from(out)), |_, _| {
            panic!("no target is made for a refused spec")
        })
        .err()
        .unwrap();
        assert_eq!(e.field(), Some("out"), "{out}");
        assert!(e.to_string().contains("GIF download"), "{e}");
    }
}
