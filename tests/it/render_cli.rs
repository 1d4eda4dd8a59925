//! `peri render` and `peri record` end to end through the real binary, on the real adapter.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn peri() -> Command {
    let mut c = Command::cargo_bin("peri").unwrap();
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("peri-render-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8(a.get_output().stderr.clone()).unwrap()
}

fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect()
}

#[test]
fn render_writes_a_png_of_the_requested_size() {
    let d = tmpdir("png");
    let out = d.join("left.png");
    let a = peri()
        .args([
            "render", "--preset", "left", "--step", "3", "--camera", "top", "--size", "320x200",
            "--ghost", "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    assert!(stderr_of(&a).contains("adapter: "), "names the adapter");
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (320, 200));
    let pose = d.join("pose.png");
    peri()
        .args([
            "render", "--phi-l", "60", "--phi-r", "120", "--size", "64x48", "--out",
        ])
        .arg(&pose)
        .assert()
        .success();
    assert_eq!(image::open(&pose).unwrap().width(), 64);
    assert!(leftovers(&d).is_empty());
}

#[test]
fn render_links_draws_the_link_chain_over_the_towers() {
    let d = tmpdir("links");
    let (plain, links) = (d.join("plain.png"), d.join("links.png"));
    for (out, extra) in [(&plain, None), (&links, Some("--links"))] {
        peri()
            .args([
                "render", "--preset", "left", "--step", "4", "--camera", "top", "--size",
                "640x400", "--out",
            ])
            .arg(out)
            .args(extra)
            .assert()
            .success();
    }
    // The rods are yellow, a colour nothing else in the scene has.
    let yellow = |path: &Path| {
        image::open(path)
            .unwrap()
            .to_rgba8()
            .pixels()
            .filter(|p| p[0] > 180 && p[1] > 140 && p[2] < 40)
            .count()
    };
    assert!(
        yellow(&plain) < 10,
        "{} yellow pixels without --links",
        yellow(&plain)
    );
    assert!(
        yellow(&links) > 200,
        "{} yellow pixels with --links",
        yellow(&links)
    );
    assert!(leftovers(&d).is_empty());
}

#[test]
fn render_rejects_bad_input_with_exit_2_and_writes_nothing() {
    let d = tmpdir("bad");
    let out = d.join("x.png");
    for (size, needle) in [
        ("0x10", "1..=8192"),
        ("99999x10", "1..=8192"),
        ("abc", "WIDTHxHEIGHT"),
        ("10x", "height"),
    ] {
        let a = peri()
            .args(["render", "--size", size, "--out"])
            .arg(&out)
            .assert()
            .code(2);
        assert!(stderr_of(&a).contains(needle), "{size}: {}", stderr_of(&a));
    }
    let a = peri()
        .args(["render", "--out", "/nonexistent-dir/x.png"])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("cannot write"), "{}", stderr_of(&a));
    let a = peri()
        .args(["render", "--out"])
        .arg(d.join("x.jpg"))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains(".png"));
    let a = peri()
        .args(["render", "--preset", "left", "--step", "9", "--out"])
        .arg(&out)
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("--step"));
    assert!(!out.exists() && leftovers(&d).is_empty());
}

#[test]
fn no_adapter_is_a_clear_error() {
    let d = tmpdir("noadapter");
    // No Metal driver exists on this platform, so this backend has no adapter.
    let a = peri()
        .env("WGPU_BACKEND", "metal")
        .args(["render", "--size", "64x64", "--out"])
        .arg(d.join("x.png"))
        .assert()
        .code(2);
    let err = stderr_of(&a);
    assert!(
        err.contains("no graphics adapter") && err.contains("mesa-vulkan-drivers"),
        "{err}"
    );
}

