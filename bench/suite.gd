# The base of the benchmark suites (bench/validate_2d.gd, bench/validate_3d.gd and the scripts
# built on them): their arguments, progress lines and results file, and what both suites build and
# measure the same way (a spawn, a paused simulation, a frame series' row, the render-mode probe, a
# speed series). Works for FluidSimulation2D and FluidSimulation3D alike (the same API), so `sim`
# is any node with that API.
@abstract
extends SceneTree

const BenchMath := preload("res://bench/bench_math.gd")
const Frame := preload("res://bench/frame.gd")

## The arguments after `--`: `--name=value` overrides a default (a bare `--name` is "true"),
## unknown names are ignored. Every suite has these; _arg_defaults() adds the suite's own.
var _args := {"out": "res://docs", "smoke": "false", "only": ""}
## The smoke run: tiny N, few steps, the same code paths.
var _smoke := false
## The progress lines' count: cases done, and expected.
var _case := 0
var _cases := 0
## When the suite started (ticks, ms): its wall clock counts from here.
var _started := 0


func _initialize() -> void:
	_args.merge(_arg_defaults(), true)
	for arg in OS.get_cmdline_user_args():
		var parts: PackedStringArray = arg.trim_prefix("--").split("=", true, 1)
		if _args.has(parts[0]):
			_args[parts[0]] = parts[1] if parts.size() == 2 else "true"
	_smoke = _args["smoke"] == "true"
	_started = Time.get_ticks_msec()
	_run.call_deferred()


## The suite's own arguments and their defaults.
@abstract func _arg_defaults() -> Dictionary

## Measures, writes the results (_finish) and quits.
@abstract func _run() -> void


## The first keys of every results file: the machine (GPU, CPU, its threads, Godot's version), the
## date (UTC) and whether this is the smoke run.
func _result() -> Dictionary:
	var rd := RenderingServer.get_rendering_device()
	var device := {
		"gpu": rd.get_device_name() if rd else "none",
		"cpu": OS.get_processor_name(),
		"threads": OS.get_processor_count(),
		"godot": Engine.get_version_info().string,
	}
	return {
		"device": device,
		"date": Time.get_datetime_string_from_system(true) + "Z",
		"smoke": _smoke,
	}


## Writes `result`, with the suite's wall clock, as <out>/`file_name` and quits.
func _finish(file_name: String, result: Dictionary) -> void:
	result["wall_s"] = (Time.get_ticks_msec() - _started) / 1000.0
	var dir := ProjectSettings.globalize_path(_args["out"])
	DirAccess.make_dir_recursive_absolute(dir)
	var file := FileAccess.open(dir.path_join(file_name), FileAccess.WRITE)
	file.store_string(JSON.stringify(result, "  "))
	file.close()
	print("wrote ", dir.path_join(file_name), " in %.0f s" % result["wall_s"])
	quit(0)


## Prints "[case/cases] label ... seconds since started_ms".
func _progress(label: String, started_ms: int) -> void:
	_case += 1
	var seconds := (Time.get_ticks_msec() - started_ms) / 1000.0
	print("[%d/%d] %s ... %.1f s" % [_case, _cases, label, seconds])


# --- simulations ---------------------------------------------------------------------------


## `spawner` (a ParticleSpawner2D or 3D) over `region` (a Rect2 or an AABB): `n` particles at the
## spacing that fills it.
func _count_spawn(spawner: Resource, region: Variant, n: int) -> Resource:
	spawner.set("regions", Array([region], typeof(region), &"", null))
	spawner.set("spacing", 0.0)
	spawner.set("particle_count", n)
	return spawner


## `spawner` over `region` on a lattice of `spacing`, each particle moved by up to `jitter`; the
## same spawn every run (a fixed seed).
func _lattice_spawn(spawner: Resource, region: Variant, spacing: float, jitter: float) -> Resource:
	spawner.set("regions", Array([region], typeof(region), &"", null))
	spawner.set("spacing", spacing)
	spawner.set("jitter", jitter)
	spawner.set("random_seed", 1)
	return spawner


## Adds `sim` (a FluidSimulation2D or 3D) to the tree in `bounds` with `spawner` and `parameters`
## (on the f64 CPU backend where `cpu`), paused (the measurements step it) and not drawn.
func _add_paused(
	sim: Node, bounds: Variant, spawner: Resource, parameters: Resource, cpu := false
) -> void:
	sim.set("force_cpu", cpu)
	sim.set("bounds", bounds)
	sim.set("show_bounds", false)
	sim.set("visible", false)
	sim.set("spawner", spawner)
	sim.set("parameters", parameters)
	sim.set("paused", true)
	root.add_child(sim)


# --- frame rate ----------------------------------------------------------------------------


## Vsync off and no fps cap: the frame series measure the main loop uncapped. Returns what
## _restore_frame_rate() puts back.
func _uncap_frame_rate() -> Array:
	var saved := [DisplayServer.window_get_vsync_mode(), Engine.max_fps]
	DisplayServer.window_set_vsync_mode(DisplayServer.VSYNC_DISABLED)
	Engine.max_fps = 0
	return saved


func _restore_frame_rate(saved: Array) -> void:
	DisplayServer.window_set_vsync_mode(saved[0])
	Engine.max_fps = saved[1]


