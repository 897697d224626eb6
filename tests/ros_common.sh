# What the ROS test scripts share (sourced, in the test's work folder): a roscore of the
# test's own on a free port, its processes cleaned up at the end, bounded waits.
pids=() core=
# roscore runs in a process group of its own (roslaunch, rosmaster, rosout): SIGINT to the
# group, as Ctrl-C would, and what is left after 5 s is killed.
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done
  [ -n "$core" ] && kill -INT -- -"$core" 2>/dev/null
  for _ in $(seq 50); do
    alive=0
    for p in "${pids[@]}" ${core:+-$core}; do kill -0 -- "$p" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  [ -n "$core" ] && kill -9 -- -"$core" 2>/dev/null
}
trap cleanup EXIT
fail() {
  echo "FAILED: $*"
  for f in *.log; do [ -s "$f" ] && { echo "--- $f"; tail -20 "$f"; }; done
  exit 1
}
# A port nothing listens on (a connection to it is refused), and ROS's files here.
port=$((20000 + $$ % 30000))
while (exec 3<>/dev/tcp/127.0.0.1/$port) 2>/dev/null; do port=$((port + 1)); done
export ROS_MASTER_URI=http://localhost:$port ROS_HOME=$PWD/ros_home ROS_LOG_DIR=$PWD/ros_log
bg() { "$@" & pids+=($!); }  # a process the cleanup stops
start_roscore() {
  setsid roscore -p "$port" > roscore.log 2>&1 &
  core=$!
}
wait_for() {  # wait_for SECONDS COMMAND...: until the command succeeds
  local until=$((SECONDS + $1)); shift
  until "$@" >/dev/null 2>&1; do [ $SECONDS -lt $until ] || return 1; sleep 0.2; done
}
