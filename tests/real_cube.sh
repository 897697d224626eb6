#!/bin/bash
# Real footage of a tool without markers: ViSP's own test sequence for its model-based
# tracker (Debian's visp-images-data: 218 frames, 640x480, of an 84 mm cube on a desk,
# moved by hand, with its camera, its .cao model and its first pose). otrack-track's edge
# method follows it from that pose; beside it, ViSP's vpMbEdgeKltTracker (otrack-visp-track,
# when this build has ViSP) on the same frames, model and pose. No ground truth exists:
# the check is that otrack keeps the cube and agrees with ViSP's edge-klt tracker.
# usage: real_cube.sh OTRACK_TRACK OTRACK_EVALUATE WORK_DIR [OTRACK_VISP_TRACK]
set -u
track=$1 evaluate=$2 work=$3 visp=${4:-}
fail() { echo "FAILED: $*"; exit 1; }
d=/usr/share/visp-images-data/ViSP-images/mbt
[ -f "$d/cube.cao" ] || fail "$d/cube.cao is missing: apt-get install visp-images-data (scripts/deps does)"
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
# The camera of cube.xml (px, py, u0, v0; no distortion), in otrack's camera file.
cat > camera.yaml <<'YAML'
%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 547.7367575, 0., 338.7036994, 0., 542.0744058, 234.5083345, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
YAML
grep -q '<px>547.7367575</px>' "$d/cube.xml" || fail "cube.xml's camera is not the one written here"
# cube.cao in millimetres: its 8 points as the tool's model, its 6 faces as they are (ViSP's
# order is counter-clockwise from outside, as otrack's); the cube's centre as the tip.
awk '/^ *-?[0-9.]+ +-?[0-9.]+ +-?[0-9.]+ *(#.*)?$/ && n < 8 { v[n++] = sprintf("    - [%.1f, %.1f, %.1f]", $1 * 1000, $2 * 1000, $3 * 1000) }
     /^4 / { f[m++] = sprintf("    - [%s, %s, %s, %s]", $2, $3, $4, $5) }
     END { print "name: visp_cube\nmodel:\n  vertices:"; for (i = 0; i < n; i++) print v[i]
           print "  faces:"; for (i = 0; i < m; i++) print f[i]; print "tip: [-42.0, 42.0, 42.0]" }' "$d/cube.cao" > tool.yaml
awk '/^ *-?[0-9.]+ +-?[0-9.]+ +-?[0-9.]+ *(#.*)?$/ && n < 8 { printf "%.1f %.1f %.1f\n", $1 * 1000, $2 * 1000, $3 * 1000; n++; next } { print }' \
  "$d/cube.cao" > model.cao
# cube.0.pos: the first pose, metres and a rotation vector (theta u): as "tx ty tz qx qy qz qw" in mm.
init=$(tr -s ' \n' ' ' < "$d/cube.0.pos" | awk '{ t = sqrt($4 * $4 + $5 * $5 + $6 * $6); s = sin(t / 2) / t
  printf "%.6f %.6f %.6f %.9f %.9f %.9f %.9f", $1 * 1000, $2 * 1000, $3 * 1000, $4 * s, $5 * s, $6 * s, cos(t / 2) }')

out=$("$track" --camera camera.yaml --tool tool.yaml --input "$d/cube/image%04d.pgm" --init-pose "$init" --tum otrack.tum 2>&1)
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "otrack-track on the real cube: exit $rc"
poses=$(grep -vc '^#' otrack.tum)
[ "$poses" -ge $((218 * 95 / 100)) ] || fail "otrack kept the real cube in $poses of 218 frames (expected >= 95 %)"
if [ -n "$visp" ]; then
  "$visp" --camera camera.yaml --model model.cao --input "$d/cube/image%04d.pgm" --init-pose "$init" --tracker edge-klt \
    --tum visp.tum > visp.log 2>&1 || { cat visp.log; fail "otrack-visp-track --tracker edge-klt"; }
  agree=$("$evaluate" --estimate otrack.tum --truth visp.tum --tip "-42 42 42" 2>&1)
  echo "--- otrack against ViSP's vpMbEdgeKltTracker on the same frames (the cube's centre):"
  grep -E '^matched|^tip|^rotation' <<<"$agree"
  "$evaluate" --estimate otrack.tum --truth visp.tum --tip "-42 42 42" --max-tip-median 6 >/dev/null ||
    fail "otrack and ViSP's edge-klt tracker disagree on the cube's centre by more than 6 mm (median)"
else
  echo "(no ViSP in this build: apt-get install libvisp-mbt-dev for the comparison)"
fi
echo "PASSED"
