#!/usr/bin/env bash
# Per-stage wall times of the study phase of `make reproduce` (issue 17, target 4): runs
# `make -j<JOBS> studies` into an empty results folder (a temporary one unless RESULTS_DIR is
# given; the tree's results/ is never touched), prints each stage's time as run_stage reports it
# (studies/studies.mk), slowest first, the summed stage time per study, and the wall time of the
# whole phase against the target.
#   scripts/time_studies.sh            # JOBS=2, target 20 s
#   JOBS=1 TARGET_S=20 scripts/time_studies.sh
# Needs the stage executables built (make build). Exit code: make's (0 when every stage ran).
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-2}"
TARGET_S="${TARGET_S:-20}"
RESULTS_DIR="${RESULTS_DIR:-$(mktemp -d /tmp/spm-time-studies.XXXXXX)}"
if [ -n "$(ls -A "$RESULTS_DIR" 2>/dev/null)" ]; then
  echo "time_studies: $RESULTS_DIR is not empty (the times would be of a partial run)" >&2
  exit 2
fi
log="$(mktemp /tmp/spm-time-studies-log.XXXXXX)"
start=$(date +%s%N)
status=0
make --no-print-directory -j "$JOBS" studies RESULTS="$RESULTS_DIR" >"$log" 2>&1 || status=$?
wall_ms=$(( ($(date +%s%N) - start) / 1000000 ))

echo "Study phase: make -j$JOBS studies into $RESULTS_DIR"
echo
echo "Per stage (ms, slowest first):"
grep -E '^study [^ ]+: .* [0-9]+ ms$' "$log" | sed -E 's/^study ([^ ]+): (.*) ([0-9]+) ms$/\3 \1 \2/' |
  sort -rn | awk '{ ms = $1; $1 = ""; printf "  %8d  %s\n", ms, substr($0, 2) }'
echo
echo "Per study (sum of its stages, ms):"
grep -E '^study [^ ]+: .* [0-9]+ ms$' "$log" | sed -E 's/^study ([^/: ]+)[^ ]*: .* ([0-9]+) ms$/\1 \2/' |
  awk '{ t[$1] += $2 } END { for (s in t) printf "  %8d  %s\n", t[s], s }' | sort -rn
echo
verdict="met"
[ "$wall_ms" -le $(( TARGET_S * 1000 )) ] || verdict="NOT met"
awk -v ms="$wall_ms" -v t="$TARGET_S" -v v="$verdict" 'BEGIN { printf "Wall time of the study phase: %.1f s (target %s s: %s)\n", ms / 1000, t, v }'
if [ "$status" -ne 0 ]; then
  echo "make failed (exit $status); its output:" >&2
  cat "$log" >&2
fi
rm -f "$log"
exit "$status"