#[test]
fn record_writes_gif_and_png_sequence() {
    let d = tmpdir("record");
    let gif = d.join("fwd.gif");
    peri()
        .args([
            "record",
            "--preset",
            "forward",
            "--fps",
            "10",
            "--size",
            "160x100",
            "--slowdown",
            "1",
            "--out",
        ])
        .arg(&gif)
        .assert()
        .success();
    let mut decoder = gif::DecodeOptions::new();
    decoder.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = decoder
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    assert_eq!((dec.width(), dec.height()), (160, 100));
    let mut frames = 0;
    while dec.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    // One cycle at 10 frames/s: the expansion sampled at 0, 0.1, 0.2, 0.3 s and at its end
    // (0.326 s), then the contraction, the same frames reversed without repeating the end.
    assert_eq!(frames, 9);
    let seq = d.join("frames");
    peri()
        .args([
            "record", "--preset", "left", "--fps", "10", "--size", "80x50", "--out",
        ])
        .arg(format!("{}/", seq.display()))
        .assert()
        .success();
    let n = std::fs::read_dir(&seq).unwrap().count();
    assert_eq!(n, frames);
    assert!(seq.join("frame_00000.png").exists());
    assert!(leftovers(&d).is_empty());
    // A non-empty directory is not overwritten.
    let a = peri()
        .args([
            "record", "--preset", "left", "--fps", "10", "--size", "80x50", "--out",
        ])
        .arg(format!("{}/", seq.display()))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("not empty"));
    assert_eq!(std::fs::read_dir(&seq).unwrap().count(), n);
}

#[test]
fn record_rejects_bad_input() {
    let d = tmpdir("record-bad");
    let gif = d.join("x.gif");
    for (args, needle) in [
        (&["--fps", "0"][..], "--fps"),
        (&["--cycles", "0"][..], "--cycles"),
        (&["--slowdown", "0"][..], "--slowdown"),
        (&["--slowdown", "nan"][..], "--slowdown"),
        (&["--size", "1x0"][..], "--size"),
    ] {
        let a = peri()
            .args(["record", "--preset", "left"])
            .args(args)
            .arg("--out")
            .arg(&gif)
            .assert()
            .code(2);
        assert!(
            stderr_of(&a).contains(needle),
            "{args:?}: {}",
            stderr_of(&a)
        );
    }
    let a = peri()
        .args(["record", "--preset", "left", "--out"])
        .arg(d.join("x.avi"))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains(".gif"));
    let a = peri()
        .args([
            "record",
            "--preset",
            "left",
            "--out",
            "/nonexistent-dir/x.gif",
        ])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("cannot write"));
    // Without ffmpeg on PATH, MP4 is refused up front.
    let a = peri()
        .env("PATH", "/nonexistent")
        .args(["record", "--preset", "left", "--out"])
        .arg(d.join("x.mp4"))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("ffmpeg"));
    assert!(!gif.exists() && leftovers(&d).is_empty());
}

#[test]
fn record_writes_mp4_when_ffmpeg_is_there() {
    // Without ffmpeg MP4 is refused up front; in CI ffmpeg must be there.
    let ffmpeg = crate::common::require("an MP4 test", &["ffmpeg"], "apt-get install ffmpeg");
    let d = tmpdir("mp4");
    let out = d.join("left.mp4");
    let a = peri()
        .args([
            "record", "--preset", "left", "--fps", "10", "--size", "161x99", "--out",
        ])
        .arg(&out)
        .assert();
    if !ffmpeg {
        a.code(2);
        return;
    }
    a.success();
    let bytes = std::fs::read(&out).unwrap();
    assert!(bytes.len() > 1000 && &bytes[4..8] == b"ftyp", "an MP4 file");
    assert!(leftovers(&d).is_empty());
}

#[test]
fn an_interrupted_recording_leaves_no_file_at_the_target() {
    let d = tmpdir("interrupt");
    let out = d.join("long.gif");
    let bin = assert_cmd::cargo::cargo_bin("peri");
    let mut child = std::process::Command::new(bin)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args([
            "record",
            "--preset",
            "left",
            "--cycles",
            "20",
            "--slowdown",
            "4",
            "--size",
            "320x200",
            "--out",
        ])
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the recording is under way (its temporary file exists), then kill it.
    let t0 = std::time::Instant::now();
    while leftovers(&d).is_empty() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!leftovers(&d).is_empty(), "the recording had started");
    assert!(!out.exists(), "no partial file at the target path");
}

fn record_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "record", "--preset", "left", "--fps", "10", "--size", "80x50",
    ];
    v.extend_from_slice(extra);
    v
}

