#!/usr/bin/env bash
# Installs every Debian package that fbpf's build, tests and tools need, and nothing else.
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

if ((${#missing[@]} == 0)); then
  ((quiet)) || echo "setup: all ${#wanted[@]} packages present"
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
echo "setup: done"
