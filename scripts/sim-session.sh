# Sourced by the scripts that fly fbpfd in `fbpf sim` (scripts/demo-live.sh,
# bench/daemon_budget.sh): the binaries, a run directory with the command socket, the cleanup
# that stops the processes the script started (by their PIDs), and fbpfctl helpers.
# The caller sets `who` (its name in messages) and `run_prefix` before sourcing.
bin=build/release/daemon
fbpf=$bin/fbpf/fbpf
fbpfd=$bin/fbpfd/fbpfd
fbpfctl=$bin/fbpfctl/fbpfctl
run=$(mktemp -d "/tmp/${run_prefix:-fbpf-run}-XXXXXX")
socket=$run/fbpfd.sock
sim_pid=""
daemon_pid=""

# Whatever happens, the processes this script started are stopped, by their PIDs.
cleanup() {
  [[ -n "$daemon_pid" ]] && kill -TERM "$daemon_pid" 2>/dev/null && wait "$daemon_pid" 2>/dev/null
  [[ -n "$sim_pid" ]] && kill -INT "$sim_pid" 2>/dev/null && wait "$sim_pid" 2>/dev/null
  rm -rf "$run"
}
trap cleanup EXIT

ctl() { "$fbpfctl" --socket "$socket" "$@"; }
# Polls `fbpfctl status` until its text output matches the pattern, or gives up after $2 s.
wait_status() {
  local pattern=$1 limit=$2 start=$SECONDS
  until ctl status 2>/dev/null | grep -Eq "$pattern"; do
    if ((SECONDS - start > limit)); then
      echo "$who: timed out after ${limit} s waiting for /$pattern/; the daemon's status:" >&2
      ctl status >&2 || true
      return 1
    fi
    sleep 0.2
  done
}
