#!/bin/bash
# export_dataset writes the YOLO segmentation layout: images/{train,val}, labels/{train,val} with one normalised
# polygon a line, data.yaml naming the catalog's classes.   export_dataset.sh EXPORT_DATASET
set -u
tool=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$tool" --scene cabinet_row --frames 5 --val-every 5 --out "$out" --vary-colours 0.1 --vary-lighting 0.2 \
  --image-noise 2 || fail "exit $?"
[ "$(ls "$out"/images/train | wc -l)" -eq 4 ] || fail "4 training images expected: $(ls "$out"/images/train)"
[ -f "$out"/images/val/cabinet_row_4.png ] || fail "no validation image"
[ -f "$out"/labels/val/cabinet_row_4.txt ] || fail "no validation labels"
grep -q "^names:" "$out"/data.yaml && grep -q "0: cabinet_large" "$out"/data.yaml || fail "data.yaml: $(cat "$out"/data.yaml)"
# Every label line: a class index of the catalog, then at least 3 points, all in [0, 1].
lines=$(cat "$out"/labels/*/*.txt | wc -l)
[ "$lines" -ge 5 ] || fail "only $lines polygons in 5 frames of the cabinet row"
awk '{ if (NF < 7 || NF % 2 == 0 || $1 !~ /^[0-4]$/) bad = 1; for (i = 2; i <= NF; ++i) if ($i < 0 || $i > 1) bad = 1 }
     END { exit bad }' "$out"/labels/*/*.txt || fail "a malformed polygon line"
err=$("$tool" --scene no_such_scene --out "$out" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$err" | grep -q "no_such_scene" || fail "missing scene: rc $rc: $err"
echo "ok: $lines polygons"
