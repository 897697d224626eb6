#!/bin/bash
# Box tracking and the learned detector from the command line, as a user runs them: a scene
# over one photograph written with its boxes.csv, otrack-train-detector on it, then
# otrack-track-box with the model over a scene on another photograph, scored against that
# scene's boxes.csv; the marker method as the detector; and the bad inputs: a box file with
# a broken row, a model file that is not one, no detector given.
# usage: track_box.sh OTRACK_MAKE_SCENE OTRACK_TRAIN_DETECTOR OTRACK_TRACK_BOX WORK_DIR
set -u
make_scene=$1 train=$2 track_box=$3 work=$4
fail() { echo "FAILED: $*"; exit 1; }
data=/usr/share/doc/opencv-doc/examples/data
rm -rf "$work" && mkdir -p "$work"
"$make_scene" --preset aruco --background "$data/building.jpg" --seed 21 --frames 60 --out "$work/a" >/dev/null ||
  fail "otrack-make-scene --background"
head -1 "$work/a/boxes.csv" | grep -q '^image,x,y,w,h$' || fail "boxes.csv has no header"
[ "$(wc -l < "$work/a/boxes.csv")" -eq 61 ] || fail "expected a box for each of the 60 frames"

out=$("$train" --boxes "$work/a/boxes.csv" --out "$work/detector.yaml" 2>&1)
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "otrack-train-detector: exit $rc"
grep -q '^otrack_hog_model: 2' "$work/detector.yaml" || fail "the model file lacks its tag"
grep -q '^components:' "$work/detector.yaml" || fail "the model file lacks its components"
found=$(sed -n 's/^on its own training images: \([0-9]*\) of \([0-9]*\) boxes.*/\1 \2/p' <<<"$out")
read -r hit total <<<"$found"
[ -n "$hit" ] && [ "$hit" -ge $((total * 9 / 10)) ] || fail "the model finds under 90 % of its own training boxes"

"$make_scene" --preset aruco --background "$data/aero1.jpg" --seed 23 --frames 60 --out "$work/b" >/dev/null ||
  fail "the test scene"
out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --detector "$work/detector.yaml" --csv "$work/boxes_out.csv" \
      --truth "$work/b/boxes.csv" 2>&1)
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "otrack-track-box --detector: exit $rc"
head -1 "$work/boxes_out.csv" | grep -q '^frame,timestamp,status,x,y,w,h,detected,experts$' || fail "the CSV header"
[ "$(wc -l < "$work/boxes_out.csv")" -eq 61 ] || fail "expected a row per frame"
rate=$(sed -n 's/.*IoU > 0.5 in \([0-9.]*\) %.*/\1/p' <<<"$out")
awk -v r="$rate" 'BEGIN { exit !(r >= 90) }' || fail "the learned detector's product: IoU > 0.5 in $rate % of frames (expected >= 90)"

out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --camera "$work/b/camera.yaml" --tool "$work/b/tool.yaml" \
      --csv "$work/marker_out.csv" --truth "$work/b/boxes.csv" --baseline 2>&1)
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "otrack-track-box --camera --tool --baseline: exit $rc"
grep -q '^detector + KLT' <<<"$out" || fail "the baseline is not named"
rate=$(sed -n 's/.*IoU > 0.5 in \([0-9.]*\) %.*/\1/p' <<<"$out")
awk -v r="$rate" 'BEGIN { exit !(r >= 90) }' || fail "the ArUco method as detector: IoU > 0.5 in $rate % (expected >= 90)"

# Each expert alone, side by side with the product (PoTE's Table I): the followers start on
# the truth's first box. This scene is easy (the detector alone is perfect on it), so the
# product is held to at least each expert's rate; test_box_tracking's hard sequences hold it
# to beating them.
out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --detector "$work/detector.yaml" --csv "$work/p.csv" \
      --truth "$work/b/boxes.csv" 2>&1) || fail "otrack-track-box (the product): exit $?"
product=$(sed -n 's/.*IoU > 0.5 in \([0-9.]*\) %.*/\1/p' <<<"$out")
[ -n "$product" ] || fail "the product printed no IoU rate: $out"
for experts in detector klt flow; do
  out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --detector "$work/detector.yaml" --csv "$work/$experts.csv" \
        --truth "$work/b/boxes.csv" --experts $experts 2>&1)
  rc=$?
  echo "$out"
  [ $rc -eq 0 ] || fail "--experts $experts: exit $rc"
  grep -q "^$experts alone" <<<"${out,,}" || fail "--experts $experts is not named"
  rate=$(sed -n 's/.*IoU > 0.5 in \([0-9.]*\) %.*/\1/p' <<<"$out")
  [ -n "$rate" ] || fail "--experts $experts printed no IoU rate"
  awk -v p="$product" -v r="$rate" 'BEGIN { exit !(p >= r) }' || fail "the product ($product %) is below $experts alone ($rate %)"
done
out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --detector "$work/detector.yaml" --csv "$work/y.csv" --experts klt 2>&1) &&
  fail "KLT alone with no box to start from was accepted"
grep -q 'cannot start a track' <<<"$out" || fail "KLT alone without --truth: $out"
out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --detector "$work/detector.yaml" --csv "$work/y.csv" \
      --baseline --experts klt 2>&1) && fail "--baseline with --experts was accepted"
grep -q 'excludes' <<<"$out" || fail "--baseline with --experts: $out"

# Bad inputs: each a clear message and a non-zero exit.
printf 'image,x,y,w,h\nframes/frame_00000.png,10,20,30\n' > "$work/broken.csv"
out=$("$train" --boxes "$work/broken.csv" --out "$work/x.yaml" 2>&1) && fail "a broken box file was accepted"
grep -q 'broken.csv:2:' <<<"$out" || fail "the broken row is not named: $out"
printf '%%YAML:1.0\nwindow: [64, 64]\n' > "$work/not_a_model.yaml"
out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --detector "$work/not_a_model.yaml" --csv "$work/y.csv" 2>&1) &&
  fail "a file that is not a model was accepted"
grep -q 'otrack_hog_model' <<<"$out" || fail "the missing key is not named: $out"
out=$("$train" --boxes "$work/a/boxes.csv" --out "$work/w.yaml" --window 64 64 2>&1) || fail "--window alone: $out"
grep -q '; 1 component$' <<<"$out" || fail "--window alone should give one component: $out"
out=$("$train" --boxes "$work/a/boxes.csv" --out "$work/x.yaml" --window 64 64 --components 3 2>&1) &&
  fail "--window with --components 3 was accepted"
grep -q 'does not go with --components' <<<"$out" || fail "--window with --components: $out"
out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --csv "$work/y.csv" 2>&1) && fail "no detector was accepted"
grep -q 'give a detector' <<<"$out" || fail "no detector: $out"
printf 'not yaml at all {{\n' > "$work/garbage.yaml"
out=$("$track_box" --input "$work/b/frames/frame_%05d.png" --detector "$work/garbage.yaml" --csv "$work/y.csv" 2>&1) &&
  fail "a garbage model file was accepted"
grep -q 'garbage.yaml: not a model file' <<<"$out" || fail "the garbage model file: $out"
echo "all box tracking command-line checks passed"
