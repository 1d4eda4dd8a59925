//! A small W3C WebDriver client for the browser tests: the distribution's `chromedriver`
//! driving its headless Chromium with software WebGL (SwiftShader), and a static file server
//! for the site. Plain HTTP/1.1 over `std::net` with JSON bodies: the handful of calls the
//! tests make (navigate, run a script, real pointer input, screenshot) need no async runtime
//! or client crate.

use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A free local port.
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .unwrap()
}

/// One HTTP/1.1 request; the response's status and body.
fn http(
    port: u16,
    method: &str,
    path: &str,
    body: Option<&Value>,
) -> std::io::Result<(u16, Vec<u8>)> {
    let mut s = TcpStream::connect(("127.0.0.1", port))?;
    s.set_read_timeout(Some(Duration::from_secs(120)))?;
    let body = body.map(|b| b.to_string()).unwrap_or_default();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )?;
    let mut r = BufReader::new(s);
    let mut status = String::new();
    r.read_line(&mut status)?;
    let code = status
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let mut length = None;
    loop {
        let mut line = String::new();
        r.read_line(&mut line)?;
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some((k, v)) = line.split_once(':')
            && k.eq_ignore_ascii_case("content-length")
        {
            length = v.trim().parse::<usize>().ok();
        }
    }
    let mut out = Vec::new();
    match length {
        Some(n) => {
            out.resize(n, 0);
            r.read_exact(&mut out)?;
        }
        None => {
            r.read_to_end(&mut out)?;
        }
    }
    Ok((code, out))
}

/// `chromedriver` and one headless Chromium session.
pub struct Browser {
    port: u16,
    session: String,
    driver: Child,
}

impl Browser {
    /// Starts chromedriver and a headless Chromium of `width`×`height` CSS pixels.
    pub fn start(width: u32, height: u32) -> Browser {
        Browser::start_with(width, height, &[])
    }

    /// The same with more command-line switches for Chromium.
    pub fn start_with(width: u32, height: u32, switches: &[&str]) -> Browser {
        Browser::start_full(width, height, switches, None)
    }

    /// The same, saving downloads into `downloads` without asking.
    pub fn start_downloading(width: u32, height: u32, downloads: &Path) -> Browser {
        Browser::start_full(width, height, &[], Some(downloads))
    }

    fn start_full(width: u32, height: u32, switches: &[&str], downloads: Option<&Path>) -> Browser {
        let port = free_port();
        let driver = Command::new("chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver (apt-get install chromium chromium-driver)");
        let end = Instant::now() + Duration::from_secs(30);
        while http(port, "GET", "/status", None).is_err() {
            assert!(Instant::now() < end, "chromedriver did not start");
            std::thread::sleep(Duration::from_millis(50));
        }
        let mut args: Vec<String> = [
            "--headless=new",
            "--no-sandbox",
            "--disable-dev-shm-usage",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
        ]
        .map(String::from)
        .to_vec();
        args.push(format!("--window-size={width},{height}"));
        args.extend(switches.iter().map(|s| s.to_string()));
        let mut options = json!({ "binary": "/usr/bin/chromium", "args": args });
        if let Some(dir) = downloads {
            options["prefs"] = json!({
                "download.default_directory": dir.display().to_string(),
                "download.prompt_for_download": false,
            });
        }
        let caps = json!({"capabilities": {"alwaysMatch": { "goog:chromeOptions": options }}});
        let (code, body) = http(port, "POST", "/session", Some(&caps)).unwrap();
        let v: Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(code, 200, "no session: {v}");
        let session = v["value"]["sessionId"].as_str().unwrap().to_string();
        Browser {
            port,
            session,
            driver,
        }
    }

    /// A WebDriver command of this session; its `value`.
    pub fn call(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let path = format!("/session/{}{path}", self.session);
        let (code, out) = http(self.port, method, &path, body.as_ref()).unwrap();
        let v: Value = serde_json::from_slice(&out).unwrap_or(Value::Null);
        assert_eq!(code, 200, "{method} {path}: {v}");
        v["value"].clone()
    }

    pub fn goto(&self, url: &str) {
        self.call("POST", "/url", Some(json!({ "url": url })));
    }

    /// Runs `script` (a function body; `return` gives its value) in the page.
    pub fn eval(&self, script: &str) -> Value {
        self.call(
            "POST",
            "/execute/sync",
            Some(json!({ "script": script, "args": [] })),
        )
    }

    /// Runs `script` with `args` (`arguments[0]`, …) and waits up to `secs` for it to call
    /// its last argument, `arguments[arguments.length - 1]`, with the value returned.
    pub fn eval_async(&self, script: &str, args: &[Value], secs: u64) -> Value {
        self.call("POST", "/timeouts", Some(json!({ "script": secs * 1000 })));
        self.call(
            "POST",
            "/execute/async",
            Some(json!({ "script": script, "args": args })),
        )
    }

