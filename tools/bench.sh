#!/usr/bin/env bash
# Benchmarks (not tests): ms per substep for the README, measured in one run.
#   tools/bench.sh [--sizes=4096,16384,65536] [--frames=4] [--substeps=2] [--out=res://...]
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"
tools/bootstrap.sh
tools/build.sh
ensure_imported build/bench/import.log
tools/run_in_env.sh godot --path . -s res://bench/bench_2d.gd -- "$@"
