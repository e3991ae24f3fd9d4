#!/usr/bin/env bash
# Lint: rustfmt, clippy (warnings are errors), gdtoolkit on GDScript, glslangValidator on every
# compute shader in each variant the library compiles. Prints `lint: N passed, N failed`.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

passed=0 failed=0
check() {
    local name="$1"; shift
    if "$@" >"$CACHE_DIR/lint.log" 2>&1; then
        passed=$((passed + 1)); log "lint ok: $name"
    else
        failed=$((failed + 1)); log "lint FAILED: $name"; cat "$CACHE_DIR/lint.log" >&2
    fi
}

check "cargo fmt --check" bash -c "cd gdextension && cargo fmt --all --check"
check "cargo clippy -D warnings" bash -c "cd gdextension && cargo clippy --workspace --all-targets --locked -- -D warnings"

# The meta-test fixtures are broken on purpose (one does not even parse).
mapfile -t gd_files < <(git ls-files --cached --others --exclude-standard '*.gd' | grep -v '^tests/meta/fixtures/')
check "gdformat --check" "$VENV/bin/gdformat" --check "${gd_files[@]}"
check "gdlint" "$VENV/bin/gdlint" "${gd_files[@]}"

validate_shaders() {
    local f variant dim status=0
    local defines
    for f in shaders/*.glsl shaders/*/*.glsl; do
        # Files without main() are includes, validated through the passes that include them.
        grep -q 'void main()' "$f" || continue
        # Every variant the library compiles (Features in sim/gpu/passes.rs), in both dimensions.
        for dim in 2 3; do
            for variant in 000 001 010 011 100 101 110 111; do
                defines=(-DDIM="$dim" -DNEIGHBOUR_SEARCH_HASH="${variant:0:1}"
                    -DNEAR_PRESSURE="${variant:1:1}" -DVISCOSITY="${variant:2:1}")
                glsl_check "$f" "$dim $variant" "${defines[@]}" || status=1
                # Hash mode over hashed cells (a tank too big for a dense grid).
                if [[ "${variant:0:1}" == 1 ]]; then
                    glsl_check "$f" "$dim $variant, hashed cells" "${defines[@]}" -DDENSE_GRID=0 || status=1
                fi
                # A pass that can walk the cells or the neighbour lists: its list variant too.
                if grep -q '^#if !NEIGHBOURS_FROM_LIST' "$f"; then
                    glsl_check "$f" "$dim $variant, lists" "${defines[@]}" -DNEIGHBOURS_FROM_LIST=1 || status=1
                fi
                # A pass that moves particles: its variant without colliders.
                if grep -q 'colliders.glsl' "$f"; then
                    glsl_check "$f" "$dim $variant, no colliders" "${defines[@]}" -DCOLLIDERS=0 || status=1
                    glsl_check "$f" "$dim $variant, distance grids" "${defines[@]}" -DDISTANCE_GRIDS=1 || status=1
                    glsl_check "$f" "$dim $variant, few colliders" "${defines[@]}" -DCOLLIDER_CULLING=0 || status=1
                fi
                # The position-based correction's last-iteration variant.
                if grep -q '^#if LAST_ITERATION' "$f"; then
                    glsl_check "$f" "$dim $variant, last iteration" "${defines[@]}" -DLAST_ITERATION=1 || status=1
                fi
            done
        done
    done
    return $status
}
glsl_check() {
    local f="$1" label="$2"
    shift 2
    tools/run_in_env.sh glslangValidator -V --target-env vulkan1.1 -S comp "$@" -o /dev/null "$f" \
        || { echo "in $f ($label)"; return 1; }
}
check "glslangValidator" validate_shaders

echo "lint: $passed passed, $failed failed"
[[ -z "${SPH_RESULTS_FILE:-}" ]] || echo "lint $passed $failed" >>"$SPH_RESULTS_FILE"
(( failed == 0 ))
