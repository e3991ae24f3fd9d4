#!/usr/bin/env bash
# The demos (`make demo`, or `make demo SCENE=2d|3d|cave|terrain`): sets up and builds what it
# needs, then, when there is a display, runs the chosen scene (res://demo/dam_break_2d.tscn,
# dam_break_3d.tscn, cave_2d.tscn or terrain_3d.tscn) in a window, or a tiny menu of them; without
# a display it renders each chosen scene (all by default) under Xvfb with Godot's movie writer to
# build/demo/<scene>.avi (MJPEG, ~5 s) plus one PNG still, build/demo/<scene>.png.
#   tools/demo.sh [2d|3d|cave|terrain]    the scene (default: the menu, or every movie)
#   SPH_FLUID_FORCE_XVFB=1   render to files even when a display is available
#   SPH_FLUID_DEMO_SECONDS   length of each movie (default 5)
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

choice="${1:-}"
case "$choice" in
    "") scenes=(dam_break_2d dam_break_3d cave_2d terrain_3d) ;;
    2d | 3d) scenes=("dam_break_$choice") ;;
    cave) scenes=(cave_2d) ;;
    terrain) scenes=(terrain_3d) ;;
    *) die "tools/demo.sh takes 2d, 3d, cave, terrain or nothing, got '$choice'" ;;
esac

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
        scene="res://demo/menu.tscn"
        [[ -z "$choice" ]] || scene="res://demo/${scenes[0]}.tscn"
        log "running $scene in a window (close it to quit)"
        exec tools/run_in_env.sh godot --path "$ROOT_DIR" "$scene"
    fi
    log "a display is set but Godot >= 4.6 is not installed here: rendering to files instead"
fi

# No display: render under Xvfb. With --fixed-fps each rendered frame advances 1/fps of game
# time, so at 60 physics ticks/s and 30 fps the physics steps twice per frame: real time.
# --quit-after counts rendered frames. Frame 36 (1.2 s) is the 2D surge hitting the far wall,
# frame 30 (1 s) the 3D one's splash.
seconds="${SPH_FLUID_DEMO_SECONDS:-5}"
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -gt 0 ]] || die "SPH_FLUID_DEMO_SECONDS wants whole seconds, got '$seconds'"
fps=30
outputs=()
for scene in "${scenes[@]}"; do
    movie="$out/$scene.avi"
    still="$out/$scene.png"
    still_frame=36
    [[ "$scene" == dam_break_3d ]] && still_frame=30
    # The cave's water has run onto its floor by 2.5 s, the terrain's into its valley by 2 s.
    [[ "$scene" == cave_2d ]] && still_frame=75
    [[ "$scene" == terrain_3d ]] && still_frame=60
    rm -f "$movie" "$still"
    log "no display: rendering ${seconds} s of $scene under Xvfb (slow on a CPU Vulkan; log: $out/$scene.log)"
    start=$SECONDS
    set +e
    timeout -k 10 900 tools/run_in_env.sh godot --path "$ROOT_DIR" "res://demo/$scene.tscn" \
        --write-movie "$movie" --fixed-fps "$fps" --quit-after $((seconds * fps)) \
        -- --still="res://$still" --still-frame="$still_frame" >"$out/$scene.log" 2>&1
    rc=$?
    set -e
    grep -E '^(ERROR|SCRIPT ERROR|WARNING|still saved|Done recording|[0-9]+ frames at)' "$out/$scene.log" >&2 || true
    ((rc == 0)) || die "Godot exited with status $rc after $((SECONDS - start)) s, see $out/$scene.log"
    [[ -s "$movie" ]] || die "the movie was not written: $movie (see $out/$scene.log)"
    [[ -s "$still" ]] || die "the still was not written: $still (see $out/$scene.log)"
    log "$scene rendered in $((SECONDS - start)) s"
    outputs+=("$ROOT_DIR/$movie" "$ROOT_DIR/$still")
done
printf '%s\n' "${outputs[@]}"
