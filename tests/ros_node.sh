#!/bin/bash
# otrack on ROS 1, against the real thing: roscore, rosbag, rostopic on loopback.
#   - a scene into a bag (otrack-ros-bag write), read back by `rosbag info`;
#   - the bag tracked offline (otrack-ros-bag track): the same poses as otrack-track on the
#     same frames; its output bag read by `rosbag info` and replayed by `rosbag play`;
#   - otrack-ros-node with no roscore says so and waits, then runs when one starts;
#   - `rosbag play` at 30 Hz and at 200 Hz into the node: every frame's pose reaches
#     `rostopic echo`, with the image's stamp and frame_id, equal to otrack-track's;
#     tf, the covariance and the status carry what they should;
#   - nothing subscribed: the node does no tracking;
#   - bad input (camera_info of another size, no camera_info, an encoding otrack cannot
#     take): a clear status, and the node runs on.
#   - a live camera (otrack-ros-rig publish stamps each frame as it sends it): the latency
#     from the image's stamp to the pose, printed;
# usage: ros_node.sh OTRACK_MAKE_SCENE OTRACK_TRACK OTRACK_EVALUATE OTRACK_ROS_BAG OTRACK_ROS_NODE OTRACK_ROS_RIG WORK_DIR
set -u
make_scene=$1 track=$2 evaluate=$3 ros_bag=$4 node=$5 rig_tool=$6 work=$7
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
source "$(dirname "$0")/ros_common.sh"
lines() { [ -f "$1" ] && grep -vc '^%' "$1"; true; }  # rostopic echo -p's lines but its header (none: 0)

# A small, fast camera: 640x360, the tool moving fast (the imu preset), 90 frames at 30 fps.
"$make_scene" --preset imu --size 640x360 --frames 90 --out scene >/dev/null || fail "otrack-make-scene"
timeout 60 "$ros_bag" write --input scene/frames/frame_%05d.png --camera scene/camera.yaml --out scene.bag \
  > write.log 2>&1 || fail "otrack-ros-bag write"
info=$(timeout 30 rosbag info scene.bag) || fail "rosbag info scene.bag"
grep -qE '/camera/image_raw +90 msgs +: sensor_msgs/Image' <<<"$info" || fail "the bag's images: $info"
grep -qE '/camera/camera_info +90 msgs +: sensor_msgs/CameraInfo' <<<"$info" || fail "the bag's camera_info: $info"

# otrack-track on the same frames: the reference (timestamps from 0; the bag's from 1e9 s).
timeout 60 "$track" --camera scene/camera.yaml --tool scene/tool.yaml --input scene/frames/frame_%05d.png \
  --tum track.tum > track.log || fail "otrack-track"
# same_poses A B: TUM files with the same poses (B's stamps 1e9 s later), to the last digit
# written (1e-6 mm, 1e-9 of a quaternion) give or take one in its last place.
same_poses() {
  awk 'NR == FNR { if ($1 !~ /^#/) ref[sprintf("%.4f", $1)] = $0; next }
       $1 !~ /^#/ { k = sprintf("%.4f", $1 - 1e9); if (!(k in ref)) { print "no reference pose at " k; bad = 1; next }
         split(ref[k], r, " "); n++
         for (i = 2; i <= 8; i++) { tol = i <= 4 ? 2e-6 : 2e-9; d = $i - r[i]; if (d < 0) d = -d
           if (d > tol) { print "pose at " k ", column " i ": " $i " against " r[i]; bad = 1 } } }
       END { if (n == 0) { print "no poses"; bad = 1 } exit bad }' "$1" "$2"
}

# Offline: the bag as a source, poses into a bag.
timeout 60 "$ros_bag" track --bag scene.bag --tool scene/tool.yaml --out poses.bag --tum bag.tum > bag_track.log 2>&1 ||
  fail "otrack-ros-bag track"
[ "$(grep -vc '^#' bag.tum)" -eq "$(grep -vc '^#' track.tum)" ] || fail "the bag's and otrack-track's pose counts differ"
same_poses track.tum bag.tum || fail "the bag's poses are not otrack-track's"
info=$(timeout 30 rosbag info poses.bag) || fail "rosbag info poses.bag"
for t in '/otrack/sphere_pointer/pose +90 msgs +: geometry_msgs/PoseStamped' \
         '/otrack/sphere_pointer/pose_with_covariance +90 msgs' '/otrack/status +90 msgs +: diagnostic_msgs/DiagnosticArray' \
         '/tf +90 msgs +: tf2_msgs/TFMessage'; do
  grep -qE "$t" <<<"$info" || fail "poses.bag lacks '$t': $info"
done

# No roscore yet: the node says so, and waits.
bg "$node" image:=/camera/image_raw _tool:="$work/scene/tool.yaml" > node.log 2>&1
wait_for 10 grep -q "no roscore at $ROS_MASTER_URI: waiting for one" node.log || fail "no word of the missing roscore"
start_roscore
wait_for 60 rostopic list || fail "roscore did not start (60 s)"
wait_for 20 grep -q "roscore found" node.log || fail "the node did not find the roscore"
wait_for 20 bash -c 'rostopic info /camera/image_raw | grep -q "/otrack "' || fail "the node did not subscribe"

