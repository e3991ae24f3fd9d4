#!/usr/bin/env bash
# The whole test run: set-up, build, lint, `cargo test`, the Godot integration tests under Xvfb +
# Vulkan (the 3D surface's again under the Mobile renderer, and the CPU-fallback suite under
# --headless), the meta-tests that prove the Godot runner
# catches every kind of failure, the benchmark suite's smoke run, the Windows DLL's format and
# exports, the install path (the release zip unzipped into a new project and run) and a game
# exported with Debian's template and run, and the demo scene opened in the editor.
# Ends with one line `N passed, N failed` over all phases; exits non-zero if anything failed.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

"$ROOT_DIR/tools/bootstrap.sh"
"$ROOT_DIR/tools/build.sh"

export SPH_RESULTS_FILE="$CACHE_DIR/results.$$"
: >"$SPH_RESULTS_FILE"
trap 'rm -f "$SPH_RESULTS_FILE"' EXIT
status=0

tools/lint.sh || status=1

log "cargo test"
cargo_log="$CACHE_DIR/cargo-test.log"
if (cd gdextension && cargo test --workspace --release --locked 2>&1) | tee "$cargo_log"; then
    cargo_status=0
else
    cargo_status=1; status=1
fi
read -r cargo_passed cargo_failed < <(awk '/^test result:/ { p += $4; f += $6 } END { print p + 0, f + 0 }' "$cargo_log")
# A build failure runs no test at all: count it as one failure.
(( cargo_status == 0 || cargo_failed > 0 )) || cargo_failed=1
echo "cargo $cargo_passed $cargo_failed" >>"$SPH_RESULTS_FILE"

tools/godot_tests.sh || status=1
# The 3D surface is drawn by a spatial shader of its own: it runs under the Mobile renderer too.
tools/godot_tests.sh --rendering-method=mobile --filter=test_surface_3d || status=1
tools/godot_tests.sh --headless --dir=res://tests/headless || status=1
tools/meta_tests.sh || status=1
tools/bench_smoke.sh || status=1
tools/windows_check.sh || status=1
tools/install_test.sh || status=1
tools/export_test.sh || status=1
tools/editor_test.sh || status=1

read -r passed failed < <(awk '{ p += $2; f += $3 } END { print p + 0, f + 0 }' "$SPH_RESULTS_FILE")
log "by phase: $(awk '{ printf "%s %s/%s  ", $1, $2, $2 + $3 }' "$SPH_RESULTS_FILE")(passed/total)"
(( failed == 0 )) || status=1
echo "$passed passed, $failed failed"
exit $status
