#!/usr/bin/env bash
# The dam-break demo (`make demo`): sets up and builds what it needs, then runs
# res://demo/dam_break_2d.tscn in a window when there is a display, or else renders it under Xvfb
# with Godot's movie writer to build/demo/dam_break_2d.avi (MJPEG, ~5 s) plus one PNG still of the
# collapse, build/demo/dam_break_2d.png.
#   SPH_FLUID_FORCE_XVFB=1   render to files even when a display is available
#   SPH_FLUID_DEMO_SECONDS   length of the movie (default 5)
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

"$ROOT_DIR/tools/bootstrap.sh"
"$ROOT_DIR/tools/build.sh"

out=build/demo
mkdir -p "$out"
touch "$out/.gdignore"  # keeps Godot's import from picking up the still
ensure_imported "$out/import.log"

if [[ -n "${DISPLAY:-}" && -z "${CI:-}" && "${SPH_FLUID_FORCE_XVFB:-0}" != 1 ]]; then
    # Only a Godot on this machine can open a window; the private userland's runs under Xvfb.
    find_host_godot
    if [[ -n "$HOST_GODOT" ]]; then
        log "running the demo in a window (close it to quit)"
        exec tools/run_in_env.sh godot --path "$ROOT_DIR" res://demo/dam_break_2d.tscn
    fi
    log "a display is set but Godot >= 4.6 is not installed here: rendering to files instead"
fi

# No display: render under Xvfb. With --fixed-fps each rendered frame advances 1/fps of game
# time, so at 60 physics ticks/s and 30 fps the physics (and the simulation: one physics tick is
# `substeps` x `time_step` = 1/60 s with the water preset) steps twice per frame: real time.
# --quit-after counts rendered frames. Frame 36 (1.2 s) is the surge hitting the far wall.
seconds="${SPH_FLUID_DEMO_SECONDS:-5}"
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -gt 0 ]] || die "SPH_FLUID_DEMO_SECONDS wants whole seconds, got '$seconds'"
fps=30
movie="$out/dam_break_2d.avi"
still="$out/dam_break_2d.png"
still_frame=36
rm -f "$movie" "$still"
log "no display: rendering ${seconds} s of the demo under Xvfb (slow on a CPU Vulkan; log: $out/demo.log)"
start=$SECONDS
set +e
timeout -k 10 900 tools/run_in_env.sh godot --path "$ROOT_DIR" res://demo/dam_break_2d.tscn \
    --write-movie "$movie" --fixed-fps "$fps" --quit-after $((seconds * fps)) \
    -- --still="res://$still" --still-frame="$still_frame" >"$out/demo.log" 2>&1
rc=$?
set -e
grep -E '^(ERROR|SCRIPT ERROR|WARNING|still saved|Done recording|[0-9]+ frames at)' "$out/demo.log" >&2 || true
((rc == 0)) || die "Godot exited with status $rc after $((SECONDS - start)) s, see $out/demo.log"
[[ -s "$movie" ]] || die "the movie was not written: $movie (see $out/demo.log)"
[[ -s "$still" ]] || die "the still was not written: $still (see $out/demo.log)"
log "rendered in $((SECONDS - start)) s"
echo "$ROOT_DIR/$movie"
echo "$ROOT_DIR/$still"
