#!/usr/bin/env bash
# `make fuzz`: runs each libFuzzer target for a bounded time on a working corpus seeded from
# tests/fuzz/corpus/<target>/, prints the executions run and the crashes found per target, and
# copies each crasher into tests/fuzz/corpus/<target>/ so that it becomes a regression test
# (ctest fuzz_corpus_<target>). Exit 1 when a target crashed.
# Usage: scripts/fuzz.sh <bin dir> <seconds per target> <target>...
# FUZZ_RUNS=N in the environment: each target runs N executions instead of a time (the seconds
# are then not a limit), and the line says how long they took.
set -uo pipefail
bin=$1; seconds=$2; shift 2
work=${SPM_FUZZ_WORK:-build-fuzz/fuzz-work}
failed=0
for target in "$@"; do
  seeds=tests/fuzz/corpus/$target
  mkdir -p "$work/$target/corpus" "$work/$target/artifacts"
  log=$work/$target/log.txt
  if [ -n "${FUZZ_RUNS:-}" ]; then limit=(-runs="$FUZZ_RUNS"); else limit=(-max_total_time="$seconds"); fi
  start=$(date +%s)
  "$bin/fuzz_$target" "${limit[@]}" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$work/$target/artifacts/" "$work/$target/corpus" "$seeds" >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  crashes=0
  for artifact in "$work/$target/artifacts"/*; do
    [ -e "$artifact" ] || continue
    crashes=$((crashes + 1))
    cp "$artifact" "$seeds/regression-$(basename "$artifact")"
  done
  rm -f "$work/$target/artifacts"/*
  elapsed=$(( $(date +%s) - start ))
  echo "fuzz $target: ${execs:-0} executions in ${elapsed} s, $crashes crash(es) (exit $rc; log $log)"
  if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ]; then failed=1; fi
done
exit $failed
