#!/usr/bin/env python3
"""ctest of scripts/bench_summary.py on a hand-written Google Benchmark JSON: the expected figures
are worked out by hand below (the median aggregate, not the mean; a single run's time converted
from us to ms; benchmarks without both counters and failed runs not listed)."""
import json
import os
import subprocess
import sys
import tempfile

script = sys.argv[1]
sample = {"benchmarks": [
    # Repetitions: mean 2.5 ms, median 2.0 ms -> the median; 2.0 / 12.0 = 0.167 x today; met (<= 3).
    {"name": "BM_A_mean", "run_name": "BM_A", "run_type": "aggregate", "aggregate_name": "mean",
     "real_time": 2.5, "cpu_time": 2.5, "time_unit": "ms", "target_ms": 3.0, "today_ms": 12.0},
    {"name": "BM_A_median", "run_name": "BM_A", "run_type": "aggregate", "aggregate_name": "median",
     "real_time": 2.0, "cpu_time": 2.0, "time_unit": "ms", "target_ms": 3.0, "today_ms": 12.0},
    {"name": "BM_A_stddev", "run_name": "BM_A", "run_type": "aggregate", "aggregate_name": "stddev",
     "real_time": 0.4, "cpu_time": 0.4, "time_unit": "ms", "target_ms": 0.0, "today_ms": 0.0},
    # One iteration run of 8000 us = 8 ms; 8 / 32 = 0.25 x today; NOT met (> 6).
    {"name": "BM_B/2/real_time", "run_name": "BM_B/2/real_time", "run_type": "iteration",
     "real_time": 8000.0, "cpu_time": 100.0, "time_unit": "us", "target_ms": 6.0, "today_ms": 32.0},
    # A study timing of scripts/bench_studies.sh (ms, >= 10^4): printed without an exponent, 25000 ms;
    # 25000.4 / 53000 = 0.472 x today; NOT met (> 20000).
    {"name": "STUDY_x", "run_name": "STUDY_x", "run_type": "iteration", "real_time": 25000.4,
     "cpu_time": 25000.4, "time_unit": "ms", "target_ms": 20000.0, "today_ms": 53000.0},
    # No counters: not a target line.
    {"name": "BM_C", "run_name": "BM_C", "run_type": "iteration", "real_time": 1.0, "cpu_time": 1.0,
     "time_unit": "ms"},
    # A failed run: not a target line.
    {"name": "BM_D", "run_name": "BM_D", "run_type": "iteration", "error_occurred": True,
     "real_time": 0.0, "cpu_time": 0.0, "time_unit": "ms", "target_ms": 1.0, "today_ms": 2.0},
]}
fails = []
with tempfile.TemporaryDirectory() as d:
    path = os.path.join(d, "bench.json")
    with open(path, "w") as f:
        json.dump(sample, f)
    run = subprocess.run([sys.executable, script, path], capture_output=True, text=True)
    lines = [l.split() for l in run.stdout.splitlines() if l.startswith("  BM_")]
    if run.returncode != 0:
        fails.append("exit %d without --check" % run.returncode)
    if [l[0] for l in lines] != ["BM_A", "BM_B/2/real_time"]:
        fails.append("listed %s" % [l[0] for l in lines])
    else:
        a, b = lines
        if (a[1], a[4], a[7], a[10], a[-1]) != ("2", "3", "12", "0.167", "met"):
            fails.append("BM_A line: %s" % " ".join(a))
        if (b[1], b[4], b[7], b[10], " ".join(b[-2:])) != ("8", "6", "32", "0.250", "NOT met"):
            fails.append("BM_B line: %s" % " ".join(b))
    study = [l.split() for l in run.stdout.splitlines() if l.startswith("  STUDY_x")]
    if not study or (study[0][1], study[0][4], study[0][7], study[0][10], " ".join(study[0][-2:])) != (
            "25000", "20000", "53000", "0.472", "NOT met"):
        fails.append("STUDY_x line: %s" % study)
    if "1 of 3 targets met" not in run.stdout:
        fails.append("summary line missing")
    check = subprocess.run([sys.executable, script, "--check", path], capture_output=True, text=True)
    if check.returncode != 1:
        fails.append("--check exit %d, expected 1 (BM_B not met)" % check.returncode)
    # The same runs split over two files (make bench: the benchmarks' JSON and the study timings'):
    # the same two target lines.
    first, second = os.path.join(d, "first.json"), os.path.join(d, "second.json")
    with open(first, "w") as f:
        json.dump({"benchmarks": sample["benchmarks"][:4]}, f)
    with open(second, "w") as f:
        json.dump({"benchmarks": sample["benchmarks"][4:]}, f)
    split = subprocess.run([sys.executable, script, first, second], capture_output=True, text=True)
    split_lines = [l.split() for l in split.stdout.splitlines() if l.startswith("  BM_")]
    if split.returncode != 0 or split_lines != lines:
        fails.append("two files: exit %d, lines %s" % (split.returncode, split_lines))
    missing = subprocess.run([sys.executable, script, os.path.join(d, "none.json")], capture_output=True, text=True)
    if missing.returncode != 2 or "bench_summary: error: cannot read" not in missing.stderr:
        fails.append("missing file: exit %d, stderr %r" % (missing.returncode, missing.stderr))
print(run.stdout)
for f in fails:
    print("FAIL:", f)
sys.exit(1 if fails else 0)