#[test]
fn temporaries_are_not_predictable_and_links_are_not_followed() {
    // A link planted where the old scheme put the temporary (`.NAME.partial-PID`) and a link
    // at the target itself: writing the target replaces neither victim's contents.
    let d = tmpdir("links");
    let victim = d.join("victim");
    std::fs::write(&victim, b"precious").unwrap();
    let out = d.join("a.png");
    let planted = d.join(format!(".a.png.partial-{}", std::process::id()));
    std::os::unix::fs::symlink(&victim, &planted).unwrap();
    peri::io::atomic::check_target(&out, peri::io::atomic::Target::File).unwrap();
    peri::record::png::save(&out, 2, 1, &[255; 8]).unwrap();
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    assert!(std::fs::symlink_metadata(&out).unwrap().is_file());
    let linked = d.join("b.png");
    std::os::unix::fs::symlink(&victim, &linked).unwrap();
    peri::record::png::save(&linked, 2, 1, &[255; 8]).unwrap();
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    assert!(std::fs::symlink_metadata(&linked).unwrap().is_file());
    std::fs::remove_file(&planted).unwrap();
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    crate::common::assert_no_live_temporaries_in(&d);
}

#[test]
fn concurrent_recordings_to_one_target_do_not_share_a_temporary() {
    let d = tmpdir("concurrent");
    let bin = assert_cmd::cargo::cargo_bin("peri");
    let ffmpeg = peri::record::encode::ffmpeg_available();
    let names: &[&str] = if ffmpeg {
        &["same.gif", "same.mp4"]
    } else {
        &["same.gif"]
    };
    for name in names {
        let out = d.join(name);
        let runs: Vec<_> = (0..2)
            .map(|_| {
                std::process::Command::new(&bin)
                    .env("XDG_RUNTIME_DIR", std::env::temp_dir())
                    .args(record_args(&["--out"]))
                    .arg(&out)
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for r in runs {
            let o = r.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let bytes = std::fs::read(&out).unwrap();
        if name.ends_with(".gif") {
            let mut frames = 0;
            let mut dec = gif::DecodeOptions::new().read_info(&bytes[..]).unwrap();
            while dec.read_next_frame().unwrap().is_some() {
                frames += 1;
            }
            assert_eq!(frames, 9);
        } else {
            assert!(&bytes[4..8] == b"ftyp" && bytes.len() > 1000);
        }
    }
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
}

/// Starts a long recording, waits for its temporary, sends `signal` and returns the status.
fn interrupt(d: &Path, out: &str, signal: i32) -> std::process::ExitStatus {
    use std::os::unix::process::CommandExt;
    let bin = assert_cmd::cargo::cargo_bin("peri");
    let mut command = std::process::Command::new(bin);
    // SAFETY: between fork and exec only async-signal-safe calls: the signal's default action
    // back, whatever this test run inherited (a shell's background job ignores SIGINT, and
    // `peri` keeps a signal ignored at its start ignored).
    unsafe {
        command.pre_exec(move || {
            libc::signal(signal, libc::SIG_DFL);
            Ok(())
        });
    }
    let mut child = command
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args([
            "record",
            "--preset",
            "left",
            "--cycles",
            "20",
            "--slowdown",
            "4",
            "--size",
            "320x200",
            "--out",
        ])
        .arg(d.join(out))
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while leftovers(d).is_empty() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(!leftovers(d).is_empty(), "the recording had started");
    // Well into the recording: PNG files in a temporary directory, GIF frames written.
    std::thread::sleep(std::time::Duration::from_millis(800));
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: sends a signal to our own child.
    assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
    child.wait().unwrap()
}

#[test]
fn sigint_and_sigterm_remove_the_temporaries() {
    for (out, signal, code) in [
        ("int.gif", libc::SIGINT, 130),
        ("term.gif", libc::SIGTERM, 143),
        ("frames/", libc::SIGTERM, 143),
        ("intframes/", libc::SIGINT, 130),
    ] {
        let d = tmpdir(&format!("signal-{}", out.trim_end_matches('/')));
        let status = interrupt(&d, out, signal);
        assert_eq!(status.code(), Some(code), "{out}");
        assert!(leftovers(&d).is_empty(), "{out}: {:?}", leftovers(&d));
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "{out}: nothing");
    }
}

#[test]
fn sigterm_stops_ffmpeg_and_removes_its_temporary() {
    if !crate::common::require("an MP4 test", &["ffmpeg"], "apt-get install ffmpeg") {
        return;
    }
    let d = tmpdir("signal-mp4");
    let status = interrupt(&d, "m.mp4", libc::SIGTERM);
    assert_eq!(status.code(), Some(143));
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(
        std::fs::read_dir(&d).unwrap().count(),
        0,
        "{:?}",
        leftovers(&d)
    );
}

#[test]
fn no_output_is_started_without_a_graphics_device() {
    let d = tmpdir("nogpu");
    // A backend wgpu knows whose driver this platform lacks, and one it does not know.
    for (backend, needles) in [
        ("metal", &["no graphics adapter"][..]),
        (
            "bogus",
            &[
                "WGPU_BACKEND = \"bogus\"",
                "unknown backend",
                "vulkan",
                "gl",
            ][..],
        ),
        ("vulkan,nope", &["unknown backend \"nope\""][..]),
    ] {
        for out in ["x.gif", "seq/"] {
            let a = peri()
                .env("WGPU_BACKEND", backend)
                .args(record_args(&["--out"]))
                .arg(d.join(out))
                .assert()
                .code(2);
            let err = stderr_of(&a);
            for n in needles {
                assert!(err.contains(n), "{backend} {out}: {err}");
            }
            assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "{backend} {out}");
        }
    }
    let a = peri()
        .env("WGPU_BACKEND", "bogus")
        .args(["render", "--size", "8x8", "--out"])
        .arg(d.join("x.png"))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("unknown backend \"bogus\""));
    // Known names in any case, with spaces, are accepted.
    peri()
        .env("WGPU_BACKEND", " Vulkan, GL ")
        .args(["render", "--size", "8x8", "--out"])
        .arg(d.join("ok.png"))
        .assert()
        .success();
}

