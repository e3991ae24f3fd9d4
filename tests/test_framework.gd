extends "res://tests/framework/test_case.gd"
## Tests of the test framework itself (tests/framework/). The failure paths of the runner and of
## tools/godot_tests.sh are proven by tools/meta_tests.sh with the fixtures of tests/meta/.

var _hook_log: PackedStringArray = []


func before_all() -> void:
	_hook_log.append("before_all")


func before_each() -> void:
	_hook_log.append("before_each")


func after_each() -> void:
	_hook_log.append("after_each")


## Runs an assert on a throwaway test case and tells whether it failed: asserts record, not throw.
func _fails(assertion: Callable) -> bool:
	var probe := (get_script() as GDScript).new() as Node
	assertion.call(probe)
	var failed: bool = not probe._get_failures().is_empty()
	probe.free()
	return failed


func test_asserts_pass_on_good_values() -> void:
	assert_eq(1 + 1, 2)
	assert_eq(2, 2.0, "int and float compare by value")
	assert_eq([1, "a"], [1, "a"])
	assert_ne(1, 2)
	assert_ne(1, "1", "different types are never equal")
	assert_true(true)
	assert_false(false)
	assert_null(null)
	assert_not_null(self)
	assert_gt(2, 1)
	assert_lt(1.5, 2)
	assert_between(5, 1, 10)
	assert_between(1, 1, 1, "bounds are inclusive")
	assert_has([1, 2, 3], 2)
	assert_has({"k": 1}, "k")
	assert_has("fluid", "lu")
	assert_has(PackedInt32Array([4, 5]), 5)
	pass_test("all good values")


func test_asserts_fail_on_bad_values() -> void:
	assert_true(_fails(func(t: Node) -> void: t.assert_eq(1, 2)), "assert_eq 1 2")
	assert_true(_fails(func(t: Node) -> void: t.assert_eq(1, "1")), "assert_eq int string")
	assert_true(_fails(func(t: Node) -> void: t.assert_ne(3, 3)), "assert_ne")
	assert_true(_fails(func(t: Node) -> void: t.assert_true(1)), "assert_true needs a bool")
	assert_true(_fails(func(t: Node) -> void: t.assert_false(null)), "assert_false")
	assert_true(_fails(func(t: Node) -> void: t.assert_null(0)), "assert_null")
	assert_true(_fails(func(t: Node) -> void: t.assert_not_null(null)), "assert_not_null")
	assert_true(_fails(func(t: Node) -> void: t.assert_gt(1, 1)), "assert_gt")
	assert_true(_fails(func(t: Node) -> void: t.assert_lt(2, 1)), "assert_lt")
	assert_true(_fails(func(t: Node) -> void: t.assert_lt("a", 1)), "assert_lt mixed types")
	assert_true(_fails(func(t: Node) -> void: t.assert_between(11, 1, 10)), "assert_between")
	assert_true(_fails(func(t: Node) -> void: t.assert_has([1], 2)), "assert_has")
	assert_true(_fails(func(t: Node) -> void: t.fail_test("boom")), "fail_test")


func test_failure_message_has_text_values_and_line() -> void:
	var probe := (get_script() as GDScript).new() as Node
	probe.assert_eq(41, 42, "the answer")
	var failures: PackedStringArray = probe._get_failures()
	probe.free()
	assert_eq(failures.size(), 1)
	var message: String = failures[0] if failures.size() == 1 else ""
	assert_has(message, "the answer")
	assert_has(message, "41")
	assert_has(message, "42")
	assert_has(message, "test_framework.gd:", "names the calling line")


func test_almost_eq_tolerance() -> void:
	assert_almost_eq(1.0, 1.05, 0.1)
	assert_almost_eq(1.0, 0.75, 0.25, "the interval is inclusive")
	assert_almost_eq(Vector2(1, 2), Vector2(1.01, 1.99), 0.02)
	assert_almost_eq(Vector3(1, 2, 3), Vector3(1.1, 2, 3), Vector3(0.2, 0, 0))
	assert_almost_ne(1.0, 1.2, 0.1)
	assert_true(_fails(func(t: Node) -> void: t.assert_almost_eq(1.0, 1.2, 0.1)), "out of range")
	assert_true(_fails(func(t: Node) -> void: t.assert_almost_ne(1.0, 1.05, 0.1)), "almost_ne")
	assert_true(
		_fails(func(t: Node) -> void: t.assert_almost_eq(Vector2(0, 0), Vector2(0, 1), 0.5)),
		"one vector component out of range"
	)


func test_no_assert_is_risky() -> void:
	var probe := (get_script() as GDScript).new() as Node
	probe._reset_test_state()
	assert_eq(probe._get_assert_count(), 0, "the runner fails a test whose count stays 0")
	probe.pass_test("counts")
	assert_eq(probe._get_assert_count(), 1)
	probe.free()


func test_hooks_ran_in_order() -> void:
	assert_eq(_hook_log[0], "before_all")
	assert_eq(_hook_log[-1], "before_each", "before_each runs right before each test")
	assert_has(_hook_log, "after_each", "after_each ran after the earlier tests")


func test_await_works() -> void:
	var start := Engine.get_process_frames()
	await wait_frames(3)
	assert_gt(Engine.get_process_frames(), start + 2, "three process frames went by")
	assert_true(is_inside_tree(), "the test case is in the tree")


func test_wait_physics_frames_advances_physics() -> void:
	var start := Engine.get_physics_frames()
	await wait_physics_frames(4)
	assert_eq(Engine.get_physics_frames() - start, 4)


func test_children_can_be_added() -> void:
	var child := Node.new()
	add_child(child)
	await wait_frames(1)
	assert_true(child.is_inside_tree())
	child.queue_free()
