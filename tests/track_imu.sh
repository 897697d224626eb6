#!/bin/bash
# otrack-track --imu as a user meets it: a scene with a 200 Hz IMU on the tool, poses at the
# IMU's rate in the TUM file scored against the truth at every sample (otrack-evaluate),
# the filter's parameters listed, a bad imu.csv refused with its line, and an IMU whose
# samples end early leaving the frames with the camera's poses.
# usage: track_imu.sh OTRACK_MAKE_SCENE OTRACK_TRACK OTRACK_EVALUATE WORK_DIR
set -u
make_scene=$1 track=$2 evaluate=$3 work=$4
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
"$make_scene" --preset imu --frames 90 --out "$work/scene" >/dev/null || fail "otrack-make-scene"
s=$work/scene
args=(--camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png")
samples=$(($(wc -l < "$s/imu.csv") - 1))
[ "$samples" -eq 594 ] || fail "expected 594 IMU samples for 90 frames at 200 Hz, got $samples"

out=$("$track" "${args[@]}" --imu "$s/imu.csv" --tum "$work/imu.tum" --csv "$work/frames.csv"); rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "--imu: exit $rc"
grep -q "^imu      594 samples" <<<"$out" || fail "the IMU summary is missing"
poses=$(grep -vc '^#' "$work/imu.tum")
# A pose per sample, less the first frames' (the speed is not known before a second one).
[ "$poses" -ge 580 ] || fail "expected a pose per IMU sample, got $poses of $samples"
# The camera alone loses frame 87 (two spheres seen); the IMU carries the pose across it.
[ "$(grep -c ',tracked,' "$work/frames.csv")" -eq 90 ] || fail "the per-frame log lost frames"
# Poses at the IMU's rate against the truth at every sample.
"$evaluate" --estimate "$work/imu.tum" --truth "$s/groundtruth_imu.tum" --tip "0 -120 0" --max-dt 0.001 \
  --min-matched 580 --max-tip-median 0.3 --max-tip-p95 1.0 || fail "the IMU-rate poses are not accurate"

# The filter's parameters by name.
list=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --imu "$s/imu.csv" --list-params) || fail "--list-params"
grep -q '^imu\.max_coast_s ' <<<"$list" || fail "imu.* parameters are not listed"
grep -qE '^filter\.smooth +bool +false ' <<<"$list" || fail "the method's filter does not pass raw poses with --imu"

# A bad line: exit 2, naming the file and line, before anything is written.
sed '3s/^\([^,]*\),[^,]*,/\1,oops,/' "$s/imu.csv" > "$work/bad.csv"
err=$("$track" "${args[@]}" --imu "$work/bad.csv" --tum "$work/bad.tum" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "a bad imu.csv: exit $rc, expected 2"
grep -q "bad.csv:3: field 2 ('oops') is not a finite number" <<<"$err" || fail "the error does not name the line: $err"
[ ! -e "$work/bad.tum" ] || fail "a refused run wrote its output"
# --imu with a live camera: refused (its clock is not the file's).
"$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --device "videotestsrc ! appsink" --imu "$s/imu.csv" \
  >/dev/null 2>&1
[ $? -eq 2 ] || fail "--imu with --device was not refused"

# The IMU unplugged halfway: the run goes on with the camera's poses, and says so.
head -n 300 "$s/imu.csv" > "$work/half.csv"
out=$("$track" "${args[@]}" --imu "$work/half.csv" --tum "$work/half.tum" --csv "$work/half.csv.log"); rc=$?
[ $rc -eq 0 ] || fail "a short imu.csv: exit $rc"
grep -q "warning  the IMU's samples end at 1.490 s" <<<"$out" || fail "the missing IMU is not reported: $out"
# From 0.1 s after its last sample on, the frames are the camera's own poses, as tracked without --imu.
"$track" "${args[@]}" --set filter.smooth=false --csv "$work/alone.csv" >/dev/null || fail "the camera alone"
after() { awk -F, 'NR > 1 && $2 > 1.6' "$1" | cut -d, -f1-13; }
[ "$(after "$work/alone.csv" | wc -l)" -gt 30 ] || fail "no frames after the IMU stopped"
diff <(after "$work/alone.csv") <(after "$work/half.csv.log") || fail "after the IMU stopped, the poses are not the camera's"
echo "ok"
