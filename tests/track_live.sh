#!/bin/bash
# otrack-track on a live camera, with GStreamer's videotestsrc standing in for one (no camera
# here): what was granted is reported, frames carry the driver's timestamps, a session
# recorded with --record replays to the same log, a camera that stops ends the run with
# exit 1 keeping every row, and a missing camera, a bad pipeline or a size the camera file
# is not for are refused with exit 2.
# usage: track_live.sh OTRACK_MAKE_SCENE OTRACK_TRACK WORK_DIR
set -u
make_scene=$1 track=$2 work=$3
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
"$make_scene" --preset spheres --frames 1 --out "$work/scene" >/dev/null || fail "otrack-make-scene"
setup=(--camera "$work/scene/camera.yaml" --tool "$work/scene/tool.yaml")
size=$(awk '/image_width/ {w=$2} /image_height/ {h=$2} END {print w "x" h}' "$work/scene/camera.yaml")
w=${size%x*} h=${size#*x}
live() {  # BUFFERS [CAPS-SIZE]: a test pattern of that many frames at 30 fps
  echo "videotestsrc num-buffers=$1 pattern=ball ! video/x-raw,width=${2:-$w},height=${3:-$h},framerate=30/1 ! videoconvert ! appsink"
}
columns() { cut -d, -f1-3 "$1"; }  # frame, timestamp, status

# GStreamer's position query (OpenCV's CAP_PROP_POS_MSEC, opencv#19025) fails now and then
# on a loaded machine, and then the session rightly falls back on the arrival time: one more
# session is run before that counts as a failure (seen twice in four loaded ctest runs).
for attempt in 1 2; do
  rm -rf "$work/rec"
  out=$("$track" "${setup[@]}" --device "$(live 60)" --max-frames 20 --csv "$work/live.csv" --record "$work/rec" 2>&1); rc=$?
  grep -q "timestamps from the driver" <<<"$out" && break
  echo "track_live.sh: attempt $attempt had no driver timestamps"
done
echo "$out"
[ $rc -eq 0 ] || fail "a live run to --max-frames: exit $rc"
grep -q "granted ${w}x${h} @ 30 fps (GSTREAMER)" <<<"$out" || fail "what the camera granted is not reported"
grep -q "timestamps from the driver" <<<"$out" || fail "the driver's timestamps were not used"
[ "$(wc -l < "$work/live.csv")" -eq 21 ] || fail "expected a header and 20 rows"
[ "$(ls "$work/rec"/frame_*.png | wc -l)" -eq 20 ] || fail "expected 20 recorded frames"
[ "$(wc -l < "$work/rec/timestamps.csv")" -eq 21 ] || fail "expected 20 recorded timestamps"
# The driver's stamps: 1/30 s apart (to 1 ms), whatever the reads' jitter.
awk -F, 'NR > 2 { d = $2 - prev; if (d < 0.0323 || d > 0.0343) bad = 1 } NR > 1 { prev = $2 } END { exit bad }' \
  "$work/rec/timestamps.csv" || fail "timestamps are not the driver's 30 Hz stamps"

# The recording replays to the same frames, times and statuses.
"$track" "${setup[@]}" --input "$work/rec/frame_%05d.png" --csv "$work/replay.csv" >/dev/null || fail "replay"
diff <(columns "$work/live.csv") <(columns "$work/replay.csv") || fail "the replay differs from the live session"

# Frames that could not be kept (deleted here, first and last too) replay as bad frames in
# their places: timestamps.csv has every row.
rm "$work/rec/frame_00000.png" "$work/rec/frame_00007.png" "$work/rec/frame_00019.png"
"$track" "${setup[@]}" --input "$work/rec/frame_%05d.png" --csv "$work/gaps.csv" >/dev/null 2>&1 || fail "replay with gaps"
[ "$(wc -l < "$work/gaps.csv")" -eq 21 ] || fail "a replay with gaps should still have 20 rows"
[ "$(grep -c ',bad_frame,' "$work/gaps.csv")" -eq 3 ] || fail "the 3 missing frames should be bad frames"
diff <(cut -d, -f1-2 "$work/live.csv") <(cut -d, -f1-2 "$work/gaps.csv") || fail "the gaps moved the other frames' times"

# A camera that stops: exit 1, named, the rows before it kept.
out=$("$track" "${setup[@]}" --device "$(live 5)" --csv "$work/stopped.csv" 2>&1); rc=$?
echo "$out"
[ $rc -eq 1 ] || fail "a camera that stops must end the run with exit 1, got $rc"
grep -q "stopped delivering frames after 5" <<<"$out" || fail "the stop is not explained"
[ "$(wc -l < "$work/stopped.csv")" -eq 6 ] || fail "the 5 frames before the stop are not all logged"

refuse() {  # EXPECTED ARGS...
  local expect=$1
  shift
  out=$("$track" "${setup[@]}" "$@" 2>&1); rc=$?
  echo "$out"
  [ $rc -eq 2 ] || fail "$*: expected exit 2, got $rc"
  grep -qF -- "$expect" <<<"$out" || fail "$*: expected '$expect'"
}
refuse "cannot open camera '/dev/video9' (no such device)" --device /dev/video9
refuse "GStreamer could not build or start the pipeline" --device "nosuchsrc ! appsink"
refuse "gives 320x240 frames, the camera file is for ${w}x${h}" --device "$(live 5 320 240)"
refuse "--request 1280: expected WxH or WxH@FPS" --device "$(live 5)" --request 1280
refuse "--request 1280x720junk: expected WxH or WxH@FPS" --device "$(live 5)" --request 1280x720junk
refuse "--device: one live camera, instead of --input" --device 0 --input "$work/rec/frame_%05d.png"
echo "passed"
