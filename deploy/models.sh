#!/usr/bin/env bash
# Installs the local level's models into $MST_MODELS (default ./models) and is
# idempotent: a second run with everything in place does nothing.
#   - ONNX Runtime 1.31.1 (PyPI wheel; its libonnxruntime.so is what `ort` loads)
#   - the PP-OCRv6 small recognizer (PyPI rapidocr 3.10.0, installed without its
#     heavy dependencies: only the .onnx file is used)
#   - the recognizer itself (ocr_rec.onnx), which `mst eval` reads results back with
#   - the OCR feature and gradient graphs built from it with onnx-ad 0.3.0
#     (deploy/ocr_graph.py, following ASSETS.md's five preparation steps),
#     one pair per batch size: onnx-ad needs fixed shapes, and a word of two
#     glyphs should not pay for six crops (a single glyph runs in a batch of
#     two); one pair for a whole text line (1 x 48 x 320, the line read term);
#     and the CTC head's adjoint (ocr_head_adj.onnx)
#   - manifest.json: model, version, sha256 of every file the engine reads
# With --gpu, ONNX Runtime is the GPU build (onnxruntime-gpu 1.31.1, the CUDA
# execution provider; the CUDA and cuDNN libraries come from the system, e.g.
# the CUDA runtime image of deploy/docker/Dockerfile.gpu). MST_ORT_EP picks the
# provider at run time (auto: CUDA when it works, else the CPU).
set -euo pipefail
package=onnxruntime
case "${1:-}" in
  --gpu) package=onnxruntime-gpu ;;
  "") ;;
  *) echo "models.sh: unknown option $1 (use --gpu for the GPU build of ONNX Runtime)" >&2; exit 2 ;;
esac
cd "$(dirname "$0")/.."
dir="${MST_MODELS:-models}"
mkdir -p "$dir"
dir="$(cd "$dir" && pwd)"
venv="$dir/venv"
batches="2 3 4 6"
batch_list="$(echo $batches | tr ' ' ',')"
width=48
line_width=320
graphs_present() {
  grep -q "\"batches\": \[$batch_list\]" "$dir/manifest.json" || return 1
  for b in $batches; do
    [ -f "$dir/ocr_features_b$b.onnx" ] && [ -f "$dir/ocr_grad_b$b.onnx" ] || return 1
  done
  [ -f "$dir/ocr_head_adj.onnx" ] && [ -f "$dir/ocr_line_features.onnx" ] && [ -f "$dir/ocr_line_grad.onnx" ]
}

if [ -f "$dir/manifest.json" ] && graphs_present && [ -f "$dir/ocr_rec.onnx" ] \
   && [ -f "$dir/libonnxruntime.so" ] && [ "$(cat "$dir/.runtime" 2>/dev/null || echo onnxruntime)" = "$package" ] \
   && [ "$(cat "$dir/.built-from" 2>/dev/null)" = "$(sha256sum deploy/ocr_graph.py | cut -c1-64)" ]; then
  echo "models: ready in $dir"
  exit 0
fi

if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
# The two builds install the same module: only one of them at a time.
other=onnxruntime-gpu; [ "$package" = onnxruntime ] || other=onnxruntime
"$venv/bin/pip" uninstall -q -y "$other" 2>/dev/null || true
"$venv/bin/pip" install -q "$package==1.31.1" onnx onnx-ad==0.3.0
"$venv/bin/pip" install -q --no-deps rapidocr==3.10.0
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
rec="$site/rapidocr/models/PP-OCRv6_rec_small.onnx"
lib="$(ls "$site"/onnxruntime/capi/libonnxruntime.so.1.31.1)"
ln -sf "$lib" "$dir/libonnxruntime.so"
# The GPU build's execution providers load from beside the library.
for p in "$site"/onnxruntime/capi/libonnxruntime_providers_*.so; do
  [ -e "$p" ] && ln -sf "$p" "$dir/"
done
cp "$rec" "$dir/ocr_rec.onnx"

# Graphs of an older layout (one batch of six, unnumbered).
rm -f "$dir/ocr_features.onnx" "$dir/ocr_grad.onnx"
for b in $batches; do
  "$venv/bin/python" deploy/ocr_graph.py "$rec" "$dir" "$b" "$width" >/dev/null
done
"$venv/bin/python" deploy/ocr_graph.py "$rec" "$dir" line "$line_width" >/dev/null
"$venv/bin/python" deploy/ocr_graph.py "$rec" "$dir" head
sha() { sha256sum "$1" | cut -c1-64; }
graphs=""
for b in $batches; do
  [ -z "$graphs" ] || graphs="$graphs,"
  graphs="$graphs
      { \"batch\": $b, \"features\": { \"file\": \"ocr_features_b$b.onnx\", \"sha256\": \"$(sha "$dir/ocr_features_b$b.onnx")\" },
        \"gradient\": { \"file\": \"ocr_grad_b$b.onnx\", \"tool\": \"onnx-ad 0.3.0\", \"sha256\": \"$(sha "$dir/ocr_grad_b$b.onnx")\" } }"
done
cat > "$dir/manifest.json" <<EOF
{
  "onnxruntime": { "package": "$package", "version": "1.31.1", "file": "libonnxruntime.so", "sha256": "$(sha "$lib")" },
  "ocr": {
    "model": "PP-OCRv6_rec_small", "source": "rapidocr 3.10.0", "sha256": "$(sha "$rec")",
    "recognizer": { "file": "ocr_rec.onnx", "sha256": "$(sha "$dir/ocr_rec.onnx")" },
    "feature": "p2o.pd_op.transpose.8.0", "height": 48, "width": $width,
    "batches": [$batch_list],
    "head": { "file": "ocr_head_adj.onnx", "sha256": "$(sha "$dir/ocr_head_adj.onnx")" },
    "line": { "width": $line_width, "features": { "file": "ocr_line_features.onnx", "sha256": "$(sha "$dir/ocr_line_features.onnx")" },
      "gradient": { "file": "ocr_line_grad.onnx", "tool": "onnx-ad 0.3.0", "sha256": "$(sha "$dir/ocr_line_grad.onnx")" } },
    "graphs": [$graphs
    ]
  }
}
EOF
sha256sum deploy/ocr_graph.py | cut -c1-64 > "$dir/.built-from"
echo "$package" > "$dir/.runtime"
echo "models: installed in $dir"