# The bag written by the sink, replayed by rosbag play (before any image: it's the node's topics).
bg rostopic echo -p /otrack/sphere_pointer/pose > replayed.csv 2> echo_replayed.log
wait_for 20 bash -c 'rostopic info /otrack/sphere_pointer/pose | grep -q rostopic' || fail "echo did not subscribe"
timeout 60 rosbag play -q --wait-for-subscribers poses.bag --topics /otrack/sphere_pointer/pose \
  > play_poses.log 2>&1 || fail "rosbag play poses.bag"
wait_for 60 bash -c "[ \$(grep -vc '^%' replayed.csv) -ge 90 ]" || fail "rosbag play gave $(lines replayed.csv) of 90 poses"
kill -INT "${pids[-1]}"
wait "${pids[-1]}" 2>/dev/null
wait_for 10 bash -c '! rostopic info /otrack/sphere_pointer/pose | grep -q rostopic' || fail "the echo did not leave"

# Nothing subscribed to the node's outputs: the images arrive, and nothing is tracked.
timeout 60 rosbag play -q --wait-for-subscribers scene.bag > play_idle.log 2>&1 || fail "rosbag play (idle)"
status=$(timeout 20 rostopic echo -n 1 /otrack/status) || fail "no status"
grep -A1 'key: "images"' <<<"$status" | grep -q 'value: "90"' || fail "the idle node did not see the images: $status"
grep -A1 'key: "tracked_frames"' <<<"$status" | grep -q 'value: "0"' || fail "the idle node tracked: $status"

# Every frame's pose at 30 Hz and at 200 Hz.
bg rostopic echo -p /otrack/sphere_pointer/pose > poses.csv 2> echo.log
bg rostopic echo -p /otrack/sphere_pointer/pose_with_covariance > covariance.csv 2> echo_cov.log
bg rostopic echo -p /tf > tf.csv 2> echo_tf.log
bg rostopic echo -p /otrack/status > status.csv 2> echo_status.log
for topic in /otrack/sphere_pointer/pose /otrack/sphere_pointer/pose_with_covariance /tf /otrack/status; do
  wait_for 20 bash -c "rostopic info $topic | grep -q rostopic" || fail "echo did not subscribe to $topic"
done
expected=$(grep -vc '^#' track.tum)
# The waits are long because rostopic echo (Python) lags far behind on a loaded machine; they
# end as soon as the poses are there.
for rate in 1 6.6667; do  # the bag's 30 fps, and 200 Hz
  before=$(lines poses.csv)
  timeout 60 rosbag play -q --wait-for-subscribers -r $rate scene.bag > play.log 2>&1 || fail "rosbag play -r $rate"
  hz=$(awk -v r=$rate 'BEGIN { printf "%.0f", 30 * r }')
  wait_for 60 bash -c "[ \$((\$(grep -vc '^%' poses.csv) - $before)) -ge $expected ]"
  got=$(($(lines poses.csv) - before))
  echo "at $hz Hz: $got poses of $expected tracked frames reached rostopic echo"
  [ "$got" -eq "$expected" ] || fail "at $hz Hz, $got poses of $expected reached rostopic echo"
done
# The echoed poses are otrack-track's (metres to mm), at the images' stamps and frame_id.
awk -F, 'NR > 1 { if ($4 != "camera") { print "frame_id " $4; exit 1 }
           printf "%.9f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", $3 / 1e9, 1e3 * $5, 1e3 * $6, 1e3 * $7, $8, $9, $10, $11 }' \
  poses.csv > echoed.tum || fail "an echoed pose's frame_id is not the image's"
same_poses track.tum echoed.tum || fail "the node's poses are not otrack-track's"
# ... and against the scene's truth (the first play's 90): the tip within half a millimetre.
head -n "$expected" echoed.tum > echoed_first.tum
score=$("$evaluate" --estimate echoed_first.tum --truth scene/groundtruth.tum --tip "0 -120 0" \
  --offset -1000000000 --min-matched "$expected" --max-tip-median 0.5) || fail "the node's poses against the truth: $score"
grep '^tip' <<<"$score"
# tf: camera -> the tool and its tip, at the same stamps.
grep -q ',camera,sphere_pointer,' tf.csv || fail "no camera -> sphere_pointer transform on /tf"
grep -q ',camera,sphere_pointer_tip,' tf.csv || fail "no camera -> sphere_pointer_tip transform on /tf"
# The covariance is the estimator's, in m^2 and rad^2: sigma(x) of micrometres to a millimetre,
# a rotation's of under a tenth of a radian.
awk -F, 'NR == 2 { v = $12; r = $33; if (!(v > 1e-12 && v < 1e-6 && r > 0 && r < 1e-2)) { print "var(x) = " v " m^2, var(rx) = " r; exit 1 } }' \
  covariance.csv || fail "the covariance is not the estimator's"
