#!/usr/bin/env bash
# Bounded coverage-guided fuzzing of every target in fuzz/ (cargo-fuzz, libFuzzer):
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET]      (default 20)
# Installs the nightly toolchain's cargo-fuzz if missing, builds the fuzz crate once, runs each
# target for SECONDS_PER_TARGET s (-max_total_time) on a corpus seeded from fuzz/seeds/, prints
# executions per target (and, for kernel_input, the SurfaceInputs stepped) and fails on the
# first crash (the reproducer is written to fuzz/artifacts/TARGET/).
# Environment: FUZZ_TARGETS="wits0 csv_ingest" to run a subset; FUZZ_CORPUS_DIR (default
# fuzz/corpus) to keep corpora elsewhere; CARGO_TARGET_DIR is honoured.
set -euo pipefail
cd "$(dirname "$0")/.."

SECS="${1:-20}"
TARGETS="${FUZZ_TARGETS:-kernel_input wits0 csv_ingest config_toml recording_reader las_ingest witsml_log csv_mapping}"
CORPUS="${FUZZ_CORPUS_DIR:-$PWD/fuzz/corpus}"

rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz"
  cargo install cargo-fuzz --locked
fi

echo "== build (nightly, libFuzzer, no sanitizer: safe Rust; panics and allocation bounds are asserted)"
(cd fuzz && cargo +nightly fuzz build --sanitizer none --release)
BIN_DIR="${CARGO_TARGET_DIR:-$PWD/fuzz/target}/x86_64-unknown-linux-gnu/release"

status=0
summary=()
for t in $TARGETS; do
  mkdir -p "$CORPUS/$t" "fuzz/artifacts/$t"
  log="$(mktemp)"
  echo "== $t: ${SECS} s"
  set +e
  "$BIN_DIR/$t" -max_total_time="$SECS" -print_final_stats=1 -rss_limit_mb=2048 \
    -artifact_prefix="fuzz/artifacts/$t/" "$CORPUS/$t" "fuzz/seeds/$t" >"$log" 2>&1
  rc=$?
  set -e
  execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)"
  steps="$(grep -o 'inputs stepped [0-9]*' "$log" | grep -o '[0-9]*$' || true)"
  line="$t: ${execs:-?} execs in ${SECS} s"
  [ -n "$steps" ] && line="$line, $steps SurfaceInputs stepped"
  if [ "$rc" -ne 0 ] || grep -q 'Test unit written to' "$log"; then
    line="$line — CRASH (exit $rc)"
    status=1
    grep -E 'panicked|ERROR|SUMMARY|Test unit written' "$log" | head -20
  fi
  echo "$line"
  summary+=("$line")
  rm -f "$log"
done

echo "== fuzz summary"
printf '%s\n' "${summary[@]}"
exit "$status"
