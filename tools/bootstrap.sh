#!/usr/bin/env bash
# Makes sure Godot >= 4.6, Xvfb, Vulkan (lavapipe) and glslangValidator can run, and the Python
# lint tools exist. Idempotent: a second run only checks markers.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

# A userland that was ready at an older USERLAND_VERSION gets the packages it lacks in place
# (apt-get install of the whole list), which is quicker than a new one and leaves what is there.
upgrade_userland() {
    local install=(chroot "$USERLAND" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq
        --no-install-recommends $USERLAND_PACKAGES)
    log "updating the userland from version $(cat "$USERLAND_READY") to $USERLAND_VERSION: $USERLAND_PACKAGES"
    if ! "${install[@]}" >"$CACHE_DIR/apt.log" 2>&1; then
        chroot "$USERLAND" apt-get -qq -o Acquire::Check-Valid-Until=false update >>"$CACHE_DIR/apt.log" 2>&1 \
            && "${install[@]}" >>"$CACHE_DIR/apt.log" 2>&1 || return 1
    fi
    chroot "$USERLAND" apt-get clean
    echo "$USERLAND_VERSION" >"$USERLAND_READY"
}

bootstrap_userland() {
    [[ -f "$USERLAND_READY" && "$(cat "$USERLAND_READY")" == "$USERLAND_VERSION" ]] && return 0
    if [[ -f "$USERLAND_READY" && "$(id -u)" == 0 ]]; then
        upgrade_userland && return 0
        log "updating the userland failed (see $CACHE_DIR/apt.log): making a new one"
    fi
    if [[ "$(id -u)" != 0 ]]; then
        die "no Godot >= 4.6 found (set GODOT=/path/to/godot or put 'godot' on PATH).
  Without root this script cannot build its private Debian userland. Install Godot 4.6+,
  a Vulkan driver (mesa-vulkan-drivers), xvfb, xauth and glslang-tools, then run again."
    fi
    log "bootstrapping a private Debian unstable userland in $USERLAND (once; about 2 minutes)"
    if ! command -v debootstrap >/dev/null; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null
    fi
    # A half-made userland from an interrupted run is not trusted: start again.
    rm -rf "$USERLAND"
    mkdir -p "$CACHE_DIR"
    debootstrap --variant=minbase sid "$USERLAND" >"$CACHE_DIR/debootstrap.log" 2>&1 \
        || die "debootstrap failed; see $CACHE_DIR/debootstrap.log"
    cp /etc/resolv.conf "$USERLAND/etc/resolv.conf"
    # The mirror serves a dated snapshot whose Release file may be 'expired'.
    chroot "$USERLAND" apt-get -qq -o Acquire::Check-Valid-Until=false update
    chroot "$USERLAND" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        --no-install-recommends $USERLAND_PACKAGES >"$CACHE_DIR/apt.log" 2>&1 \
        || die "installing $USERLAND_PACKAGES in the userland failed; see $CACHE_DIR/apt.log"
    chroot "$USERLAND" apt-get clean
    echo "$USERLAND_VERSION" >"$USERLAND_READY"
    log "userland ready: $(chroot "$USERLAND" godot --version 2>/dev/null | head -n1)"
}

bootstrap_python_tools() {
    [[ -x "$VENV/bin/gdlint" ]] && return 0
    log "installing gdtoolkit into $VENV"
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install -q "gdtoolkit==4.*"
}

bootstrap_rust_tools() {
    command -v cargo >/dev/null || die "cargo not found: install Rust 1.94+ (https://rustup.rs), then run again"
    if ! cargo fmt --version >/dev/null 2>&1 || ! cargo clippy --version >/dev/null 2>&1; then
        command -v rustup >/dev/null || die "cargo fmt / cargo clippy missing: install rustfmt and clippy"
        log "adding the rustfmt and clippy components"
        rustup component add rustfmt clippy
    fi
}

bootstrap_rust_tools
find_host_godot
if [[ -z "$HOST_GODOT" ]]; then
    bootstrap_userland
elif ! command -v glslangValidator >/dev/null || ! command -v xvfb-run >/dev/null; then
    log "using $HOST_GODOT; glslangValidator and xvfb-run also need to be installed (Debian: glslang-tools xvfb)"
fi
bootstrap_python_tools
