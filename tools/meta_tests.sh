#!/usr/bin/env bash
# Proves that tools/godot_tests.sh catches each way a Godot test run can go wrong, by running it
# on the deliberately broken fixtures of tests/meta/fixtures/<case>/ (a .gdignore'd folder, so the
# import and the main suite never see them) and checking its exit status and output.
#   tools/meta_tests.sh
# Prints "meta: N passed, N failed", appends "meta N N" to $SPH_RESULTS_FILE when set, and exits
# non-zero when a case was not judged as expected.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

fixtures=tests/meta/fixtures
# Each case runs from a copy under build/meta/ (also .gdignore'd), where the parse-error fixture,
# stored as .gd.broken so that no linter or import parses it, becomes a .gd file.
work=build/meta
rm -rf "$work"
mkdir -p "$work"
: >"$work/.gdignore"
passed=0
failed=0
checked=()

# check CASE TIMEOUT pass|fail ERE...: the exit status must be as said and every ERE must match.
check() {
    local case=$1 timeout=$2 expect=$3 out rc=0 re f
    shift 3
    checked+=("$case")
    cp -r "$fixtures/$case" "$work/$case"
    for f in "$work/$case"/*.gd.broken; do [[ ! -e "$f" ]] || mv "$f" "${f%.broken}"; done
    # The inner run must not add its counts to the results file: only this script's count.
    out="$(env -u SPH_RESULTS_FILE tools/godot_tests.sh --dir="res://$work/$case" \
        --timeout="$timeout" 2>&1)" || rc=$?
    local problems=()
    [[ "$expect" == fail ]] || ((rc == 0)) || problems+=("exit status $rc, expected 0")
    [[ "$expect" == pass ]] || ((rc != 0)) || problems+=("exit status 0, expected a failure")
    for re in "$@"; do
        grep -qE -- "$re" <<<"$out" || problems+=("no line matches /$re/")
    done
    if ((${#problems[@]} == 0)); then
        passed=$((passed + 1))
        echo "PASS meta::$case: $(grep -E '^godot: (OK|FAILED)' <<<"$out" || true)"
    else
        failed=$((failed + 1))
        echo "FAIL meta::$case: $(printf '%s; ' "${problems[@]}")"
        tail -n 20 <<<"$out" | sed 's/^/    | /'
    fi
}

failed_line='^godot: FAILED: '
check pass 120 pass '^godot: 3 passed, 0 failed$' '^godot: OK$'
check fail_assert 120 fail "${failed_line}1 test\(s\) failed" '^godot: 1 passed, 1 failed$' \
    '^FAIL .*::test_fails: assert_eq: got 1, expected 2: one is not two \(test_fail_assert.gd:10\)'
check no_asserts 120 fail "${failed_line}1 test\(s\) failed" '::test_does_nothing: risky: no asserts$'
check parse_error 120 fail "${failed_line}GDScript error in the output: SCRIPT ERROR: Parse Error" \
    '^FAIL [^:]*/test_parse_error.gd: failed to load the script'
check runtime_error 120 fail \
    "${failed_line}GDScript error in the output: SCRIPT ERROR: Cannot call method 'get_name' on a null" \
    '^FAIL .*::test_calls_a_method_on_null: SCRIPT ERROR: '
check crash 120 fail "${failed_line}Godot died from signal [0-9]+"
check hang 20 fail "${failed_line}timed out after 20 s"
check early_quit 120 fail "${failed_line}the runner's closing line is missing"
check leak_object 120 fail "${failed_line}leak reported: WARNING: ObjectDB instances leaked at exit"
check leak_rid 120 fail "${failed_line}leak reported: WARNING: 1 RID of type \"StorageBuffer\" was leaked"
check leak_rs_rid 120 fail "${failed_line}leak reported: " \
    "^ERROR: 1 RID allocations of type '.*Texture.*' were leaked at exit"

# A fixture folder without a check above would prove nothing: count it as a failure.
for dir in "$fixtures"/*/; do
    case_name="$(basename "$dir")"
    if [[ " ${checked[*]} " != *" $case_name "* ]]; then
        failed=$((failed + 1))
        echo "FAIL meta::$case_name: fixture without a check in $0"
    fi
done

echo "meta: $passed passed, $failed failed"
[[ -z "${SPH_RESULTS_FILE:-}" ]] || echo "meta $passed $failed" >>"$SPH_RESULTS_FILE"
((failed == 0))
