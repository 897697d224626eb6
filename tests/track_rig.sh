#!/bin/bash
# otrack-track on a rig as a user runs it: the four-camera JHU scene written to disk, one
# --camera/--input pair per camera, scored against the scene's truth with otrack-evaluate;
# then the bad inputs of a rig, each a clear message: a camera file without its pose in the
# rig, frames of the wrong size, sequences of different lengths, cameras that share no view,
# and --camera/--input counts that differ. And a tool of spheres told apart by colour.
# usage: track_rig.sh OTRACK_MAKE_SCENE OTRACK_TRACK OTRACK_EVALUATE WORK_DIR
set -u
make_scene=$1 track=$2 evaluate=$3 work=$4
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
s=$work/scene
"$make_scene" --preset jhu_rig --frames 30 --out "$s" >/dev/null || fail "otrack-make-scene"
rig=()
for c in 0 1 2 3; do
  d=frames; [ $c -gt 0 ] && d=frames_$c
  rig+=(--camera "$s/camera_$c.yaml" --input "$s/$d/frame_%05d.png")
done

out=$("$track" "${rig[@]}" --tool "$s/tool.yaml" --range 200 600 --threads 2 --tum "$work/est.tum" --csv "$work/est.csv" 2>&1)
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "the rig run: exit $rc"
grep -q 'spheres, 4 cameras: 30 frames' <<<"$out" || fail "the rig method is not named"
head -1 "$work/est.csv" | grep -q ',latency_us,cameras,fre_mm,tip_error_expected_mm$' || fail "the CSV lacks the rig columns"
[ "$(grep -c ',tracked,' "$work/est.csv")" -eq 30 ] || fail "expected all 30 bundles tracked"
# Frames 20-29 have a hand in front of camera 0: 3 cameras.
awk -F, 'NR > 1 && $3 == "tracked" && ($17 < 2 || $18 == "" || $19 <= 0) { bad = 1 } END { exit bad }' "$work/est.csv" ||
  fail "a tracked row without two cameras, an FRE and an expected error"
awk -F, 'NR > 21 && $17 != 3 { bad = 1 } END { exit bad }' "$work/est.csv" || fail "frames 20-29 should use 3 cameras"
"$evaluate" --estimate "$work/est.tum" --truth "$s/groundtruth.tum" --tip "0 -120 0" --min-matched 30 \
  --max-tip-median 0.05 --max-tip-p95 0.15 || fail "the rig's accuracy against the truth"

# Spheres told apart by colour: the jhu_colors square (four turns alike in its geometry),
# its tool file's colours written, read and used; the one-camera method refuses them.
c=$work/colors
"$make_scene" --preset jhu_colors --frames 30 --out "$c" >/dev/null || fail "otrack-make-scene --preset jhu_colors"
grep -q '^  colors:' "$c/tool.yaml" || fail "the colour square's tool file lacks its colours"
crig=()
for k in 0 1 2 3; do
  d=frames; [ $k -gt 0 ] && d=frames_$k
  crig+=(--camera "$c/camera_$k.yaml" --input "$c/$d/frame_%05d.png")
done
out=$("$track" "${crig[@]}" --tool "$c/tool.yaml" --range 200 600 --threads 2 --tum "$work/colors.tum" 2>&1) ||
  fail "the colour square's run: $out"
"$evaluate" --estimate "$work/colors.tum" --truth "$c/groundtruth.tum" --tip "35 -120 0" --min-matched 30 \
  --max-tip-median 0.05 --max-tip-p95 0.15 || fail "the colour square's accuracy against the truth"
out=$("$track" --camera "$c/camera_0.yaml" --input "$c/frames/frame_%05d.png" --tool "$c/tool.yaml" 2>&1); rc=$?
echo "$out" | tail -2
[ $rc -eq 2 ] || fail "the one-camera method given colours: exit 2 expected, got $rc"
grep -q 'by colour' <<<"$out" || fail "the one-camera method does not say it cannot use colours"

