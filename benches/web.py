#!/usr/bin/env python3
"""Measures the page in headless Chromium with software WebGL (SwiftShader), as the README and
web/README.md report it: the first frame with a pose after load, and the frame rate while the
left servo's slider is dragged, with the CPU time per frame of the browser's GPU process (where
SwiftShader draws) and of the page's renderer process.

    ./web/build.sh && python3 benches/web.py [--site target/web] [--runs 5] [--moves 200]

Starts its own static server and chromedriver (`apt-get install chromium chromium-driver`).
Each run loads the page afresh, waits for the first frame with a pose, lets the first passes of
the plot panel finish, then drags φL back and forth along its slider twice: with WebDriver
pointer moves (25 ms apart; each waits for the browser to take it) and with mouse events
dispatched in the page every 8 ms for 5 s (as a 125 Hz mouse sends them, whether or not a frame
is drawn). The frame rate is the page's frames (`peri_state().frames`) over the drag's wall
time. The machine's speed varies from minute to minute, so give several runs and read the
median.
"""
import argparse, functools, http.server, json, os, re, socket, statistics, subprocess
import threading, time, urllib.request

ap = argparse.ArgumentParser()
ap.add_argument("--site", default="target/web")
ap.add_argument("--runs", type=int, default=5)
ap.add_argument("--moves", type=int, default=200)
ap.add_argument("--chromium", default="/usr/bin/chromium")
ap.add_argument("--chromedriver", default="chromedriver")
a = ap.parse_args()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


handler = functools.partial(Quiet, directory=a.site)
server = http.server.ThreadingHTTPServer(("127.0.0.1", free_port()), handler)
threading.Thread(target=server.serve_forever, daemon=True).start()
url = f"http://127.0.0.1:{server.server_port}/"
dport = free_port()
driver = subprocess.Popen([a.chromedriver, f"--port={dport}"], stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL)


def call(method, path, body=None):
    req = urllib.request.Request(f"http://127.0.0.1:{dport}{path}", method=method,
                                 data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=300) as r:
        return json.loads(r.read())["value"]


def chromium_cpu():
    """CPU ticks of each Chromium process by its type (gpu-process, renderer, …)."""
    out = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = open(f"/proc/{pid}/cmdline").read().replace("\0", " ")
            # Its processes run the distribution's binary (/usr/lib/chromium/chromium).
            if "chromium" not in cmd.split(" ")[0]:
                continue
            stat = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
            kind = re.search(r"--type=([a-z-]+)", cmd)
            out[pid] = (kind.group(1) if kind else "browser", int(stat[11]) + int(stat[12]))
        except OSError:
            pass
    return out


# A drag of φL's slider by mouse events at 125 Hz for 5 s; returns [frames, seconds].
MOUSE = """const done = arguments[arguments.length - 1];
const c = document.getElementById('peri');
const x = i => 16 + Math.abs((3 * i) % 216 - 108);
const pointer = (type, i, buttons) => new PointerEvent(type, {clientX: x(i), clientY: 53,
  button: 0, buttons, bubbles: true, pointerType: 'mouse', isPrimary: true, pointerId: 1});
c.dispatchEvent(pointer('pointerdown', 0, 1));
let i = 0;
const f0 = window.peri_state().frames, t0 = performance.now();
const timer = setInterval(() => { i++; c.dispatchEvent(new MouseEvent('mousemove',
  {clientX: x(i), clientY: 53, buttons: 1, bubbles: true})); }, 8);
setTimeout(() => {
  clearInterval(timer);
  const frames = window.peri_state().frames - f0, s = (performance.now() - t0) / 1e3;
  c.dispatchEvent(pointer('pointerup', i, 0));
  done([frames, s]);
}, 5000);"""


def run():
    caps = {"capabilities": {"alwaysMatch": {"timeouts": {"script": 60000}, "goog:chromeOptions": {
        "binary": a.chromium, "args": ["--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                                       "--enable-unsafe-swiftshader", "--window-size=1280,800"]}}}}
    s = call("POST", "/session", caps)["sessionId"]
    ev = lambda js: call("POST", f"/session/{s}/execute/sync", {"script": js, "args": []})
    try:
        t0 = time.time()
        call("POST", f"/session/{s}/url", {"url": url})
        while time.time() - t0 < 60:
            st = ev("return window.peri_state ? window.peri_state() : null")
            if st and st.get("frames", 0) > 1 and st.get("heading_deg") is not None:
                break
            time.sleep(0.05)
        first = time.time() - t0
        time.sleep(4)
        # φL's slider: the first control of the left panel.
        moves = [{"type": "pointerMove", "duration": 0, "x": 14, "y": 53},
                 {"type": "pointerDown", "button": 0}]
        # Back and forth inside the slider (16..124 px): every move changes the angle.
        moves += [{"type": "pointerMove", "duration": 25, "x": 16 + abs((3 * i) % 216 - 108),
                   "y": 53} for i in range(a.moves)]
        moves.append({"type": "pointerUp", "button": 0})
        f0 = ev("return window.peri_state().frames")
        c0, t1 = chromium_cpu(), time.time()
        call("POST", f"/session/{s}/actions", {"actions": [{
            "type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
            "actions": moves}]})
        c1, t2 = chromium_cpu(), time.time()
        frames = ev("return window.peri_state().frames") - f0
        hz = os.sysconf("SC_CLK_TCK")
        ms = lambda kind: sum(t - c0[p][1] for p, (k, t) in c1.items()
                              if k == kind and p in c0) * 1e3 / hz / max(frames, 1)
        mouse = call("POST", f"/session/{s}/execute/async", {"script": MOUSE, "args": []})
        return first, frames / (t2 - t1), ms("gpu-process"), ms("renderer"), mouse[0] / mouse[1]
    finally:
        call("DELETE", f"/session/{s}")


try:
    for _ in range(50):
        try:
            call("GET", "/status")
            break
        except OSError:
            time.sleep(0.1)
    results = []
    for i in range(a.runs):
        r = run()
        results.append(r)
        print(f"run {i + 1}: first frame {r[0]:.2f} s, dragging {r[1]:.1f} frames/s by WebDriver "
              f"(CPU per frame: GPU process {r[2]:.0f} ms, page {r[3]:.0f} ms), "
              f"{r[4]:.1f} frames/s by 125 Hz mouse events", flush=True)
    med = [statistics.median(r[k] for r in results) for k in range(5)]
    span = lambda k: f"{min(r[k] for r in results):.1f}–{max(r[k] for r in results):.1f}"
    print(f"median of {a.runs}: first frame {med[0]:.2f} s; dragging {med[1]:.1f} frames/s by "
          f"WebDriver ({span(1)}; GPU process {med[2]:.0f} ms, page {med[3]:.0f} ms per frame), "
          f"{med[4]:.1f} by mouse events ({span(4)})")
finally:
    driver.terminate()
    server.shutdown()
