#!/usr/bin/env bash
# Installs the Debian packages named on the command line that are missing.
# As root: apt-get update (when the lists are empty or older than a day), then apt-get install.
# Not root: prints the exact apt-get line and exits 2.
set -euo pipefail
# One dpkg-query for all packages (every make run that builds or runs a study passes here: one
# query per package cost about 0.6 s a run). It prints "name status" for the packages it knows.
installed=" $(dpkg-query -W -f='${Package} ${Status}\n' "$@" 2>/dev/null | awk '/ install ok installed$/ { printf "%s ", $1 }' || true)"
missing=()
for p in "$@"; do
  case "$installed" in *" $p "*) ;; *) missing+=("$p") ;; esac
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
# SPM_SETUP_NOT_ROOT=1 takes the not-root path even as root (for the test of that path).
if [ "$(id -u)" -ne 0 ] || [ "${SPM_SETUP_NOT_ROOT:-0}" = 1 ]; then
  echo "setup: error: missing Debian packages, run as root: apt-get install -y ${missing[*]}" >&2
  exit 2
fi
echo "setup: installing ${missing[*]}" >&2
lists=(/var/lib/apt/lists/*_Packages)
if [ ! -e "${lists[0]}" ] || [ -n "$(find /var/lib/apt/lists -maxdepth 1 -name '*_Packages' -mmin +1440 -print -quit)" ]; then
  apt-get update -q
fi
DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
