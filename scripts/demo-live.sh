#!/usr/bin/env bash
# The live half of `make demo`: the unmodified daemon flies the paper's mission in the live
# simulated world. Starts `fbpf sim` and `fbpfd --config config/sim.toml`, flies take-off → goto
# the goal → land with `fbpfctl`, prints reached, localized and the time, stops both (by their
# PIDs), and leaves the live flight's top view beside the lockstep experiment's.
# Usage: scripts/demo-live.sh [OUT_DIR]   (default out/demo; the lockstep run writes there first)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/demo}
arena=config/arenas/paper.toml
live=$out/live
mkdir -p "$live"
who=demo run_prefix=fbpf-demo
source scripts/sim-session.sh

field() { ctl status | sed -n "s/^$1: //p"; }

echo "demo: live flight: fbpf sim on $arena, fbpfd with config/sim.toml (logs in $live/)"
"$fbpf" sim --arena "$arena" --out "$live" --beside "$out" >"$live/sim.log" 2>&1 &
sim_pid=$!
"$fbpfd" --config config/sim.toml --socket "$socket" >"$live/fbpfd.log" 2>&1 &
daemon_pid=$!
wait_status '^flight.pose_valid: true' 30
wait_status '^vision.frames: [1-9][0-9]+' 30
height=$(sed -n 's/^flight_height_m *= *//p' "$arena")
goal=$(sed -n 's/^goal_m *= *\[\(.*\)\]/\1/p' "$arena" | tr -d ' ' | tr ',' ' ')
read -r gx gy <<<"$goal"

ctl takeoff "$height" >/dev/null
wait_status '^state: hovering' 30
ctl goto "$gx" "$gy" "$height" >/dev/null
wait_status '^navigation.active: false' 120
reached=$(field navigation.reached)
localized=$(field navigation.localized)
time_s=$(field navigation.time_s)
min_inliers=$(field navigation.min_inliers)
ctl land >/dev/null
wait_status '^state: idle' 30

kill -TERM "$daemon_pid"
wait "$daemon_pid" && daemon_status=0 || daemon_status=$?
daemon_pid=""
kill -INT "$sim_pid"
wait "$sim_pid" || true
sim_pid=""
echo "demo: live flight (fbpfd in fbpf sim, mode fbpf): reached=$reached localized=$localized" \
  "time=${time_s} s min_inliers=$min_inliers; fbpfd exited $daemon_status"
echo "demo: live top view $live/top_view_live.png, beside the lockstep one in $live/live_vs_lockstep.png"
[[ "$reached" == true && "$localized" == true && "$daemon_status" == 0 ]]
