#!/usr/bin/env bash
# make bench-peers: the same problems in C++ and in GNU Octave (Debian octave, octave-control),
# timed in the same run: the condensed CLQR QP of the stored afm_clqr move (qp), the afm_rc
# PID + RC loop (a script), a DARE (dare) and a pole placement (place). build/bin/spm_peers
# exports the problems and times the C++ side (tests/bench/peers/spm_peers.cpp), Octave runs
# tests/bench/peers/peers.m, spm_peers compare prints each pair: both times, their ratio and the
# accuracy of both solutions (cost and constraint violation, tracking-error difference, DARE
# residual, pole error), measured by the same C++ code.
# Parameters (environment): BIN (build/bin), QP_RUNS (1: Octave's qp takes seconds on this QP).
# Exit 2 bad parameters, 3 environment (Octave or spm_peers missing), 1 a solver failed.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-build/bin}
QP_RUNS=${QP_RUNS:-1}
fail() { echo "bench-peers: error: $2" >&2; exit "$1"; }
[[ "$QP_RUNS" =~ ^[1-9][0-9]*$ ]] || fail 2 "QP_RUNS must be a positive integer (got '$QP_RUNS')"
[ -x "$BIN/spm_peers" ] || fail 3 "no $BIN/spm_peers: run make build first"
bash scripts/setup.sh octave octave-control
command -v octave-cli >/dev/null || fail 3 "octave-cli not on PATH"
tmp=$(mktemp -d /tmp/spm-peers.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
control=$(dpkg-query -W -f='${Version}' octave-control 2>/dev/null || echo unknown)
echo "bench-peers: $(octave-cli --version | head -n 1), octave-control $control; qp runs: $QP_RUNS"
"$BIN/spm_peers" export "$tmp"
# (Octave 7 prints "error: ignoring const execution_exception& while preparing to exit" on a
# clean exit on some systems; that line is dropped, any other error stays.)
octave-cli --no-window-system --quiet --norc \
  --eval "addpath('$(pwd)/tests/bench/peers'); peers('$tmp', $QP_RUNS)" \
  2> >(grep -v 'ignoring const execution_exception& while preparing to exit' >&2) || fail 1 "the Octave side failed"
"$BIN/spm_peers" compare "$tmp"