## A frame series' row of `sim` (running, in the tree; `n` particles asked for, of `preset`): the
## frame window running, then paused (drawing only), then the pass times. The row has the keys of
## every frame series, then `extra`, then the running window's (bench/frame.gd). Frees `sim` and
## tells the progress, its line starting with `label`.
func _frame_row(
	label: String, sim: Node, n: int, preset: String, extra: Dictionary, min_frames := 0
) -> Dictionary:
	var t0 := Time.get_ticks_msec()
	var run: Dictionary = await Frame.window(self, sim, true, _smoke, min_frames)
	sim.set("paused", true)
	var still: Dictionary = await Frame.window(self, sim, false, _smoke, min_frames)
	sim.set("paused", false)
	var passes: Dictionary = await Frame.pass_times(self, sim, _smoke)
	var parameters: Resource = sim.get("parameters")
	var row := {
		"n": n,
		"particles": sim.call("get_particle_count"),
		"preset": preset,
		"solver": parameters.get("solver"),
		"iterations": parameters.get("iterations"),
		"fps_paused": still["fps"],
		"sim_share": 1.0 - run["fps"] / still["fps"] if still["fps"] > 0.0 else -1.0,
		"backend": sim.call("get_backend"),
		"window": [root.get_visible_rect().size.x, root.get_visible_rect().size.y],
		"pass_ms": passes,
	}
	row.merge(extra)
	row.merge(run)
	sim.free()
	await process_frame
	_progress(
		(
			"%s N=%d %.1f fps, %.3f fluid s per wall s, %.1f fps drawing only"
			% [label, row.particles, row.fps, row.fluid_per_wall, row.fps_paused]
		),
		t0
	)
	return row


## --only=surface, drawing only: 90 frames into `sim`'s dam break (a frame series' sim), then
## paused, the FPS of PARTICLES, then of SURFACE at each of `scales` (at least `min_scale`), and
## what SURFACE adds to a frame (bench/frame.gd), with `result` into <out>/`file_name` instead of
## the suite's results. Frees `sim`.
func _surface_probe(
	result: Dictionary,
	file_name: String,
	sim: Node,
	scales: Array,
	min_scale: float,
	min_frames := 0
) -> void:
	_cases = 1 + scales.size()
	_uncap_frame_rate()
	sim.set("paused", true)
	sim.call("step", 90)
	result["surface"] = await Frame.render_mode_rows(
		self, sim, scales, min_scale, _smoke, min_frames, _progress
	)
	sim.free()
	_finish(file_name, result)


# --- speed ---------------------------------------------------------------------------------


## The speed series of `backend` ("gpu" or "cpu") and `search` ("hash" or "brute") over `sizes`,
## each row from `measure(n, cpu, brute)` (a coroutine: the row of _speed_row). A series stops
## past the largest count the backend takes, and when its next N would pass `limit_ms` per substep
## (brute force grows about 4x per doubling, the hash about 2x) or the clock passes `deadline_ms`,
## unless that N is at most `measure_to`. Progress lines start with `label`.
func _speed_series_rows(
	label: String,
	backend: String,
	search: String,
	sizes: Array[int],
	measure: Callable,
	limit_ms: float,
	measure_to := 0,
	deadline_ms := INF
) -> Array:
	var rows := []
	var last := 0.0
	var stop := false
	for n in sizes:
		var line := "%s %s %s N=%d" % [label, backend, search, n]
		var t0 := Time.get_ticks_msec()
		var growth := 4.0 if search == "brute" else 2.0
		var late := last * growth > limit_ms or Time.get_ticks_msec() > deadline_ms
		if stop or (n > measure_to and late):
			stop = true
			_progress(line + " skipped", t0)
			continue
		var row: Dictionary = await measure.call(n, backend == "cpu", search == "brute")
		if row["ms_per_step"] <= 0.0 or row["particles"] < n:
			# Past the largest count the backend takes (get_device_max_particles).
			stop = true
			_progress(line + " skipped (%d particles taken)" % row["particles"], t0)
			continue
		row["backend"] = backend
		row["search"] = search
		rows.append(row)
		last = row["ms_per_step"]
		_progress(line + " %.2f ms/substep" % last, t0)
	return rows


## Steps the paused `sim` (`n` particles asked for) once a frame and keeps its step times once
## they appear (GPU timestamps arrive a few frames after the work; the CPU
## backend reports its wall clock the same way): the keys of every speed row.
func _speed_row(sim: Node, n: int) -> Dictionary:
	var wanted := 2 if _smoke else 3
	var samples: Array[float] = []
	var wall0 := Time.get_ticks_usec()
	var frames := 0
	for frame in wanted + 6:
		sim.call("step", 1)
		frames += 1
		await process_frame
		var ms: float = sim.call("get_step_ms")
		if frame >= 2 and ms > 0.0:
			samples.append(ms)
			if samples.size() >= wanted:
				break
	var wall_ms := (Time.get_ticks_usec() - wall0) / 1000.0
	var ms_step := BenchMath.median(samples)
	var particles: int = sim.call("get_particle_count")
	return {
		"requested": n,
		"particles": particles,
		"backend_name": sim.call("get_backend"),
		"ms_per_step": ms_step,
		"particle_steps_per_s": particles * 1000.0 / ms_step if ms_step > 0 else -1.0,
		"samples": samples,
		"wall_ms_per_frame": wall_ms / frames,
	}
