#!/usr/bin/env bash
# Every test of Peri Studio, with its own set-up: what the tests need and is missing is installed
# (the system packages when run as root with apt-get, otherwise the one command to run is
# printed), then the browser build is made, `cargo test --release` runs every test of the
# crate, and the Python package is built and tested in a virtual environment under target/.
#
#   ./test.sh                  # everything
#   ./test.sh -- window_e2e    # arguments after `--` go to `cargo test --release`
#
# A test whose tool is still missing fails when CI is set (CI=true) and is skipped, loudly,
# elsewhere.
set -euo pipefail
cd "$(dirname "$0")"

export PATH="${CARGO_HOME:-$HOME/.cargo}/bin:$PATH"
say() { printf 'test.sh: %s\n' "$*" >&2; }

# --- System packages: the software Vulkan driver (rendering), ffmpeg (MP4), Xvfb, xdotool and
# ImageMagick (the window's end-to-end test), Chromium and its WebDriver (the page's tests).
# A package is wanted when the file or command it provides is missing.
missing=()
want() { # want PACKAGE TEST...: PACKAGE is missing when every TEST fails
  local pkg=$1
  shift
  for t in "$@"; do
    if [[ $t == /* ]]; then compgen -G "$t" >/dev/null && return 0; else command -v "$t" >/dev/null && return 0; fi
  done
  missing+=("$pkg")
}
want mesa-vulkan-drivers '/usr/share/vulkan/icd.d/lvp_icd*.json'
want libvulkan1 '/usr/lib/*/libvulkan.so.1' '/usr/lib/libvulkan.so.1'
want ffmpeg ffmpeg
want xvfb Xvfb
want xdotool xdotool
want imagemagick import
want chromium chromium
want chromium-driver chromedriver
# Python 3 with venv (the Python package's tests).
if ! command -v python3 >/dev/null; then
  missing+=(python3 python3-venv)
elif ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
  missing+=(python3-venv)
fi
if ((${#missing[@]})); then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    say "installing ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    say "missing system packages; install them with:"
    printf '\n    sudo apt-get install -y --no-install-recommends %s\n\n' "${missing[*]}" >&2
    say "the tests that need them are skipped (they fail when CI is set)"
  fi
fi

# --- The browser build: the wasm target and wasm-bindgen-cli at exactly Cargo.lock's version.
rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || rustup target add wasm32-unknown-unknown
want_bg=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"$/\1/p')
if [ "$(wasm-bindgen --version 2>/dev/null | cut -d' ' -f2)" != "$want_bg" ]; then
  say "installing wasm-bindgen-cli $want_bg (once, about 3 minutes)"
  # --locked first; where the registry lacks one of its pinned dependencies, the newest
  # compatible ones. No debug info and no LTO: the tool runs for seconds, it builds faster.
  export CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_LTO=false
  cargo install -q --locked wasm-bindgen-cli --version "$want_bg" \
    || cargo install -q wasm-bindgen-cli --version "$want_bg"
  unset CARGO_PROFILE_RELEASE_DEBUG CARGO_PROFILE_RELEASE_LTO
fi
./web/build.sh

# --- Every test of the Rust crate.
[ "${1:-}" = "--" ] && shift
cargo test --release "$@"

# --- The Python package (python/): its wheel built by maturin into a virtual environment under
# target/ with what the tests need (python/requirements-test.txt), its tests (among them a real
# Dask cluster on 127.0.0.1) and the design study of examples/. Not run when arguments choose
# some Rust tests.
if (($#)); then
  say "the Python tests are not run when arguments choose tests (run ./test.sh alone for all)"
  exit 0
fi
if ! command -v python3 >/dev/null || ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
  if [ -n "${CI:-}" ]; then
    say "FAILED: python3 with venv is missing (CI requires the Python tests)"
    exit 1
  fi
  say "SKIPPED: the Python tests (python3 with venv is missing; see above)"
  exit 0
fi
venv=target/python-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
say "installing the Python test requirements into $venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check -r python/requirements-test.txt
say "building the peri wheel (maturin, release profile)"
# A folder of its own, emptied first: exactly one wheel in it is the one just built.
rm -rf target/python-wheel
VIRTUAL_ENV="$PWD/$venv" "$venv/bin/maturin" build --release -q -m python/Cargo.toml -o target/python-wheel
"$venv/bin/python" -m pip install -q --disable-pip-version-check --force-reinstall --no-deps \
  target/python-wheel/peri-*.whl
PERI_BIN="$PWD/target/release/peri" "$venv/bin/python" -m pytest -q python/tests
"$venv/bin/python" examples/design_study.py --out target/design-study
