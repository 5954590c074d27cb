#!/bin/bash
# fit_scene's --segmenter: the same JSON lines from the scene's labels, from the DepthSegmenter and from an ONNX
# network, --distances, and clear errors for bad arguments.   fit_scene_segmenters.sh FIT_SCENE SOURCE_DIR SHARED_DIR
set -u
fit_scene=$1 src=$2 shared=$3
scene=$shared/data/boxes/6dof_sugar
if [ ! -d "$scene" ]; then
  echo "skipped: $scene is absent (../shared is not beside this clone)"
  exit 77
fi
fail() { echo "FAIL: $*"; exit 1; }
catalog=$shared/data/boxes/catalog.yaml

out=$("$fit_scene" --catalog "$catalog" "$scene") || fail "labels: exit $?"
echo "labels: $out"
echo "$out" | grep -q '"class": "004_sugar_box".*"pose": \[' || fail "labels: no fitted sugar box"

out=$("$fit_scene" --catalog "$catalog" --segmenter depth "$scene") || fail "depth: exit $?"
echo "depth: $out"
# The DepthSegmenter names the box by its face sizes alone and the chain fits it.
echo "$out" | grep -q '"class": "004_sugar_box".*"pose": \[' || fail "depth: no fitted sugar box"

# A network that detects nothing of use here still runs end to end: exit 0, JSON lines or none.
out=$("$fit_scene" --catalog "$catalog" --segmenter onnx --model "$src/test/fixtures/onnx/tiny_conv_yolov8_det.onnx" \
  --input-size 64 "$scene" 2>&1) && echo "onnx: ${out:-(no instance)}" || fail "onnx: exit $?: $out"

# --distances: one BoxDepth line per instance, the sugar box's front 0.4-0.55 m away (its centre is at 0.52 m).
out=$("$fit_scene" --catalog "$catalog" --distances "$scene") || fail "distances: exit $?"
line=$(echo "$out" | grep '"distance"') || fail "distances: no distance line: $out"
echo "distances: $line"
echo "$line" | grep -q '"id": 1, "class": "004_sugar_box", "distance": 0\.4[0-9]*.*"method": "robust_mask", "status": "ok"' \
  || echo "$line" | grep -q '"distance": 0\.5[0-4][0-9]*' || fail "distances: not the sugar box at 0.4-0.55 m: $line"

err=$("$fit_scene" --catalog "$catalog" --segmenter nets "$scene" 2>&1); rc=$?
[ $rc -eq 2 ] && echo "$err" | grep -q "must be labels, depth or onnx" || fail "bad --segmenter: rc $rc: $err"
err=$("$fit_scene" --catalog "$catalog" --segmenter onnx "$scene" 2>&1); rc=$?
[ $rc -eq 2 ] && echo "$err" | grep -q "needs --model" || fail "onnx without a model: rc $rc: $err"
err=$("$fit_scene" --catalog "$catalog" --segmenter onnx --model /nonexistent.onnx "$scene" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$err" | grep -q "/nonexistent.onnx" || fail "missing model: rc $rc: $err"
echo "ok"