#[test]
fn bad_targets_are_refused_before_any_work() {
    let d = tmpdir("targets");
    std::fs::write(d.join("afile"), b"keep").unwrap();
    std::fs::create_dir(d.join("d.gif")).unwrap();
    std::fs::create_dir(d.join("d.png")).unwrap();
    std::fs::create_dir(d.join("plain")).unwrap();
    let t = |p: &str| format!("{}/{p}", d.display());
    for (args, needle) in [
        (
            record_args(&["--out", &t("afile/")]),
            "afile/: cannot write there: exists and is not a directory".to_string(),
        ),
        (
            record_args(&["--out", &t("d.gif")]),
            format!(
                "d.gif: cannot write there: is a directory (a PNG sequence in it is asked for \
                 with the trailing /: --out {}/)",
                t("d.gif")
            ),
        ),
        (
            record_args(&["--out", &t("plain")]),
            format!(
                "(for a PNG sequence in this directory write {}/)",
                t("plain")
            ),
        ),
        (
            record_args(&["--out", &t("missing/x.gif")]),
            format!("the directory {} does not exist", t("missing")),
        ),
        (
            record_args(&["--out", &t("missing/seq/")]),
            format!("the directory {} does not exist", t("missing")),
        ),
        (
            record_args(&["--out", &t("afile/x.gif")]),
            format!("{} is not a directory", t("afile")),
        ),
        (
            vec!["render", "--size", "8x8", "--out", &t("d.png")],
            "d.png: cannot write there: is a directory".into(),
        ),
        (
            vec!["render", "--size", "8x8", "--out", &t("x.png/")],
            "ends in `/`, expected a file name".into(),
        ),
    ] {
        let t0 = std::time::Instant::now();
        let a = peri().args(&args).assert().code(2);
        let err = stderr_of(&a);
        assert!(err.contains(&needle), "{args:?}: {err}");
        assert!(
            !err.contains("adapter"),
            "refused before opening the device"
        );
        assert!(t0.elapsed().as_secs() < 20);
    }
    assert_eq!(std::fs::read(d.join("afile")).unwrap(), b"keep");
    assert_eq!(std::fs::read_dir(d.join("d.gif")).unwrap().count(), 0);
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 4);
    // An existing empty directory asked for with the trailing / is filled.
    peri()
        .args(record_args(&["--out", &t("plain/")]))
        .assert()
        .success();
    assert_eq!(std::fs::read_dir(d.join("plain")).unwrap().count(), 9);
    assert!(leftovers(&d).is_empty());
}

