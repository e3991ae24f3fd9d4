@tool
extends Node
## Opened in the editor by tools/editor_test.sh: drags the fluid nodes' editor handles as a user
## does (mouse events pushed into the editor's 2D and 3D viewports over the selected node), then
## checks that the box moved where the pointer went, that the drag made one undo action, and that
## undoing it gives the old value back. Prints one "handles: PASS|FAIL name: detail" line a check
## and "handles: DONE" at the end.

const FRAMES_BETWEEN_EVENTS := 3


func _ready() -> void:
	if not Engine.is_editor_hint() or get_tree().edited_scene_root != self:
		return
	# The editor finishes opening the scene before the checks begin.
	await _frames(30)
	await _check_2d()
	await _check_3d()
	await _check_3d_rate_label()
	# The editor quits with nothing selected, as it opened.
	EditorInterface.get_selection().clear()
	await _frames(5)
	print("handles: DONE")


func _frames(n: int) -> void:
	for i in n:
		await get_tree().process_frame


func _report(name: String, ok: bool, detail: String) -> void:
	print("handles: %s %s: %s" % ["PASS" if ok else "FAIL", name, detail])


func _select(node: Node, screen: String) -> void:
	EditorInterface.set_main_screen_editor(screen)
	var selection := EditorInterface.get_selection()
	selection.clear()
	selection.add_node(node)
	await _frames(10)


## `at` (in the viewport `vp`'s pixels) in the editor window's coordinates.
func _in_window(vp: SubViewport, at: Vector2) -> Vector2:
	var container := vp.get_parent() as Control
	return container.get_global_transform_with_canvas() * at


func _mouse(at: Vector2, pressed: Variant) -> void:
	var event: InputEventMouse
	if pressed == null:
		event = InputEventMouseMotion.new()
	else:
		event = InputEventMouseButton.new()
		event.button_index = MOUSE_BUTTON_LEFT
		event.pressed = pressed
	event.button_mask = MOUSE_BUTTON_MASK_LEFT if pressed != false else 0
	event.position = at
	event.global_position = at
	get_tree().root.push_input(event)
	await _frames(FRAMES_BETWEEN_EVENTS)


## Drags from `from` to `to` (window coordinates) with the left button.
func _drag(from: Vector2, to: Vector2) -> void:
	await _mouse(from, null)
	await _mouse(from, true)
	await _mouse(from.lerp(to, 0.5), null)
	await _mouse(to, null)
	await _mouse(to, false)


func _history(node: Object) -> UndoRedo:
	var manager := EditorInterface.get_editor_undo_redo()
	return manager.get_history_undo_redo(manager.get_object_history_id(node))


## Checks one drag: `read` gives the value dragged, `expect` whether the dragged value is right.
func _check_drag(
	name: String, node: Node, from: Vector2, to: Vector2, read: Callable, expect: Callable
) -> void:
	var before: Variant = read.call()
	var history := _history(node)
	# The version counts committed actions net of undone ones (a count of the actions would not
	# see a new one replace an undone one).
	var version := history.get_version()
	await _drag(from, to)
	var after: Variant = read.call()
	_report(name + "_moves", expect.call(before, after), "%s -> %s" % [before, after])
	var added := history.get_version() - version
	_report(name + "_one_action", added == 1, "%d undo actions added by the drag" % added)
	if added > 0:
		history.undo()
	var undone: Variant = read.call()
	# Only a drag that changed the value tells whether undo gives it back.
	var detail := "after undo %s (before the drag %s, after it %s)" % [undone, before, after]
	_report(name + "_undo", undone == before and after != before, detail)


func _check_2d() -> void:
	var fluid := $Fluid2D as FluidSimulation2D
	await _select(fluid, "2D")
	var vp := EditorInterface.get_editor_viewport_2d()
	# The editor shows the canvas through the viewport's global canvas transform (its pan and
	# zoom); the handles are drawn and grabbed where the node draws its bounds.
	var xform := vp.global_canvas_transform * fluid.get_global_transform_with_canvas()
	var shift := Vector2(40, 30)
	# The bounds' right edge, by 40 screen px (the local distance depends on the editor's zoom).
	var b := fluid.bounds
	var edge := xform * Vector2(b.end.x, b.get_center().y)
	var grow := (xform.affine_inverse() * (edge + shift) - xform.affine_inverse() * edge).x
	await _check_drag(
		"2d_bounds_right",
		fluid,
		_in_window(vp, edge),
		_in_window(vp, edge + shift),
		func(): return fluid.bounds,
		func(old, new):
			return (
				absf(new.end.x - old.end.x - grow) < 0.5
				and new.position == old.position
				and new.size.y == old.size.y
			)
	)
	# The spawn region's bottom-left corner: both of its faces follow the pointer.
	var r: Rect2 = fluid.spawner.regions[0]
	var corner := xform * Vector2(r.position.x, r.end.y)
	var moved := xform.affine_inverse() * (corner + shift) - xform.affine_inverse() * corner
	await _check_drag(
		"2d_region_corner",
		fluid,
		_in_window(vp, corner),
		_in_window(vp, corner + shift),
		func(): return fluid.spawner.regions[0],
		func(old, new):
			return (
				absf(new.position.x - old.position.x - moved.x) < 0.5
				and absf(new.end.y - old.end.y - moved.y) < 0.5
				and new.position.y == old.position.y
				and new.end.x == old.end.x
			)
	)

	# The right button during a drag puts the box back and leaves no action.
	var before := fluid.bounds
	var history := _history(fluid)
	var version := history.get_version()
	await _mouse(_in_window(vp, edge), null)
	await _mouse(_in_window(vp, edge), true)
	await _mouse(_in_window(vp, edge + shift), null)
	var dragged := fluid.bounds
	var right := InputEventMouseButton.new()
	right.button_index = MOUSE_BUTTON_RIGHT
	right.pressed = true
	right.position = _in_window(vp, edge + shift)
	right.global_position = right.position
	get_tree().root.push_input(right)
	await _frames(FRAMES_BETWEEN_EVENTS)
	await _mouse(_in_window(vp, edge + shift), false)
	# Only a drag that moved the box tells whether the cancel put it back.
	var kept := fluid.bounds == before and dragged != before and history.get_version() == version
	var actions := history.get_version() - version
	var said := "bounds %s (before %s, while dragged %s)" % [fluid.bounds, before, dragged]
	_report("2d_cancel", kept, "%s, %d actions" % [said, actions])


