#!/usr/bin/env bash
# The whole test suite, from a fresh machine: installs what it needs, then
#  1. builds the kernel and shared crates for the MCU target (thumbv7em-none-eabihf),
#  2. links and runs the no_std/no_main check binary (fails if the kernel needs std or a heap),
#     and links the Cortex-M target harness (mcu-harness/, run under QEMU by scripts/target.sh),
#  3. runs every unit and integration test of the workspace in an optimised profile
#     (the physics and end-to-end tests simulate tens of seconds of a 5.4 km string),
#     with Debian's chromium installed first for the live view's headless-browser test.
set -euo pipefail
cd "$(dirname "$0")/.."

rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 || rustup target add thumbv7em-none-eabihf

echo "== no_std: kernel + shared for thumbv7em-none-eabihf"
cargo build --locked -p drilltwin-kernel -p drilltwin-shared --target thumbv7em-none-eabihf --release
echo "== no_std: check binary (no_std, no_main, no allocator) links and runs"
cargo run --locked -p drilltwin-nostd-check --release
echo "== target harness: the Cortex-M binary links (N = 256, the largest state; the emulated run and its figures: scripts/target.sh)"
cargo build --locked -p drilltwin-mcu --target thumbv7em-none-eabihf --release --features n256

# The live view's test opens the page in a real headless browser (tests/processes/rig_out.rs):
# Debian's chromium. Without one that test fails, saying so; DRILLTWIN_NO_BROWSER=1 opts out.
if [ "${DRILLTWIN_NO_BROWSER:-}" != "1" ] && ! command -v chromium >/dev/null 2>&1; then
  echo "== installing Debian's chromium (the live view's browser test)"
  if command -v apt-get >/dev/null 2>&1; then
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null) \
      || echo "warning: could not install chromium: the browser test will fail (DRILLTWIN_NO_BROWSER=1 opts out)"
  else
    echo "warning: no apt-get to install chromium: the browser test will fail (DRILLTWIN_NO_BROWSER=1 opts out)"
  fi
fi

echo "== tests"
if command -v cargo-nextest >/dev/null 2>&1; then
  cargo nextest run --locked --workspace --cargo-profile test-release --no-fail-fast
  # nextest does not run doctests
  cargo test --locked --workspace --profile test-release --doc
else
  cargo test --locked --workspace --profile test-release --no-fail-fast
fi
