#!/bin/sh
# Builds Peri Studio for the browser into target/web (index.html, peri.js, peri_bg.wasm).
#   rustup target add wasm32-unknown-unknown
#   cargo install --locked wasm-bindgen-cli --version <the wasm-bindgen version in Cargo.lock>
# Serve it with e.g. `python3 -m http.server -d target/web 8000`.
set -eu
cd "$(dirname "$0")/.."
target_dir="${CARGO_TARGET_DIR:-target}"
out="${OUT_DIR:-target/web}"
want=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"$/\1/p')
have=$(wasm-bindgen --version 2>/dev/null | cut -d' ' -f2 || true)
if [ "$want" != "$have" ]; then
    echo "build.sh: wasm-bindgen $want is needed (found: ${have:-none}):" >&2
    echo "  cargo install --locked wasm-bindgen-cli --version $want" >&2
    exit 1
fi
# The library as a cdylib for this build only: natively it stays an rlib (no shared library
# linked on every build). No debug info in the page; whole-program (fat) LTO makes the module
# about 0.9 MB smaller (0.4 MB gzipped) for a longer link — CARGO_PROFILE_RELEASE_LTO=false
# ./web/build.sh for quick rebuilds while working on the page.
CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_LTO="${CARGO_PROFILE_RELEASE_LTO:-fat}" \
    cargo rustc --release --lib --target wasm32-unknown-unknown --crate-type cdylib
mkdir -p "$out"
wasm-bindgen --target web --no-typescript --out-dir "$out" --out-name peri \
    "$target_dir/wasm32-unknown-unknown/release/peri.wasm"
cp web/index.html web/fit-worker.js "$out/"
wasm=$(wc -c < "$out/peri_bg.wasm")
gz=$(gzip -9 -c "$out/peri_bg.wasm" | wc -c)
echo "build.sh: $out/peri_bg.wasm: $wasm bytes ($gz gzipped)"
