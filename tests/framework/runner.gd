extends SceneTree
## Runs the GDScript tests (without --headless: GPU tests need a RenderingDevice):
##   godot --path . -s res://tests/framework/runner.gd -- [--dir=res://tests] [--filter=substring]
## Runs every test_*.gd under --dir (recursively; skips folders holding a .gdignore file and this
## framework folder): each method named test_* in sorted order, awaited, between the hooks of
## test_case.gd. --filter keeps the tests whose "file::test" name contains the substring.
## Prints "PASS file::test" / "FAIL file::test: messages", then exactly "N passed, N failed", and
## exits 1 if anything failed. tools/godot_tests.sh also checks the output for errors and leaks.

const FRAMEWORK_DIR := "res://tests/framework"
const TEST_CASE_PATH := "res://tests/framework/test_case.gd"


## Collects the script errors (runtime and parse) that Godot raises, so the runner can fail the
## test during which one happened: Godot only prints them and goes on.
class ScriptErrorLog:
	extends Logger

	var _mutex := Mutex.new()  # loggers may be called from any thread
	var _errors: PackedStringArray = []

	func _log_error(
		function: String,
		file: String,
		line: int,
		code: String,
		rationale: String,
		_editor_notify: bool,
		error_type: int,
		_script_backtraces: Array[ScriptBacktrace]
	) -> void:
		if error_type != ERROR_TYPE_SCRIPT:
			return
		var message := rationale if rationale != "" else code
		_mutex.lock()
		_errors.append(
			"SCRIPT ERROR: %s (%s:%d in %s)" % [message, file.get_file(), line, function]
		)
		_mutex.unlock()

	## Returns the errors logged since the last call, and forgets them.
	func take() -> PackedStringArray:
		_mutex.lock()
		var errors := _errors
		_errors = []
		_mutex.unlock()
		return errors


var _passed := 0
var _failed := 0
var _error_log := ScriptErrorLog.new()


func _initialize() -> void:
	_run_all()


func _run_all() -> void:
	var options := _parse_options()
	var dir: String = options.get("dir", "res://tests")
	var filter: String = options.get("filter", "")
	OS.add_logger(_error_log)
	await process_frame  # the tree is running from here on
	if not DirAccess.dir_exists_absolute(dir):
		_report(dir, ["no such directory"])
	else:
		var files: PackedStringArray = []
		_find_tests(dir.trim_suffix("/") if dir != "res://" else dir, files)
		files.sort()
		if files.is_empty():
			_report(dir, ["no test_*.gd file found"])
		for path in files:
			await _run_file(path, filter)
	OS.remove_logger(_error_log)
	# Let queue_free()d objects go before the exit, where Godot checks for leaks.
	for i in 3:
		await process_frame
	print("%d passed, %d failed" % [_passed, _failed])
	quit(0 if _failed == 0 else 1)


func _parse_options() -> Dictionary:
	var options := {}
	for arg in OS.get_cmdline_user_args():
		if arg.begins_with("--") and arg.contains("="):
			options[arg.substr(2, arg.find("=") - 2)] = arg.substr(arg.find("=") + 1)
		else:
			push_warning("runner.gd: ignoring argument " + arg)
	return options


func _find_tests(dir: String, out: PackedStringArray) -> void:
	var access := DirAccess.open(dir)
	if access == null:
		return
	for sub in access.get_directories():
		var path := dir.path_join(sub)
		if path != FRAMEWORK_DIR and not FileAccess.file_exists(path.path_join(".gdignore")):
			_find_tests(path, out)
	for file in access.get_files():
		if file.begins_with("test_") and file.ends_with(".gd"):
			out.append(dir.path_join(file))


func _run_file(path: String, filter: String) -> void:
	var file_name := path.trim_prefix("res://")
	_error_log.take()
	var script := load(path) as GDScript
	var load_errors := _error_log.take()
	if script == null or not script.can_instantiate():
		if filter == "" or file_name.contains(filter):
			_report(file_name, PackedStringArray(["failed to load the script"]) + load_errors)
		return
	if not _extends_test_case(script):
		_report(file_name, ["does not extend " + TEST_CASE_PATH])
		return
	var tests: PackedStringArray = []
	for method in script.get_script_method_list():
		var full_name: String = file_name + "::" + method.name
		if method.name.begins_with("test_") and (filter == "" or full_name.contains(filter)):
			if not tests.has(method.name):
				tests.append(method.name)
	if tests.is_empty():
		return
	tests.sort()

	var instance: Node = script.new()
	instance.name = file_name.get_file().get_basename()
	root.add_child(instance)
	await _run_hook(instance, file_name, "before_all")
	for test in tests:
		instance._reset_test_state()
		await instance.before_each()
		await instance.call(test)
		await instance.after_each()
		var failures: PackedStringArray = instance._get_failures() + _error_log.take()
		if failures.is_empty() and instance._get_assert_count() == 0:
			failures.append("risky: no asserts")
		_report(file_name + "::" + test, failures)
	await _run_hook(instance, file_name, "after_all")
	instance.free()
	await process_frame


## before_all/after_all: a script error or failed assert there is reported as its own failure.
func _run_hook(instance: Node, file_name: String, hook: String) -> void:
	instance._reset_test_state()
	await instance.call(hook)
	var failures: PackedStringArray = instance._get_failures() + _error_log.take()
	if not failures.is_empty():
		_report(file_name + "::" + hook, failures)


func _extends_test_case(script: Script) -> bool:
	while script != null:
		if script.resource_path == TEST_CASE_PATH:
			return true
		script = script.get_base_script()
	return false


func _report(test_name: String, failures: PackedStringArray) -> void:
	if failures.is_empty():
		_passed += 1
		print("PASS " + test_name)
	else:
		_failed += 1
		print("FAIL %s: %s" % [test_name, "; ".join(failures)])
