#!/bin/bash
# otrack-track --tune under Xvfb: the tuning window opens on a (virtual) display with the
# frame and a trackbar per parameter, and a screenshot of it is taken (track_tune/screen.png,
# from Xvfb's own framebuffer file); without a display the run goes on and says so.
# usage: track_tune.sh OTRACK_MAKE_SCENE OTRACK_TRACK WORK_DIR
set -u
make_scene=$1 track=$2 work=$3
fail() { echo "FAILED: $*"; exit 1; }
command -v Xvfb >/dev/null || fail "Xvfb is missing (scripts/deps installs xvfb)"
here=$(dirname "$0")
rm -rf "$work" && mkdir -p "$work"
"$make_scene" --preset spheres --frames 1 --out "$work/scene" >/dev/null || fail "otrack-make-scene"
setup=(--camera "$work/scene/camera.yaml" --tool "$work/scene/tool.yaml")
size=$(awk '/image_width/ {w=$2} /image_height/ {h=$2} END {print w "x" h}' "$work/scene/camera.yaml")
w=${size%x*} h=${size#*x}
# A live test pattern at 30 fps, paced in real time: the window stays up for the screenshot.
live="videotestsrc is-live=true num-buffers=200 pattern=smpte ! video/x-raw,width=$w,height=$h,framerate=30/1 ! videoconvert ! appsink"

# No display: no window, the run goes on.
out=$(env -u DISPLAY -u WAYLAND_DISPLAY "$track" "${setup[@]}" --device "$live" --max-frames 5 --tune 2>&1); rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "--tune without a display must still track: exit $rc"
grep -q "no display" <<<"$out" || fail "the missing display is not said"

# A virtual display, a screenshot while it runs.
display=:$((90 + RANDOM % 400))
mkdir -p "$work/fb"
Xvfb "$display" -screen 0 1600x1400x24 -fbdir "$work/fb" -nolisten tcp >"$work/xvfb.log" 2>&1 &
xvfb=$! run=
trap 'kill $xvfb $run 2>/dev/null' EXIT
for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X${display#:}" ] && break; sleep 0.1; done
kill -0 $xvfb 2>/dev/null || { cat "$work/xvfb.log"; fail "Xvfb did not start on $display"; }
export DISPLAY=$display QT_QPA_PLATFORM=xcb
"$track" "${setup[@]}" --device "$live" --max-frames 150 --tune --csv "$work/tune.csv" >"$work/track.log" 2>&1 &
run=$!
sleep 3
shot=$(python3 "$here/xwd_to_png.py" "$work/fb/Xvfb_screen0" "$work/screen.png") || fail "no screenshot"
wait $run; rc=$?
cat "$work/track.log"
[ $rc -eq 0 ] || fail "the tuned run: exit $rc"
# The screenshot: the window is there (not one flat colour: the frame, its trackbars).
echo "screenshot $work/screen.png: $shot (size, colours sampled)"
[ "${shot#* }" -gt 20 ] || fail "the screenshot shows no window"
[ "$(wc -l < "$work/tune.csv")" -eq 151 ] || fail "the tuned run did not track all 150 frames"
echo "passed"
