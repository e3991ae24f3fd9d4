# Water that comes and goes against water that stays (docs/usage.md, "Emitters and drains"): the
# fixed 16k realtime dam break of bench/validate_2d.gd's frame series, then the same dam break in a
# budget of its own 16k with a hose pouring in (as fast as the drain frees room: the budget is
# full) and a drain taking water out, in one run, as frames per second and fluid seconds per wall
# second, with the particles emitted and drained since the start (the warm-up and the measured
# window) and the live count at the end. Writes <out>/emitters_2d.json.
#   tools/run_in_env.sh godot --path . -s res://bench/emitters_2d.gd -- --out=res://docs
extends "res://bench/validate_2d.gd"


## Adds a hose high in the right half of `sim`'s tank, aimed down and left, and a drain in its
## bottom left corner, under the column; returns them.
func _hose_and_drain(sim: FluidSimulation2D) -> Array:
	var size: Vector2 = sim.bounds.size
	var hose := FluidEmitter2D.new()
	hose.position = Vector2(size.x * 0.8, size.y * 0.1)
	hose.rotation = PI * 0.75
	hose.width = 128.0
	hose.speed = 400.0
	hose.rate = 1200.0
	sim.add_child(hose)
	var drain := FluidDrain2D.new()
	var circle := CircleShape2D.new()
	circle.radius = 56.0
	drain.shape = circle
	drain.position = Vector2(0.0, size.y)
	sim.add_child(drain)
	return [hose, drain]


func _run() -> void:
	_uncap_frame_rate()
	var rows := []
	_cases = 2
	for flowing in [false, true]:
		var t0 := Time.get_ticks_msec()
		var n := 256 if _smoke else FRAME_N
		var sim := _frame_sim(n, "realtime")
		var nodes := []
		if flowing:
			sim.max_particles = n
			nodes = _hose_and_drain(sim)
		var run := await Frame.window(self, sim, true, _smoke)
		var row := {
			"case": "hose and drain" if flowing else "fixed dam break",
			"particles_at_end": sim.get_particle_count(),
			"budget": sim.get_particle_counts().get("budget", 0),
		}
		if flowing:
			row["emitted"] = nodes[0].get_emitted_count()
			row["drained"] = nodes[1].get_drained_count()
			row["rejected"] = sim.get_rejected_count()
		row.merge(run)
		rows.append(row)
		sim.free()
		await process_frame
		_progress(
			(
				"%s: %.1f fps, %.3f fluid s per wall s, %d particles"
				% [row.case, row.fps, row.fluid_per_wall, row.particles_at_end]
			),
			t0
		)
	var result := _result()
	result["runs"] = rows
	result["fps_ratio"] = rows[1].fps / rows[0].fps if rows[0].fps > 0.0 else -1.0
	result["fluid_per_wall_ratio"] = (
		rows[1].fluid_per_wall / rows[0].fluid_per_wall if rows[0].fluid_per_wall > 0.0 else -1.0
	)
	_finish("emitters_2d.json", result)
