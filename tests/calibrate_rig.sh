#!/bin/bash
# A rig calibrated as a user calibrates one, then tracked with the calibrated files: the
# four-camera JHU scene with rendered ChArUco views of its rig, otrack-calibrate --rig on
# those images, otrack-track with the files it wrote, scored against the scene's truth.
# usage: calibrate_rig.sh OTRACK_MAKE_SCENE OTRACK_CALIBRATE OTRACK_TRACK OTRACK_EVALUATE WORK_DIR
set -u
make_scene=$1 calibrate=$2 track=$3 evaluate=$4 work=$5
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
s=$work/scene
out=$("$make_scene" --preset jhu_rig --frames 30 --calibration-views 30 --out "$s" 2>&1) || fail "otrack-make-scene: $out"
echo "$out"
# The command it prints is the one to run.
board=$(grep -o -- '--charuco [^-]*' <<<"$out") || fail "otrack-make-scene does not say how to calibrate"
[ "$(ls "$s"/calibration/camera_3/board_*.png | wc -l)" -eq 30 ] || fail "expected 30 views of camera 3"

args=()
for c in 0 1 2 3; do args+=(--images "$s/calibration/camera_$c" -o "$work/calibrated_$c.yaml"); done
# shellcheck disable=SC2086
out=$("$calibrate" --rig --refine-intrinsics $board "${args[@]}" 2>&1); rc=$?
grep -v '^\[' <<<"$out"
[ $rc -eq 0 ] || fail "otrack-calibrate --rig: exit $rc"
rms=$(sed -n 's/^rig: RMS \([0-9.]*\) px.*/\1/p' <<<"$out")
awk -v r="$rms" 'BEGIN { exit !(r > 0 && r < 0.15) }' || fail "rig RMS $rms px (expected below 0.15 px)"
grep -q '^rotation' "$work/calibrated_2.yaml" || fail "a non-reference camera file without its pose in the rig"
# Each camera's pose in the rig against the scene's truth: within 0.5 mm and 0.05 degrees.
python3 - "$s" "$work" <<'PY' || fail "the calibrated poses in the rig are off"
import math, re, sys
scene, work = sys.argv[1], sys.argv[2]
def matrix(path, key):
    text = open(path).read()
    m = re.search(key + r': !!opencv-matrix[^\]]*data: \[([^\]]*)\]', text, re.S)
    return [float(v) for v in m.group(1).replace('\n', ' ').split(',')]
for c in (1, 2, 3):
    t_true, t_cal = (matrix(f, 'translation') for f in (f"{scene}/camera_{c}.yaml", f"{work}/calibrated_{c}.yaml"))
    R_true, R_cal = (matrix(f, 'rotation') for f in (f"{scene}/camera_{c}.yaml", f"{work}/calibrated_{c}.yaml"))
    dt = math.dist(t_true, t_cal)
    # angle of R_cal^T R_true: trace = sum of elementwise products of the two matrices
    trace = sum(a * b for a, b in zip(R_true, R_cal))
    deg = math.degrees(math.acos(max(-1.0, min(1.0, (trace - 1.0) / 2.0))))
    print(f"camera {c}: calibrated pose {dt:.3f} mm and {deg:.4f} deg from the truth")
    if dt > 0.5 or deg > 0.05:
        sys.exit(1)
PY

rig=()
for c in 0 1 2 3; do
  d=frames; [ $c -gt 0 ] && d=frames_$c
  rig+=(--camera "$work/calibrated_$c.yaml" --input "$s/$d/frame_%05d.png")
done
"$track" "${rig[@]}" --tool "$s/tool.yaml" --range 200 600 --threads 2 --tum "$work/est.tum" >/dev/null ||
  fail "tracking with the calibrated cameras"
# The calibrated reference camera defines the frame the poses are in: its own error (its
# principal point, a fraction of a pixel) tilts every pose, and is part of this figure.
"$evaluate" --estimate "$work/est.tum" --truth "$s/groundtruth.tum" --tip "0 -120 0" --min-matched 30 \
  --max-tip-median 0.1 || fail "the tip with calibrated cameras"
echo "passed"
