#!/bin/bash
# An ArUco tool whose marker is partly hidden (the aruco_occluded scene: twice the preset's
# speed, blurred, a disc over part of the marker in frames 30-55 and 95-120), tracked by
# otrack-track's aruco pipeline and by aruco-klt (the marker pose, and a KLT pose on the
# marker where ArUco decodes nothing), both scored with otrack-evaluate; the parameters of
# aruco-klt by name, and a sphere tool refused.
# usage: track_klt.sh OTRACK_MAKE_SCENE OTRACK_TRACK OTRACK_EVALUATE WORK_DIR
set -u
make_scene=$1 track=$2 evaluate=$3 work=$4
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
s=$work/scene
"$make_scene" --preset aruco_occluded --out "$s" >/dev/null || fail "otrack-make-scene --preset aruco_occluded"
tip=$(sed -n 's/^tip: \[\(.*\)\]/\1/p' "$s/tool.yaml" | tr -d ',')
for p in aruco aruco-klt; do  # each into $work/<pipeline>.tum
  out=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --input "$s/frames/frame_%05d.png" --pipeline "$p" \
        --tum "$work/$p.tum" 2>&1) || fail "otrack-track --pipeline $p: $out"
  grep -E '^tracked|^lost' <<<"$out"
done
alone=$(grep -vc '^#' "$work/aruco.tum")
klt=$(grep -vc '^#' "$work/aruco-klt.tum")
printf 'ArUco alone: %s poses of 150; ArUco with KLT: %s (50 frames have the marker partly hidden)\n' "$alone" "$klt"
[ "$alone" -le 102 ] || fail "ArUco alone gave $alone poses: the marker is partly hidden in 50 of the 150 frames"
[ "$klt" -ge $((alone + 18)) ] || fail "aruco-klt gave $klt poses, not 18 more than ArUco alone ($alone)"
# Every pose within 4 mm at the tip, below the 5 mm of a false pose (a 50 mm marker's
# features carry a tip 100 mm away), and as good as ArUco's in the median.
out=$("$evaluate" --estimate "$work/aruco-klt.tum" --truth "$s/groundtruth.tum" --tip "$tip" --max-tip-median 0.8 --max-tip-max 4 2>&1) ||
  fail "aruco-klt: a tip median above 0.8 mm or a pose more than 4 mm off: $out"
grep -E '^matched|^tip' <<<"$out"
out=$("$evaluate" --estimate "$work/aruco.tum" --truth "$s/groundtruth.tum" --tip "$tip" 2>&1) || fail "otrack-evaluate: $out"
grep -E '^matched|^tip' <<<"$out"
params=$("$track" --camera "$s/camera.yaml" --tool "$s/tool.yaml" --pipeline aruco-klt --list-params 2>&1)
grep -q '^klt.product' <<<"$params" && grep -q '^klt.max_frames_alone' <<<"$params" && grep -q '^pose\.' <<<"$params" ||
  fail "--list-params lacks KLT's or the marker pose's parameters: $params"
# A sphere tool: refused, with the reason.
"$make_scene" --preset spheres --frames 2 --out "$work/spheres" >/dev/null || fail "otrack-make-scene --preset spheres"
msg=$("$track" --camera "$work/spheres/camera.yaml" --tool "$work/spheres/tool.yaml" \
      --input "$work/spheres/frames/frame_%05d.png" --pipeline aruco-klt 2>&1)
[ $? -eq 2 ] && grep -q 'carries no ArUco marker' <<<"$msg" || fail "a sphere tool in aruco-klt: $msg"
echo "PASSED"
