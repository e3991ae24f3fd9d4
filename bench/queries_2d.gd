# The cost of asking the water (docs/usage.md, "Asking the water"): the 16k realtime frame-series
# scene of bench/validate_2d.gd without queries, then with the field on and 1000 queries every
# frame (sample_fill, sample_velocity, is_submerged and get_surface_height at points spread over
# the tank), in one run, as frames per second, fluid seconds per wall second and the CPU time of
# a frame's queries. Writes <out>/queries_2d.json.
#   tools/run_in_env.sh godot --path . -s res://bench/queries_2d.gd -- --out=res://docs
extends "res://bench/validate_2d.gd"

const QUERIES := 1000


## Asks `sim` QUERIES questions each rendered frame and keeps the CPU time they took.
class Asker:
	extends Node
	var sim: FluidSimulation2D
	var usec: Array[float] = []

	func _process(_delta: float) -> void:
		var size: Vector2 = sim.bounds.size
		var t0 := Time.get_ticks_usec()
		for k in QUERIES / 4:
			var p: Vector2 = (
				sim.position
				+ sim.scale * size * Vector2(fmod(k * 0.618, 1.0), fmod(k * 0.382, 1.0))
			)
			sim.sample_fill(p)
			sim.sample_velocity(p)
			sim.is_submerged(p)
			sim.get_surface_height(p.x)
		usec.append(Time.get_ticks_usec() - t0)


func _run() -> void:
	_uncap_frame_rate()
	var n := 1024 if _smoke else FRAME_N
	var rows := []
	_cases = 2
	for asking in [false, true]:
		var t0 := Time.get_ticks_msec()
		var sim := _frame_sim(n, "realtime")
		var asker := Asker.new()
		asker.sim = sim
		if asking:
			root.add_child(asker)
		var run := await Frame.window(self, sim, true, _smoke)
		var row := {
			"queries_per_frame": QUERIES if asking else 0, "particles": sim.get_particle_count()
		}
		row.merge(run)
		row["query_ms_per_frame"] = BenchMath.median(asker.usec) / 1000.0 if asking else 0.0
		row["field_ready"] = sim.is_field_ready() if asking else false
		rows.append(row)
		asker.free()
		sim.free()
		await process_frame
		_progress(
			(
				"%d queries per frame: %.1f fps, %.3f fluid s per wall s, queries %.3f ms per frame"
				% [row.queries_per_frame, row.fps, row.fluid_per_wall, row.query_ms_per_frame]
			),
			t0
		)
	var result := _result()
	result["queries"] = rows
	result["frame_ratio"] = rows[0].fps / rows[1].fps if rows[1].fps > 0.0 else -1.0
	_finish("queries_2d.json", result)