#[test]
fn too_many_frames_are_refused_at_once() {
    let d = tmpdir("toomany");
    let t0 = std::time::Instant::now();
    let a = peri()
        .args([
            "record",
            "--preset",
            "left",
            "--cycles",
            "1000",
            "--fps",
            "120",
            "--slowdown",
            "1000",
            "--out",
        ])
        .arg(d.join("x.mp4"))
        .assert()
        .code(2);
    let err = stderr_of(&a);
    assert!(
        err.contains("--cycles 1000 --fps 120 --slowdown 1000 make ")
            && err.contains("frames, more than the 20000 one recording may have: lower --cycles, --fps or --slowdown"),
        "{err}"
    );
    assert!(t0.elapsed().as_secs() < 10, "refused before simulating");
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
}

#[test]
fn gif_frame_rates_must_be_whole_hundredths() {
    let d = tmpdir("gif-fps");
    for fps in ["30", "70", "120", "3", "100"] {
        let a = peri()
            .args([
                "record", "--preset", "left", "--size", "8x8", "--fps", fps, "--out",
            ])
            .arg(d.join("x.gif"))
            .assert()
            .code(2);
        assert!(
            stderr_of(&a).contains(&format!(
                "--fps = {fps}: a GIF stores frame delays in whole hundredths of a second, so \
                 for .gif --fps must be one of 1, 2, 4, 5, 10, 20, 25, 50 (MP4 and PNG \
                 sequences allow 1..=120)"
            )),
            "{fps}: {}",
            stderr_of(&a)
        );
    }
    // Each allowed rate is stored exactly.
    let gif = d.join("x.gif");
    peri()
        .args([
            "record", "--preset", "left", "--size", "8x8", "--fps", "20", "--out",
        ])
        .arg(&gif)
        .assert()
        .success();
    let mut dec = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!(f.delay, 5);
    }
    // Other outputs keep 1..=120.
    peri()
        .args([
            "record", "--preset", "left", "--size", "8x8", "--fps", "30", "--out",
        ])
        .arg(format!("{}/seq30/", d.display()))
        .assert()
        .success();
    assert_eq!(std::fs::read_dir(d.join("seq30")).unwrap().count(), 21);
}

#[test]
fn a_successful_render_prints_no_error_without_xdg_runtime_dir() {
    let d = tmpdir("xdg");
    let a = Command::cargo_bin("peri")
        .unwrap()
        .env_remove("XDG_RUNTIME_DIR")
        .args(["render", "--size", "16x16", "--out"])
        .arg(d.join("x.png"))
        .assert()
        .success();
    let err = stderr_of(&a);
    assert!(!err.to_lowercase().contains("error"), "{err}");
    assert!(err.contains("adapter: ") && err.contains("wrote "), "{err}");
}

#[test]
fn frames_are_encoded_in_batches_of_bounded_size() {
    use peri::cli::record::batch_frames;
    assert_eq!(batch_frames(640 * 400 * 4), 16);
    assert_eq!(batch_frames(8192 * 8192 * 4), 1);
    assert_eq!(batch_frames(4096 * 4096 * 4), 4);
    assert_eq!(batch_frames(usize::MAX), 1);
    assert_eq!(batch_frames(0), 16);
}

#[test]
fn camera_names_are_top_iso_side() {
    let a = peri()
        .args(["render", "--camera", "front", "--out", "x.png"])
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("[possible values: top, iso, side]"),
        "{}",
        stderr_of(&a)
    );
}

#[test]
fn a_full_stderr_does_not_stop_a_render() {
    let d = tmpdir("fullerr");
    let out = d.join("x.png");
    let status = std::process::Command::new(assert_cmd::cargo::cargo_bin("peri"))
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args(["render", "--size", "16x16", "--out"])
        .arg(&out)
        .stderr(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap(),
        )
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(0));
    assert_eq!(image::open(&out).unwrap().width(), 16);
}

#[test]
fn record_camera_names_add_follow_and_render_keeps_its_own() {
    let a = peri()
        .args(record_args(&["--camera", "front", "--out", "x.gif"]))
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("[possible values: top, iso, side, follow]"),
        "{}",
        stderr_of(&a)
    );
    let a = peri()
        .args(["render", "--camera", "follow", "--out", "x.png"])
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("[possible values: top, iso, side]"),
        "{}",
        stderr_of(&a)
    );
}

