#!/usr/bin/env bash
# The daemon's latency and CPU budget (docs/profiling.md): fbpfd flies `fbpf sim` for DURATION
# seconds (take-off, goto the goal and back, repeated, land) twice, with and without the profiling
# mode (`fbpfd --profile DIR`), and measures the daemon's CPU over the flight from /proc/PID/stat
# (utime + stime). Ends with one line:
#   summary: e2e_frame_p50_ms=… e2e_frame_p99_ms=… vision_p99_ms=… radio_p99_us=…
#            control_wake_p99_us=… cpu_pct=… profile_overhead_pct=…
# cpu_pct is the profiled run's (percent of one core); profile_overhead_pct the profiled run's
# minus the plain one's, same flight, same length. On a shared machine both are noisy: run it on
# an idle one, and read the overhead as a bound, not a measurement, when it is near the noise.
# Usage: bench/daemon_budget.sh [DURATION_S] [OUT_DIR]   (defaults 60, out/budget)
set -euo pipefail
cd "$(dirname "$0")/.."
duration=${1:-60}
out=${2:-out/budget}
arena=config/arenas/paper.toml
mkdir -p "$out"
who=budget run_prefix=fbpf-budget
source scripts/sim-session.sh
for b in "$fbpf" "$fbpfd" "$fbpfctl"; do
  [[ -x $b ]] || { echo "budget: $b is missing: make build first" >&2; exit 1; }
done
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }

# Ports and a camera socket of this run's own, so that it does not meet another sim.
crtp_port=$((20000 + RANDOM % 20000))
natnet_port=$((crtp_port + 1))
data_port=$((crtp_port + 2))
camera=$run/camera.sock
config=$run/fbpfd.toml
sed -e "s|udp://127.0.0.1:19850|udp://127.0.0.1:$crtp_port|" \
  -e "s|natnet://127.0.0.1:1510?|natnet://127.0.0.1:$natnet_port?|" \
  -e "s|data_port=1511|data_port=$data_port|" \
  -e "s|sim:///tmp/fbpf-sim-camera.sock|sim://$camera|" \
  -e "s|calibration = \"calibration/|calibration = \"$PWD/config/calibration/|" \
  config/sim.toml >"$config"

height=$(sed -n 's/^flight_height_m *= *//p' "$arena")
read -r gx gy <<<"$(sed -n 's/^goal_m *= *\[\(.*\)\]/\1/p' "$arena" | tr -d ' ' | tr ',' ' ')"
read -r sx sy <<<"$(sed -n 's/^start_m *= *\[\(.*\)\]/\1/p' "$arena" | tr -d ' ' | tr ',' ' ')"

# One flight of $duration s; $1: "on" (profiled into $out/profile) or "off". Prints cpu_pct.
fly() {
  local mode=$1 profile=()
  [[ $mode == on ]] && rm -rf "$out/profile" && profile=(--profile "$out/profile")
  "$fbpf" sim --arena "$arena" --crtp-port "$crtp_port" --natnet-port "$natnet_port" \
    --natnet-data-port "$data_port" --camera-socket "$camera" >"$out/sim-$mode.log" 2>&1 &
  sim_pid=$!
  "$fbpfd" --config "$config" --socket "$socket" "${profile[@]}" >"$out/fbpfd-$mode.log" 2>&1 &
  daemon_pid=$!
  wait_status '^flight.pose_valid: true' 60
  wait_status '^vision.frames: [1-9][0-9]+' 60
  local t0 c0 t1 c1 end leg=0
  t0=$(date +%s.%N)
  c0=$(cpu_ticks "$daemon_pid")
  end=$((SECONDS + duration))
  ctl takeoff "$height" >/dev/null
  wait_status '^state: hovering' 30
  while ((SECONDS < end - 8)); do
    # A failsafe may have landed it (a loaded machine): take off again, then go on.
    if ctl status 2>/dev/null | grep -Eq '^state: (idle|landing)'; then
      wait_status '^state: (idle|hovering)' 30 || true
      if ctl status 2>/dev/null | grep -Eq '^state: idle'; then
        ctl takeoff "$height" >/dev/null 2>&1 || true
        wait_status '^state: hovering' 30 || true
      fi
    fi
    if ((leg % 2 == 0)); then ctl goto "$gx" "$gy" "$height" >/dev/null 2>&1 || sleep 0.5
    else ctl goto "$sx" "$sy" "$height" >/dev/null 2>&1 || sleep 0.5; fi
    leg=$((leg + 1))
    local limit=$((end - 8 - SECONDS))
    ((limit > 0)) && wait_status '^navigation.active: false' "$limit" 2>/dev/null || true
  done
  ctl land >/dev/null || true
  wait_status '^state: idle' 30 || true
  while ((SECONDS < end)); do sleep 0.2; done
  t1=$(date +%s.%N)
  c1=$(cpu_ticks "$daemon_pid")
  kill -TERM "$daemon_pid"
  wait "$daemon_pid" || true
  daemon_pid=""
  kill -INT "$sim_pid"
  wait "$sim_pid" || true
  sim_pid=""
  awk -v c0="$c0" -v c1="$c1" -v t0="$t0" -v t1="$t1" -v hz="$(getconf CLK_TCK)" \
    'BEGIN { printf "%.2f\n", 100.0 * (c1 - c0) / hz / (t1 - t0) }'
}

echo "budget: $duration s flights in fbpf sim, plain then profiled (logs in $out/)" >&2
cpu_off=$(fly off)
cpu_on=$(fly on)
table=$out/profile/latency.json
[[ -f $table ]] || { echo "budget: fbpfd wrote no $table" >&2; exit 1; }
# latency.json lists each stage's numbers before its "stage" name (keys sorted).
stage() {
  awk -v want="$1" -v key="\"$2\":" '
    index($0, key) { v = $2; gsub(/,/, "", v) }
    /"stage":/ { s = $2; gsub(/[",]/, "", s); if (s == want) { print v; exit } }' "$table"
}
ms() { awk -v v="$1" 'BEGIN { printf "%.2f", v / 1000.0 }'; }
echo "budget: the profiled run's table: $table, figure $out/profile/latency.png," \
  "trace $out/profile/trace.json (ui.perfetto.dev)" >&2
echo "summary: e2e_frame_p50_ms=$(ms "$(stage e2e.frame p50_us)")" \
  "e2e_frame_p99_ms=$(ms "$(stage e2e.frame p99_us)")" \
  "vision_p99_ms=$(ms "$(stage vision p99_us)")" \
  "radio_p99_us=$(stage radio.publish_to_sent p99_us)" \
  "control_wake_p99_us=$(stage control.wake p99_us)" \
  "cpu_pct=$cpu_on" \
  "profile_overhead_pct=$(awk -v a="$cpu_on" -v b="$cpu_off" 'BEGIN { printf "%.2f", a - b }')"
