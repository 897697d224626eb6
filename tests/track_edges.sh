#!/bin/bash
# A tool without markers as a user tracks it: the rendered instrument written to disk
# (tool.yaml with its mesh, model.cao for ViSP), otrack-track's edge method from
# --init-pose, scored with otrack-evaluate; beside it, with the same frames, model and
# initial pose, ViSP's vpMbEdgeTracker and vpMbEdgeKltTracker (otrack-visp-track, when
# this build has ViSP), scored the same way and printed side by side. Then the bad inputs:
# no --init-pose, a malformed one, one from which no edge is in view, a mesh that does not load.
# Started by the learned detector (--init-detector, trained with otrack-train-detector on
# another rendering) from a prior far off; and by an ArUco marker on the handle, the edges
# keeping the pose while the marker is hidden.
# usage: track_edges.sh OTRACK_MAKE_SCENE OTRACK_TRACK OTRACK_EVALUATE OTRACK_TRAIN_DETECTOR WORK_DIR [OTRACK_VISP_TRACK]
set -u
make_scene=$1 track=$2 evaluate=$3 train=$4 work=$5 visp=${6:-}
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
s=$work/scene
frames=60
"$make_scene" --preset instrument --frames $frames --out "$s" >/dev/null || fail "otrack-make-scene"
tip=$(sed -n 's/^tip: \[\(.*\)\]/\1/p' "$s/tool.yaml" | tr -d ',')
first=$(grep -v '^#' "$s/groundtruth.tum" | head -1 | cut -d' ' -f2-)

score() {  # name estimate [truth]: the evaluation's tip line, and the share of frames it paired
  local out
  out=$("$evaluate" --estimate "$2" --truth "${3:-$s/groundtruth.tum}" --tip "$tip" --json "$work/$1.json" 2>&1) || true
  printf '%-22s %s | %s\n' "$1" "$(grep -E '^matched' <<<"$out" | tr -s ' ')" "$(grep -E '^tip' <<<"$out" | tr -s ' ')"
}

out=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" \
      --init-pose "$first" --tum "$work/otrack.tum" --csv "$work/otrack.csv" 2>&1)
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "otrack-track: exit $rc"
grep -q 'grasper, edges: '$frames' frames' <<<"$out" || fail "the edge method is not named"
"$evaluate" --estimate "$work/otrack.tum" --truth "$s/groundtruth.tum" --tip "$tip" \
  --min-matched $((frames * 95 / 100)) --max-tip-median 0.5 --max-tip-max 5 >/dev/null ||
  fail "otrack: fewer than 95 % of the frames, a tip median above 0.5 mm, or a pose more than 5 mm off"
# The same from the truth file itself (--init-pose FILE takes its first pose).
"$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" \
  --init-pose "$s/groundtruth.tum" --tum "$work/otrack_file.tum" >/dev/null 2>&1 || fail "--init-pose FILE"
cmp -s "$work/otrack.tum" "$work/otrack_file.tum" || fail "--init-pose FILE and its first pose as numbers differ"

echo "--- side by side: $frames frames at 1280x720, one initialisation from the true first pose"
score "otrack edges+KLT" "$work/otrack.tum"
grep -E '^latency' <<<"$out" | sed 's/^/otrack edges+KLT       /'
if [ -n "$visp" ]; then
  for t in edge edge-klt; do
    v=$("$visp" --camera "$s/camera.yaml" --model "$s/model.cao" --input "$s/frames/frame_%05d.png" \
        --init-pose "$first" --tracker $t --tum "$work/visp_$t.tum" 2>&1) || { echo "$v"; fail "otrack-visp-track --tracker $t"; }
    score "ViSP $t" "$work/visp_$t.tum"
    grep -iE 'ms' <<<"$v" | tail -1 | sed "s/^/ViSP $t        /"
  done
else
  echo "(no ViSP in this build: apt-get install libvisp-mbt-dev for the comparison)"
fi

echo "--- started by the learned detector, from a prior 88 mm and 10 degrees off"
# A detector trained on another rendering (another motion, over a photograph), the prior
# the true first pose moved (+60, -40, +50) mm and turned 10 degrees about the camera's x.
"$make_scene" --preset instrument --seed 11 --frames 40 --background /usr/share/doc/opencv-doc/examples/data/building.jpg \
  --out "$work/train" >/dev/null || fail "the detector's training scene"
"$train" --boxes "$work/train/boxes.csv" --out "$work/detector.yaml" >/dev/null 2>&1 || fail "otrack-train-detector"
prior=$(awk '{ h = 5 * atan2(0, -1) / 180; s = sin(h); c = cos(h)  # q = (sin h, 0, 0, cos h) * q_first
               printf "%.4f %.4f %.4f %.9f %.9f %.9f %.9f", $1 + 60, $2 - 40, $3 + 50,
                      c*$4 + s*$7, c*$5 - s*$6, c*$6 + s*$5, c*$7 - s*$4 }' <<<"$first")