/// The frames of a PNG sequence, RGBA.
fn png_frames(dir: &Path) -> Vec<Vec<u8>> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    names
        .iter()
        .map(|p| image::open(p).unwrap().to_rgba8().into_raw())
        .collect()
}

#[test]
fn follow_recordings_keep_the_robot_large() {
    let d = tmpdir("follow");
    let (w, h) = (192u32, 108u32);
    let record = |camera: &str, out: &str| {
        peri()
            .args([
                "record", "--preset", "forward", "--cycles", "10", "--fps", "10", "--size",
                "192x108", "--camera", camera, "--out",
            ])
            .arg(format!("{}/{out}/", d.display()))
            .assert()
            .success();
        png_frames(&d.join(out))
    };
    // Rows with the robot's cells in them: the floor, the grid, the plates and the scale bar
    // are white, grey or black, the cells blue, orange or green (the path is magenta).
    let robot_rows = |f: &[u8]| -> f32 {
        let rows: Vec<u32> = (0..h)
            .filter(|&y| {
                (0..w).any(|x| {
                    let p = &f[((y * w + x) * 4) as usize..][..3];
                    let (lo, hi) = (*p.iter().min().unwrap(), *p.iter().max().unwrap());
                    let magenta = p[0] > 150 && p[2] > 150 && p[1] < 100;
                    hi - lo > 60 && !magenta
                })
            })
            .collect();
        match (rows.first(), rows.last()) {
            (Some(a), Some(b)) => (b - a + 1) as f32 / h as f32,
            _ => 0.0,
        }
    };
    let follow = record("follow", "follow");
    let fixed = record("iso", "iso");
    assert_eq!(follow.len(), fixed.len());
    let least = follow.iter().map(|f| robot_rows(f)).fold(1.0, f32::min);
    let most_fixed = fixed.iter().map(|f| robot_rows(f)).fold(0.0, f32::max);
    eprintln!("follow ≥ {least:.3}, fixed iso ≤ {most_fixed:.3} of the height");
    assert!(
        least > 0.35 && least > 1.2 * most_fixed,
        "the robot's cells and feet span ≥ {least} of the height with the follow camera, \
         ≤ {most_fixed} with the fixed iso one over 10 cycles"
    );
    assert!(leftovers(&d).is_empty());
}

#[test]
fn overlay_burns_a_caption_into_each_frame_and_nothing_else() {
    let d = tmpdir("overlay");
    let (w, h) = (320u32, 200u32);
    for (out, extra) in [("plain", &[][..]), ("shown", &["--overlay"][..])] {
        peri()
            .args([
                "record", "--preset", "left", "--fps", "10", "--size", "320x200",
            ])
            .args(extra)
            .arg("--out")
            .arg(format!("{}/{out}/", d.display()))
            .assert()
            .success();
    }
    let plain = png_frames(&d.join("plain"));
    let shown = png_frames(&d.join("shown"));
    assert_eq!(plain.len(), 9);
    assert_eq!(plain.len(), shown.len());
    let mut boxes = Vec::new();
    for (i, (a, b)) in plain.iter().zip(&shown).enumerate() {
        assert_ne!(a, b, "frame {i} has a caption");
        // Every changed pixel lies in the top-left caption box.
        let (mut x1, mut y1) = (0, 0);
        let mut white = 0;
        for (j, (p, q)) in a.chunks_exact(4).zip(b.chunks_exact(4)).enumerate() {
            if p != q {
                let (x, y) = (j as u32 % w, j as u32 / w);
                (x1, y1) = (x1.max(x), y1.max(y));
                if q[..3].iter().all(|&c| c >= 200) {
                    white += 1;
                }
            }
        }
        assert!(
            x1 < w && y1 < h / 4,
            "frame {i}: changes up to ({x1}, {y1})"
        );
        assert!(white > 50, "frame {i}: {white} text pixels");
        boxes.push((x1, y1));
    }
    // Each frame is the plain one with the library's caption of that frame burned in.
    let r = peri::model::robot::Robot::new(&peri::model::params::Params::defaults());
    let crawl = peri::scene::anim::Crawl::new(&r, peri::model::robot::Gait::Left, 1, 0.1).unwrap();
    for (i, f) in crawl.frames().enumerate() {
        let mut expect = plain[i].clone();
        let rect = peri::record::overlay::caption(&mut expect, w, h, &f.caption());
        assert_eq!(expect, shown[i], "frame {i}: {}", f.caption());
        assert!(rect.contains(boxes[i].0, boxes[i].1));
    }
    assert!(leftovers(&d).is_empty());
}