# Bad input, each named.
sed -e '/^# T_camera_rig/,$d' "$s/camera_2.yaml" > "$work/no_pose.yaml"
grep -q '^translation' "$work/no_pose.yaml" && fail "test setup: the pose is still in no_pose.yaml"
bad=("${rig[@]}"); bad[9]=$work/no_pose.yaml
out=$("$track" "${bad[@]}" --tool "$s/tool.yaml" 2>&1); rc=$?
echo "$out"
[ $rc -eq 2 ] || fail "a rig camera without its pose: exit 2 expected, got $rc"
grep -q 'no_pose.yaml: no rotation / translation' <<<"$out" || fail "the camera file without a pose is not named"

# Camera 1's file says 1300x760: its frames are bad, the others track (over the first 20
# bundles, before the hands come).
sed -e 's/^image_width: .*/image_width: 1300/' -e 's/^image_height: .*/image_height: 760/' "$s/camera_1.yaml" > "$work/small.yaml"
bad=("${rig[@]}"); bad[5]=$work/small.yaml
out=$("$track" "${bad[@]}" --tool "$s/tool.yaml" --range 200 600 --max-frames 20 --csv "$work/small.csv" 2>&1); rc=$?
echo "$out" | tail -8
[ $rc -eq 0 ] || fail "one camera's bad frames fail the run: exit $rc"
grep -q '1280x720 pixels, expected 1300x760' <<<"$out" || fail "the size mismatch is not said"
grep -q 'camera 1 20 frames.*20 bad frames' <<<"$out" || fail "camera 1's bad frames are not counted"
[ "$(grep -c ',tracked,' "$work/small.csv")" -eq 20 ] || fail "the other cameras should keep tracking"

# Camera 3 has 25 frames only: it ends, the others go on (bundles 25-29 with cameras 1 and 2).
mkdir -p "$work/short" && cp "$s"/frames_3/frame_000{0,1}*.png "$work/short/" && cp "$s"/frames_3/frame_0002[0-4].png "$work/short/"
bad=("${rig[@]}"); bad[15]=$work/short/frame_%05d.png
out=$("$track" "${bad[@]}" --tool "$s/tool.yaml" --range 200 600 --csv "$work/short.csv" 2>&1); rc=$?
echo "$out" | tail -6
[ $rc -eq 0 ] || fail "a shorter sequence fails the run: exit $rc"
grep -q 'camera 3 25 frames, its input ended at bundle 25 (the others went on)' <<<"$out" || fail "the short camera is not reported"
[ "$(wc -l < "$work/short.csv")" -eq 31 ] || fail "expected a row for each of the 30 bundles"
[ "$(grep -c ',tracked,' "$work/short.csv")" -ge 25 ] || fail "the others should keep tracking"

# Camera 1 turned to face away from the others (a wrong rotation): with camera 0 only...
python3 - "$s/camera_1.yaml" "$work/away.yaml" <<'EOF' || fail "test setup: away.yaml"
import sys, re
text = open(sys.argv[1]).read()
# rotation: the rotation matrix's data replaced by a half-turn about y, translation by 2 m back
text = re.sub(r'(rotation: !!opencv-matrix[^\]]*data: \[)[^\]]*\]', r'\g<1> -1., 0., 0., 0., 1., 0., 0., 0., -1. ]', text)
text = re.sub(r'(translation: !!opencv-matrix[^\]]*data: \[)[^\]]*\]', r'\g<1> 0., 0., -2000. ]', text)
open(sys.argv[2], 'w').write(text)
EOF
out=$("$track" --camera "$s/camera_0.yaml" --input "${rig[3]}" --camera "$work/away.yaml" --input "${rig[7]}" \
        --tool "$s/tool.yaml" --range 200 600 2>&1); rc=$?
echo "$out"
[ $rc -eq 2 ] || fail "cameras that share no view: exit 2 expected, got $rc"
grep -q 'no two cameras share a view' <<<"$out" || fail "cameras that share no view are not said"

out=$("$track" "${rig[@]:0:6}" --camera "$s/camera_2.yaml" --tool "$s/tool.yaml" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "3 --camera and 2 --input: exit 2 expected, got $rc"
grep -q 'give one --input per --camera' <<<"$out" || fail "the count mismatch is not said"
echo "passed"
