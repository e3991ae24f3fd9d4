# Shared settings for the project's scripts; sourced, never run.
# Everything slow to make (the Debian userland, Python tools, the cargo build) lives in a cache
# outside the clone, so a fresh clone on the same machine reuses it.
set -euo pipefail

ROOT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CACHE_DIR="${SPH_FLUID_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/sph_fluid}"
USERLAND="$CACHE_DIR/debian-sid"
USERLAND_READY="$USERLAND/.sph_fluid_ready"
VENV="$CACHE_DIR/venv"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$CACHE_DIR/cargo-target}"
# Packages the userland needs; bump USERLAND_VERSION when this list changes.
# (godot-template-release: Debian's Linux export template, for tools/export_test.sh; ca-certificates:
# the editor loads the system CA bundle and logs an ERROR without it.)
USERLAND_PACKAGES="godot godot-template-release ca-certificates mesa-vulkan-drivers libvulkan1 xvfb xauth glslang-tools"
USERLAND_VERSION=2
GODOT_MIN_MAJOR=4
GODOT_MIN_MINOR=6

log() { printf '\033[1m[sph_fluid]\033[0m %s\n' "$*" >&2; }
die() { printf '\033[1;31m[sph_fluid] error:\033[0m %s\n' "$*" >&2; exit 1; }

# True when "$1 --version" reports Godot >= 4.6.
godot_is_recent() {
    local v major minor
    v="$("$1" --version 2>/dev/null | head -n1)" || return 1
    major="${v%%.*}"; minor="${v#*.}"; minor="${minor%%.*}"
    [[ "$major" =~ ^[0-9]+$ && "$minor" =~ ^[0-9]+$ ]] || return 1
    (( major > GODOT_MIN_MAJOR || (major == GODOT_MIN_MAJOR && minor >= GODOT_MIN_MINOR) ))
}

# Sets HOST_GODOT to a usable Godot on this machine, or empty.
find_host_godot() {
    HOST_GODOT=""
    local candidate
    for candidate in "${GODOT:-}" "$(command -v godot 2>/dev/null || true)" "$(command -v godot4 2>/dev/null || true)"; do
        if [[ -n "$candidate" ]] && godot_is_recent "$candidate"; then
            HOST_GODOT="$candidate"
            return 0
        fi
    done
    [[ -z "${GODOT:-}" ]] || log "GODOT=$GODOT does not report Godot >= $GODOT_MIN_MAJOR.$GODOT_MIN_MINOR; ignoring it"
}

# GDExtensions load only once an import wrote .godot/extension_list.cfg (a fresh clone has no
# .godot/); redo it when the .gdextension or the library is newer. The import leaves the file
# untouched when its content is unchanged, so touch it to keep this check cheap afterwards.
#   ensure_imported LOG_FILE
ensure_imported() {
    local ext_cfg="$ROOT_DIR/.godot/extension_list.cfg"
    local gdext="$ROOT_DIR/addons/sph_fluid/sph_fluid.gdextension"
    local lib="$ROOT_DIR/addons/sph_fluid/bin/libsph_fluid.so"
    if [[ -f "$ext_cfg" && ! "$gdext" -nt "$ext_cfg" && ! "$lib" -nt "$ext_cfg" ]]; then
        return 0
    fi
    log "importing the project (log: $1)"
    mkdir -p "$(dirname "$1")"
    local rc=0
    timeout -k 10 600 "$ROOT_DIR/tools/run_in_env.sh" godot --path "$ROOT_DIR" --import >"$1" 2>&1 || rc=$?
    # Godot 4.6.3's importer has aborted at start-up ("terminate called after throwing an
    # instance of 'std::system_error'", exit 134) in about one fresh import in ten here; once more.
    if ((rc == 134)); then
        log "the import aborted (exit 134: $(grep -m1 -a 'what()' "$1" || echo 'no message')); importing once more"
        cp "$1" "$1.aborted"
        rc=0
        timeout -k 10 600 "$ROOT_DIR/tools/run_in_env.sh" godot --path "$ROOT_DIR" --import >"$1" 2>&1 || rc=$?
    fi
    ((rc == 0)) || die "the import failed (exit $rc), see $1"
    if [[ -f "$ext_cfg" ]]; then touch "$ext_cfg"; else log "warning: the import wrote no $ext_cfg"; fi
}

# The Windows cross-build (tools/build_windows.sh): Rust's GNU target, linked by Debian's MinGW-w64.
WINDOWS_TARGET=x86_64-pc-windows-gnu
MINGW_PREFIX=x86_64-w64-mingw32
MINGW_PACKAGES="gcc-mingw-w64-x86-64 binutils-mingw-w64-x86-64"

