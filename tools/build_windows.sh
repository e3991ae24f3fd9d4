#!/usr/bin/env bash
# Cross-compiles the Windows x86_64 library (release) and places it where the .gdextension file
# expects it, addons/sph_fluid/bin/sph_fluid.dll. Sets up what it needs, once, on this machine:
# the Rust target x86_64-pc-windows-gnu (rustup) and Debian's MinGW-w64 linker and binutils
# (apt-get, on the host: the private userland is only for running Godot). Cargo's own cache makes a
# second run cheap. Nothing here can run the DLL; tools/windows_check.sh checks its format/exports.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

ensure_windows_toolchain

log "building the Windows extension (release, $WINDOWS_TARGET) in $CARGO_TARGET_DIR"
# The linker is chosen here rather than in a cargo config, so that plain `cargo build` stays as is.
export CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER="$MINGW_PREFIX-gcc"
(cd "$ROOT_DIR/gdextension" && cargo build -p sph_fluid --release --locked --target "$WINDOWS_TARGET" 2>&1 \
    | grep -vE '^\s+(Compiling|Fresh)' >&2) || die "cargo build --target $WINDOWS_TARGET failed"
src="$CARGO_TARGET_DIR/$WINDOWS_TARGET/release/sph_fluid.dll"
dst="$ROOT_DIR/addons/sph_fluid/bin/sph_fluid.dll"
[[ -f "$src" ]] || die "cargo built no $src"
mkdir -p "$(dirname "$dst")"
cmp -s "$src" "$dst" 2>/dev/null || { cp "$src" "$dst.tmp" && mv -f "$dst.tmp" "$dst"; }
