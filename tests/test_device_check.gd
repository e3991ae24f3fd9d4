extends "res://tests/framework/test_case.gd"
## FluidDeviceCheck: the GPU foundation. A compute dispatch on a local RenderingDevice gives
## exact results, shader errors are located in the file and line a person edits (also through
## #include), and every embedded pass compiles in both neighbour-search variants.
##
## A failed compile push_errors once by design (an engine ERROR line, not a SCRIPT ERROR, so
## the runner does not count it): the log of this file shows the expected "shader error" lines.

## A custom source with an undeclared identifier on line 5.
const UNDECLARED_SOURCE := """#version 450
layout(local_size_x = 1) in;
layout(set = 0, binding = 0, std430) buffer Data { float values[]; };
void main() {
	values[0] = not_declared_anywhere * 2.0;
}
"""

## A custom source that includes common.glsl and calls its spiky2(d, h) with one argument, on
## line 7 of this source (common.glsl's lines come in between once expanded).
const WRONG_ARGS_SOURCE := """#version 450
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

void main() {
	float w = 1.0;
	w += spiky2(0.5);
	positions[0] = vec2(w);
}
"""


func _new_check() -> FluidDeviceCheck:
	return FluidDeviceCheck.new()


func test_smoke_test_values_are_exact() -> void:
	var check := _new_check()
	assert_not_null(check, "FluidDeviceCheck is registered")
	if check == null:
		return
	# 300 values: more than one workgroup of 64 and not a multiple of it, so the bounds check and
	# the group count both matter. Every result is exactly representable in f32.
	var values := PackedFloat32Array()
	for i in 300:
		values.append(float(i % 17) * 0.25 - 1.5)
	var out: PackedFloat32Array = check.run_smoke_test(values)
	assert_eq(out.size(), values.size(), "one result per input")
	var wrong := 0
	for i in mini(out.size(), values.size()):
		if out[i] != values[i] * 2.0 + float(i):
			wrong += 1
			if wrong <= 3:
				fail_test("value %d: got %f, expected %f" % [i, out[i], values[i] * 2.0 + i])
	assert_eq(wrong, 0, "every value is value * 2 + index, exactly")
	assert_true(check.get_last_error().is_empty(), "no error after a success")
	# An empty input runs too (no dispatch of zero groups may crash).
	var empty: PackedFloat32Array = check.run_smoke_test(PackedFloat32Array())
	assert_eq(empty.size(), 0)


func test_syntax_error_reports_file_line_message() -> void:
	var check := _new_check()
	assert_false(check.compile_source("probe_undeclared.glsl", UNDECLARED_SOURCE))
	var error: Dictionary = check.get_last_error()
	assert_eq(error.get("file"), "probe_undeclared.glsl", "the custom source's own name")
	assert_eq(error.get("line"), 5, "the line of the undeclared identifier")
	assert_has(str(error.get("message", "")), "not_declared_anywhere", "names the identifier")
	assert_has(str(error.get("message", "")), "undeclared", "says what is wrong")
	# A true syntax error (a dangling operator) on line 5 too.
	var broken := UNDECLARED_SOURCE.replace("not_declared_anywhere * 2.0", "1.0 + ")
	assert_false(check.compile_source("probe_syntax.glsl", broken))
	error = check.get_last_error()
	assert_eq(error.get("file"), "probe_syntax.glsl")
	assert_eq(error.get("line"), 5, "the line of the dangling '+'")
	assert_has(str(error.get("message", "")), "syntax error")
	# Recovers: a good source compiles afterwards on the same object and clears the error.
	var good := UNDECLARED_SOURCE.replace("not_declared_anywhere", "values[1]")
	assert_true(check.compile_source("probe_fixed.glsl", good), "the fixed source compiles")
	assert_true(check.get_last_error().is_empty(), "the error is cleared by a success")


func test_error_after_include_reports_line_in_own_source() -> void:
	var check := _new_check()
	assert_false(check.compile_source("probe_include.glsl", WRONG_ARGS_SOURCE))
	var error: Dictionary = check.get_last_error()
	assert_eq(error.get("file"), "probe_include.glsl", "not common.glsl: the call is ours")
	assert_eq(error.get("line"), 7, "line 7 of the custom source, not of the expanded text")
	var message := str(error.get("message", ""))
	assert_has(message, "spiky2", "names the misused function")
	assert_has(message, "no matching overloaded function", "says why")


func test_error_inside_included_file_reports_that_file() -> void:
	# A macro defined before the include breaks common.glsl's own line `const float PI = ...`:
	# the error must be located in common.glsl, at that line.
	var common := FileAccess.get_file_as_string("res://shaders/common.glsl")
	assert_gt(common.length(), 0, "shaders/common.glsl is readable")
	var pi_line := 0
	var lines := common.split("\n")
	for i in lines.size():
		if lines[i].begins_with("const float PI"):
			pi_line = i + 1
			break
	assert_gt(pi_line, 0, "common.glsl defines PI")
	var source := (
		'#version 450\n#define PI (1.0)\n#include "common.glsl"\n'
		+ "void main() { positions[0] = vec2(0.0); }\n"
	)
	var check := _new_check()
	assert_false(check.compile_source("probe_breaks_common.glsl", source))
	var error: Dictionary = check.get_last_error()
	assert_eq(error.get("file"), "common.glsl", "located in the included file")
	assert_eq(error.get("line"), pi_line, "at common.glsl's PI line")
	assert_ne(str(error.get("message", "")), "", "with the compiler's message")


func test_missing_include_and_unknown_embedded_shader_are_errors() -> void:
	var check := _new_check()
	var source := '#version 450\nlayout(local_size_x = 1) in;\n#include "no_such_file.glsl"\n'
	assert_false(check.compile_source("probe_missing.glsl", source))
	var error: Dictionary = check.get_last_error()
	assert_eq(error.get("file"), "probe_missing.glsl")
	assert_eq(error.get("line"), 3, "the #include line")
	assert_has(str(error.get("message", "")), "no_such_file.glsl")
	assert_false(check.compile_embedded("fluid/no_such_pass.glsl", {}))
	assert_eq(check.get_last_error().get("file"), "fluid/no_such_pass.glsl")


func test_every_embedded_pass_compiles_in_both_search_variants() -> void:
	var check := _new_check()
	var names := FluidDeviceCheck.embedded_shaders()
	assert_has(names, "common.glsl", "the list holds the include files too")
	assert_has(names, "smoke_test.glsl")
	var passes: PackedStringArray = []
	for shader_name in names:
		var text := FileAccess.get_file_as_string("res://shaders/" + shader_name)
		assert_gt(text.length(), 0, "%s is embedded from shaders/" % shader_name)
		if text.contains("void main"):
			passes.append(shader_name)
	# Every file of shaders/fluid/ is a pass: all of them must be in the embedded list.
	for file in DirAccess.get_files_at("res://shaders/fluid"):
		if file.ends_with(".glsl"):
			assert_has(passes, "fluid/" + file, "embedded and has a main()")
	assert_gt(passes.size(), 10, "the smoke test and the ten 2D passes at least")
	for shader_name in passes:
		for hash_mode in [0, 1]:
			var ok: bool = check.compile_embedded(shader_name, {"NEIGHBOUR_SEARCH_HASH": hash_mode})
			var error: Dictionary = check.get_last_error()
			assert_true(
				ok, "%s with NEIGHBOUR_SEARCH_HASH=%d: %s" % [shader_name, hash_mode, error]
			)
