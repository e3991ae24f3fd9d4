#!/usr/bin/env bash
# The install path, tested as a user would follow it: makes the release zip (tools/package.sh),
# unzips it into a new, empty Godot project (build/install/project/: a generated project.godot and
# a main scene that holds only a FluidSimulation2D with its defaults, plus tools/install_probe.gd
# as an autoload), imports it, runs it under Xvfb + Vulkan for FRAMES frames and checks from the
# probe's line that the fluid simulated on the GPU, with no error in the logs.
# Prints "install: N passed, N failed" and appends "install N N" to $SPH_RESULTS_FILE when set.
#   tools/install_test.sh [--no-build]   --no-build: package the libraries already built
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

work=build/install
project="$ROOT_DIR/$work/project"
phase install

rm -rf "$work"
mkdir -p "$work"
: >"$work/.gdignore"  # the repository's own import never looks in here

# 1. The package, with every file the Asset Library layout needs.
version="$(package_version)"
zip_path="build/sph_fluid-$version.zip"
if ! tools/package.sh "$@" >"$work/package.log" 2>&1; then
    tail -20 "$work/package.log"
    phase_check package 1 "tools/package.sh failed (log: $work/package.log)"
    phase_report; exit 1
fi
rc=0
detail="$(python3 - "$zip_path" "$project" <<'PY' 2>&1
import sys, zipfile
z = zipfile.ZipFile(sys.argv[1])
names = set(z.namelist())
need = ["sph_fluid.gdextension", "sph_fluid.gdextension.uid", "README.md", "LICENSE",
        "CHANGELOG.md", "bin/libsph_fluid.so", "bin/sph_fluid.dll",
        "icons/fluid_simulation_2d.svg", "icons/fluid_resource.svg", "presets/realtime.tres",
        "presets/water.tres", "presets/seed.tres", "presets/viscous.tres", "presets/accurate.tres",
        "presets/3d/realtime.tres", "presets/3d/water.tres", "presets/3d/seed.tres",
        "presets/3d/viscous.tres"]
missing = [n for n in need if "addons/sph_fluid/" + n not in names]
outside = sorted(n for n in names if not n.startswith("addons/"))
if missing or outside:
    sys.exit(f"missing {missing}, outside addons/: {outside}")
z.extractall(sys.argv[2])
print(f"{len(names)} entries under addons/sph_fluid/")
PY
)" || rc=$?
phase_check package "$rc" "$zip_path: $detail"
((rc == 0)) || { phase_report; exit 1; }

# 2. The new project: nothing but the unzipped addon, a scene with one node and the probe.
cat >"$project/project.godot" <<'GODOT'
; A new, empty project made by tools/install_test.sh (the addon comes from the release zip).
config_version=5

[application]

config/name="sph_fluid install test"
run/main_scene="res://main.tscn"
config/features=PackedStringArray("4.6", "Forward Plus")

[autoload]

InstallProbe="*res://install_probe.gd"
GODOT
cat >"$project/main.tscn" <<'TSCN'
[gd_scene format=3]

[node name="FluidSimulation2D" type="FluidSimulation2D"]
TSCN
cp tools/install_probe.gd "$project/install_probe.gd"

# 3. The import (it registers the extension in .godot/extension_list.cfg).
rc=0
timeout -k 10 300 tools/run_in_env.sh godot --path "$project" --import >"$work/import.log" 2>&1 || rc=$?
if ((rc == 0)) && grep -q 'res://addons/sph_fluid/sph_fluid.gdextension' "$project/.godot/extension_list.cfg" 2>/dev/null; then
    phase_check import 0 "imported; the extension is registered"
else
    tail -20 "$work/import.log"
    phase_check import 1 "exit $rc, extension_list.cfg: $(cat "$project/.godot/extension_list.cfg" 2>&1 | head -n1) (log: $work/import.log)"
fi

# 4. The run: the main scene under Xvfb + Vulkan until the probe quits.
rc=0
timeout -k 10 300 tools/run_in_env.sh godot --path "$project" >"$work/run.log" 2>&1 || rc=$?
phase_check_probe "$rc" "$work/run.log"
phase_check version "$(succeeds test "$(probe_field version)" = "$version")" "get_version() '$(probe_field version)', Cargo.toml '$version'"

# 5. Clean logs.
bad="$(godot_log_errors "$work/import.log"; godot_log_errors "$work/run.log")"
phase_check clean_log "$(succeeds test -z "$bad")" "${bad:-no ERROR, SCRIPT ERROR, panic or leak line in the import and run logs}"
phase_report