    /// The viewport as RGBA pixels (width, height, data).
    pub fn screenshot(&self) -> (u32, u32, Vec<u8>) {
        use base64_decode as b64;
        let png = b64(self.call("GET", "/screenshot", None).as_str().unwrap());
        let img = image::load_from_memory(&png).unwrap().to_rgba8();
        (img.width(), img.height(), img.into_raw())
    }

    /// Presses `key` (a character, or a WebDriver key code such as `\u{e009}` for Control)
    /// with Control held.
    pub fn ctrl(&self, key: &str) {
        let ctrl = "\u{e009}";
        self.call(
            "POST",
            "/actions",
            Some(
                json!({"actions": [{"type": "key", "id": "keyboard", "actions": [
                    {"type": "keyDown", "value": ctrl}, {"type": "keyDown", "value": key},
                    {"type": "keyUp", "value": key}, {"type": "keyUp", "value": ctrl},
                ]}]}),
            ),
        );
    }

    /// Presses and releases `key` (a character, or a WebDriver key code such as `\u{e013}`
    /// for the up arrow).
    pub fn key(&self, key: &str) {
        self.call(
            "POST",
            "/actions",
            Some(
                json!({"actions": [{"type": "key", "id": "keyboard", "actions": [
                    {"type": "keyDown", "value": key}, {"type": "keyUp", "value": key},
                ]}]}),
            ),
        );
    }

    /// A real left-button click at (`x`, `y`) (CSS pixels of the viewport).
    pub fn click(&self, x: f64, y: f64) {
        self.call(
            "POST",
            "/actions",
            Some(json!({"actions": [{
                "type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
                "actions": [
                    {"type": "pointerMove", "duration": 0, "x": x as i64, "y": y as i64},
                    {"type": "pointerDown", "button": 0},
                    {"type": "pointerUp", "button": 0},
                ],
            }]})),
        );
    }

    /// A real left-button drag with the mouse from `from` to `to` (CSS pixels of the
    /// viewport), in `steps` moves.
    pub fn drag(&self, from: (f64, f64), to: (f64, f64), steps: usize) {
        let mut actions = vec![
            json!({"type": "pointerMove", "duration": 0, "x": from.0 as i64, "y": from.1 as i64}),
            json!({"type": "pointerDown", "button": 0}),
        ];
        for k in 1..=steps {
            let t = k as f64 / steps as f64;
            let x = from.0 + t * (to.0 - from.0);
            let y = from.1 + t * (to.1 - from.1);
            actions
                .push(json!({"type": "pointerMove", "duration": 16, "x": x as i64, "y": y as i64}));
        }
        actions.push(json!({"type": "pointerUp", "button": 0}));
        self.call(
            "POST",
            "/actions",
            Some(json!({"actions": [{
                "type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
                "actions": actions,
            }]})),
        );
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let path = format!("/session/{}", self.session);
        let _ = http(self.port, "DELETE", &path, None);
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// Standard base64 (what WebDriver screenshots are), decoded.
fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0);
    for v in s.bytes().filter_map(val) {
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    out
}

/// Serves the files of `root` over HTTP on a free local port (a thread per connection), with
/// the MIME types a browser insists on for modules and WebAssembly.
pub struct StaticServer {
    pub port: u16,
}

impl StaticServer {
    pub fn start(root: &Path) -> StaticServer {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        let root = root.to_path_buf();
        std::thread::spawn(move || {
            for stream in listener.incoming().flatten() {
                let root = root.clone();
                std::thread::spawn(move || serve(stream, &root));
            }
        });
        StaticServer { port }
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://127.0.0.1:{}/{path}", self.port)
    }
}

fn serve(stream: TcpStream, root: &Path) {
    let mut r = BufReader::new(&stream);
    let mut line = String::new();
    if r.read_line(&mut line).is_err() {
        return;
    }
    loop {
        let mut h = String::new();
        if r.read_line(&mut h).map_or(true, |n| n == 0) || h.trim().is_empty() {
            break;
        }
    }
    let path = line.split_whitespace().nth(1).unwrap_or("/");
    let path = path
        .split(['?', '#'])
        .next()
        .unwrap_or("/")
        .trim_start_matches('/');
    let file: PathBuf = if path.is_empty() {
        root.join("index.html")
    } else {
        root.join(path)
    };
    let mut w = &stream;
    let ok = !path.contains("..");
    match std::fs::read(&file) {
        Ok(bytes) if ok => {
            let mime = match file.extension().and_then(|e| e.to_str()) {
                Some("html") => "text/html; charset=utf-8",
                Some("js") => "text/javascript",
                Some("wasm") => "application/wasm",
                Some("png") => "image/png",
                _ => "application/octet-stream",
            };
            let _ = write!(
                w,
                "HTTP/1.1 200 OK\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                bytes.len()
            );
            let _ = w.write_all(&bytes);
        }
        _ => {
            let _ = write!(
                w,
                "HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
            );
        }
    }
}
