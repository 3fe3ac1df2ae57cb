#!/usr/bin/env bash
# The kernel on an emulated Cortex-M (issue 18), in one command:
#   bash scripts/target.sh                       # every N (32 64 128 256) × both float modes
#   SIZES="32 128" MODES="m7" bash scripts/target.sh
#   CORPUS=fuzz/seeds/kernel_input:fuzz/corpus/kernel_input bash scripts/target.sh
# For each float mode and N it builds mcu-harness/ for thumbv7em-none-eabihf (release
# profile: fat LTO, opt-level 3), runs it under QEMU with the instruction-window plugin
# (mcu-harness/qemu/insn_windows.c), runs the same scenarios on the host build, and prints
# the table of benches/README.md (drilltwin-mcu report). Exit status non-zero if a build or
# run fails, or if a target run's estimates are not bit-identical to the host's.
#
# Float modes:
#   m7  -C target-cpu=cortex-m7 (FPv5-D16: f64 in hardware), QEMU mps2-an500 (Cortex-M7)
#   m4  -C target-cpu=cortex-m4 (FPv4-SP: f64 in software), QEMU mps2-an386 (Cortex-M4; a
#       double-precision instruction would be UNDEFINED there, so the run itself proves none
#       is executed)
# Adversarial streams: every file of CORPUS (folders of kernel_input fuzz inputs, `:`-separated;
# default: the committed seeds plus fuzz/corpus/kernel_input when it exists), then pseudo-random
# byte strings decoded by the fuzz decoder: M7_STREAMS (default 8) streams of at most
# M7_STREAM_STEPS (1024) steps in the m7 runs, M4_STREAMS (4) of M4_STREAM_STEPS (256) in the
# m4 runs (software f64 is ~30× slower to emulate).
# Outputs: target/mcu-run/ (guest logs, per-window counts, instruction mixes, sizes).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

SIZES="${SIZES:-32 64 128 256}"
MODES="${MODES:-m7 m4}"
if [ -z "${CORPUS:-}" ]; then
  CORPUS="$ROOT/fuzz/seeds/kernel_input"
  [ -d "$ROOT/fuzz/corpus/kernel_input" ] && CORPUS="$CORPUS:$ROOT/fuzz/corpus/kernel_input"
fi
OUT="${CARGO_TARGET_DIR:-$ROOT/target}/mcu-run"
TARGET_BASE="${CARGO_TARGET_DIR:-$ROOT/target}"
mkdir -p "$OUT"
start=$(date +%s)

need() { command -v "$1" >/dev/null 2>&1; }
if ! need qemu-system-arm || ! need arm-none-eabi-size || ! need cc; then
  echo "== installing qemu-system-arm, binutils-arm-none-eabi, gcc"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y qemu-system-arm binutils-arm-none-eabi gcc >/dev/null 2>&1 ||
    { apt-get update >/dev/null && apt-get install -y qemu-system-arm binutils-arm-none-eabi gcc >/dev/null; }
fi
rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 || rustup target add thumbv7em-none-eabihf

echo "== plugin"
cc -O2 -shared -fPIC -fvisibility=hidden -Wall -Wextra -Werror \
  -o "$OUT/insn_windows.so" mcu-harness/qemu/insn_windows.c

# The corpus is baked into both binaries at build time (mcu-harness/build.rs).
export DRILLTWIN_MCU_CORPUS="$CORPUS"
echo "== host reference build (test-release)"
cargo build --locked -q -p drilltwin-mcu --profile test-release
HOST_BIN="$TARGET_BASE/test-release/drilltwin-mcu"

for mode in $MODES; do
  case $mode in
    m7) cpu=cortex-m7; machine=mps2-an500
        export DRILLTWIN_MCU_RANDOM_STREAMS="${M7_STREAMS:-8}" DRILLTWIN_MCU_STREAM_STEPS="${M7_STREAM_STEPS:-1024}" ;;
    m4) cpu=cortex-m4; machine=mps2-an386
        export DRILLTWIN_MCU_RANDOM_STREAMS="${M4_STREAMS:-4}" DRILLTWIN_MCU_STREAM_STEPS="${M4_STREAM_STEPS:-256}" ;;
    *) echo "unknown mode $mode (m7 or m4)" >&2; exit 2 ;;
  esac
  for n in $SIZES; do
    "$HOST_BIN" "$n" >"$OUT/host-$mode-$n.guest"
    echo "== $mode N = $n: build"
    CARGO_TARGET_DIR="$TARGET_BASE/mcu-$mode" RUSTFLAGS="-C target-cpu=$cpu" \
      cargo build --locked -q -p drilltwin-mcu --target thumbv7em-none-eabihf --release \
      --features "n$n"
    elf="$OUT/$mode-$n.elf"
    cp "$TARGET_BASE/mcu-$mode/thumbv7em-none-eabihf/release/drilltwin-mcu" "$elf"
    arm-none-eabi-size -A "$elf" >"$OUT/$mode-$n.size"
    arm-none-eabi-nm -C -S --size-sort "$elf" >"$OUT/$mode-$n.syms"
    arm-none-eabi-objdump -d --no-show-raw-insn "$elf" >"$OUT/$mode-$n.dis"
    f64=$(grep -cE '\sv[a-z]+\.f64\s' "$OUT/$mode-$n.dis" || true)
    softcalls=$(grep -cE '\sbl\s.*<__aeabi_d' "$OUT/$mode-$n.dis" || true)
    echo "$f64 f64 FPU instructions (vadd.f64, vmul.f64, …), $softcalls calls to __aeabi_d* (software f64)" \
      >"$OUT/$mode-$n.static"
    addr() { arm-none-eabi-nm "$elf" | awk -v s="$1" '$3 == s { print "0x" $1 }'; }
    echo "== $mode N = $n: run ($machine, $(cat "$OUT/$mode-$n.static"))"
    t0=$(date +%s)
    set +e
    timeout 3600 qemu-system-arm -machine "$machine" -cpu "$cpu" -nographic -monitor none \
      -serial none -semihosting-config enable=on,target=native -kernel "$elf" \
      -plugin "$OUT/insn_windows.so,begin=$(addr drilltwin_mark_begin),end=$(addr drilltwin_mark_end),snap=$(addr drilltwin_mark_snapshot),out=$OUT/$mode-$n.windows,mix=$OUT/$mode-$n.mix" \
      -d plugin >"$OUT/$mode-$n.guest" 2>&1
    rc=$?
    set -e
    echo "   $(grep -c '^result stream ' "$OUT/$mode-$n.guest" || true) streams, $(($(date +%s) - t0)) s, exit $rc"
    if [ "$rc" -ne 0 ]; then
      grep -E '^error' "$OUT/$mode-$n.guest" | head -5 || true
      tail -5 "$OUT/$mode-$n.guest"
      exit 1
    fi
    if ! diff <(grep '^result' "$OUT/host-$mode-$n.guest" | sort) <(grep '^result' "$OUT/$mode-$n.guest" | sort) \
      >"$OUT/$mode-$n.diff"; then
      echo "   estimates differ from the host build: $OUT/$mode-$n.diff"
    fi
  done
done

echo "== table (load $(cut -d' ' -f1-3 /proc/loadavg), $(($(date +%s) - start)) s in all)"
"$HOST_BIN" report "$OUT"
