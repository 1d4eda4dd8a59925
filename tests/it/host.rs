//! The view host that the window and the page share, on a real device (lavapipe, a software
//! rasteriser, in CI) under the real UI laid out by egui_kittest: what it draws when, where
//! the picture is, and screenshots written through the platform.

use egui_kittest::Harness;
use peri::app::Studio;
use peri::app::command::WindowRequest;
use peri::app::host::{Frame, HostOptions, Picture, ViewHost};
use peri::desktop::Native;
use peri::model::params::Params;
use peri::render::Headless;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A shell as small as can be: the studio's UI, then the host's frame, and screenshots to a
/// chosen file.
struct Shell {
    studio: Studio,
    host: ViewHost,
    last: Option<Frame>,
    shot_to: PathBuf,
}

fn shell(options: HostOptions, shot_to: PathBuf) -> Harness<'static, Shell> {
    let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(|| {});
    let studio = Studio::new(Params::defaults(), Box::new(Native::new(wake)));
    let gpu = Headless::new(64, 64).expect("a graphics adapter (install mesa-vulkan-drivers)");
    let host = ViewHost::new(gpu, options);
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(
            |ui, s: &mut Shell| {
                s.studio.ui(ui);
                s.last = Some(s.host.frame(&mut s.studio, Instant::now()));
                // As the page does: a screenshot asked for in this frame is picked up from the
                // next one on.
                for r in s.studio.take_window_requests() {
                    if let WindowRequest::Screenshot(_) = r {
                        s.host.screenshot(&mut s.studio, s.shot_to.clone());
                    }
                }
            },
            Shell {
                studio,
                host,
                last: None,
                shot_to,
            },
        )
}

fn step_until(h: &mut Harness<'_, Shell>, what: &str, done: impl Fn(&Shell) -> bool) {
    let end = Instant::now() + Duration::from_secs(60);
    while !done(h.state()) {
        assert!(Instant::now() < end, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
        h.step();
    }
}

fn is_cpu() -> bool {
    let gpu = Headless::new(1, 1).expect("a graphics adapter");
    gpu.ctx.info.device_type == wgpu::DeviceType::Cpu
}

#[test]
fn a_moving_scene_is_drawn_small_then_whole_once_still_and_a_screenshot_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let options = HostOptions {
        moving_scale: 0.5,
        gamma_view: true,
        moving_on_cpu: true,
    };
    let mut h = shell(options, dir.path().join("shot.png"));
    step_until(&mut h, "the first picture", |s| {
        s.studio.snapshot().is_some() && s.last.is_some_and(|f| f.rect.is_some())
    });
    let area = h.state().studio.view_area().unwrap();
    let frame = h.state().last.unwrap();
    assert_eq!(frame.rect, Some(area.rect));
    if is_cpu() {
        // Moving: half the view's size without multisampling, and a wake-up to draw it whole.
        let s = h.state();
        assert_eq!(s.host.picture(), Picture::Moving);
        let half = |v: u32| ((v as f32 * 0.5).round() as u32).max(1);
        assert_eq!(s.host.shown().size(), (half(area.px.0), half(area.px.1)));
        let at = frame.wake_at.expect("a time to draw the still picture");
        assert!(at > Instant::now() - Duration::from_secs(1));
        std::thread::sleep(peri::app::host::SETTLE + Duration::from_millis(20));
        h.step();
    }
    let s = h.state();
    assert_eq!(s.host.picture(), Picture::Still);
    assert_eq!(s.host.shown().size(), area.px, "whole, at the view's size");
    assert_eq!(s.last.unwrap().wake_at, None, "nothing more to draw");

    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::P);
    step_until(&mut h, "the screenshot", |s| {
        s.studio
            .status()
            .is_some_and(|m| m.text.starts_with("screenshot"))
    });
    let status = h.state().studio.status().cloned().unwrap();
    let (error, said) = (status.is_error(), status.text);
    let path = dir.path().join("shot.png");
    assert!(!error, "{said}");
    assert_eq!(
        said,
        format!(
            "screenshot: {} ({}x{})",
            path.display(),
            area.px.0,
            area.px.1
        )
    );
    let img = image::open(&path).unwrap().to_rgba8();
    assert_eq!((img.width(), img.height()), area.px);
    let background = *img.get_pixel(0, 0);
    let robot = img.pixels().filter(|p| **p != background).count();
    assert!(robot > 1000, "the robot is in the picture: {robot} pixels");

    // A second Ctrl+P while the first is on its way back is refused, not queued.
    std::fs::remove_file(&path).unwrap();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::P);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::P);
    h.step();
    let said = h.state().studio.status().cloned().unwrap();
    assert_eq!(said.text, "a screenshot is being taken");
    assert!(!said.is_error(), "the one under way is taken");
    step_until(&mut h, "the first of the two", |s| {
        s.studio
            .status()
            .is_some_and(|m| m.text.starts_with("screenshot:"))
    });
    assert!(path.exists());
}

