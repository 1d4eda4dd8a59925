#!/usr/bin/env python3
"""Smoke test of the browser build in headless Chromium, through chromedriver's WebDriver API.

    ./web/build.sh && python3 -m http.server -d target/web 8000 &
    chromedriver --port=9515 &
    python3 web/smoke.py [--url http://localhost:8000/] [--out /tmp/peri-web.png]

Loads the page with software WebGL (SwiftShader), waits for the studio to start, drags the
left servo's slider (a burst of requests to the model, which runs between frames), saves a
screenshot, and fails if the page said it could not start or panicked. Prints the frames the
page named as slow (over 50 ms).
"""
import argparse, base64, json, sys, time, urllib.request

ap = argparse.ArgumentParser()
ap.add_argument("--url", default="http://localhost:8000/")
ap.add_argument("--driver", default="http://127.0.0.1:9515")
ap.add_argument("--out", default="/tmp/peri-web.png")
ap.add_argument("--chromium", default="/usr/bin/chromium")
ap.add_argument("--webgpu", action="store_true",
                help="offer WebGPU on SwiftShader's Vulkan (else the page falls back to WebGL2)")
a = ap.parse_args()
webgpu = ["--enable-unsafe-webgpu", "--use-webgpu-adapter=swiftshader",
          "--enable-features=Vulkan"] if a.webgpu else []


def call(method, path, body=None):
    req = urllib.request.Request(a.driver + path, method=method,
                                 data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=120) as r:
        return json.loads(r.read())["value"]


caps = {"capabilities": {"alwaysMatch": {
    "goog:chromeOptions": {"binary": a.chromium, "args": [
        # Software WebGL2 in headless Chrome needs both SwiftShader flags.
        "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader", "--window-size=1280,800"] + webgpu},
    "goog:loggingPrefs": {"browser": "ALL"}}}}
session = call("POST", "/session", caps)["sessionId"]
console = []


def drain():
    for e in call("POST", f"/session/{session}/se/log", {"type": "browser"}):
        console.append(e)
        print(f"  console {e['level']}: {e['message'][:300]}")


def pointer(actions):
    call("POST", f"/session/{session}/actions", {"actions": [{
        "type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"},
        "actions": actions}]})


failed = []
try:
    t0 = time.time()
    call("POST", f"/session/{session}/url", {"url": a.url})
    shown = ""
    while time.time() - t0 < 60:
        shown = call("POST", f"/session/{session}/execute/sync", {
            "script": "const m = document.getElementById('message');"
                      "return m.style.display == 'none' ? '' : m.textContent;", "args": []})
        if shown == "":
            break
        time.sleep(0.2)
    print(f"page: {'started' if shown == '' else shown!r} after {time.time() - t0:.1f} s")
    if shown != "":
        failed.append(f"did not start: {shown}")
    time.sleep(2)
    drain()
    # φL's slider is the first control of the left panel.
    drag = [{"type": "pointerMove", "duration": 0, "x": 14, "y": 53},
            {"type": "pointerDown", "button": 0}]
    drag += [{"type": "pointerMove", "duration": 25, "x": 14 + 3 * i, "y": 53}
             for i in range(40)]
    drag.append({"type": "pointerUp", "button": 0})
    t1 = time.time()
    pointer(drag)
    print(f"slider drag: {time.time() - t1:.1f} s")
    time.sleep(3)
    drain()
    png = call("GET", f"/session/{session}/screenshot")
    with open(a.out, "wb") as f:
        f.write(base64.b64decode(png))
    print(f"screenshot: {a.out}")
finally:
    call("DELETE", f"/session/{session}")

for e in console:
    m = e["message"]
    if "panicked" in m or "Peri Studio stopped" in m or "cannot start" in m:
        failed.append(m)
slow = [e["message"] for e in console if "slow frame" in e["message"]]
print(f"slow frames: {len(slow)}")
if failed:
    print("FAILED:", *failed, sep="\n  ")
    sys.exit(1)