#[test]
fn render_writes_the_scale_bars_length_beside_it() {
    use peri::scene::camera::CameraPreset;
    let d = tmpdir("label");
    let r = peri::model::robot::Robot::new(&peri::model::params::Params::defaults());
    let s =
        peri::scene::compose::gait_scene(&r, peri::model::robot::Gait::Forward, 0, false).unwrap();
    let mut data = peri::scene::SceneData::default();
    peri::scene::build(&s, &mut data);
    assert_eq!(data.scale_label.as_ref().unwrap().1, "50 mm");
    for (w, h) in [(1280u32, 720u32), (3840, 2160)] {
        let out = d.join(format!("{w}x{h}.png"));
        peri()
            .args(["render", "--size", &format!("{w}x{h}"), "--out"])
            .arg(&out)
            .assert()
            .success();
        let shot = image::open(&out).unwrap().to_rgba8().into_raw();
        // The same frame drawn here, without the label, and the label alone.
        let cam = peri::cli::render::camera(CameraPreset::Iso, &data, &s, (w, h));
        let mut gpu = peri::render::Headless::new(w, h).unwrap();
        let plain = gpu.render(&data, &cam).unwrap();
        let mut labelled = plain.clone();
        let rect = peri::record::overlay::scale_label(&mut labelled, w, h, &data, &cam);
        assert_eq!(
            rect,
            peri::record::overlay::scale_label_rect(&data, &cam, w, h)
        );
        assert!(rect.height >= h / 40, "{w}x{h}: {rect:?}");
        assert!(
            shot == labelled,
            "{w}x{h}: the frame with the label written by the library"
        );
        // Dark text inside the box, and nothing changed outside it.
        let (mut dark, mut outside) = (0, 0);
        for (i, (p, q)) in plain.chunks_exact(4).zip(shot.chunks_exact(4)).enumerate() {
            let (x, y) = (i as u32 % w, i as u32 / w);
            if p != q {
                outside += usize::from(!rect.contains(x, y));
                dark += usize::from(q[..3].iter().all(|&c| c < 100));
            }
        }
        assert_eq!(outside, 0, "{w}x{h}");
        assert!(
            dark as u32 > rect.width * rect.height / 20,
            "{w}x{h}: {dark} text pixels"
        );
        // Beside the bar, not over it: no point of its long edges lies in the box.
        let bar = data.scale_bar.unwrap();
        for (i, j) in [(0, 1), (3, 2)] {
            for k in 0..=50 {
                let p = bar[i].lerp(bar[j], k as f32 / 50.0);
                let px = cam.to_pixels(p, (w, h)).unwrap();
                assert!(
                    !rect.contains(px.x as u32, px.y as u32),
                    "{w}x{h}: the bar at {px} is under the label {rect:?}"
                );
            }
        }
    }
    assert!(leftovers(&d).is_empty());
}

