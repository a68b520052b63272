#!/usr/bin/env bash
# The ROS 1 node (ros/) end to end, on Debian 12's ROS packages:
#   1. apt-get installs them when missing;
#   2. installs ${HYDRA_BUILD_DIR:-build} into a temporary prefix, builds
#      ros/ against it (find_package(hydra_rt) + roscpp's pkg-config) and
#      runs its ROS-free convert_test;
#   3. writes the replay fixture (tests/python/replay_fixture.py: a policy,
#      its 40-tick episode and a scene) and its `hydra-rt run --events`;
#   4. starts its own rosmaster on 127.0.0.1 at a free port and the node with
#      ~tick_on:=complete_set; ros/test/replay.py sends the episode at 10 Hz,
#      one observation set at a time (waiting for each tick's command), plus
#      bad sets that must hold, and compares the commands with the events;
#   5. restarts the node on its 10 Hz timer; replay.py stops a camera's
#      publisher: the first tick past max_age must hold (stale);
#   6. stops everything it started (also on failure: the EXIT trap) and
#      prints one summary line.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
build="${HYDRA_BUILD_DIR:-build}"
case "$build" in /*) ;; *) build="$root/$build" ;; esac
[ -x "$build/hydra-rt" ] || { echo "ros_test: $build/hydra-rt is missing (run scripts/build.sh)" >&2; exit 2; }

packages=(ros-core libroscpp-dev libsensor-msgs-dev libgeometry-msgs-dev libdiagnostic-msgs-dev
  libstd-msgs-dev catkin python3-rospy python3-rosmaster python3-sensor-msgs python3-geometry-msgs
  python3-diagnostic-msgs python3-std-msgs)
bash scripts/apt_install.sh "${packages[@]}" >/dev/null

work="$(mktemp -d)"
pids=()
exited() { ! kill -0 "$1" 2>/dev/null || [[ "$(ps -o stat= -p "$1")" == Z* ]]; }
forget() {  # pid: waited for, so no longer ours to stop
  local p keep=()
  for p in "${pids[@]}"; do [ "$p" = "$1" ] || keep+=("$p"); done
  pids=("${keep[@]}")
}
cleanup() {
  local pid
  # TERM: background jobs of a script ignore INT (the node and the master handle it, python does not)
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do exited "$pid" && break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP

cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S ros -B "$work/ros-build" -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/ros-build" -j2 >/dev/null
node="$work/ros-build/hydra_rt_node"
"$work/ros-build/convert_test"

fx="$work/fixture"
/usr/bin/python3 tests/python/replay_fixture.py "$fx" >/dev/null
"$build/hydra-rt" run "$fx/m.hblob" --observations "$fx/episode.npz" --scene "$fx/scene.json" \
  --timeout 0.5 --events "$fx/events.jsonl" >/dev/null
config="$root/tests/fixtures/small_two_camera.json"

port="$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_IP=127.0.0.1 ROS_MASTER_URI="http://127.0.0.1:$port"
export ROS_HOME="$work/ros_home" ROS_LOG_DIR="$work/ros_log"
unset ROS_HOSTNAME
rosmaster --core -p "$port" >"$work/master.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  /usr/bin/python3 -c "import rosgraph, sys; sys.exit(0 if rosgraph.is_master_online() else 1)" && break
  sleep 0.1
done
/usr/bin/python3 -c "import rosgraph, sys; sys.exit(0 if rosgraph.is_master_online() else 1)" ||
  { echo "ros_test: rosmaster did not start on port $port" >&2; cat "$work/master.log" >&2; exit 1; }

start_node() {  # log extra params...
  local log="$1"
  shift
  "$node" _blob:="$fx/m.hblob" _scene:="$fx/scene.json" _timeout:=0.5 _rate:=10.0 "$@" \
    >"$work/$log" 2>&1 &
  node_pid=$!
  pids+=("$node_pid")
}
replay() {  # out-file mode args...: ros/test/replay.py, stopped by the trap too
  local out="$1"
  shift
  /usr/bin/python3 ros/test/replay.py "$@" >"$work/$out" 2>&1 &
  local pid=$!
  pids+=("$pid")
  local rc=0
  wait "$pid" || rc=$?
  forget "$pid"
  return "$rc"
}
stop_node() {  # log
  kill -INT "$node_pid"
  local rc=0
  wait "$node_pid" || rc=$?
  forget "$node_pid"
  [ "$rc" = 0 ] || { echo "ros_test: the node exited with $rc" >&2; cat "$work/$1" >&2; exit 1; }
}

# Two threads, pinned: the outputs are bitwise those of one thread (PolicyOptions::threads).
start_node node-exact.log _tick_on:=complete_set _threads:=2 _pin_cpu:=0
# With the Python module built: also the float64 bits of its Policy + ModeMachine replay.
reference=()
compgen -G "$build/python/hydra_rt*.so" >/dev/null &&
  reference=("$fx/m.hblob" "$fx/scene.json" 0.5 "$build/python")
replay exact.out exact "$fx/episode.npz" "$fx/events.jsonl" "$config" "${reference[@]}" ||
  { cat "$work/exact.out" "$work/node-exact.log" >&2; exit 1; }
exact="$(cat "$work/exact.out")"
stop_node node-exact.log

start_node node-stop.log _tick_on:=timer _max_age:=0.15
replay stop.out stop "$fx/episode.npz" "$config" 0.15 ||
  { cat "$work/stop.out" "$work/node-stop.log" >&2; exit 1; }
stop="$(cat "$work/stop.out")"
stop_node node-stop.log

grep -v '^summary: ' <<<"$exact"$'\n'"$stop"
summary="$(sed -n 's/^summary: //p' <<<"$exact"$'\n'"$stop" | paste -sd'|' | sed 's/|/, /g')"
echo "ros_test: $summary"