grep -q 'tracked,true' status.csv || fail "the status never says tracked"
# The camera stops (the bag ended): the node says so, and runs on.
wait_for 10 grep -q 'no image on /camera/image_raw for' status.csv || fail "no status of the camera that stopped"
median_of() {  # median_of KEY FILE: the median of a status value
  grep -o "$1,[0-9.]*" "$2" | cut -d, -f2 | sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'
}
echo "the node's status: processing median $(median_of processing_ms status.csv) ms a frame (640x360)"

# A live camera (the frames stamped as they are sent, by otrack-ros-rig publish): the
# latency from the image's stamp to the pose, as the status gives it.
bg rostopic echo -p /otrack/status > live_status.csv 2> echo_live.log
wait_for 20 bash -c 'rostopic info /otrack/status | grep -c rostopic | grep -q 2' || fail "echo did not subscribe"
timeout 60 "$rig_tool" publish --camera scene/camera.yaml --input scene/frames/frame_%05d.png --topic /camera/image_raw \
  --frame-id camera --fps 30 --wait 0 > publish_live.log 2>&1 || fail "otrack-ros-rig publish (a live camera)"
wait_for 10 bash -c "[ \$(grep -c 'tracked,true' live_status.csv) -ge 80 ]" || fail "the live camera's frames were not tracked"
echo "a live camera: latency from the image's stamp to the pose median $(median_of latency_ms live_status.csv) ms," \
     "processing $(median_of processing_ms live_status.csv) ms"
kill "${pids[0]}"  # the node

# Bad input: a clear status each time, and the node runs on.
bg "$node" __name:=bad_size image:=/bad/image_raw _tool:="$work/scene/tool.yaml" > bad_size.log 2>&1
bg rostopic pub -r 20 /bad/camera_info sensor_msgs/CameraInfo \
  "{width: 320, height: 240, distortion_model: plumb_bob, D: [0, 0, 0, 0, 0], K: [300, 0, 160, 0, 300, 120, 0, 0, 1], P: [300, 0, 160, 0, 0, 300, 120, 0, 0, 0, 1, 0]}" \
  > pub_bad.log 2>&1
bg "$node" __name:=no_info image:=/noinfo/image_raw _tool:="$work/scene/tool.yaml" > no_info.log 2>&1
bg "$node" __name:=encoding image:=/enc/image_raw _tool:="$work/scene/tool.yaml" > encoding.log 2>&1
bg rostopic pub -r 20 /enc/camera_info sensor_msgs/CameraInfo \
  "{width: 2, height: 2, distortion_model: plumb_bob, D: [0, 0, 0, 0, 0], K: [3, 0, 1, 0, 3, 1, 0, 0, 1], P: [3, 0, 1, 0, 0, 3, 1, 0, 0, 0, 1, 0]}" \
  > pub_enc_info.log 2>&1
bg rostopic pub -r 20 /enc/image_raw sensor_msgs/Image \
  "{header: {frame_id: camera}, height: 2, width: 2, encoding: 32FC1, step: 8, data: [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]}" \
  > pub_enc.log 2>&1
for n in bad_size no_info encoding; do
  bg rostopic echo /$n/status > ${n}_status.txt 2>&1
  bg rostopic echo /$n/sphere_pointer/pose > ${n}_poses.txt 2>&1
done
for n in bad_size no_info encoding; do
  wait_for 20 bash -c "rostopic info /$n/status | grep -q rostopic" || fail "echo did not subscribe to /$n/status"
done
wait_for 20 bash -c 'rostopic info /bad/camera_info | grep -q "/bad_size "' || fail "bad_size did not subscribe"
timeout 60 rosbag play -q scene.bag /camera/image_raw:=/bad/image_raw > play_bad.log 2>&1 || fail "rosbag play (bad size)"
timeout 60 rosbag play -q scene.bag /camera/image_raw:=/noinfo/image_raw /camera/camera_info:=/elsewhere/camera_info \
  > play_noinfo.log 2>&1 || fail "rosbag play (no camera_info)"
wait_for 10 grep -q 'the image is 640x360, camera_info is for 320x240' bad_size_status.txt ||
  fail "no status of the camera_info's other size"
wait_for 10 grep -q 'no camera_info on /noinfo/camera_info yet' no_info_status.txt || fail "no status of the missing camera_info"
wait_for 10 grep -q "image encoding '32FC1' cannot be taken" encoding_status.txt || fail "no status of the encoding"
for n in bad_size no_info encoding; do
  grep -q 'position:' ${n}_poses.txt && fail "$n published a pose from input it cannot take"
  rosnode ping -c 1 /$n > /dev/null 2>&1 || fail "the node $n did not run on"
done
echo "ros_node.sh: all checks passed"
