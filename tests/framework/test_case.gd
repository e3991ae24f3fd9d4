extends Node  # gdlint: ignore=max-public-methods
## Base class of the GDScript tests: `extends "res://tests/framework/test_case.gd"`.
##
## The assert names and signatures are GUT's (9.x), so moving a test to GUT means changing only
## its `extends` line. No class_name: a global class would clash with GUT's and needs the import.
## The runner (runner.gd) adds the instance to the tree, so tests can add children and await frames.
##
## A test that makes no assert at all fails ("risky: no asserts"): a test cannot pass by accident.

var _failures: PackedStringArray = []
var _assert_count := 0


## Hooks, overridden by tests that need them (they may be coroutines).
func before_all() -> void:
	pass


func after_all() -> void:
	pass


func before_each() -> void:
	pass


func after_each() -> void:
	pass


## Awaitable helpers: `await wait_frames(3)`.
func wait_frames(frames: int, _msg := "") -> void:
	for i in frames:
		await get_tree().process_frame


func wait_process_frames(frames: int, _msg := "") -> void:
	await wait_frames(frames)


func wait_physics_frames(frames: int, _msg := "") -> void:
	for i in frames:
		await get_tree().physics_frame


func wait_seconds(seconds: float, _msg := "") -> void:
	await get_tree().create_timer(seconds).timeout


func assert_eq(got: Variant, expected: Variant, text := "") -> void:
	var ok: bool = _same_kind(got, expected) and got == expected
	_check(ok, "assert_eq: got %s, expected %s" % [_fmt(got), _fmt(expected)], text)


func assert_ne(got: Variant, not_expected: Variant, text := "") -> void:
	var ok: bool = not (_same_kind(got, not_expected) and got == not_expected)
	_check(ok, "assert_ne: got %s, expected anything else" % _fmt(got), text)


func assert_almost_eq(got: Variant, expected: Variant, error_interval: Variant, text := "") -> void:
	var ok: bool = _within(got, expected, error_interval)
	var what := "got %s, expected %s +/- %s" % [_fmt(got), _fmt(expected), _fmt(error_interval)]
	_check(ok, "assert_almost_eq: " + what, text)


func assert_almost_ne(
	got: Variant, not_expected: Variant, error_interval: Variant, text := ""
) -> void:
	var ok: bool = (
		_numeric_like(got, not_expected) and not _within(got, not_expected, error_interval)
	)
	var what := (
		"got %s, expected outside %s +/- %s" % [_fmt(got), _fmt(not_expected), _fmt(error_interval)]
	)
	_check(ok, "assert_almost_ne: " + what, text)


func assert_true(got: Variant, text := "") -> void:
	_check(got is bool and got, "assert_true: got %s" % _fmt(got), text)


func assert_false(got: Variant, text := "") -> void:
	_check(got is bool and not got, "assert_false: got %s" % _fmt(got), text)


func assert_null(got: Variant, text := "") -> void:
	_check(got == null, "assert_null: got %s" % _fmt(got), text)


func assert_not_null(got: Variant, text := "") -> void:
	_check(got != null, "assert_not_null: got null", text)


func assert_gt(got: Variant, than: Variant, text := "") -> void:
	var ok: bool = _comparable(got, than) and got > than
	_check(ok, "assert_gt: got %s, expected > %s" % [_fmt(got), _fmt(than)], text)


func assert_lt(got: Variant, than: Variant, text := "") -> void:
	var ok: bool = _comparable(got, than) and got < than
	_check(ok, "assert_lt: got %s, expected < %s" % [_fmt(got), _fmt(than)], text)


func assert_between(got: Variant, expect_low: Variant, expect_high: Variant, text := "") -> void:
	var ok: bool = _comparable(got, expect_low) and _comparable(got, expect_high)
	ok = ok and got >= expect_low and got <= expect_high
	var what := "got %s, expected in [%s, %s]" % [_fmt(got), _fmt(expect_low), _fmt(expect_high)]
	_check(ok, "assert_between: " + what, text)


## Like GUT: anything with has() (Array, Dictionary, packed arrays) or a String (substring).
func assert_has(obj: Variant, element: Variant, text := "") -> void:
	var ok: bool = false
	if obj is String or obj is StringName:
		ok = (element is String or element is StringName) and String(obj).contains(element)
	elif obj is Array or obj is Dictionary or (obj is Object and obj.has_method("has")):
		ok = obj.has(element)
	elif typeof(obj) >= TYPE_PACKED_BYTE_ARRAY and typeof(obj) < TYPE_MAX:
		ok = Array(obj).has(element)  # Array.has is false, not an error, on a type mismatch
	_check(ok, "assert_has: %s does not contain %s" % [_fmt(obj), _fmt(element)], text)


func fail_test(text: String) -> void:
	_check(false, "fail_test", text)


func pass_test(text: String) -> void:
	_check(true, "pass_test", text)


## Used by the runner: clears and reads the per-test state.
func _reset_test_state() -> void:
	_failures = []
	_assert_count = 0


func _get_failures() -> PackedStringArray:
	return _failures


func _get_assert_count() -> int:
	return _assert_count


## The runner records script errors raised during a test through this.
func _record_failure(message: String) -> void:
	_failures.append(message)


func _check(ok: bool, what: String, text: String) -> void:
	_assert_count += 1
	if ok:
		return
	var message := what
	if text != "":
		message += ": " + text
	_failures.append("%s (%s)" % [message, _caller_location()])


## File:line of the test code that called the assert, from the script backtrace.
func _caller_location() -> String:
	for backtrace in Engine.capture_script_backtraces():
		for i in backtrace.get_frame_count():
			var file := backtrace.get_frame_file(i)
			if file != "res://tests/framework/test_case.gd":
				return "%s:%d" % [file.get_file(), backtrace.get_frame_line(i)]
	return "?"


## == between an int and a String is false, not an error; but 1 == 1.0 must hold.
static func _same_kind(a: Variant, b: Variant) -> bool:
	return typeof(a) == typeof(b) or (_is_number(a) and _is_number(b)) or a == null or b == null


static func _is_number(v: Variant) -> bool:
	return v is int or v is float


static func _comparable(a: Variant, b: Variant) -> bool:
	if _is_number(a) and _is_number(b):
		return true
	return typeof(a) == typeof(b) and (a is String or a is StringName or _is_vector(a))


static func _is_vector(v: Variant) -> bool:
	return v is Vector2 or v is Vector3 or v is Vector4 or v is Color


static func _numeric_like(a: Variant, b: Variant) -> bool:
	return (_is_number(a) and _is_number(b)) or (_is_vector(a) and typeof(a) == typeof(b))


## Numbers, or vectors/colours component by component (tolerance a number or the same type).
static func _within(got: Variant, expected: Variant, tolerance: Variant) -> bool:
	if _is_number(got) and _is_number(expected) and _is_number(tolerance):
		return absf(float(got) - float(expected)) <= float(tolerance)
	if not (_is_vector(got) and typeof(got) == typeof(expected)):
		return false
	var count := 4 if got is Vector4 or got is Color else (3 if got is Vector3 else 2)
	for i in count:
		var tol: Variant = tolerance if _is_number(tolerance) else tolerance[i]
		if not _is_number(tol) or absf(got[i] - expected[i]) > tol:
			return false
	return true


static func _fmt(v: Variant) -> String:
	if v is String:
		return '"%s"' % v
	if v is StringName:
		return '&"%s"' % v
	if v is Object and not is_instance_valid(v):
		return "<freed object>"
	return str(v)