#[test]
fn control_characters_in_arguments_are_escaped_in_messages() {
    let d = tmpdir("escape");
    let esc = |s: &str| s.replace("ESC", "\u{1b}");
    let quiet = |a: &assert_cmd::assert::Assert, what: &str| {
        let err = &a.get_output().stderr;
        assert!(
            !err.contains(&0x1b),
            "{what}: a raw ESC in {:?}",
            String::from_utf8_lossy(err)
        );
        stderr_of(a)
    };
    // Written: the path in "wrote …" is escaped.
    let out = d.join(esc("xESC[31m.png"));
    let a = peri()
        .args(["render", "--size", "8x8", "--out"])
        .arg(&out)
        .assert()
        .success();
    let err = quiet(&a, "render --out");
    assert!(
        err.contains("xESC[31m.png".replace("ESC", "\\u{1b}").as_str()),
        "{err}"
    );
    assert!(out.exists());
    // Refused: the paths, values and keys in the messages are escaped.
    let missing = format!("{}/{}", d.display(), esc("noESC[31m/x.png"));
    for (args, needle) in [
        (vec!["render", "--out", missing.as_str()], "--out = "),
        (
            vec!["record", "--preset", "left", "--out", missing.as_str()],
            "--out = ",
        ),
        (
            vec!["record", "--preset", "left", "--out", &esc("x.aviESC[31m")],
            "--out = ",
        ),
        (
            vec!["render", "--set", &esc("feet.mu=ESC[31m"), "--out", "x.png"],
            "feet.mu",
        ),
        (
            vec![
                "render",
                "--set",
                &esc("feESC[31met.mu=1"),
                "--out",
                "x.png",
            ],
            "section",
        ),
        (
            vec!["render", "--size", &esc("8xESC[31m"), "--out", "x.png"],
            "--size",
        ),
        (
            vec!["render", "--camera", &esc("ESC[31mtop"), "--out", "x.png"],
            "--camera",
        ),
    ] {
        let a = peri().args(&args).assert().code(2);
        let err = quiet(&a, &format!("{args:?}"));
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn a_size_too_large_for_a_number_says_so() {
    for (size, needle) in [
        (
            "99999999999x10",
            "the width is too large (at most 8192 pixels)",
        ),
        (
            "10x99999999999",
            "the height is too large (at most 8192 pixels)",
        ),
        ("x10", "the width is missing"),
        ("ax10", "the width is not a whole number"),
    ] {
        let a = peri()
            .args(["render", "--size", size, "--out", "x.png"])
            .assert()
            .code(2);
        let err = stderr_of(&a);
        assert!(
            err.contains(&format!("--size = \"{size}\": {needle}")),
            "{size}: {err}"
        );
        let a = peri()
            .args([
                "record", "--preset", "left", "--size", size, "--out", "x.gif",
            ])
            .assert()
            .code(2);
        assert!(
            stderr_of(&a).contains(needle),
            "record {size}: {}",
            stderr_of(&a)
        );
    }
}

#[test]
fn the_noop_backend_is_refused_up_front() {
    let d = tmpdir("noop");
    for value in ["noop", "NoOp", "vulkan,noop"] {
        for args in [
            vec!["render", "--size", "8x8", "--out"],
            record_args(&["--out"]),
        ] {
            let a = peri()
                .env("WGPU_BACKEND", value)
                .args(&args)
                .arg(d.join("x.gif"))
                .assert()
                .code(2);
            let err = stderr_of(&a);
            assert!(
                err.contains(&format!("WGPU_BACKEND = \"{value}\""))
                    && err.contains("draws nothing"),
                "{value}: {err}"
            );
            assert!(
                !err.contains("adapter") && !err.contains("Mesa"),
                "{value}: {err}"
            );
        }
    }
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
}

#[test]
fn an_mp4_of_odd_size_is_padded_and_says_so() {
    if !crate::common::require("an MP4 test", &["ffmpeg"], "apt-get install ffmpeg") {
        return;
    }
    let d = tmpdir("mp4-odd");
    for (size, said) in [
        ("1x1", "2x2: 1x1 padded to even sides for yuv420p"),
        ("161x99", "162x100: 161x99 padded to even sides for yuv420p"),
        ("160x100", "160x100, "),
    ] {
        let out = d.join(format!("{size}.mp4"));
        let a = peri()
            .args([
                "record", "--preset", "left", "--fps", "10", "--size", size, "--out",
            ])
            .arg(&out)
            .assert()
            .success();
        let err = stderr_of(&a);
        assert!(err.contains(&format!("frames, {said}")), "{size}: {err}");
        // The size written is the size said.
        let probe = std::process::Command::new("ffprobe")
            .args([
                "-v",
                "error",
                "-show_entries",
                "stream=width,height",
                "-of",
                "csv=p=0",
            ])
            .arg(&out)
            .output();
        if let Some(p) = probe.ok().filter(|p| p.status.success()) {
            let wh = String::from_utf8_lossy(&p.stdout).trim().replace(',', "x");
            assert!(said.starts_with(&wh), "{size}: ffprobe says {wh}");
        }
    }
    assert!(leftovers(&d).is_empty());
}
