#!/usr/bin/env bash
# The study targets of issue 17 (tests/bench/study_targets.tsv), timed as part of `make bench`:
# the whole study phase (`make -jJOBS studies`, by scripts/time_studies.sh, whose per-stage table
# is printed) and each listed study alone (`make -jJOBS study-<name>`), every run into its own
# empty temporary results folder (the tree's results/ is never touched). Writes the wall times in
# Google Benchmark's JSON form (one iteration run per target, counters target_ms and today_ms) so
# that scripts/bench_summary.py prints their target lines beside the benchmarks'.
#   scripts/bench_studies.sh OUT.json        # JOBS=2
# Needs the stage executables built (make build). Exit code: 0, or make's when a study fails.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:?usage: bench_studies.sh OUT.json}"
JOBS="${JOBS:-2}"
targets=tests/bench/study_targets.tsv
tmp=$(mktemp -d /tmp/spm-bench-studies.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
now_ms() { echo $(( $(date +%s%N) / 1000000 )); }

# Prints the wall time (ms) of running "$@"; its output goes to $tmp/last.log (shown on failure).
timed() {
  local start status=0
  start=$(now_ms)
  "$@" >"$tmp/last.log" 2>&1 || status=$?
  if [ "$status" -ne 0 ]; then
    echo "bench_studies: '$*' failed (exit $status):" >&2
    cat "$tmp/last.log" >&2
    exit "$status"
  fi
  echo $(( $(now_ms) - start ))
}

entries=()
while IFS=$'\t' read -r name what target_ms today_ms source; do
  case "$name" in ''|'#'*) continue ;; esac
  mkdir -p "$tmp/$name"
  if [ "$name" = phase ]; then
    echo "bench_studies: $what (scripts/time_studies.sh) ..."
    ms=$(timed env JOBS="$JOBS" RESULTS_DIR="$tmp/$name" scripts/time_studies.sh)
    sed -n '/^Per stage/,$p' "$tmp/last.log"
  else
    echo "bench_studies: $what ..."
    ms=$(timed make --no-print-directory -j "$JOBS" "study-$name" RESULTS="$tmp/$name")
  fi
  echo "bench_studies: $what: $ms ms (target $target_ms ms)"
  entries+=("$(printf '{"name": "STUDY_%s", "run_name": "STUDY_%s", "run_type": "iteration", "iterations": 1, "real_time": %s, "cpu_time": %s, "time_unit": "ms", "target_ms": %s, "today_ms": %s, "label": "%s"}' \
    "$name" "$name" "$ms" "$ms" "$target_ms" "$today_ms" "$what")")
done < "$targets"
{
  echo '{"context": {"executable": "scripts/bench_studies.sh", "jobs": '"$JOBS"'}, "benchmarks": ['
  for i in "${!entries[@]}"; do
    [ "$i" -gt 0 ] && echo ","
    printf '  %s' "${entries[$i]}"
  done
  echo
  echo ']}'
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "bench_studies: wrote $out"
