#!/usr/bin/env bash
# Benchmarks (not tests), for the README. In order:
#   1. bench/validate_2d.gd + bench/report.py: frame rate and fluid time per wall second in a
#      rendered scene, speed against N, feature costs, dam break against Martin & Moyce,
#      hydrostatic tank, GPU vs f64 CPU, cost/error trade table, measured in one run
#      -> docs/benchmarks.md, docs/benchmarks.json, docs/*.png
#   2. bench/validate_3d.gd: the 3D rows (frame series, speed against N, GPU vs f64 CPU, a dam
#      break one column deep against the 2D node) -> docs/benchmarks_3d.json, rendered by
#      report.py as the "3D" section of docs/benchmarks.md (docs/speed_3d.png, column_3d.png)
#   3. bench/colliders_2d.gd: the 16k realtime scene with 0, 16 and 256 colliders
#      (docs/colliders_2d.json); bench/queries_2d.gd: the same scene without queries and with
#      the field on and 1000 queries per frame (docs/queries_2d.json); bench/emitters_2d.gd: a
#      16k-budget tank with a hose and a drain against the fixed 16k scene (docs/emitters_2d.json);
#      bench/level_geometry_2d.gd: the 16k scene on a tile floor against the tank's own, and the
#      level bakes (docs/level_geometry_2d.json); bench/level_geometry_3d.gd: the 16k 3D scene on
#      a trimesh floor, one body or 300, against the tank's own (docs/level_geometry_3d.json).
#   4. bench/validate_2d.gd and validate_3d.gd --only=surface: drawing-only FPS at 16k particles
#      of each render_mode, SURFACE at each resolution scale -> docs/surface_2d.json and
#      docs/surface_3d.json
#   5. bench/still_pools.gd: still pools by depth, fixed iterations against a max_density_error
#      (docs/still_pools.md)
#   6. bench/soak_2d.gd: the long soak, water then realtime preset (docs/soak_2d.md;
#      SPH_FLUID_SOAK_SUBSTEPS water substeps, default 100000)
# Other arguments go to the 2D suite (see bench/validate_2d.gd), except:
#   tools/bench.sh --smoke   the suites (1) to (3) and (5) only, tiny N and few steps, into
#                            build/bench-smoke/
#                            (what tools/bench_smoke.sh checks; SPH_FLUID_BENCH_SMOKE=1 too)
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"
smoke="${SPH_FLUID_BENCH_SMOKE:-0}"
args=()
for arg in "$@"; do
    if [[ "$arg" == --smoke ]]; then smoke=1; else args+=("$arg"); fi
done
tools/bootstrap.sh
tools/build.sh
ensure_imported build/bench/import.log
# The report's plots need matplotlib in the project's venv (installed once).
"$VENV/bin/python" -c "import matplotlib" 2>/dev/null || "$VENV/bin/pip" install -q matplotlib
started=$SECONDS
# A script error leaves a SceneTree script running instead of quitting: bound every run.
if [[ "$smoke" == 1 ]]; then
    # First: a failure here leaves no benchmarks.json, which the smoke check reports.
    mkdir -p build/bench-smoke
    timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/still_pools.gd -- --smoke \
        --out=res://build/bench-smoke/still_pools.md
    timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/validate_2d.gd -- --smoke \
        --out=res://build/bench-smoke
    timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/validate_3d.gd -- --smoke \
        --out=res://build/bench-smoke
    timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/colliders_2d.gd -- --smoke \
        --out=res://build/bench-smoke
    timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/queries_2d.gd -- --smoke \
        --out=res://build/bench-smoke
    timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/emitters_2d.gd -- --smoke \
        --out=res://build/bench-smoke
    timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/level_geometry_2d.gd -- --smoke \
        --out=res://build/bench-smoke
    timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/level_geometry_3d.gd -- --smoke \
        --out=res://build/bench-smoke
    "$VENV/bin/python" bench/report.py build/bench-smoke
    exit 0
fi
timeout -k 10 3600 tools/run_in_env.sh godot --path . -s res://bench/validate_2d.gd -- --out=res://docs "${args[@]}"
log "2D suite: $((SECONDS - started)) s"
timeout -k 10 3600 tools/run_in_env.sh godot --path . -s res://bench/validate_3d.gd -- --out=res://docs
timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/colliders_2d.gd -- --out=res://docs
timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/queries_2d.gd -- --out=res://docs
timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/emitters_2d.gd -- --out=res://docs
timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/level_geometry_2d.gd -- --out=res://docs
timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/level_geometry_3d.gd -- --out=res://docs
"$VENV/bin/python" bench/report.py docs
log "suites: $((SECONDS - started)) s"
timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/validate_2d.gd -- --only=surface --out=res://docs
timeout -k 10 600 tools/run_in_env.sh godot --path . -s res://bench/validate_3d.gd -- --only=surface --out=res://docs
timeout -k 10 3600 tools/run_in_env.sh godot --path . -s res://bench/still_pools.gd -- --out=res://docs/still_pools.md
timeout -k 10 3600 tools/run_in_env.sh godot --path . -s res://bench/soak_2d.gd -- \
    --substeps-total="${SPH_FLUID_SOAK_SUBSTEPS:-100000}" --out=res://docs/soak_2d.md
log "make bench: $((SECONDS - started)) s"
