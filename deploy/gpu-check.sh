#!/usr/bin/env bash
# On a machine with a GPU: the wgpu equivalence tests on its adapter, then
# `mst bench` on both backends, and the CPU:GPU ratio of each figure.
#
#   deploy/gpu-check.sh [BIN_DIR]
#
# BIN_DIR holds `mst` and the engine's test binary `mst-lib-tests` (default
# target/release; `cargo test -p mst-worker --lib --release --no-run` builds
# the latter, this script copies it there when cargo is at hand). Nothing is
# fetched: a machine without network runs what was carried to it. The OCR
# figures need the models (MST_MODELS); the CUDA execution provider needs
# the GPU build of ONNX Runtime (deploy/models.sh --gpu) and the CUDA
# libraries; without them the script says what it could not run.
set -uo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-target/release}
out=$(mktemp -d)
status=0

if [ ! -x "$BIN/mst-lib-tests" ] && command -v cargo >/dev/null; then
  exe=$(cargo test -p mst-worker --lib --release --no-run --message-format=json 2>/dev/null \
    | sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -1)
  [ -n "$exe" ] && cp "$exe" "$BIN/mst-lib-tests"
fi

echo "== adapters"
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
if command -v vulkaninfo >/dev/null; then vulkaninfo --summary 2>/dev/null | grep -E "deviceName|deviceType"; fi

echo "== equivalence tests (wgpu against the CPU backend, on the best adapter)"
if [ -x "$BIN/mst-lib-tests" ]; then
  CI=1 "$BIN/mst-lib-tests" render::gpu --test-threads 1 || status=1
else
  echo "could not run: no $BIN/mst-lib-tests and no cargo to build it"
  status=1
fi

echo "== bench"
for backend in cpu wgpu; do
  echo "-- --backend $backend"
  "$BIN/mst" bench --backend "$backend" --runs "${MST_GPU_CHECK_RUNS:-5}" 2>&1 | grep -v XDG_RUNTIME | tee "$out/$backend.txt"
done

echo "== CPU:GPU (median over median; above 1 the GPU is faster)"
figure() { # file, pattern: the first number after "median" (or the ms figure) on the line
  grep -m1 -- "$2" "$1" | sed -n 's/.*median[^0-9]*\([0-9.]*\) ms.*/\1/p; t; s/.* \([0-9.][0-9.]*\) ms\b.*/\1/p' | head -1
}
for pattern in "one candidate, one core" "  render " "  backward " "OCR off" "OCR on (every 10)" "candidates on"; do
  c=$(figure "$out/cpu.txt" "$pattern"); g=$(figure "$out/wgpu.txt" "$pattern")
  if [ -n "$c" ] && [ -n "$g" ]; then
    awk -v p="$pattern" -v c="$c" -v g="$g" 'BEGIN { printf "%-28s cpu %9.1f ms  wgpu %9.1f ms  ratio %.2f\n", p, c, g, c / g }'
  else
    echo "$pattern: not measured"
  fi
done
grep -h "OCR execution provider" "$out/wgpu.txt" || echo "OCR execution provider: no OCR session ran (models missing?)"
exit $status