#[test]
fn a_view_larger_than_the_device_takes_is_drawn_at_the_largest_size() {
    let dir = tempfile::tempdir().unwrap();
    let options = HostOptions {
        moving_scale: 1.0,
        gamma_view: false,
        moving_on_cpu: true,
    };
    let mut h = shell(options, dir.path().join("shot.png"));
    step_until(&mut h, "the first picture", |s| {
        s.studio.snapshot().is_some() && s.last.is_some_and(|f| f.rect.is_some())
    });
    // A window wider than any texture: the view is drawn at the renderer's largest side.
    h.set_size(egui::vec2(12_000.0, 600.0));
    step_until(&mut h, "the wide view", |s| {
        s.studio.view_area().is_some_and(|a| a.px.0 > 8192)
    });
    std::thread::sleep(peri::app::host::SETTLE + Duration::from_millis(20));
    h.step();
    h.step();
    let s = h.state();
    let max = s
        .host
        .ctx()
        .max_texture_side()
        .min(peri::render::headless::MAX_SIDE);
    let area = s.studio.view_area().unwrap();
    assert_eq!(s.host.shown().size(), (max, area.px.1));
}

/// Ctrl+P, then the window resized before the pixels are back: the screenshot is the view as
/// it was when asked for, whole, and the view goes on at its new size.
#[test]
fn a_view_resized_while_its_screenshot_is_read_back_still_gives_the_screenshot() {
    let dir = tempfile::tempdir().unwrap();
    let options = HostOptions {
        moving_scale: 1.0,
        gamma_view: false,
        // As on a GPU: the still picture, resized at once, while the read-back is under way.
        moving_on_cpu: false,
    };
    let path = dir.path().join("shot.png");
    let mut h = shell(options, path.clone());
    step_until(&mut h, "the first picture", |s| {
        s.studio.snapshot().is_some() && s.last.is_some_and(|f| f.rect.is_some())
    });
    std::thread::sleep(peri::app::host::SETTLE + Duration::from_millis(20));
    h.step();
    let asked = h.state().studio.view_area().unwrap().px;
    h.input_mut().events.push(egui::Event::Key {
        key: egui::Key::P,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers: egui::Modifiers::COMMAND,
    });
    h.step();
    h.set_size(egui::vec2(1000.0, 700.0));
    step_until(&mut h, "the screenshot", |s| {
        s.studio
            .status()
            .is_some_and(|m| m.text.starts_with("screenshot"))
    });
    let said = h.state().studio.status().cloned().unwrap();
    assert_eq!(
        said.text,
        format!("screenshot: {} ({}x{})", path.display(), asked.0, asked.1)
    );
    let img = image::open(&path).unwrap().to_rgba8();
    assert_eq!((img.width(), img.height()), asked);
    let background = *img.get_pixel(0, 0);
    assert!(img.pixels().filter(|p| **p != background).count() > 1000);
    std::thread::sleep(peri::app::host::SETTLE + Duration::from_millis(20));
    h.step();
    h.step();
    let s = h.state();
    let now = s.studio.view_area().unwrap().px;
    assert_ne!(now, asked, "the window was resized");
    assert_eq!(s.host.shown().size(), now);
}
