#!/usr/bin/env bash
# Measures the window on this machine (README, "Performance"): idle CPU over 30 s, frame
# interval / draw time / request → frame latency while a servo slider is dragged, and resident
# memory over 10 000 scripted slider changes. Needs Xvfb and xdotool; uses the release binary.
#   benches/window.sh [path/to/peri]
set -euo pipefail
PERI=$(realpath "${1:-target/release/peri}")
D=:${PERI_BENCH_DISPLAY:-97}
TMP=$(mktemp -d)
Xvfb "$D" -screen 0 1400x900x24 -nolisten tcp >/dev/null 2>&1 &
XVFB=$!
APP=
trap 'kill $APP $XVFB 2>/dev/null || true; rm -rf "$TMP"' EXIT
export DISPLAY=$D
for _ in $(seq 50); do xdotool getdisplaygeometry >/dev/null 2>&1 && break; sleep 0.1; done
ticks() { awk '{print $14 + $15}' /proc/"$1"/stat; }
rss_kib() { awk '/VmRSS/ {print $2}' /proc/"$1"/status; }
HZ=$(getconf CLK_TCK)

start_app() {
  (cd "$TMP" && PERI_DIAG=1 exec "$PERI" 2>"$TMP/diag.txt") &
  APP=$!
  W=$(xdotool search --sync --name '^Peri Studio$' | head -1)
  xdotool windowmove "$W" 0 0
  sleep 8 # first snapshot, fonts, shaders
}
# The φR slider: second slider of the left panel, under its label (window coordinates).
SY=102
drag() { # $1 = number of moves, $2 = seconds between moves
  xdotool mousemove --window "$W" 22 $SY mousedown 1
  local args=() i
  for ((i = 0; i < $1; i++)); do
    args+=(mousemove --window "$W" $((28 + (i * 7) % 110)) $SY sleep "$2")
    if ((${#args[@]} > 2000)); then xdotool "${args[@]}"; args=(); fi
  done
  ((${#args[@]})) && xdotool "${args[@]}"
  xdotool mouseup 1
}
quit() { xdotool windowfocus --sync "$W" key ctrl+q; wait $APP || true; }

echo "== idle CPU over 30 s"
start_app
t0=$(ticks $APP); sleep ${IDLE_S:-30}; t1=$(ticks $APP)
echo "idle CPU: $(awk -v a=$t0 -v b=$t1 -v hz=$HZ 'BEGIN {printf "%.2f", (b-a)/hz/30*100}') % of one core"

echo "== dragging φR for 4 s (a move every 10 ms)"
t0=$(ticks $APP)
drag 400 0.01
t1=$(ticks $APP)
quit
echo "CPU while dragging: $(awk -v a=$t0 -v b=$t1 -v hz=$HZ 'BEGIN {printf "%.0f", (b-a)/hz/4*100}') % of one core (approx.)"
cat "$TMP/diag.txt"

echo "== resident memory over 10 000 slider changes"
start_app
r0=$(rss_kib $APP); echo "RSS before: $r0 KiB"
for k in $(seq 10); do
  drag 1000 0.002
  echo "after $((k * 1000)) changes: $(rss_kib $APP) KiB"
done
sleep 3
r1=$(rss_kib $APP)
echo "RSS change: $(awk -v a=$r0 -v b=$r1 'BEGIN {printf "%+.1f", (b-a)/a*100}') %"
quit
echo "(the last 5 s of that run:)"
cat "$TMP/diag.txt"
