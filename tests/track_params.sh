#!/bin/bash
# otrack-track's parameters by name as a user meets them: --list-params for a camera and a
# tool (no input needed), --set and --params changing what is tracked, and every refusal
# naming the parameter and its range with exit 2 before a frame is read.
# usage: track_params.sh OTRACK_MAKE_SCENE OTRACK_TRACK WORK_DIR
set -u
make_scene=$1 track=$2 work=$3
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
"$make_scene" --preset spheres --frames 12 --out "$work/scene" >/dev/null || fail "otrack-make-scene"
setup=(--camera "$work/scene/camera.yaml" --tool "$work/scene/tool.yaml")
args=("${setup[@]}" --input "$work/scene/frames/frame_%05d.png")
tracked() { grep -c ',tracked,' "$1"; }

# The list: one parameter a line, starting with stage.param; --set shows in it.
out=$("$track" "${setup[@]}" --list-params --set pose.max_rms_px=0.75); rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "--list-params: exit $rc"
[ "$(grep -cvE '^[a-z0-9_]+\.[a-z0-9_.]+ +(int|double|bool) ' <<<"$out")" -eq 0 ] || fail "a line not starting with stage.param type"
grep -qE '^pose\.max_rms_px +double +0\.75 +\[0, 100\] ' <<<"$out" || fail "pose.max_rms_px is not listed with its value and range"
for p in threshold.v_min blobs.min_area windows.enabled filter.max_gap_s; do
  grep -q "^$p " <<<"$out" || fail "$p is not listed"
done

# Defaults, then a change by --set and the same by --params: every frame lost.
"$track" "${args[@]}" --csv "$work/default.csv" >/dev/null || fail "default run"
[ "$(tracked "$work/default.csv")" -eq 12 ] || fail "the default run should track all 12 frames"
"$track" "${args[@]}" --csv "$work/set.csv" --set pose.max_rms_px=0 >/dev/null || fail "--set run"
[ "$(tracked "$work/set.csv")" -eq 0 ] || fail "pose.max_rms_px=0 should accept no pose"
printf 'pose:\n  max_rms_px: 0\nwindows.enabled: false\n' > "$work/params.yaml"
"$track" "${args[@]}" --csv "$work/file.csv" --params "$work/params.yaml" >/dev/null || fail "--params run"
[ "$(tracked "$work/file.csv")" -eq 0 ] || fail "the parameter file was not applied"
# --set after --params: the last word wins.
"$track" "${args[@]}" --csv "$work/both.csv" --params "$work/params.yaml" --set pose.max_rms_px=1 >/dev/null ||
  fail "--params and --set run"
[ "$(tracked "$work/both.csv")" -eq 12 ] || fail "--set should override --params"

# A parameter file may pick the pipeline.
printf 'pipeline: spheres-whole-frame\npose.max_rms_px: 1\n' > "$work/named.yaml"
out=$("$track" "${args[@]}" --params "$work/named.yaml") || fail "a file naming its pipeline"
grep -q 'spheres-whole-frame: 12 frames' <<<"$out" || fail "the file's pipeline was not run: $out"
printf 'pipeline: no-such\n' > "$work/unknown.yaml"

# Refusals: exit 2, the parameter and what it takes named, no output written.
refuse() {  # EXPECTED-MESSAGE ARGS...
  local expect=$1
  shift
  out=$("$track" "${args[@]}" --csv "$work/refused.csv" "$@" 2>&1); rc=$?
  echo "$out"
  [ $rc -eq 2 ] || fail "$*: expected exit 2, got $rc"
  grep -qF -- "$expect" <<<"$out" || fail "$*: expected '$expect'"
  [ ! -e "$work/refused.csv" ] || fail "$*: an output was opened (an earlier result would be overwritten)"
}
refuse "pose.max_rms_px = '500': out of range (double in [0, 100])" --set pose.max_rms_px=500
refuse "threshold.v_min = 'bright': not a number (int in [0, 255])" --set threshold.v_min=bright
refuse "unknown parameter 'pose.max_rms'" --set pose.max_rms=1
refuse "--set pose.max_rms_px: expected stage.param=value" --set pose.max_rms_px
refuse "refused by its stage: min_depth_mm is not below max_depth_mm" --set pose.min_depth_mm=5000
printf 'filter:\n  max_gap_s: 0.5\n  gain: 2\n' > "$work/bad.yaml"
refuse "--pipeline no-such: expected one of spheres, spheres-whole-frame, aruco" --params "$work/unknown.yaml"
refuse "bad.yaml:3: key 'filter.gain': unknown parameter 'filter.gain'" --params "$work/bad.yaml"
echo "passed"
