#!/usr/bin/env bash
# Builds the extension (release unless SPH_FLUID_PROFILE=debug) and places the library where the
# .gdextension file expects it. Cargo's own cache makes a second run cheap.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

profile="${SPH_FLUID_PROFILE:-release}"
command -v cargo >/dev/null || die "cargo not found: install Rust (https://rustup.rs), then run again"
log "building the extension ($profile) in $CARGO_TARGET_DIR"
flags=()
[[ "$profile" == release ]] && flags+=(--release)
(cd "$ROOT_DIR/gdextension" && cargo build -p sph_fluid "${flags[@]}" --locked 2>&1 | grep -vE '^\s+(Compiling|Fresh)' >&2) \
    || die "cargo build failed"
dir="$([[ "$profile" == release ]] && echo release || echo debug)"
mkdir -p "$ROOT_DIR/addons/sph_fluid/bin"
# Copy only when changed, so Godot's import cache and timestamps stay valid.
for lib in libsph_fluid.so libsph_fluid.dylib sph_fluid.dll; do
    src="$CARGO_TARGET_DIR/$dir/$lib"
    dst="$ROOT_DIR/addons/sph_fluid/bin/$lib"
    [[ -f "$src" ]] || continue
    # Replace by rename: a running Godot keeps its mapping of the old file intact.
    cmp -s "$src" "$dst" 2>/dev/null || { cp "$src" "$dst.tmp" && mv -f "$dst.tmp" "$dst"; }
done
