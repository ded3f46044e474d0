#!/usr/bin/env python3
"""The target lines of `make bench` (issue 17's benchmark convention).

Reads the JSON that Google Benchmark writes with --benchmark_out=FILE --benchmark_out_format=json
and prints one line per benchmark that carries the counters `target_ms` and `today_ms`:
  name, figure (median real time, ms), target (ms), ratio figure / today, met | NOT met.
The figure is the `median` aggregate of a benchmark run with repetitions, else the median of its
iteration runs (one run: its time). Real (wall) time, converted from the run's time_unit to ms.
Several files are read as one list (make bench passes the benchmarks' file and the study timings
of scripts/bench_studies.sh, written in the same form).
Exit status 0 (bench is informational), or with --check 1 when a target is not met and 2 when
a file cannot be read or none holds a benchmark with both counters.
Usage: bench_summary.py [--check] BENCH.json [MORE.json ...]
"""
import json
import statistics
import sys

TO_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}


def Figures(runs):
    """{run_name: (median_ms, target_ms, today_ms)} over the runs that carry both counters."""
    groups = {}
    for r in runs:
        if "target_ms" not in r or "today_ms" not in r or r.get("error_occurred"):
            continue
        groups.setdefault(r.get("run_name", r["name"]), []).append(r)
    out = {}
    for name, rs in groups.items():
        medians = [r for r in rs if r.get("run_type") == "aggregate" and r.get("aggregate_name") == "median"]
        iterations = [r for r in rs if r.get("run_type", "iteration") == "iteration"]
        chosen = medians if medians else iterations
        if not chosen:
            continue
        ms = statistics.median(r["real_time"] * TO_MS[r["time_unit"]] for r in chosen)
        out[name] = (ms, float(chosen[0]["target_ms"]), float(chosen[0]["today_ms"]))
    return out


def Ms(x):
    """Four significant digits, without an exponent for the seconds-long study timings."""
    return "%.4g" % x if abs(x) < 1e4 else "%.0f" % x


def Line(name, ms, target_ms, today_ms):
    met = ms <= target_ms
    ratio = ms / today_ms if today_ms > 0 else float("nan")
    return "%-44s %10s ms  target %9s ms  today %9s ms  ratio %6.3f  %s" % (
        name, Ms(ms), Ms(target_ms), Ms(today_ms), ratio, "met" if met else "NOT met"), met


def main(argv):
    check = "--check" in argv
    files = [a for a in argv if a != "--check"]
    if not files:
        print("bench_summary: error: usage: bench_summary.py [--check] BENCH.json [MORE.json ...]", file=sys.stderr)
        return 2
    runs = []
    for path in files:
        try:
            with open(path) as f:
                runs += json.load(f)["benchmarks"]
        except (OSError, ValueError, KeyError) as e:
            print("bench_summary: error: cannot read %s: %s" % (path, e), file=sys.stderr)
            return 2
    figures = Figures(runs)
    if not figures:
        print("bench_summary: no benchmark in %s carries target_ms and today_ms" % ", ".join(files))
        return 2 if check else 0
    print("Issue 17 targets (median wall time; ratio = figure / today's figure):")
    all_met = True
    for name in sorted(figures):
        text, met = Line(name, *figures[name])
        all_met = all_met and met
        print("  " + text)
    print("bench_summary: %d of %d targets met" % (sum(1 for v in figures.values() if v[0] <= v[1]), len(figures)))
    return 1 if check and not all_met else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
