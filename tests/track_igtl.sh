#!/bin/bash
# otrack-track --igtl as a user runs it, against OpenIGTLink's own ReceiveServer: every
# tracked frame's two TRANSFORMs arrive; a tool name too long for the protocol stops the start
# with the fix named; a port in use is said and the tracking goes on.
# usage: track_igtl.sh OTRACK_MAKE_SCENE OTRACK_TRACK RECEIVE_SERVER WORK_DIR
set -u
make_scene=$1 track=$2 receive_server=$3 work=$4
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
"$make_scene" --preset spheres --frames 24 --out "$work/scene" >/dev/null || fail "otrack-make-scene"
args=(--camera "$work/scene/camera.yaml" --tool "$work/scene/tool.yaml" --input "$work/scene/frames/frame_%05d.png")
port=$(( 20000 + RANDOM % 20000 ))

timeout 30 "$receive_server" "$port" > "$work/peer.txt" 2>&1 &
peer=$!
for _ in $(seq 100); do (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null && break; sleep 0.05; done

# sphere_pointer -> SpherePointerToTracker: 22 characters, more than the protocol's 20.
out=$("$track" "${args[@]}" --igtl "127.0.0.1:$port" 2>&1); rc=$?
echo "$out"
[ $rc -eq 2 ] || fail "a device name too long must stop the start (exit 2), got $rc"
grep -q -- "--igtl-name" <<<"$out" || fail "the message does not name the fix"

out=$("$track" "${args[@]}" --igtl "127.0.0.1:$port" --igtl-name Pointer --tum "$work/out.tum" 2>&1); rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "exit $rc"
tracked=$(grep -vc '^#' "$work/out.tum")
[ "$tracked" -gt 0 ] || fail "nothing tracked"
grep -q "igtl     $tracked of $tracked poses reached a receiver" <<<"$out" || fail "not every tracked pose reached the receiver"
for _ in $(seq 100); do
  [ "$(grep -c '^Receiving TRANSFORM data type.' "$work/peer.txt")" -eq $((2 * tracked)) ] && break; sleep 0.05
done
[ "$(grep -c '^Receiving TRANSFORM data type.' "$work/peer.txt")" -eq $((2 * tracked)) ] ||
  fail "ReceiveServer printed $(grep -c '^Receiving TRANSFORM' "$work/peer.txt") TRANSFORMs, expected $((2 * tracked))"

# The port is ReceiveServer's: otrack's server cannot listen there, says so, and tracks on.
out=$("$track" "${args[@]}" --igtl-server "$port" --igtl-name Pointer --tum "$work/out2.tum" 2>&1); rc=$?
echo "$out"
kill "$peer" 2>/dev/null
[ $rc -eq 0 ] || fail "a port in use must not fail the tracking: exit $rc"
grep -q "cannot listen on port $port (Address already in use)" <<<"$out" || fail "the port in use is not said"
cmp -s "$work/out.tum" "$work/out2.tum" || fail "the trajectory differs with the stream off"
echo "passed"
