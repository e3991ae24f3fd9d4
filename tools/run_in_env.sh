#!/usr/bin/env bash
# Runs a command where Godot 4.6, Xvfb, Vulkan and glslangValidator exist: on this machine when it
# has them, otherwise inside the private Debian userland (see bootstrap.sh) with this project
# bind-mounted at the same path. The mounts live in a private mount namespace (unshare), so the
# kernel undoes them when the command ends, whatever way it ends.
#   tools/run_in_env.sh godot [godot args...]   Godot under Xvfb (or the real display) with Vulkan
#   tools/run_in_env.sh CMD [args...]           any other command of that environment
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

find_host_godot
if [[ -n "$HOST_GODOT" ]]; then
    if [[ "${1:-}" == godot ]]; then
        shift
        if [[ -n "${DISPLAY:-}" && "${SPH_FLUID_FORCE_XVFB:-0}" != 1 ]]; then
            exec "$HOST_GODOT" --rendering-driver vulkan "$@"
        fi
        exec xvfb-run -a -s "-screen 0 1280x720x24" "$HOST_GODOT" --rendering-driver vulkan \
            --audio-driver Dummy "$@"
    fi
    exec "$@"
fi

[[ -f "$USERLAND_READY" ]] || die "the Debian userland is missing: run tools/bootstrap.sh (make does it)"
[[ "$(id -u)" == 0 ]] || die "running Godot from the private userland needs root (chroot)"

if [[ "${1:-}" == godot ]]; then
    shift
    set -- xvfb-run -a -s "-screen 0 1280x720x24" godot --rendering-driver vulkan --audio-driver Dummy "$@"
fi

# Paths the command may touch: this project, and the cargo target dir for built libraries.
exec unshare --mount --propagation private -- bash -euo pipefail -c '
    root=$1; project=$2; shift 2
    mount --bind /proc "$root/proc"
    mount --rbind /dev "$root/dev"
    mkdir -p "$root$project"
    mount --bind "$project" "$root$project"
    mkdir -p -m 700 "$root/tmp/xdg-runtime"
    cd "$root$project"
    exec chroot "$root" env -i HOME=/root PATH=/usr/local/bin:/usr/bin:/bin \
        XDG_RUNTIME_DIR=/tmp/xdg-runtime LANG=C.UTF-8 TERM="${TERM:-dumb}" \
        bash -c "cd \"\$0\" && exec \"\$@\"" "$project" "$@"
' sph-env "$USERLAND" "$ROOT_DIR" "$@"