out=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" \
      --init-pose "$prior" --tum "$work/plain.tum" 2>&1)
grep -q '^tracked  0 ' <<<"$out" || fail "from the prior alone the edges should find nothing: $out"
out=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" \
      --init-pose "$prior" --init-detector "$work/detector.yaml" --tum "$work/detector.tum" 2>&1)
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "otrack-track --init-detector: exit $rc"
grep -q 'grasper, edges-detector: ' <<<"$out" || fail "the edges-detector pipeline is not named"
score "otrack from detector" "$work/detector.tum"
"$evaluate" --estimate "$work/detector.tum" --truth "$s/groundtruth.tum" --tip "$tip" \
  --min-matched $((frames * 85 / 100)) --max-tip-median 0.5 --max-tip-max 2 >/dev/null ||
  fail "from the detector: fewer than 85 % of the frames (it starts within a few), a tip median above 0.5 mm, or a pose more than 2 mm off"
printf '%%YAML:1.0\nwindow: [64, 64]\n' > "$work/not_a_model.yaml"
msg=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" --init-pose "$prior" \
      --init-detector "$work/not_a_model.yaml" 2>&1)
[ $? -eq 2 ] && grep -q 'otrack_hog_model' <<<"$msg" || fail "a detector file that is not a model: $msg"
msg=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" \
      --init-detector "$work/detector.yaml" 2>&1)
[ $? -eq 2 ] && grep -q 'needs --init-detector MODEL and --init-pose' <<<"$msg" || fail "a detector without a prior: $msg"

echo "--- an ArUco marker on the handle starts the edges, which keep the pose while it is hidden"
a=$work/aruco
"$make_scene" --preset instrument_aruco --frames 75 --out "$a" >/dev/null || fail "otrack-make-scene --preset instrument_aruco"
grep -q 'DICT_4X4_50' "$a/tool.yaml" && grep -q 'instrument.obj' "$a/tool.yaml" || fail "the tool file lacks the marker or the model"
out=$("$track" --camera "$a/camera.yaml" --tool "$a/tool.yaml" --input "$a/frames/frame_%05d.png" --tum "$work/aruco_edges.tum" 2>&1)
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "otrack-track (aruco-edges): exit $rc"
grep -q 'grasper, aruco-edges: 75 frames' <<<"$out" || fail "the aruco-edges pipeline is not named"
"$evaluate" --estimate "$work/aruco_edges.tum" --truth "$a/groundtruth.tum" --tip "$tip" \
  --min-matched $((75 * 95 / 100)) --max-tip-median 0.5 --max-tip-max 2 >/dev/null ||
  fail "marker + edges: fewer than 95 % of the frames (the marker is hidden in 60-74), a tip median above 0.5 mm, or a pose more than 2 mm off"
"$track" --camera "$a/camera.yaml" --tool "$a/tool.yaml" --input "$a/frames/frame_%05d.png" --pipeline aruco \
  --tum "$work/aruco_alone.tum" >/dev/null 2>&1 || fail "otrack-track --pipeline aruco"
alone=$(grep -vc '^#' "$work/aruco_alone.tum")
[ "$alone" -le 60 ] || fail "the marker alone gave $alone poses: it should be hidden from frame 60"
printf '%-22s %s poses of 75 (its marker hidden in frames 60-74)\n' "ArUco alone" "$alone"
score "ArUco + edges" "$work/aruco_edges.tum" "$a/groundtruth.tum"
params=$("$track" --camera "$a/camera.yaml" --tool "$a/tool.yaml" --list-params 2>&1)
grep -q '^edges.range_px' <<<"$params" && grep -q '^pose\.' <<<"$params" || fail "--list-params lacks the edges' or the marker pose's: $params"

echo "--- bad inputs"
msg=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" 2>&1)
[ $? -eq 2 ] && grep -q 'starts from a pose: --init-pose' <<<"$msg" || fail "no --init-pose: $msg"
msg=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" --init-pose "1 2 3" 2>&1)
[ $? -eq 2 ] && grep -q 'expected "tx ty tz qx qy qz qw"' <<<"$msg" || fail "a short --init-pose: $msg"
msg=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" --init-pose "0 0 -300 0 0 0 1" 2>&1)
[ $? -eq 2 ] && grep -q 'no edge of tool .grasper. is in view' <<<"$msg" || fail "a pose behind the camera: $msg"
sed 's/instrument.obj/missing.obj/' "$s/tool.yaml" > "$work/bad_tool.yaml"
msg=$("$track" --camera "$s/camera.yaml" --tool "$work/bad_tool.yaml" --input "$s/frames/frame_%05d.png" --init-pose "$first" 2>&1)
[ $? -eq 2 ] && grep -q 'missing.obj' <<<"$msg" || fail "a mesh that is not there: $msg"
echo "PASSED"
