#!/usr/bin/env bash
# Runs the test suites that `make test` names, in order, each built by its own preset, and ends
# with one line counting every test of every suite: "total: N passed, N failed", after one line
# per suite with its build and test times (the whole run must stay well inside CI's budget).
# Usage: scripts/test-suites.sh release asan tsan fuzz
set -uo pipefail
cd "$(dirname "$0")/.."
jobs=${JOBS:-$(nproc)}
passed=0
failed=0
status=0
times=()
for suite in "$@"; do
  echo "== $suite suite"
  t0=$SECONDS
  if ! cmake --preset "$suite" >/dev/null || ! cmake --build --preset "$suite" -j "$jobs"; then
    echo "== $suite: build failed"
    exit 1
  fi
  t1=$SECONDS
  log=$(mktemp)
  ctest --preset "$suite" 2>&1 | tee "$log"
  rc=${PIPESTATUS[0]}
  times+=("$suite: build $((t1 - t0)) s, tests $((SECONDS - t1)) s")
  # "100% tests passed, 0 tests failed out of 36"
  line=$(grep -E '[0-9]+% tests passed, [0-9]+ tests? failed out of [0-9]+' "$log" | tail -n 1)
  rm -f "$log"
  if [[ -n "$line" ]]; then
    total=$(sed -E 's/.* out of ([0-9]+).*/\1/' <<<"$line")
    bad=$(sed -E 's/.*passed, ([0-9]+) tests? failed.*/\1/' <<<"$line")
    passed=$((passed + total - bad))
    failed=$((failed + bad))
  fi
  ((rc == 0)) || status=1
done
printf '== %s\n' "${times[@]}"
echo "total: $passed passed, $failed failed (${SECONDS} s)"
exit $status
