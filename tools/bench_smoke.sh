#!/usr/bin/env bash
# The benchmark suite's smoke run (same code paths, tiny N, few steps; into build/bench-smoke/)
# and the check that its outputs are well formed: the JSON parses with the expected keys and
# finite numbers, the PNGs exist and are non-empty, the .md has its tables. One check counted
# per verified output; prints `bench: N passed, N failed` and appends `bench <passed> <failed>`
# to $SPH_RESULTS_FILE when set. A smoke run that fails to produce anything counts one failure.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"
rm -rf build/bench-smoke
mkdir -p build
if ! tools/bench.sh --smoke >build/bench-smoke.log 2>&1; then
    tail -30 build/bench-smoke.log
    if [[ ! -f build/bench-smoke/benchmarks.json ]]; then
        echo "bench: 0 passed, 1 failed"
        [[ -n "${SPH_RESULTS_FILE:-}" ]] && echo "bench 0 1" >>"$SPH_RESULTS_FILE"
        exit 1
    fi
fi
"$VENV/bin/python" bench/report.py --check build/bench-smoke
