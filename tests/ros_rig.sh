#!/bin/bash
# The rig method split across processes by ROS 1: four camera processes (otrack-ros-rig
# camera) and one fusion process (otrack-ros-rig fusion) on a real roscore, fed by four
# synchronised cameras replayed live (otrack-ros-rig publish) from the four-camera JHU scene.
#   - every instant gives a pose, with the tip accuracy of the in-process rig method
#     (otrack-track on the same frames) within 10 %; the latency of the hop is printed;
#   - a camera process that dies: the fusion names the missing camera and goes on with three;
#   - a fusion without its camera list: a clear error, exit 2.
# usage: ros_rig.sh OTRACK_MAKE_SCENE OTRACK_TRACK OTRACK_EVALUATE OTRACK_ROS_RIG WORK_DIR
set -u
make_scene=$1 track=$2 evaluate=$3 rig_tool=$4 work=$5
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
source "$(dirname "$0")/ros_common.sh"

# Four 640x360 cameras around the tool, hands in front of some of them now and then.
"$make_scene" --preset jhu_rig --size 640x360 --frames 60 --out scene >/dev/null || fail "otrack-make-scene"
s=$work/scene
inproc=() publish=() cameras=() observations=()
for c in 0 1 2 3; do
  d=frames; [ $c -gt 0 ] && d=frames_$c
  inproc+=(--camera "$s/camera_$c.yaml" --input "$s/$d/frame_%05d.png")
  publish+=(--camera "$s/camera_$c.yaml" --input "$s/$d/frame_%05d.png" --topic /cam$c/image_raw)
  cameras+=("$s/camera_$c.yaml") observations+=(/cam$c/observations)
done
list() { local IFS=,; echo "[$*]"; }
range=(_range_min_mm:=200 _range_max_mm:=600)

# The in-process rig method on the same frames: the reference.
timeout 120 "$track" "${inproc[@]}" --tool "$s/tool.yaml" --range 200 600 --tum inproc.tum > inproc.log 2>&1 ||
  fail "otrack-track on the rig"
ref=$("$evaluate" --estimate inproc.tum --truth "$s/groundtruth.tum" --tip "0 -120 0" --json inproc.json) ||
  fail "otrack-evaluate (in process)"

# A fusion without its cameras: exit 2, saying what is missing (no roscore needed to refuse).
start_roscore
wait_for 60 rostopic list || fail "roscore did not start (60 s)"
out=$(timeout 20 "$rig_tool" fusion __name:=incomplete _tool:="$s/tool.yaml" 2>&1); rc=$?
[ $rc -eq 2 ] || fail "a fusion without ~cameras: exit $rc, expected 2"
grep -q '~cameras: the rig.s camera files' <<<"$out" || fail "a fusion without ~cameras: $out"

for c in 0 1 2 3; do
  bg "$rig_tool" camera __name:=cam$c image:=/cam$c/image_raw _tool:="$s/tool.yaml" _camera_file:="$s/camera_$c.yaml" \
    "${range[@]}" > cam$c.log 2>&1
  cam_pid[$c]=${pids[-1]}
done
bg "$rig_tool" fusion __name:=fusion _tool:="$s/tool.yaml" _cameras:="$(list "${cameras[@]}")" \
  _observations:="$(list "${observations[@]}")" "${range[@]}" > fusion.log 2>&1
fusion_pid=${pids[-1]}
bg rostopic echo -p /fusion/sphere_pointer/pose > poses.csv 2> echo.log
bg rostopic echo /fusion/status > status.txt 2> echo_status.log
for c in 0 1 2 3; do
  wait_for 20 bash -c "rostopic info /cam$c/observations | grep -q /fusion" || fail "the fusion did not subscribe to camera $c"
done
wait_for 20 bash -c 'rostopic info /fusion/sphere_pointer/pose | grep -q rostopic' || fail "echo did not subscribe"
timeout 120 "$rig_tool" publish "${publish[@]}" --fps 30 --stamps stamps.txt > publish.log 2>&1 || fail "publish"
wait_for 60 bash -c "[ \$(grep -vc '^%' poses.csv) -ge 60 ]"
got=$(grep -vc '^%' poses.csv)
[ "$got" -eq 60 ] || fail "$got poses of 60 instants came from the fusion"

# The fused poses against the truth: each stamp back to its instant's recording time.
awk 'NR == FNR { split($3, a, "."); t[a[1] sprintf("%09d", a[2])] = $2; next }
     FNR > 1 { split($0, f, ","); if (!(f[3] in t)) { print "unknown stamp " f[3] > "/dev/stderr"; exit 1 }
       printf "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", t[f[3]], 1e3 * f[5], 1e3 * f[6], 1e3 * f[7], f[8], f[9], f[10], f[11] }' \
  stamps.txt poses.csv > fused.tum || fail "a fused pose's stamp is no instant's"
fused=$("$evaluate" --estimate fused.tum --truth "$s/groundtruth.tum" --tip "0 -120 0" --json fused.json) ||
  fail "otrack-evaluate (across processes)"
median() { awk '/"tip_mm"/ { f = 1 } f && /"median"/ { gsub(/[^0-9.e+-]/, "", $2); print $2; exit }' "$1"; }
a=$(median inproc.json) b=$(median fused.json)
echo "tip error median: in process $a mm, across processes $b mm"
awk -v a="$a" -v b="$b" 'BEGIN { d = b - a; if (d < 0) d = -d; exit !(a > 0 && d <= 0.1 * a) }' ||
  fail "the fused tip error ($b mm) is not within 10 % of the in-process method's ($a mm)"

# A camera that dies: the fusion names it, and goes on with the other three.
kill -INT "${cam_pid[3]}"  # cam3's process, as Ctrl-C would: it leaves the master
wait "${cam_pid[3]}" 2>/dev/null
wait_for 10 bash -c "! rostopic info /cam3/observations | grep -q '/cam3 '" || fail "cam3 did not leave"
timeout 120 "$rig_tool" publish "${publish[@]}" --fps 30 --max-frames 20 --wait 0 > publish2.log 2>&1 || fail "publish (3 cameras)"
wait_for 10 bash -c "[ \$(grep -vc '^%' poses.csv) -ge 78 ]"
got=$(( $(grep -vc '^%' poses.csv) - 60 ))
[ "$got" -ge 18 ] || fail "with camera 3 gone, $got poses of 20 instants"
grep -q 'missing: /cam3/observations' status.txt || fail "the status does not name the missing camera"
kill -INT "$fusion_pid"
wait_for 10 grep -q 'bundles fused' fusion.log || fail "the fusion's summary"
grep -A4 'bundles fused' fusion.log
# Most bundles complete (a camera process that stalls past ~wait_s on these two shared
# cores misses one now and then: counted, not a failure).
grep -qE 'every camera (5[5-9]|60), median' fusion.log || fail "the summary's latency of complete bundles"
grep -qE '/cam3/observations: (5[5-9]|60) observations, (1[5-9]|2[0-5]) bundles missed' fusion.log ||
  fail "the summary does not count camera 3's misses"
echo "in process: $(grep latency inproc.log)"
echo "ros_rig.sh: all checks passed"
