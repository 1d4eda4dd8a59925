//! End to end through the real binary in a real X server (Xvfb), on each backend
//! (`WGPU_BACKEND=vulkan` and `gl`): the window opens and shows the robot, dragging the φR
//! slider with the mouse changes the 3D view where the robot is, Ctrl+P writes a PNG of the
//! view, the window shows the view in the PNG's colours, and Ctrl+Q closes the window with exit
//! code 0.
//!
//! Needs `Xvfb`, `xdotool` and ImageMagick's `import` (`./test.sh` installs them): without
//! them it fails in CI and is skipped, loudly, elsewhere.

use image::RgbaImage;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Kills a child process when dropped (the X server, the app).
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts Xvfb on a free display number; `None` when it cannot start.
fn start_xvfb() -> Option<(Guard, String)> {
    // A display number of this call's own: two tests of this process starting servers at once
    // must not both find the first one's server answering on the same number (the second
    // would lose its display when the first test ends and stops it).
    static CALLS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    for n in 0..20 {
        let display = format!(
            ":{}",
            140 + (std::process::id() % 50) + (n * 8 + call % 8) * 50
        );
        let child = Command::new("Xvfb")
            .args([
                display.as_str(),
                "-screen",
                "0",
                "1280x800x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let mut guard = Guard(child);
        let end = Instant::now() + Duration::from_secs(10);
        while Instant::now() < end {
            if let Ok(Some(_)) = guard.0.try_wait() {
                break; // display in use: try the next number
            }
            let ok = Command::new("xdotool")
                .arg("getdisplaygeometry")
                .env("DISPLAY", &display)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            if ok {
                return Some((guard, display));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    None
}

fn xdotool(display: &str, args: &[&str]) -> String {
    let out = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .expect("xdotool runs");
    assert!(
        out.status.success(),
        "xdotool {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

fn screenshot(display: &str, window: &str, dir: &Path, name: &str) -> RgbaImage {
    let path = dir.join(name);
    let ok = Command::new("import")
        .args(["-window", window, path.to_str().unwrap()])
        .env("DISPLAY", display)
        .status()
        .expect("ImageMagick import runs")
        .success();
    assert!(ok, "import -window {window}");
    image::open(&path).expect("a PNG").to_rgba8()
}

/// Share of pixels that differ (any channel by more than 24/255) inside a rectangle.
fn changed(a: &RgbaImage, b: &RgbaImage, x0: u32, y0: u32, x1: u32, y1: u32) -> f64 {
    let mut n = 0;
    let mut total = 0;
    for y in y0..y1.min(a.height()).min(b.height()) {
        for x in x0..x1.min(a.width()).min(b.width()) {
            total += 1;
            let (p, q) = (a.get_pixel(x, y).0, b.get_pixel(x, y).0);
            if (0..3).any(|c| p[c].abs_diff(q[c]) > 24) {
                n += 1;
            }
        }
    }
    n as f64 / total.max(1) as f64
}

/// Distinct colours (a blank or single-colour window has one or two).
fn colours(img: &RgbaImage) -> usize {
    let mut set = std::collections::HashSet::new();
    for p in img.pixels().step_by(7) {
        set.insert([p[0] >> 3, p[1] >> 3, p[2] >> 3]);
    }
    set.len()
}

/// Pixels of the cells' blue (folded) and orange/green (driven, deployed) inside a rectangle.
fn robot_pixels(img: &RgbaImage, x0: u32, y0: u32, x1: u32, y1: u32) -> usize {
    let mut n = 0;
    for y in y0..y1.min(img.height()) {
        for x in x0..x1.min(img.width()) {
            let [r, g, b, _] = img.get_pixel(x, y).0;
            let (r, g, b) = (r as i32, g as i32, b as i32);
            let blue = b > r + 40 && b > g;
            let orange = r > b + 60 && g > b + 20;
            let green = g > r + 30 && g > b + 20;
            n += usize::from(blue || orange || green);
        }
    }
    n
}

/// How far (per channel, in 1/255) the window's pixels may be from the 3D view's own: the
/// compositor copies its bytes, or on GL decodes and encodes them again (rounding).
const COLOUR_TOL: u8 = 3;

/// The commonest colour of the cells in `img` and how many pixels have it exactly.
fn commonest_cell_colour(img: &RgbaImage) -> ([u8; 3], usize) {
    let mut counts = std::collections::HashMap::new();
    for y in 0..img.height() {
        for x in 0..img.width() {
            if robot_pixels(img, x, y, x + 1, y + 1) == 1 {
                let [r, g, b, _] = img.get_pixel(x, y).0;
                *counts.entry([r, g, b]).or_insert(0usize) += 1;
            }
        }
    }
    counts
        .into_iter()
        .max_by_key(|&(c, n)| (n, c))
        .expect("cell pixels")
}

/// Pixels of `img` within `COLOUR_TOL` of `colour` in every channel.
fn pixels_near(img: &RgbaImage, colour: [u8; 3]) -> usize {
    img.pixels()
        .filter(|p| (0..3).all(|c| p[c].abs_diff(colour[c]) <= COLOUR_TOL))
        .count()
}

/// An X server and an empty working directory named after `test` for the app, or `None` (the
/// test is skipped, loudly; in CI it fails) where Xvfb, xdotool or ImageMagick is missing.
fn x_server(test: &str) -> Option<(Guard, String, PathBuf)> {
    if !crate::common::require(
        "the window's end-to-end test",
        &["Xvfb", "xdotool", "import"],
        "apt-get install xvfb xdotool imagemagick",
    ) {
        return None;
    }
    let (xvfb, display) = start_xvfb().expect("Xvfb did not start on any display number");
    let dir = std::env::temp_dir().join(format!("peri-e2e-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Some((xvfb, display, dir))
}

/// The windows of both backends are run one after the other: two at once on a small machine
/// would starve each other of the CPU their software rasterisers need.
static ONE_WINDOW: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn the_window_works_on_vulkan() {
    let _one = ONE_WINDOW.lock().unwrap_or_else(|e| e.into_inner());
    window_shows_the_robot_follows_the_slider_saves_a_screenshot_and_closes("vulkan");
}

#[test]
fn the_window_works_on_gl() {
    let _one = ONE_WINDOW.lock().unwrap_or_else(|e| e.into_inner());
    window_shows_the_robot_follows_the_slider_saves_a_screenshot_and_closes("gl");
}

fn window_shows_the_robot_follows_the_slider_saves_a_screenshot_and_closes(backend: &str) {
    let Some((_xvfb, display, dir)) = x_server(backend) else {
        return;
    };
    let app = Command::new(env!("CARGO_BIN_EXE_peri"))
        .current_dir(&dir)
        .env("DISPLAY", &display)
        .env("WGPU_BACKEND", backend)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("peri starts");
    let mut app = Guard(app);
    let window = xdotool(&display, &["search", "--sync", "--name", "^Peri Studio$"]);
    let window = window.lines().next().unwrap().to_string();

    // Wait for the first frames with the robot in the 3D view (the middle of the window, above
    // the plot panel).
    let (vx0, vy0, vx1, vy1) = (330, 60, 930, 400);
    let end = Instant::now() + Duration::from_secs(60);
    let before = loop {
        std::thread::sleep(Duration::from_millis(500));
        let img = screenshot(&display, &window, &dir, "before.png");
        if colours(&img) > 20 && robot_pixels(&img, vx0, vy0, vx1, vy1) > 500 {
            break img;
        }
        assert!(Instant::now() < end, "the window never showed the robot");
    };
    assert_eq!((before.width(), before.height()), (1280, 800));

    // Drag the φR slider (second slider of the left panel, under its label) from its left end
    // to its right.
    let (sx0, sx1, sy) = ("22", "140", "102");
    xdotool(&display, &["mousemove", "--window", &window, sx0, sy]);
    xdotool(&display, &["mousedown", "1"]);
    for x in [40, 60, 80, 100, 120, 140] {
        xdotool(
            &display,
            &["mousemove", "--window", &window, &x.to_string(), sy],
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = sx1;
    xdotool(&display, &["mouseup", "1"]);
    let end = Instant::now() + Duration::from_secs(30);
    let after = loop {
        std::thread::sleep(Duration::from_millis(300));
        let img = screenshot(&display, &window, &dir, "after.png");
        if changed(&before, &img, vx0, vy0, vx1, vy1) > 0.01 {
            break img;
        }
        assert!(
            Instant::now() < end,
            "dragging φR did not change the 3D view"
        );
    };
    assert!(robot_pixels(&after, vx0, vy0, vx1, vy1) > 500);

    // Ctrl+P: a PNG of the 3D view in the working directory. Keys go through XTEST to the
    // focused window (winit ignores synthetic events sent to a window).
    xdotool(&display, &["windowfocus", "--sync", &window]);
    xdotool(&display, &["mousemove", "--window", &window, "640", "400"]);
    xdotool(&display, &["key", "ctrl+p"]);
    let end = Instant::now() + Duration::from_secs(20);
    let shot = loop {
        let found = std::fs::read_dir(&dir).unwrap().flatten().find(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.starts_with("peri-screenshot-") && n.ends_with(".png")
        });
        if let Some(e) = found {
            std::thread::sleep(Duration::from_millis(200));
            break image::open(e.path()).expect("a whole PNG").to_rgba8();
        }
        assert!(Instant::now() < end, "Ctrl+P wrote no screenshot");
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(
        shot.width() > 400 && shot.height() > 300,
        "{}x{}",
        shot.width(),
        shot.height()
    );
    assert!(robot_pixels(&shot, 0, 0, shot.width(), shot.height()) > 500);

    // The window shows the view in the PNG's colours: its commonest cell colour is on screen
    // on (nearly) as many pixels. A view copied without its sRGB encoding is much darker (a
    // folded cell 100,122,162 instead of 168,184,209).
    let (colour, n) = commonest_cell_colour(&shot);
    let shown = screenshot(&display, &window, &dir, "shown.png");
    let near = pixels_near(&shown, colour);
    assert!(
        near * 10 >= n * 9,
        "{backend}: the screenshot's cell colour {colour:?} ({n} pixels) is on {near} pixels of \
         the window"
    );

    // Ctrl+Q closes the window; the process exits cleanly.
    xdotool(&display, &["key", "ctrl+q"]);
    let end = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(s) = app.0.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < end, "the window did not close");
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "exit status {status}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Through the real key path (XTEST key events to the real window): a value typed into μ and
/// applied with Enter is unsaved work, so Ctrl+Q opens the save / discard / cancel prompt and
/// the window stays open (egui's own Ctrl+Q used to close it at once); "Discard and close"
/// then closes it with exit code 0.
#[test]
fn ctrl_q_with_unsaved_changes_asks_before_closing() {
    let _one = ONE_WINDOW.lock().unwrap_or_else(|e| e.into_inner());
    let Some((_xvfb, display, dir)) = x_server("quit") else {
        return;
    };
    let app = Command::new(env!("CARGO_BIN_EXE_peri"))
        .current_dir(&dir)
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("peri starts");
    let mut app = Guard(app);
    let window = xdotool(&display, &["search", "--sync", "--name", "^Peri Studio$"]);
    let window = window.lines().next().unwrap().to_string();
    let end = Instant::now() + Duration::from_secs(60);
    while robot_pixels(
        &screenshot(&display, &window, &dir, "up.png"),
        330,
        60,
        930,
        400,
    ) < 500
    {
        assert!(Instant::now() < end, "the window never showed the robot");
        std::thread::sleep(Duration::from_millis(300));
    }
    // μ's box (the Design section's first row), 0.7, Enter.
    xdotool(&display, &["windowfocus", "--sync", &window]);
    xdotool(
        &display,
        &["mousemove", "--window", &window, "175", "191", "click", "1"],
    );
    std::thread::sleep(Duration::from_millis(300));
    xdotool(&display, &["key", "ctrl+a"]);
    xdotool(&display, &["type", "0.7"]);
    xdotool(&display, &["key", "Return"]);
    std::thread::sleep(Duration::from_millis(800));
    let before = screenshot(&display, &window, &dir, "typed.png");
    xdotool(&display, &["key", "ctrl+q"]);
    std::thread::sleep(Duration::from_millis(3000));
    assert!(
        app.0.try_wait().unwrap().is_none(),
        "Ctrl+Q closed the window with unsaved changes"
    );
    // The prompt is drawn over the middle of the window.
    let asked = screenshot(&display, &window, &dir, "asked.png");
    assert!(
        changed(&before, &asked, 440, 350, 840, 450) > 0.2,
        "no prompt drawn"
    );
    xdotool(
        &display,
        &["mousemove", "--window", &window, "616", "433", "click", "1"],
    );
    let end = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(s) = app.0.try_wait().unwrap() {
            break s;
        }
        assert!(
            Instant::now() < end,
            "Discard and close did not close the window"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "exit status {status}");
    let _ = std::fs::remove_dir_all(&dir);
}