func _check_3d() -> void:
	var fluid := $Fluid3D as FluidSimulation3D
	await _select(fluid, "3D")
	var vp := EditorInterface.get_editor_viewport_3d(0)
	var camera := vp.get_camera_3d()
	# The +x face of the bounds, dragged along the screen's image of the x axis: the face follows.
	var b := fluid.bounds
	var face := fluid.global_transform * Vector3(b.end.x, b.get_center().y, b.get_center().z)
	var from := camera.unproject_position(face)
	var along := (
		(camera.unproject_position(face + fluid.global_transform.basis.x * 0.1) - from).normalized()
	)
	await _check_drag(
		"3d_bounds_x",
		fluid,
		_in_window(vp, from),
		_in_window(vp, from + along * 40.0),
		func(): return fluid.bounds,
		func(old, new):
			return (
				new.end.x > old.end.x + 0.01
				and new.position == old.position
				and new.size.y == old.size.y
			)
	)
	# The spawn region's top face (+y) dragged down the screen: the region gets lower.
	var r: AABB = fluid.spawner.regions[0]
	var top := fluid.global_transform * Vector3(r.get_center().x, r.end.y, r.get_center().z)
	var at := camera.unproject_position(top)
	var down := (
		(camera.unproject_position(top - fluid.global_transform.basis.y * 0.1) - at).normalized()
	)
	await _check_drag(
		"3d_region_top",
		fluid,
		_in_window(vp, at),
		_in_window(vp, at + down * 30.0),
		func(): return fluid.spawner.regions[0],
		func(old, new): return new.end.y < old.end.y - 0.01 and new.position == old.position
	)


## The pixels of the editor's 3D view in `box` that differ between two of its images.
func _changed(a: Image, b: Image, box: Rect2i) -> int:
	var changed := 0
	for y in range(box.position.y, box.end.y):
		for x in range(box.position.x, box.end.x):
			if not a.get_pixel(x, y).is_equal_approx(b.get_pixel(x, y)):
				changed += 1
	return changed


## The tap's rate label beside its arrow's tip: the pixels there stay as they are from one frame
## to the next, change when the rate does (the arrow does not), and again when the tap is off.
func _check_3d_rate_label() -> void:
	var tap := $Fluid3D/Tap as Node3D
	await _select(tap, "3D")
	var vp := EditorInterface.get_editor_viewport_3d(0)
	var camera := vp.get_camera_3d()
	var tip := tap.global_transform * Vector3(0.0, 0.0, -0.25 * tap.get("speed"))
	var at := Vector2i(camera.unproject_position(tip))
	var box := Rect2i(at - Vector2i(80, 40), Vector2i(160, 80)).intersection(
		Rect2i(Vector2i.ZERO, vp.size)
	)
	var rate: Variant = tap.get("rate")
	var shots: Array[Image] = []
	for change in [{}, {}, {"rate": 88888.0}, {"enabled": false}]:
		for key in change:
			tap.set(key, change[key])
		tap.update_gizmos()
		await _frames(5)
		shots.append(vp.get_texture().get_image())
	tap.set("rate", rate)
	tap.set("enabled", true)
	tap.update_gizmos()
	var still := _changed(shots[0], shots[1], box)
	var by_rate := _changed(shots[1], shots[2], box)
	var by_off := _changed(shots[2], shots[3], box)
	var detail := (
		"%d, %d and %d of %d pixels changed (none, rate, enabled)"
		% [still, by_rate, by_off, box.get_area()]
	)
	_report("3d_rate_label_follows_rate", still == 0 and by_rate > 20, detail)
	_report("3d_rate_label_says_off", still == 0 and by_off > 20, detail)
