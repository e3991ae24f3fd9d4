#!/usr/bin/env bash
# The editor: opens each demo scene (res://demo/dam_break_2d.tscn and dam_break_3d.tscn: a
# FluidSimulation2D or 3D with its editor preview) and res://tests/editor/handles.tscn (which drags
# the editor's handles and prints a "handles: PASS|FAIL" line a check) in Godot's editor under
# Xvfb + Vulkan for FRAMES main-loop iterations, then checks that the editor quit in time (no
# freeze), that it had the scene open (its saved layout names it), that the log holds no error and
# no warning from the extension, and each handle check's line.
# Prints "editor: N passed, N failed" and appends "editor N N" to $SPH_RESULTS_FILE when set.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

frames=300
timeout_s=300
work=build/editor
layout=.godot/editor/editor_layout.cfg
phase editor

mkdir -p "$work"
: >"$work/.gdignore"
ensure_imported "$work/import.log"
for scene in res://demo/dam_break_2d.tscn res://demo/dam_break_3d.tscn res://tests/editor/handles.tscn; do
    name="$(basename "$scene" .tscn)"
    log_file="$work/$name.log"
    rm -f "$layout"
    rc=0
    start=$SECONDS
    timeout -k 10 "$timeout_s" tools/run_in_env.sh godot --editor --path "$ROOT_DIR" "$scene" --quit-after "$frames" \
        >"$log_file" 2>&1 || rc=$?
    elapsed=$((SECONDS - start))
    if ((rc == 0)); then
        phase_check "$name: quits" 0 "the editor ran $frames iterations and quit after ${elapsed} s"
    else
        tail -20 "$log_file"
        phase_check "$name: quits" 1 "exit $rc after ${elapsed} s (124: no quit within $timeout_s s, a freeze; log: $log_file)"
    fi
    phase_check "$name: opened_scene" "$(succeeds grep -qF "current_scene=\"$scene\"" "$layout")" \
        "the editor's saved layout: $(grep -m1 '^current_scene=' "$layout" 2>/dev/null || echo 'no current_scene')"
    text="$(sed 's/\x1b\[[0-9;]*m//g' "$log_file")"
    errors="$(grep -E '^(ERROR|SCRIPT ERROR|USER ERROR):|leaked|\[panic ' <<<"$text" | head -n3 || true)"
    phase_check "$name: no_errors" "$(succeeds test -z "$errors")" "${errors:-no ERROR, SCRIPT ERROR, panic or leak line}"
    # A warning line and its "at:" line, from the extension: its classes or its Rust source.
    warnings="$(grep -A1 -E '^WARNING:' <<<"$text" | grep -B1 -E 'sph_fluid|Fluid(Simulation[23]D|Parameters[23]D|DeviceCheck)|ParticleSpawner[23]D' \
        | head -n4 || true)"
    phase_check "$name: no_extension_warnings" "$(succeeds test -z "$warnings")" "${warnings:-no warning from the extension}"
    [[ "$name" == handles ]] || continue
    while read -r _ verdict check detail; do
        phase_check "$name: ${check%:}" "$([[ "$verdict" == PASS ]] && echo 0 || echo 1)" "$detail"
    done < <(grep -E '^handles: (PASS|FAIL) ' <<<"$text" || true)
    phase_check "$name: done" "$(succeeds grep -qx 'handles: DONE' <<<"$text")" \
        "$(grep -cE '^handles: (PASS|FAIL) ' <<<"$text" || true) handle checks ran to the end"
done
phase_report
