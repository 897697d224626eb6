#!/bin/bash
# otrack-track as a user meets faults: a truncated frame in a PNG sequence (a row for every
# frame, the good ones tracked, the bad one counted) and a disk that fills (a file-size
# limit: a clear error, exit 1, what was written before it kept).
# usage: track_faults.sh OTRACK_MAKE_SCENE OTRACK_TRACK WORK_DIR
set -u
make_scene=$1 track=$2 work=$3
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
"$make_scene" --preset spheres --frames 12 --out "$work/scene" >/dev/null || fail "otrack-make-scene"
frames=$work/scene/frames
truncate -s 2000 "$frames/frame_00003.png"
args=(--camera "$work/scene/camera.yaml" --tool "$work/scene/tool.yaml" --input "$frames/frame_%05d.png")

out=$("$track" "${args[@]}" --csv "$work/log.csv" --tum "$work/out.tum" 2>&1); rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "a bad frame is not a failed run: exit $rc"
[ "$(wc -l < "$work/log.csv")" -eq 13 ] || fail "expected a header and 12 rows"
[ "$(grep -c ',bad_frame,' "$work/log.csv")" -eq 1 ] || fail "expected one bad_frame row"
grep -q '^3,[0-9.]*,bad_frame,' "$work/log.csv" || fail "frame 3 should be the bad one"
[ "$(grep -c ',tracked,' "$work/log.csv")" -eq 11 ] || fail "expected the 11 good frames tracked"
grep -q 'frame_00003.png: cannot be decoded' <<<"$out" || fail "the bad file is not named"
grep -q 'bad      1 frames' <<<"$out" || fail "the summary does not count the bad frame"

# A file-size limit of 1 KiB (ulimit -f counts 1024-byte blocks in bash): the CSV fills it.
out=$(ulimit -f 1; "$track" "${args[@]}" --csv "$work/full.csv" 2>&1); rc=$?
echo "$out"
[ $rc -eq 1 ] || fail "a full disk must end the run with exit 1, got $rc"
grep -q 'full.csv: write failed: File too large' <<<"$out" || fail "the failed write is not named"
grep -q '^frame,timestamp,status' "$work/full.csv" || fail "what was written before the limit is lost"
echo "passed"
