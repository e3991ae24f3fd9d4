#!/usr/bin/env bash
# The Godot phase of the tests: runs tests/framework/runner.gd (with Vulkan, not --headless: GPU
# tests need a RenderingDevice) and judges the whole run, not only the runner's counts, since
# Godot prints script errors and leaks but goes on and exits 0.
#   tools/godot_tests.sh [--dir=res://tests] [--timeout=SECONDS] [--filter=SUBSTRING] [--headless]
#                        [--rendering-method=forward_plus|mobile]
# --headless runs Godot without a RenderingDevice (the CPU-fallback suite, tests/headless/);
# --rendering-method runs it with that renderer instead of the project's (Forward+).
# Fails (non-zero, one "godot: FAILED: ..." line) on failed tests, a missing closing line (crash,
# early quit), a non-zero exit or signal, the time-out, a GDScript error, the extension not
# loading or a leak in the output.
# Prints "godot: N passed, N failed" and appends "godot N N" ("godot-mobile N N" with that
# renderer) to $SPH_RESULTS_FILE when set; a
# failure that is not a test's (crash, time-out, error, leak) counts as one extra failed.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

dir=res://tests
timeout_s=900
filter_args=()
headless_args=()
method_args=()
for arg in "$@"; do
    case "$arg" in
        --dir=*) dir="${arg#--dir=}" ;;
        --timeout=*) timeout_s="${arg#--timeout=}" ;;
        --filter=*) filter_args=("$arg") ;;
        --headless) headless_args=(--headless) ;;
        --rendering-method=*) method_args=(--rendering-method "${arg#--rendering-method=}") ;;
        *) die "unknown argument '$arg' (usage: $0 [--dir=res://tests] [--timeout=SECONDS] [--filter=S] [--headless] [--rendering-method=M])" ;;
    esac
done
[[ "$timeout_s" =~ ^[0-9]+$ ]] || die "--timeout wants whole seconds, got '$timeout_s'"

logs=build/test-logs
mkdir -p "$logs"
slug="$(printf '%s' "${dir#res://}" | tr -c 'A-Za-z0-9' _)"
log_file="$logs/godot-${slug:-root}${headless_args:+-headless}${method_args:+-${method_args[1]}}.log"

ensure_imported "$logs/import.log"

# The runner under a time-out (TERM, then KILL 10 s later: an endless GDScript loop may ignore
# TERM); all output to the log and the terminal. timeout signals its whole process group.
log "running the GDScript tests in $dir (time-out ${timeout_s} s, log: $log_file)"
start=$SECONDS
set +e
timeout -k 10 "$timeout_s" tools/run_in_env.sh godot "${headless_args[@]}" "${method_args[@]}" --path "$ROOT_DIR" \
    -s res://tests/framework/runner.gd -- --dir="$dir" "${filter_args[@]}" 2>&1 | tee "$log_file"
rc=${PIPESTATUS[0]}
set -e
elapsed=$((SECONDS - start))

# Strings Godot 4.6 prints (found by provoking them; see tests/meta/). Anchored at Godot's own
# "ERROR:"/"WARNING:" prefixes so that a test's print() or an assert's text cannot trigger them.
text="$(sed 's/\x1b\[[0-9;]*m//g' "$log_file")"  # no colour codes
errors_re='^SCRIPT ERROR: |^ERROR: (Failed to load script|Internal script error|\[panic )'
extension_re='^ERROR: (GDExtension dynamic library not found|Error loading extension)'
leaks_re='^(ERROR|WARNING): .*(leaked at exit|RIDs? of type .* (was|were) leaked|still in use at exit'
leaks_re+='|Pages in use exist at exit|cache instance\(s\) still in use|additional .*leak of)'
leaks_re+='|^(Leaked instance|Orphan StringName|StringName: [0-9]+ unclaimed)'

closing="$(grep -E '^[0-9]+ passed, [0-9]+ failed$' <<<"$text" | tail -n1 || true)"
if [[ -n "$closing" ]]; then
    read -r passed _ failed _ <<<"${closing//,/}"
else  # crash or hang: count the tests that did report
    passed="$(grep -c '^PASS ' <<<"$text" || true)"
    failed="$(grep -c '^FAIL ' <<<"$text" || true)"
fi

reasons=()
if ((rc == 124 || (rc == 137 && elapsed >= timeout_s))); then
    reasons+=("timed out after $timeout_s s")
elif ((rc > 128)); then
    reasons+=("Godot died from signal $((rc - 128)) (SIG$(kill -l $((rc - 128)) 2>/dev/null || echo '?'))")
elif [[ -z "$closing" ]]; then
    reasons+=("the runner's closing line is missing (Godot exited with $rc before the end)")
elif ((rc != 0 && !(rc == 1 && failed > 0))); then
    reasons+=("Godot exited with status $rc")
fi
if line="$(grep -m1 -E "$errors_re" <<<"$text")"; then
    reasons+=("GDScript error in the output: $line")
fi
if line="$(grep -m1 -E "$extension_re" <<<"$text")"; then
    reasons+=("the GDExtension did not load: $line")
fi
if line="$(grep -m1 -E "$leaks_re" <<<"$text")"; then
    reasons+=("leak reported: $line")
fi
# Every reason so far is not a test's own failure: one extra failed for all of them.
test_failed=$failed
((${#reasons[@]} == 0)) || failed=$((failed + 1))
((test_failed == 0)) || reasons+=("$test_failed test(s) failed (the FAIL lines above)")

echo "godot: $passed passed, $failed failed"
[[ -z "${SPH_RESULTS_FILE:-}" ]] || echo "godot${method_args:+-${method_args[1]}} $passed $failed" >>"$SPH_RESULTS_FILE"
if ((${#reasons[@]} > 0)); then
    reason_line="$(printf '%s; ' "${reasons[@]}")"
    echo "godot: FAILED: ${reason_line%; } (log: $log_file)"
    exit 1
fi
echo "godot: OK"
