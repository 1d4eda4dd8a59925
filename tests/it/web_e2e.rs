//! The site (`web/build.sh` → `target/web`) in the distribution's headless Chromium with
//! software WebGL (SwiftShader), driven through chromedriver with real input events: the robot
//! is drawn, a design link sets the pose, dragging φR changes the view, a bad link is refused.

use crate::webdriver::{Browser, StaticServer};
use serde_json::Value;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The built site (`./test.sh` builds it), with Chromium and its WebDriver to open it; `None`
/// (the test is skipped, loudly) where one is missing outside CI.
fn site() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/web");
    let files =
        ["index.html", "peri.js", "peri_bg.wasm"].map(|f| dir.join(f).display().to_string());
    let mut needs = vec!["/usr/bin/chromium", "chromedriver"];
    needs.extend(files.iter().map(String::as_str));
    crate::common::require(
        "the page's test",
        &needs,
        "apt-get install chromium chromium-driver; web/build.sh builds the site",
    )
    .then_some(dir)
}

fn state(b: &Browser) -> Value {
    b.eval("return window.peri_state ? window.peri_state() : null")
}

/// Waits until `done` holds of the page's state; returns it.
fn wait_state(b: &Browser, what: &str, secs: u64, done: impl Fn(&Value) -> bool) -> Value {
    let end = Instant::now() + Duration::from_secs(secs);
    loop {
        let s = state(b);
        if !s.is_null() && done(&s) {
            return s;
        }
        let message = b.eval("const m = document.getElementById('message'); return m && m.style.display !== 'none' ? m.textContent : null");
        assert!(
            Instant::now() < end,
            "timed out waiting for {what}: state {s}, page message {message}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The 3D view's rectangle in the screenshot (CSS pixels: the page's pixel ratio is 1).
fn view_rect(s: &Value) -> [u32; 4] {
    let r: Vec<u32> = s["view_rect"]
        .as_array()
        .expect("the view's place")
        .iter()
        .map(|v| v.as_f64().unwrap().max(0.0) as u32)
        .collect();
    [r[0], r[1], r[2], r[3]]
}

/// Pixels of the cells' blue (folded) and orange/green (driven, deployed) colours inside `r`.
fn robot_pixels((w, _, px): &(u32, u32, Vec<u8>), r: [u32; 4]) -> usize {
    let mut n = 0;
    for y in r[1]..r[3] {
        for x in r[0]..r[2].min(*w) {
            let i = 4 * (y * w + x) as usize;
            let Some(p) = px.get(i..i + 3) else { continue };
            let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
            let blue = b > r + 40 && b > g;
            let orange = r > b + 60 && g > b + 20;
            let green = g > r + 30 && g > b + 20;
            n += usize::from(blue || orange || green);
        }
    }
    n
}

/// Share of the pixels inside `r` that differ (a channel by more than 24/255).
fn changed(a: &(u32, u32, Vec<u8>), b: &(u32, u32, Vec<u8>), r: [u32; 4]) -> f64 {
    let (mut n, mut total) = (0, 0);
    for y in r[1]..r[3].min(a.1).min(b.1) {
        for x in r[0]..r[2].min(a.0).min(b.0) {
            let (i, j) = (4 * (y * a.0 + x) as usize, 4 * (y * b.0 + x) as usize);
            total += 1;
            if (0..3).any(|c| a.2[i + c].abs_diff(b.2[j + c]) > 24) {
                n += 1;
            }
        }
    }
    n as f64 / total.max(1) as f64
}

/// A JSON array of numbers.
fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

fn heading(s: &Value) -> f64 {
    s["heading_deg"].as_f64().unwrap_or(f64::NAN)
}

#[test]
fn the_page_draws_the_robot_opens_a_link_and_follows_the_slider() {
    let Some(site) = site() else { return };
    let server = StaticServer::start(&site);
    let b = Browser::start(1280, 800);
    let t0 = Instant::now();
    b.goto(&server.url(""));
    let first = wait_state(&b, "the first frame with a pose", 120, |s| {
        s["frames"].as_u64() > Some(1) && s["heading_deg"].is_number() && s["view_rect"].is_array()
    });
    eprintln!(
        "web: first frame with a pose {:.2} s after load; adapter {}",
        t0.elapsed().as_secs_f64(),
        first["adapter"]
    );
    // At rest: no heading, and the robot in the 3D view.
    assert_eq!(heading(&first), 0.0, "{first}");
    let rect = view_rect(&first);
    let wait_drawn = |what: &str| {
        let end = Instant::now() + Duration::from_secs(60);
        loop {
            let shot = b.screenshot();
            if robot_pixels(&shot, rect) > 500 {
                return shot;
            }
            assert!(
                Instant::now() < end,
                "{what}: no robot in the 3D view {rect:?}"
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    };
    let rest = wait_drawn("at rest");
    // The panels show egui's panel grey (the page leaves them unfilled and is cleared to it),
    // and the strip of the view's toolbar stays dark.
    let at = |(w, _, px): &(u32, u32, Vec<u8>), x: u32, y: u32| {
        let i = 4 * (y * w + x) as usize;
        [px[i], px[i + 1], px[i + 2]]
    };
    let panel = at(&rest, 250, 300);
    assert!(
        panel == [248; 3] || panel == [27; 3],
        "panel colour {panel:?}"
    );
    let strip = at(&rest, rect[2] - 3, rect[1] - 2);
    assert!(
        strip.iter().all(|c| c.abs_diff(16) <= 2),
        "toolbar strip {strip:?}"
    );

    // A design link turns the servos: φR = 2 φL turns left.
    b.goto(&server.url("index.html#phi_l=100&phi_r=200"));
    let linked = wait_state(&b, "the link's pose", 120, |s| {
        nums(&s["snapshot_phi_deg"]) == [100.0, 200.0]
    });
    assert!(heading(&linked) > 5.0, "{linked}");
    assert!(
        linked["link"]
            .as_str()
            .unwrap()
            .ends_with("#phi_l=100&phi_r=200&gait=left&camera=iso"),
        "{linked}"
    );
    let turned = wait_drawn("the link's pose");
    assert!(
        changed(&rest, &turned, rect) > 0.01,
        "the link's pose looks like the rest pose"
    );

    // Drag φR's slider (the left panel's second slider) to its left end with the mouse.
    let frames0 = state(&b)["frames"].as_u64().unwrap();
    let t = Instant::now();
    b.drag((100.0, 102.0), (10.0, 102.0), 20);
    let dragged = wait_state(&b, "φR to follow the drag", 60, |s| {
        s["phi_deg"][1].as_f64().is_some_and(|r| r < 150.0)
            && nums(&s["snapshot_phi_deg"]) == nums(&s["phi_deg"])
    });
    let frames = dragged["frames"].as_u64().unwrap() - frames0;
    eprintln!(
        "web: drag and answer: {frames} frames in {:.2} s ({:.1} fps)",
        t.elapsed().as_secs_f64(),
        frames as f64 / t.elapsed().as_secs_f64()
    );
    assert!(heading(&dragged) < heading(&linked), "{dragged}");
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let shot = b.screenshot();
        if changed(&turned, &shot, rect) > 0.01 && robot_pixels(&shot, rect) > 500 {
            break;
        }
        assert!(
            Instant::now() < end,
            "dragging φR did not change the 3D view"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The page draws again only what changed from one frame to the next (on a software
/// rasterizer; see vendor/README.md). After sliders were dragged, buttons hovered and the view
/// settled, the page must look exactly as it does drawn whole (after a resize, which draws
/// everything): nothing left behind where the knobs, the numbers or the robot were. The view
/// must also settle after the resize (drawn again still, at full size), with no event after it.
#[test]
fn a_page_drawn_in_pieces_looks_as_it_does_drawn_whole() {
    let Some(site) = site() else { return };
    let server = StaticServer::start(&site);
    let b = Browser::start(1280, 800);
    b.goto(&server.url(""));
    wait_state(&b, "the first frame with a pose", 120, |s| {
        s["frames"].as_u64() > Some(1) && s["view_rect"].is_array()
    });
    // The window's size (with the browser's frame) and the viewport's, for the resize below.
    let window = b.call("GET", "/window/rect", None);
    let (ww, wh) = (
        window["width"].as_i64().unwrap(),
        window["height"].as_i64().unwrap(),
    );
    // Settled: the pose of the servos' angles shown, the plot's map finished, the view still.
    let settled = || {
        wait_state(&b, "the page to settle", 120, |s| {
            s["snapshot_phi_deg"].is_array()
                && nums(&s["snapshot_phi_deg"]) == nums(&s["phi_deg"])
                && s["figure"]["shown"] == true
                && s["figure"]["coarse"] == false
                && s["figure"]["progress"].is_null()
        });
        std::thread::sleep(Duration::from_millis(1500));
        b.screenshot()
    };
    b.drag((20.0, 53.0), (90.0, 53.0), 20);
    b.drag((100.0, 102.0), (40.0, 102.0), 20);
    // Hover the toolbar's buttons (each lights up, then goes back).
    for x in [330, 400, 470, 540] {
        b.call(
            "POST",
            "/actions",
            Some(serde_json::json!({"actions": [{
                "type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
                "actions": [{"type": "pointerMove", "duration": 100, "x": x, "y": 10}],
            }]})),
        );
        std::thread::sleep(Duration::from_millis(300));
    }
    b.drag((60.0, 53.0), (75.0, 53.0), 10);
    // Nothing hovered or focused: a click on the left panel's empty grey.
    b.click(250.0, 300.0);
    let pieces = settled();
    let frames = state(&b)["frames"].as_u64().unwrap();
    for width in [ww + 1, ww] {
        b.call(
            "POST",
            "/window/rect",
            Some(serde_json::json!({"width": width, "height": wh})),
        );
        std::thread::sleep(Duration::from_millis(1000));
    }
    let whole = settled();
    assert!(
        state(&b)["frames"].as_u64().unwrap() > frames,
        "no frame drawn after the resize"
    );
    assert_eq!((pieces.0, pieces.1), (whole.0, whole.1));
    let (w, h) = (pieces.0, pieces.1);
    let (mut n, mut bounds) = (0, [u32::MAX, u32::MAX, 0, 0]);
    for y in 0..h {
        for x in 0..w {
            let i = 4 * (y * w + x) as usize;
            if (0..3).any(|c| pieces.2[i + c].abs_diff(whole.2[i + c]) > 24) {
                n += 1;
                bounds = [
                    bounds[0].min(x),
                    bounds[1].min(y),
                    bounds[2].max(x),
                    bounds[3].max(y),
                ];
            }
        }
    }
    eprintln!("web: drawn in pieces vs. whole: {n} pixels differ");
    if n > 0 {
        let dir = tempfile::Builder::new()
            .prefix("peri-pieces-")
            .tempdir()
            .unwrap()
            .keep();
        for (name, (w, h, px)) in [("pieces.png", &pieces), ("whole.png", &whole)] {
            image::RgbaImage::from_raw(*w, *h, px.clone())
                .unwrap()
                .save(dir.join(name))
                .unwrap();
        }
        panic!(
            "{n} pixels differ between the page drawn in pieces and drawn whole, within \
             {bounds:?} (x0, y0, x1, y1); both are in {}",
            dir.display()
        );
    }
}

#[test]
fn a_bad_link_shows_the_defaults_and_says_which_key_was_refused() {
    let Some(site) = site() else { return };
    let server = StaticServer::start(&site);
    let b = Browser::start(1280, 800);
    b.goto(&server.url("index.html#feet.mu=7&phi_l=100"));
    let s = wait_state(&b, "the refusal", 120, |s| {
        s["refused"]["feet.mu"].is_string()
    });
    assert!(
        s["refused"]["feet.mu"]
            .as_str()
            .unwrap()
            .contains("out of range"),
        "{s}"
    );
    assert_eq!(
        nums(&s["phi_deg"]),
        [0.0, 0.0],
        "the defaults, not half the link: {s}"
    );
    assert!(s["status"].as_str().unwrap().contains("feet.mu"), "{s}");
}

#[test]
fn without_webgl_or_webgpu_the_page_says_so_in_plain_html() {
    let Some(site) = site() else { return };
    let server = StaticServer::start(&site);
    let b = Browser::start_with(1280, 800, &["--disable-3d-apis", "--disable-webgpu"]);
    b.goto(&server.url(""));
    let end = Instant::now() + Duration::from_secs(60);
    let text = loop {
        let m = b.eval(
            "const m = document.getElementById('message'); \
             return m && m.style.display !== 'none' ? m.textContent : null",
        );
        let text = m.as_str().unwrap_or_default().to_string();
        if text.contains("needs WebGL2 or WebGPU") {
            break text;
        }
        assert!(Instant::now() < end, "no message without WebGL: {m}");
        std::thread::sleep(Duration::from_millis(100));
    };
    eprintln!("web: without WebGL: {text}");
    assert!(!text.contains("Loading"), "{text}");
    assert!(state(&b).is_null(), "the studio did not start");
}

/// The one PNG the browser has downloaded into `dir` (waits up to 30 s for it: Chrome writes
/// a `.crdownload` first and renames it when done).
fn downloaded_png(dir: &std::path::Path) -> PathBuf {
    let end = Instant::now() + Duration::from_secs(30);
    loop {
        let done: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "png"))
            .collect();
        if let [one] = done.as_slice() {
            return one.clone();
        }
        assert!(Instant::now() < end, "no PNG downloaded: {done:?}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The page at `at` (of the site's address), in a 1280 × 800 browser that downloads into a
/// directory of its own.
fn downloading_page(at: &str) -> Option<(StaticServer, tempfile::TempDir, Browser)> {
    let server = StaticServer::start(&site()?);
    let downloads = tempfile::tempdir().unwrap();
    let b = Browser::start_downloading(1280, 800, downloads.path());
    b.goto(&server.url(at));
    Some((server, downloads, b))
}

/// Ctrl+P in the page: the 3D view is drawn, read back from the GPU over the next frames
/// (the page cannot wait for it) and downloaded as a PNG of the view's size in pixels.
#[test]
fn ctrl_p_downloads_the_view_as_a_png() {
    let Some((_server, downloads, b)) = downloading_page("index.html#phi_l=100&phi_r=200") else {
        return;
    };
    let s = wait_state(&b, "the link's pose", 120, |s| {
        nums(&s["snapshot_phi_deg"]) == [100.0, 200.0] && s["view_rect"].is_array()
    });
    let rect = view_rect(&s);
    b.ctrl("p");
    let said = wait_state(&b, "the screenshot", 60, |s| {
        s["status"]
            .as_str()
            .is_some_and(|m| m.starts_with("screenshot"))
    });
    let status = said["status"].as_str().unwrap();
    let png = downloaded_png(downloads.path());
    let name = png.file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        name.starts_with("peri-screenshot-") && status.contains(&name),
        "{name} / {status}"
    );
    let img = image::open(&png).unwrap().to_rgba8();
    let (w, h) = (img.width(), img.height());
    // The view's size in pixels (the page's pixel ratio is 1), as the status says.
    let (rw, rh) = (rect[2] - rect[0], rect[3] - rect[1]);
    assert!(
        w.abs_diff(rw) <= 1 && h.abs_diff(rh) <= 1,
        "{w}x{h} for a view of {rw}x{rh}"
    );
    assert!(status.contains(&format!("({w}x{h})")), "{status}");
    let png = (w, h, img.into_raw());
    assert!(
        robot_pixels(&png, [0, 0, w, h]) > 500,
        "no robot in the downloaded PNG"
    );
    // The page shows the view in the PNG's colours (the renderer's sRGB bytes, as the desktop
    // writes them): at the cells' pixels, within 3/255 per channel. Drawn without its sRGB
    // encoding a folded cell was (128, 156, 210) on the page against (187, 205, 234).
    let page = b.screenshot();
    let (mut cells, mut same) = (0, 0);
    for y in 0..h.min(rh) {
        for x in 0..w.min(rw) {
            if robot_pixels(&png, [x, y, x + 1, y + 1]) == 0 {
                continue;
            }
            let i = 4 * (y * w + x) as usize;
            let j = 4 * ((rect[1] + y) * page.0 + rect[0] + x) as usize;
            cells += 1;
            same += usize::from((0..3).all(|c| png.2[i + c].abs_diff(page.2[j + c]) <= 3));
        }
    }
    eprintln!("web: {same} of {cells} cell pixels on the page within 3/255 of the PNG's");
    assert!(
        same * 10 >= cells * 9,
        "only {same} of {cells} cell pixels of the page are the PNG's colour (adapter {})",
        s["adapter"]
    );
}

/// Fit… in the page runs in a web worker, another instance of the page's module: the job the
/// page posts (as JSON) gives back the desktop's fitted design, with progress on the way.
#[test]
fn a_fit_runs_in_a_web_worker_and_agrees_with_the_desktop() {
    use peri::app::platform::FitJob;
    use peri::model::params::Params;
    use peri::model::robot::{GAIT_STEPS, Gait, Robot};
    use peri::model::validate::Measurement;
    const KT: &str = "drive.stiffness_nmm_per_rad";
    const Y0: &str = "bellows.preload_mm";
    let truth = Params::defaults()
        .with_value(KT, 11.2)
        .and_then(|p| p.with_value(Y0, 33.0))
        .unwrap();
    let robot = Robot::new(&truth);
    let measured: Vec<Measurement> = Gait::ALL
        .into_iter()
        .flat_map(|gait| {
            let poses = robot.gait(gait).unwrap();
            (1..=GAIT_STEPS)
                .map(|step| Measurement {
                    gait,
                    step,
                    x_mm: poses[step].dynamic.x_mm,
                    y_mm: poses[step].dynamic.y_mm,
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let job = FitJob {
        params: Params::defaults(),
        free: vec![KT.into(), Y0.into()],
        measured,
        source: "synthetic.csv".into(),
        noise_mm: None,
    };
    let desktop = job.run(&mut |_, _| true).unwrap().params;

    let Some(site) = site() else { return };
    let server = StaticServer::start(&site);
    let b = Browser::start(1280, 800);
    b.goto(&server.url(""));
    wait_state(&b, "the page", 120, |s| s["frames"].as_u64() > Some(1));
    let v = b.eval_async(
        "const [job, done] = arguments;
         const w = new Worker('fit-worker.js', { type: 'module' });
         let progress = 0;
         w.onmessage = (e) => {
           if (e.data.progress) { progress += 1; return; }
           w.terminate();
           done({ answer: e.data.answer, progress });
         };
         w.onerror = (e) => done({ error: String(e.message) });
         w.postMessage(job);",
        &[serde_json::json!(job.to_json())],
        120,
    );
    let answer = v["answer"].as_str().unwrap_or_else(|| panic!("{v}"));
    let fitted = FitJob::outcome_from_json(answer).unwrap();
    let (page, summary) = (fitted.params, fitted.summary);
    for key in [KT, Y0] {
        let (a, b) = (page.value_of(key).unwrap(), desktop.value_of(key).unwrap());
        assert!(
            (a - b).abs() <= 1e-6 * b.abs(),
            "{key}: {a} in the page's worker, {b} on the desktop ({summary})"
        );
    }
    assert!(
        v["progress"].as_u64() >= Some(1),
        "no progress from the worker: {v}"
    );
}

/// A figure saved as PNG in the page: the browser draws the figure's SVG (plotters cannot
/// draw text on wasm32) and the PNG is downloaded at the figure's size, text included.
#[test]
fn a_figure_is_downloaded_as_a_png_drawn_by_the_browser() {
    let Some((_server, downloads, b)) = downloading_page("") else {
        return;
    };
    // The plot panel opens on the turning map (two panels: 1240 × 500 px as a file).
    wait_state(&b, "the turning map", 120, |s| {
        s["figure"]["tab"] == "turning_map" && s["figure"]["shown"] == true
    });
    // "png" in the panel's "save as" row (its place in a 1280 × 800 window).
    b.click(418.0, 331.0);
    let said = wait_state(&b, "the PNG figure", 60, |s| {
        s["status"]
            .as_str()
            .is_some_and(|m| m.contains("turning_map.png"))
    });
    let png = downloaded_png(downloads.path());
    assert!(
        png.ends_with("turning_map.png"),
        "{png:?}; status {}",
        said["status"]
    );
    std::thread::sleep(Duration::from_millis(300));
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!((img.width(), img.height()), (1240, 500));
    let px: Vec<&[u8]> = img.as_raw().chunks_exact(4).collect();
    // Text and axes (near black), the heat map's colours, a white background.
    let dark = px
        .iter()
        .filter(|p| p[0] < 60 && p[1] < 60 && p[2] < 60)
        .count();
    let colour = px
        .iter()
        .filter(|p| p[0].abs_diff(p[2]) > 80 || p[1].abs_diff(p[2]) > 80)
        .count();
    let white = px
        .iter()
        .filter(|p| p[0] > 245 && p[1] > 245 && p[2] > 245)
        .count();
    assert!(dark > 2000, "{dark} dark pixels: no text or axes");
    assert!(colour > 50_000, "{colour} coloured pixels: no heat map");
    assert!(white > px.len() / 5, "{white} white pixels: no background");
}

/// The page's turning map as built: the statistic chosen with the mouse, the map computed
/// between frames with the page's 8 samples, said in its title.
#[test]
fn the_page_draws_the_turning_map_as_built() {
    let Some(site) = site() else { return };
    let server = StaticServer::start(&site);
    let b = Browser::start(1280, 800);
    b.goto(&server.url(""));
    let designed = wait_state(&b, "the turning map", 120, |s| {
        s["figure"]["tab"] == "turning_map"
            && s["figure"]["shown"] == true
            && s["figure"]["coarse"] == false
    });
    assert_eq!(
        designed["figure"]["title"], "Turning map: heading over both servo angles",
        "{designed}"
    );
    // The "statistic" combo box of the plot panel (its place in a 1280 × 800 window), then
    // its second item, "mean as built".
    b.click(410.0, 354.0);
    std::thread::sleep(Duration::from_millis(500));
    b.click(410.0, 404.0);
    let built = wait_state(&b, "the turning map as built", 120, |s| {
        s["figure"]["coarse"] == false
            && s["figure"]["title"]
                .as_str()
                .is_some_and(|t| t.ends_with("mean as built (8 samples)"))
    });
    assert_eq!(built["figure"]["shown"], true, "{built}");
}

/// The page follows its address: `location.hash = …` and Back open the design they name, an
/// empty fragment and a refused link show the same defaults (the left gait), and a refused
/// link stays in the address bar as written until the design changes.
#[test]
fn the_page_follows_its_address_and_keeps_a_refused_link() {
    let Some(site) = site() else { return };
    let server = StaticServer::start(&site);
    let b = Browser::start(1280, 800);
    b.goto(&server.url(""));
    let s = wait_state(&b, "the first frame", 120, |s| {
        s["frames"].as_u64() > Some(1)
    });
    let default_link = s["link"].as_str().unwrap().to_string();
    assert!(
        default_link.ends_with("gait=left&camera=iso"),
        "{default_link}"
    );
    b.eval("location.hash = 'phi_l=100&phi_r=200'; return null");
    wait_state(&b, "the link set by location.hash", 30, |s| {
        nums(&s["phi_deg"]) == [100.0, 200.0]
    });
    b.eval("history.back(); return null");
    wait_state(&b, "Back to the page without a link", 30, |s| {
        nums(&s["phi_deg"]) == [0.0, 0.0]
    });
    b.eval("location.hash = 'feet.mu=7&phi_l=10'; return null");
    let s = wait_state(&b, "the refused link", 30, |s| {
        s["refused"]["feet.mu"].is_string()
    });
    assert_eq!(
        s["link"].as_str(),
        Some(default_link.as_str()),
        "one default: {s}"
    );
    // Frames go on (the address bar is rewritten at most every 400 ms): the text stays.
    std::thread::sleep(Duration::from_millis(1500));
    let hash = b.eval("return location.hash");
    assert_eq!(
        hash.as_str(),
        Some("#feet.mu=7&phi_l=10"),
        "the user's text is kept"
    );
}

/// The page plans and drives: the drive tab opened with a click, two cycles driven with the
/// up arrow, a goal set with a click on its top view, and a plan to it made by the page's
/// own simulation (between frames, no thread).
#[test]
fn the_page_drives_and_plans_a_crawl() {
    let Some(site) = site() else { return };
    let server = StaticServer::start(&site);
    let b = Browser::start(1280, 800);
    b.goto(&server.url(""));
    let s = wait_state(&b, "the drive tab's button", 120, |s| {
        s["drive"]["tab"].is_array()
    });
    let centre = |r: &Value| {
        let v = nums(r);
        ((v[0] + v[2]) / 2.0, (v[1] + v[3]) / 2.0)
    };
    let (x, y) = centre(&s["drive"]["tab"]);
    b.click(x, y);
    let s = wait_state(&b, "the drive's primitives", 120, |s| {
        s["drive"]["shown"] == true && s["drive"]["actions"].is_u64()
    });
    assert!(
        s["drive"]["actions"].as_u64().unwrap() >= 3,
        "{}",
        s["drive"]
    );
    for _ in 0..2 {
        b.key("\u{e013}");
    }
    let s = wait_state(&b, "two cycles driven", 30, |s| {
        s["drive"]["route_cycles"] == 2
    });
    let end = nums(&s["drive"]["route_end"]);
    assert!(
        end[1] > 40.0 && end[0].abs() < 1.0,
        "two straight cycles: {end:?}"
    );
    // A click on the floor 130 mm ahead sets the goal there; Plan plans to it.
    let top = &s["drive"]["top"];
    let r = nums(&top["rect"]);
    let c = nums(&top["centre_mm"]);
    let k = top["points_per_mm"].as_f64().unwrap();
    let at = (
        (r[0] + r[2]) / 2.0 + (0.0 - c[0]) * k,
        (r[1] + r[3]) / 2.0 - (130.0 - c[1]) * k,
    );
    assert!(
        at.1 > r[1] && at.1 < r[3],
        "130 mm ahead is in the top view: {top}"
    );
    b.click(at.0, at.1);
    let s = wait_state(&b, "the goal", 30, |s| s["drive"]["goal"].is_array());
    let g = nums(&s["drive"]["goal"]);
    assert!(
        g[0].abs() < 2.0 / k && (g[1] - 130.0).abs() < 2.0 / k,
        "{g:?}"
    );
    let (x, y) = centre(&s["drive"]["plan_button"]);
    b.click(x, y);
    let s = wait_state(&b, "the plan", 60, |s| s["drive"]["plan"].is_object());
    let cycles = s["drive"]["plan"]["cycles"]
        .as_u64()
        .unwrap_or_else(|| panic!("{}", s["drive"]));
    assert!(cycles >= 3, "{}", s["drive"]);
    let end = nums(&s["drive"]["route_end"]);
    assert!(
        (end[0] - g[0]).hypot(end[1] - g[1]) <= 10.0,
        "{end:?} vs {g:?}"
    );
}
