#!/usr/bin/env bash
# An exported game: exports the install-test project (build/install/project/, made by
# tools/install_test.sh from the release zip; made here when missing) with Debian's Linux release
# export template (package godot-template-release in the userland, /usr/bin/godot-template-release)
# into build/export/, runs the exported binary under Xvfb + Vulkan and checks from the probe's line
# that the fluid ran on the GPU, with no error in the logs. The export holds only the binary, its
# .pck and libsph_fluid.so: the shaders are embedded in the library, and the run proves it.
# Prints "export: N passed, N failed" and appends "export N N" to $SPH_RESULTS_FILE when set.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

template="${SPH_FLUID_EXPORT_TEMPLATE:-/usr/bin/godot-template-release}"
project="$ROOT_DIR/build/install/project"
work=build/export
game="$ROOT_DIR/$work/game/sph_fluid_game.x86_64"
phase export

rm -rf "$work"
mkdir -p "$work/game"
: >"$work/.gdignore"
if [[ ! -f "$project/.godot/extension_list.cfg" ]]; then
    env -u SPH_RESULTS_FILE tools/install_test.sh >"$work/install.log" 2>&1 \
        || { tail -20 "$work/install.log"; phase_check setup 1 "tools/install_test.sh failed (log: $work/install.log)"; phase_report; exit 1; }
fi
if ! tools/run_in_env.sh test -x "$template"; then
    phase_check template 1 "no export template at $template (Debian: godot-template-release, which the userland of \
tools/bootstrap.sh has; with a Godot of your own, set SPH_FLUID_EXPORT_TEMPLATE=/path/to/its Linux release template)"
    phase_report; exit 1
fi

# 1. The export, with the template as a custom one (Debian's editor looks for none of its own).
cat >"$project/export_presets.cfg" <<CFG
[preset.0]

name="Linux"
platform="Linux"
runnable=true
export_filter="all_resources"
include_filter=""
exclude_filter=""
export_path="$game"

[preset.0.options]

custom_template/debug=""
custom_template/release="$template"
binary_format/embed_pck=false
binary_format/architecture="x86_64"
CFG
rc=0
timeout -k 10 300 tools/run_in_env.sh godot --headless --path "$project" --export-release Linux "$game" \
    >"$work/export.log" 2>&1 || rc=$?
mapfile -t files < <(cd "$work/game" && find . -type f -printf '%P\n' | sort)
want=("libsph_fluid.so" "sph_fluid_game.pck" "sph_fluid_game.x86_64")
if ((rc == 0)) && [[ "${files[*]}" == "${want[*]}" ]]; then
    phase_check export 0 "exported: ${files[*]}"
else
    tail -20 "$work/export.log"
    phase_check export 1 "exit $rc, files: '${files[*]}' (want '${want[*]}'; log: $work/export.log)"
fi
# Nothing of the shaders travels outside the library: no GLSL file in the export or in its .pck.
glsl="$(cd "$work/game" && { find . -name '*.glsl'; grep -aoE '[A-Za-z0-9_/]+\.glsl' sph_fluid_game.pck 2>/dev/null; } | head -n3 || true)"
phase_check no_shader_files "$(succeeds test -z "$glsl")" "${glsl:-no .glsl file in the export or its .pck: the shaders come from the library}"

# 2. The exported game, on its own (its folder, the Debian template, nothing of the repository).
rc=0
(cd "$work/game" && timeout -k 10 300 "$ROOT_DIR/tools/run_in_env.sh" xvfb-run -a -s "-screen 0 1280x720x24" \
    "$game" --rendering-driver vulkan --audio-driver Dummy) >"$work/run.log" 2>&1 || rc=$?
phase_check_probe "$rc" "$work/run.log"
bad="$(godot_log_errors "$work/export.log"; godot_log_errors "$work/run.log")"
phase_check clean_log "$(succeeds test -z "$bad")" "${bad:-no ERROR, SCRIPT ERROR, panic or leak line in the export and run logs}"
phase_report
