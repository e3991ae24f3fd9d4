#!/usr/bin/env bash
# Benchmarks (not tests), for the README: ms per substep measured in one run
# (docs/benchmarks_2d.md), then the long soak (docs/soak_2d.md; SPH_FLUID_SOAK_SUBSTEPS,
# default 100000). Arguments go to the speed benchmark:
#   tools/bench.sh [--sizes=4096,16384,65536] [--frames=4] [--substeps=2] [--out=res://...]
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"
tools/bootstrap.sh
tools/build.sh
ensure_imported build/bench/import.log
tools/run_in_env.sh godot --path . -s res://bench/bench_2d.gd -- "$@"
tools/run_in_env.sh godot --path . -s res://bench/soak_2d.gd -- \
    --substeps-total="${SPH_FLUID_SOAK_SUBSTEPS:-100000}" --out=res://docs/soak_2d.md
