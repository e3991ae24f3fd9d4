# The cost of colliders (docs/usage.md, "Colliders and floating bodies"): the 16k realtime
# frame-series scene of bench/validate_2d.gd with 0, 16 and 256 static circles standing in the
# flow, in one run, as frames per second and fluid seconds per wall second. Writes
# <out>/colliders_2d.json.
#   tools/run_in_env.sh godot --path . -s res://bench/colliders_2d.gd -- --out=res://docs
extends "res://bench/validate_2d.gd"

const COUNTS: Array[int] = [0, 16, 256]
const RADIUS := 10.0  # px


func _run() -> void:
	_uncap_frame_rate()
	var n := 1024 if _smoke else FRAME_N
	var rows := []
	_cases = COUNTS.size()
	for count in COUNTS:
		var t0 := Time.get_ticks_msec()
		var sim := _frame_sim(n, "realtime")
		var bodies := _circles(sim, count)
		var run := await Frame.window(self, sim, true, _smoke)
		var row := {"colliders": count, "particles": sim.get_particle_count()}
		row.merge(run)
		rows.append(row)
		for body in bodies:
			body.free()
		sim.free()
		await process_frame
		_progress(
			(
				"%d colliders: %.1f fps, %.3f fluid s per wall s"
				% [count, row.fps, row.fluid_per_wall]
			),
			t0
		)
	var result := _result()
	result["colliders"] = rows
	_finish("colliders_2d.json", result)


# `count` static circles on a grid over the lower half of `sim`'s tank (in its frame, which the
# bodies share: they are its children).
func _circles(sim: FluidSimulation2D, count: int) -> Array[StaticBody2D]:
	var bodies: Array[StaticBody2D] = []
	var columns := maxi(1, ceili(sqrt(count * 2.0)))
	var rows := ceili(float(count) / columns)
	for k in count:
		var body := StaticBody2D.new()
		var shape := CollisionShape2D.new()
		var circle := CircleShape2D.new()
		circle.radius = RADIUS
		shape.shape = circle
		body.add_child(shape)
		var cell := Vector2((k % columns + 0.5) / columns, (k / columns + 0.5) / rows)
		body.position = sim.bounds.size * Vector2(cell.x, 0.5 + 0.45 * cell.y)
		sim.add_child(body)
		bodies.append(body)
	return bodies
