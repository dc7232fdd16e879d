#!/usr/bin/env bash
# Installs every Debian package that fbpf's build, tests and tools need, and nothing else; then
# the one test-only tool from the npm registry, the reference MCAP reader (@mcap/core, pinned),
# into build/tools/node_modules (project-local; docs/testing.md): the flight-log tests compare
# the daemon's files with it, and skip when node, npm or the module is absent.
# Idempotent: when everything is present it only asks dpkg and exits (well under a second).
# Works as root; uses sudo otherwise. The package lists are scripts/deps/*.txt, one package a
# line, '#' starts a comment; each file says which part of fbpf needs them.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
quiet=0
[[ "${1:-}" == "-q" ]] && quiet=1

mapfile -t wanted < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$here"/deps/*.txt | grep -v '^$' | sort -u)

# One dpkg-query for all of them: "name installed" for each package dpkg knows.
declare -A state=()
while read -r name status; do
  state[${name%%:*}]=$status
done < <(dpkg-query -W -f='${Package} ${db:Status-Status}\n' "${wanted[@]}" 2>/dev/null || true)
missing=()
for pkg in "${wanted[@]}"; do
  [[ "${state[$pkg]:-}" == "installed" ]] || missing+=("$pkg")
done

# The reference MCAP reader, a test-only tool (npm registry: docs/testing.md).
mcap_version=2.2.2
tools="$here/../build/tools"
node_tools() {
  if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    echo "setup: node/npm not found: the flight-log tests will skip the reference MCAP reader" >&2
    return 0
  fi
  local installed
  installed=$(sed -n 's/^ *"version": *"\([^"]*\)".*/\1/p' \
    "$tools/node_modules/@mcap/core/package.json" 2>/dev/null | head -n 1 || true)
  if [[ "$installed" == "$mcap_version" ]]; then
    ((quiet)) || echo "setup: @mcap/core $mcap_version present in build/tools"
    return 0
  fi
  echo "setup: installing @mcap/core@$mcap_version into build/tools (test-only)"
  mkdir -p "$tools"
  if ! npm install --prefix "$tools" --no-audit --no-fund --no-save "@mcap/core@$mcap_version"; then
    echo "setup: npm could not install @mcap/core: the flight-log tests will skip it" >&2
  fi
}

if ((${#missing[@]} == 0)); then
  ((quiet)) || echo "setup: all ${#wanted[@]} packages present"
  node_tools
  exit 0
fi

echo "setup: installing ${#missing[@]} missing packages: ${missing[*]}"
if [[ $(id -u) -eq 0 ]]; then
  sudo=()
elif command -v sudo >/dev/null; then
  sudo=(sudo)
else
  echo "setup: not root and no sudo; install these packages by hand: ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
node_tools
echo "setup: done"
