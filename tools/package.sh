#!/usr/bin/env bash
# `make package`: builds the release libraries for Linux (tools/build.sh) and Windows
# (tools/build_windows.sh) and writes build/sph_fluid-<version>.zip in the Asset Library layout,
# one top folder addons/sph_fluid/ that unzips into a project's root:
#   addons/sph_fluid/{sph_fluid.gdextension(.uid), README.md, LICENSE, CHANGELOG.md,
#                     bin/libsph_fluid.so, bin/sph_fluid.dll, icons/*, presets/*.tres,
#                     presets/3d/*.tres}
# The version comes from gdextension/extension/Cargo.toml. The zip is reproducible: fixed entry
# order and timestamps. Prints the zip's path and size last.
#   tools/package.sh [--no-build]   --no-build: zip the libraries already in addons/sph_fluid/bin/
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

if [[ "${1:-}" != --no-build ]]; then
    SPH_FLUID_PROFILE=release tools/build.sh
    tools/build_windows.sh
fi
version="$(package_version)"
zip_path="build/sph_fluid-$version.zip"
mkdir -p build
python3 - "$zip_path" <<'PY'
import glob, os, sys, zipfile

zip_path = sys.argv[1]
addon = "addons/sph_fluid"
# (path in the zip, path here); everything sits under addons/sph_fluid/ in the zip.
files = [(f"{addon}/LICENSE", "LICENSE"), (f"{addon}/CHANGELOG.md", "CHANGELOG.md")]
required = ["sph_fluid.gdextension", "sph_fluid.gdextension.uid", "README.md",
            "bin/libsph_fluid.so", "bin/sph_fluid.dll"]
for rel in required:
    files.append((f"{addon}/{rel}", f"{addon}/{rel}"))
for pattern in ("icons/*.svg", "icons/*.svg.import", "presets/*.tres", "presets/3d/*.tres"):
    matches = sorted(glob.glob(f"{addon}/{pattern}"))
    if not matches:
        sys.exit(f"package: nothing matches {addon}/{pattern}")
    files += [(m, m) for m in matches]
missing = [src for _, src in files if not os.path.isfile(src)]
if missing:
    sys.exit("package: missing " + ", ".join(missing))
tmp = zip_path + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as z:
    dirs = sorted({os.path.dirname(name) for name, _ in files} | {"addons"})
    for d in dirs:  # directory entries first, as the Asset Library's own zips have them
        info = zipfile.ZipInfo(d + "/", date_time=(2026, 1, 1, 0, 0, 0))
        info.external_attr = (0o40755 << 16) | 0x10
        z.writestr(info, b"")
    for name, src in sorted(files):
        info = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        mode = 0o755 if name.endswith((".so", ".dll")) else 0o644
        info.external_attr = (0o100000 | mode) << 16
        with open(src, "rb") as f:
            z.writestr(info, f.read(), compresslevel=9)
os.replace(tmp, zip_path)
PY
size=$(stat -c %s "$zip_path")
log "libraries: $(stat -c '%n %s bytes' addons/sph_fluid/bin/libsph_fluid.so addons/sph_fluid/bin/sph_fluid.dll | tr '\n' ' ')"
log "package: $zip_path ($size bytes, $(( (size + 512 * 1024) / (1024 * 1024) )) MiB)"
echo "$zip_path"
