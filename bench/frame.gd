# The frame window of the benchmark suites (bench/validate_2d.gd, bench/validate_3d.gd): what a
# user sees of a running simulation in the real main loop. Works for FluidSimulation2D and
# FluidSimulation3D alike (the same API), so `sim` is any node with that API.
extends RefCounted

const BenchMath := preload("res://bench/bench_math.gd")


## Warms up (shaders compile in the first frames), then counts rendered frames and fluid time over
## a window of wall time, and at least `min_frames` frames (where frames are slow). `running`: the
## simulation runs (else it is paused: drawing only, and only the FPS is returned). `smoke`:
## short windows (the smoke run).
static func window(
	tree: SceneTree, sim: Node, running: bool, smoke: bool, min_frames := 0
) -> Dictionary:
	var warm_s := 1.0 if running else 0.5
	var window_s := 3.0
	if smoke:
		warm_s = 0.3 if running else 0.1
		window_s = 0.5
	var warm0 := Time.get_ticks_usec()
	while Time.get_ticks_usec() - warm0 < warm_s * 1e6:
		await tree.process_frame
	var wall0 := Time.get_ticks_usec()
	var sim0: float = sim.call("get_simulated_time")
	var skipped0: int = sim.call("get_skipped_ticks")
	var frames := 0
	var samples: Array[float] = []
	var substeps := 0
	var dispatches := 0
	while Time.get_ticks_usec() - wall0 < window_s * 1e6 or frames < min_frames:
		await tree.process_frame
		frames += 1
		var ms: float = sim.call("get_step_ms")
		if ms > 0.0:
			samples.append(ms)
		var last: int = sim.call("get_last_substeps")
		if last > 0:
			substeps = last
			dispatches = sim.call("get_last_dispatches")
	var wall_s := (Time.get_ticks_usec() - wall0) / 1e6
	var fps := frames / wall_s
	if not running:
		return {"fps": fps}
	var sim1: float = sim.call("get_simulated_time")
	var skipped1: int = sim.call("get_skipped_ticks")
	return {
		"fps": fps,
		"fluid_per_wall": (sim1 - sim0) / wall_s,
		"step_ms": BenchMath.median(samples),
		"substeps": substeps,
		"dispatches_per_substep": float(dispatches) / maxi(1, substeps),
		"skipped_ticks": skipped1 - skipped0,
		"frames": frames,
		"wall_s": wall_s,
		"tick_hz": Engine.physics_ticks_per_second,
		"max_ticks_per_frame": sim.get("max_ticks_per_frame"),
		"frame_budget_ms": sim.get("frame_budget_ms"),
	}


## Drawing only, for a paused `sim`: the FPS of PARTICLES, then of SURFACE at each of `scales`
## (its `surface_resolution_scale`, at least `min_scale`), each with its ratio to PARTICLES and
## the milliseconds SURFACE adds to a frame, and on a node with get_surface_pass_times() (3D) its
## stages' GPU ms (surface_stage_times). `progress(label, started_ms)` is told each row.
static func render_mode_rows(
	tree: SceneTree,
	sim: Node,
	scales: Array,
	min_scale: float,
	smoke: bool,
	min_frames: int,
	progress: Callable
) -> Array:
	const PARTICLES := 0
	const SURFACE := 1
	var rows := []
	for scale: float in [0.0] + scales:
		var t0 := Time.get_ticks_msec()
		sim.set("render_mode", SURFACE if scale > 0.0 else PARTICLES)
		sim.set("surface_resolution_scale", maxf(scale, min_scale))
		var fps: float = (await window(tree, sim, false, smoke, min_frames))["fps"]
		var row := {"particles": sim.call("get_particle_count"), "scale": scale, "fps": fps}
		if scale > 0.0:
			row["ratio"] = fps / rows[0]["fps"]
			row["extra_ms"] = 1000.0 / fps - 1000.0 / rows[0]["fps"]
			if sim.has_method("get_surface_pass_times"):
				row["stage_ms"] = await surface_stage_times(tree, sim, smoke)
		rows.append(row)
		progress.call(
			"%s %.1f fps" % ["SURFACE %.2f" % scale if scale > 0.0 else "PARTICLES", fps], t0
		)
	return rows


## GPU ms of each stage of a SURFACE frame (`profile_passes`: a timestamp after each of its
## passes, so taken after the FPS window, which they would slow): the median over `frames` frames
## (fewer in the smoke run) of the splat (with the clearing of its buffers), the smoothing rounds
## together and the resolve; -1 where no times came back.
static func surface_stage_times(
	tree: SceneTree, sim: Node, smoke: bool, frames := 12
) -> Dictionary:
	sim.set("profile_passes", true)
	var samples := {}
	for stage in ["splat", "smooth", "resolve"]:
		samples[stage] = [] as Array[float]
	for frame in 6 if smoke else frames:
		await tree.process_frame
		var times: Dictionary = sim.call("get_surface_pass_times")
		if times.is_empty():
			continue
		for stage: String in samples:
			var ms := 0.0
			for pass_name: String in times:
				if pass_name.contains(stage):
					ms += times[pass_name]
			samples[stage].append(ms)
	sim.set("profile_passes", false)
	var medians := {}
	for stage: String in samples:
		medians[stage] = BenchMath.median(samples[stage])
	return medians


## GPU ms of each pass of a step (`profile_passes`: a timestamp after every pass, so taken after
## the frame windows, which it would slow): the median over `frames` running frames (fewer in
## the smoke run). The simulation must be running.
static func pass_times(tree: SceneTree, sim: Node, smoke: bool, frames := 20) -> Dictionary:
	sim.set("profile_passes", true)
	var samples := {}
	for frame in 8 if smoke else frames:
		await tree.process_frame
		var times: Dictionary = sim.call("get_pass_times")
		for pass_name: String in times:
			if not samples.has(pass_name):
				samples[pass_name] = []
			samples[pass_name].append(times[pass_name])
	sim.set("profile_passes", false)
	var medians := {}
	for pass_name: String in samples:
		var list: Array = samples[pass_name]
		list.sort()
		medians[pass_name] = list[list.size() / 2]
	return medians