# Adds the Rust target and installs the MinGW-w64 linker and binutils on this machine, once.
ensure_windows_toolchain() {
    if ! rustup target list --installed 2>/dev/null | grep -qx "$WINDOWS_TARGET"; then
        command -v rustup >/dev/null || die "the Rust target $WINDOWS_TARGET is missing and there is no rustup to add it"
        log "adding the Rust target $WINDOWS_TARGET"
        rustup target add "$WINDOWS_TARGET" >&2
    fi
    command -v "$MINGW_PREFIX-gcc" >/dev/null && command -v "$MINGW_PREFIX-objdump" >/dev/null && return 0
    if [[ "$(id -u)" != 0 ]] || ! command -v apt-get >/dev/null; then
        die "$MINGW_PREFIX-gcc and $MINGW_PREFIX-objdump are missing: install MinGW-w64 (Debian: $MINGW_PACKAGES)"
    fi
    log "installing the MinGW-w64 linker on this machine: $MINGW_PACKAGES"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $MINGW_PACKAGES >/dev/null \
        || die "apt-get install $MINGW_PACKAGES failed"
}

# The release version: the one in gdextension/extension/Cargo.toml (also get_version()'s).
package_version() {
    sed -n 's/^version = "\([^"]*\)"$/\1/p' "$ROOT_DIR/gdextension/extension/Cargo.toml" | head -n1
}

# The counters of a test phase of its own (tools/windows_check.sh, install_test.sh,
# export_test.sh, editor_test.sh): `phase NAME` starts them; `phase_check CHECK OK DETAIL` counts
# and prints one check (OK is 0 when it passed); `phase_report` prints "NAME: N passed, N failed",
# appends "NAME N N" to $SPH_RESULTS_FILE when set, and fails when a check failed.
phase() { PHASE_NAME="$1"; PHASE_PASSED=0; PHASE_FAILED=0; }
phase_check() {
    if [[ "$2" == 0 ]]; then
        PHASE_PASSED=$((PHASE_PASSED + 1)); echo "PASS $PHASE_NAME::$1: $3"
    else
        PHASE_FAILED=$((PHASE_FAILED + 1)); echo "FAIL $PHASE_NAME::$1: $3"
    fi
}
phase_report() {
    echo "$PHASE_NAME: $PHASE_PASSED passed, $PHASE_FAILED failed"
    [[ -z "${SPH_RESULTS_FILE:-}" ]] || echo "$PHASE_NAME $PHASE_PASSED $PHASE_FAILED" >>"$SPH_RESULTS_FILE"
    ((PHASE_FAILED == 0))
}
# 0 when the command succeeds, else 1: the OK argument of phase_check.
succeeds() { if "$@" >/dev/null 2>&1; then echo 0; else echo 1; fi; }
# Lines of a Godot log that fail a run: errors, script errors, a panic of the extension, leaks.
godot_log_errors() {
    sed 's/\x1b\[[0-9;]*m//g' "$1" | grep -E '^(ERROR|SCRIPT ERROR|USER ERROR):|leaked|\[panic ' || true
}

# The checks of a run of a project holding tools/install_probe.gd (the installed zip, the exported
# game): exit status RC, and in LOG the probe's line saying the fluid simulated on the GPU, moved,
# and did not fail. PROBE is that line afterwards, and `probe_field NAME` one of its values.
phase_check_probe() {
    local rc="$1" log="$2"
    PROBE="$(grep -m1 '^install_probe: ' "$log" || true)"
    if ((rc == 0)) && [[ -n "$PROBE" ]]; then
        phase_check run 0 "$PROBE"
    else
        tail -20 "$log"
        phase_check run 1 "exit $rc, probe line: '${PROBE:-none}' (log: $log)"
    fi
    local backend particles simulated moved
    backend="$(probe_field backend)" particles="$(probe_field particles)"
    simulated="$(probe_field simulated)" moved="$(probe_field moved)"
    phase_check gpu "$(succeeds test "$backend" = gpu)" "backend '$backend' (expected gpu)"
    phase_check simulated "$(succeeds python3 -c "import sys; sys.exit(not (int('${particles:-0}') > 0 and float('${simulated:-0}') > 0.5 and float('${moved:-0}') > 1.0))")" \
        "particles $particles, simulated ${simulated} s, mean displacement ${moved} px (want > 0, > 0.5, > 1)"
    phase_check no_failure "$(succeeds grep -q " failure=''$" <<<"$PROBE")" "get_failure() $(sed -n 's/.* failure=//p' <<<"$PROBE")"
}
probe_field() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<<"$PROBE"; }
