# The benchmark and validation suite behind `make bench` (benchmarks, not tests): frame rate and
# fluid time per wall second in a rendered scene, speed against N (hash vs brute force, GPU vs
# CPU), feature costs, a dam break against Martin & Moyce (1952),
# a hydrostatic tank, GPU vs f64 CPU divergence, and the cost/error trade table. Everything is
# measured in this one run and written as raw numbers to <out>/benchmarks.json; bench/report.py
# turns that into docs/benchmarks.md and the plots. Arguments after `--`:
#   --out=res://docs  --smoke (tiny N, few steps: same code paths, for CI)
#   --speed-budget=200 (s of wall clock for the N sweep)  --max-step-ms=2000
#   --measure-to=65536 (every series is measured at least up to this N, whatever its cost)
#   --only=convergence (only the convergence table, for probes; not a full benchmarks.json)
#   --only=surface (only the render-mode series, into <out>/surface_2d.json instead)
#   --across=10,20,40,80 (the convergence table's particles across the column; smoke: 10)
#   --conv-sets=forces,forces:cfl,pbd:2:120,pbd:6:120,accurate (its row sets: the force solver,
#     "forces:HZ" with 1/HZ s steps, "forces:cfl" with 1/1200 s scaled by spacing / 6.4 cm, the
#     position-based one, "pbd:ITERATIONS:HZ", or "accurate", the accurate preset with its step
#     scaled by spacing / 6.4 cm; any of them followed by ":NAME*=FACTOR" or ":NAME=VALUE" to
#     scale or set a FluidParameters2D property after the scaling, for probes)
#     --force-max-across=80 (the force solver's cap), --cfl-max-across=40
#     (that of "forces:cfl" and "accurate": at 80 across their steps take minutes on lavapipe)
extends "res://bench/suite.gd"

const PX_SPACING := 6.4
# SI water in centimetres: the node clamps smoothing_radius to >= 1 and target_density to <= 10,
# so lengths are given in cm (1 px = 1 cm, the px water preset is exactly this water) and
# reported in metres. Values at spacing S0, scaled by (s / S0)^2.
const CM := 100.0
const S0 := 6.4
const K0 := 1.5e9
const KN0 := 6e6
const MU0 := 500.0
const G := 981.0
const A := 100.0
const TANK := 8.0
const TANK_H := 2.5
const HYDRO_W := 200.0
const HYDRO_D := 100.0
const HYDRO_H := 150.0
# The frame series: a tank of FRAME_TANK px at N = FRAME_N, scaled by sqrt(N / FRAME_N).
const FRAME_N := 16384
const FRAME_TANK := Vector2(1800, 900)
# The render-mode series: SURFACE at these resolution scales (texels per px).
const SURFACE_SCALES := [1.0, 0.5, 0.25, 0.1]


func _arg_defaults() -> Dictionary:
	var speed := {"speed-budget": "200", "max-step-ms": "2000", "measure-to": "65536"}
	var convergence := {"across": "10,20,40,80", "force-max-across": "80", "cfl-max-across": "40"}
	convergence["conv-sets"] = "forces,forces:cfl,pbd:2:120,pbd:6:120,accurate"
	return speed.merged(convergence)


func _run() -> void:
	var result := _result()
	var sizes: Array[int] = []
	var n := 1024
	var top := 4096 if _smoke else 4194304
	while n <= top:
		sizes.append(n)
		n *= 2
	var trade := _trade_settings()
	var frame_sizes: Array[int] = [4096, 16384, 65536]
	if _smoke:
		frame_sizes = [1024]
	var conv := _convergence_settings()
	_cases = frame_sizes.size() * 2 + 1 + sizes.size() * 4 + 10 + trade.size() * 2 + 1
	_cases += conv.size() * 2
	if _args["only"] == "surface":
		var sim := _frame_sim(256 if _smoke else FRAME_N, "realtime")
		await _surface_probe(result, "surface_2d.json", sim, SURFACE_SCALES, 0.05)
		return
	if _args["only"] == "convergence":
		_cases = conv.size() * 2
		result["convergence"] = await _convergence(conv)
		result["experiment"] = BenchMath.martin_moyce()
		_finish("benchmarks.json", result)
		return
	# First: what a user sees, before anything else has warmed the device up.
	result["frame"] = await _frame_series(frame_sizes)
	result["speed"] = await _speed(sizes)
	result["features"] = await _features()
	result["trade"] = []
	for setting in trade:
		var dam := await _dam_break(setting)
		var hydro := await _hydrostatic(setting)
		result["trade"].append({"setting": setting, "dam_break": dam, "hydrostatic": hydro})
	result["convergence"] = await _convergence(conv)
	result["divergence"] = await _divergence()
	result["experiment"] = BenchMath.martin_moyce()
	_finish("benchmarks.json", result)


# --- frame rate ----------------------------------------------------------------------------


# A rendered dam break in the real main loop (vsync off, no fps cap, the project's physics tick
# rate), for each N and preset: frames per second and fluid seconds per wall second, then the
# same scene paused (drawing only). Then the demo scene itself.
func _frame_series(sizes: Array[int]) -> Array:
	var saved := _uncap_frame_rate()
	var rows := []
	for n in sizes:
		for preset in ["water", "realtime"]:
			var sim := _frame_sim(n, preset)
			var extra := {"tank": [sim.bounds.size.x, sim.bounds.size.y], "draw_scale": sim.scale.x}
			rows.append(await _frame_row("frame " + preset, sim, n, preset, extra))
	var t0 := Time.get_ticks_msec()
	var demo: Node = load("res://demo/dam_break_2d.tscn").instantiate()
	root.add_child(demo)
	var demo_sim: FluidSimulation2D = demo.get_node("Fluid")
	var row := {"n": 0, "preset": "demo"}
	row.merge(await Frame.window(self, demo_sim, true, _smoke))
	row["n"] = demo_sim.get_particle_count()
	row["particles"] = demo_sim.get_particle_count()
	row["solver"] = demo_sim.parameters.solver
	row["iterations"] = demo_sim.parameters.iterations
	row["backend"] = demo_sim.get_backend()
	rows.append(row)
	demo.free()
	await process_frame
	_progress(
		(
			"frame demo N=%d %.1f fps, %.3f fluid s per wall s"
			% [row.particles, row.fps, row.fluid_per_wall]
		),
		t0
	)
	_restore_frame_rate(saved)
	return rows


# A block of N particles (area N * 6.4^2 px^2, 0.8 of the tank high) at the left and bottom of
# the tank, visible and scaled to fit the window, running (not paused).
func _frame_sim(n: int, preset: String) -> FluidSimulation2D:
	var tank := FRAME_TANK * sqrt(float(n) / FRAME_N)
	var height := tank.y * 0.8
	var width := n * PX_SPACING * PX_SPACING / height
	var sim := FluidSimulation2D.new()
	sim.bounds = Rect2(Vector2.ZERO, tank)
	sim.show_bounds = true
	var region := Rect2(0, tank.y - height, width, height)
	sim.spawner = _count_spawn(ParticleSpawner2D.new(), region, n)
	sim.parameters = FluidParameters2D.preset(preset)
	var view := root.get_visible_rect().size
	var fit := minf(view.x / tank.x, view.y / tank.y) * 0.95
	sim.scale = Vector2(fit, fit)
	sim.position = (view - tank * fit) * 0.5
	root.add_child(sim)
	return sim


# --- speed ---------------------------------------------------------------------------------


# Each series up to N = --measure-to (not in the smoke run), and past it until its next N would
# pass --max-step-ms per substep or the sweep has run --speed-budget seconds.
func _speed(sizes: Array[int]) -> Array:
	var rows := []
	var limit := float(_args["max-step-ms"])
	var measure_to := 0 if _smoke else int(_args["measure-to"])
	var deadline := Time.get_ticks_msec() + float(_args["speed-budget"]) * 1000.0
	var measure := _measure_speed.bind({})
	for backend in ["gpu", "cpu"]:
		for search in ["hash", "brute"]:
			rows.append_array(
				await _speed_series_rows(
					"speed", backend, search, sizes, measure, limit, measure_to, deadline
				)
			)
	return rows


func _block_sim(n: int, cpu: bool, brute: bool, overrides: Dictionary) -> FluidSimulation2D:
	var side := sqrt(float(n)) * PX_SPACING
	var region := Rect2(PX_SPACING * 0.5, side * 0.2 - PX_SPACING * 0.5, side, side)
	var params := FluidParameters2D.preset("water")
	params.substeps = 1
	for key in overrides:
		params.set(key, overrides[key])
	var sim := FluidSimulation2D.new()
	sim.neighbour_search = 1 if brute else 0
	var spawner := _count_spawn(ParticleSpawner2D.new(), region, n)
	_add_paused(sim, Rect2(0, 0, side * 1.6, side * 1.2), spawner, params, cpu)
	return sim


# A speed row (_speed_row) of the water preset block with `overrides`, and its ms per frame.
func _measure_speed(n: int, cpu: bool, brute: bool, overrides: Dictionary) -> Dictionary:
	var sim := _block_sim(n, cpu, brute, overrides)
	var row := await _speed_row(sim, n)
	var substeps: int = sim.parameters.substeps
	row["ms_per_frame"] = row["ms_per_step"] * substeps
	row["substeps"] = substeps
	sim.free()
	await process_frame
	return row


func _features() -> Array:
	var n := 2048 if _smoke else 16384
	var cases := [
		["water preset", {}],
		["viscosity off", {"viscosity_strength": 0.0}],
		["near pressure off", {"near_pressure_multiplier": 0.0}],
		["viscosity and near off", {"viscosity_strength": 0.0, "near_pressure_multiplier": 0.0}],
		["substeps 2", {"substeps": 2}],
		["substeps 4", {"substeps": 4}],
	]
	var rows := []
	for backend in ["gpu", "cpu"]:
		# The CPU ratios are cheap context; the GPU ones are the point.
		var list := cases if backend == "gpu" else cases.slice(0, 4)
		for c in list:
			var t0 := Time.get_ticks_msec()
			var row := await _measure_speed(n, backend == "cpu", false, c[1])
			row["backend"] = backend
			row["case"] = c[0]
			rows.append(row)
			_progress(
				"feature %s %s N=%d %.2f ms/substep" % [backend, c[0], n, row.ms_per_step], t0
			)
	return rows


# --- accuracy ------------------------------------------------------------------------------


func _trade_settings() -> Array:
	var base := {"label": "baseline", "spacing": S0, "dt": 1.0 / 1200.0, "k_scale": 1.0}
	var list := [base]
	# The realtime preset's position-based solver: 1/120 s steps, 2 per 1/60 s frame.
	var pbf := _with(base, {"label": "realtime it 3", "solver": 1, "dt": 1.0 / 120.0})
	pbf["iterations"] = 3
	if _smoke:
		base["spacing"] = 12.8
		pbf["spacing"] = 12.8
		list.append(_with(base, {"label": "dt 1/600", "dt": 1.0 / 600.0}))
		list.append(pbf)
		return list
	list.append(pbf)
	var accurate := FluidParameters2D.preset("accurate")
	var accurate_row := {"label": "accurate", "preset": "accurate", "dt": accurate.time_step}
	accurate_row.merge({"solver": accurate.solver, "iterations": accurate.iterations})
	list.append(_with(base, accurate_row))
	list.append(_with(pbf, {"label": "realtime it 2", "iterations": 2}))
	list.append(_with(pbf, {"label": "realtime it 6", "iterations": 6}))
	# The iterations stop once the mean compression is within 1% (100 is only the cap).
	var error_row := {"label": "realtime max_density_error 1%", "iterations": 100}
	list.append(_with(pbf, error_row.merged({"overrides": ["max_density_error=0.01"]})))
	list.append(_with(pbf, {"label": "realtime spacing 0.032 m", "spacing": 3.2}))
	list.append(_with(base, {"label": "dt 1/2400", "dt": 1.0 / 2400.0}))
	list.append(_with(base, {"label": "dt 1/600", "dt": 1.0 / 600.0}))
	list.append(_with(base, {"label": "spacing 0.045 m", "spacing": 4.5}))
	list.append(_with(base, {"label": "spacing 0.032 m", "spacing": 3.2}))
	list.append(_with(base, {"label": "k 0.25x", "k_scale": 0.25}))
	list.append(_with(base, {"label": "k 4x", "k_scale": 4.0}))
	return list


# The convergence table: the dam break and the hydrostatic tank at `--across` particles across
# the 1 m column (spacing = 100 cm / n), for each row set of `--conv-sets`: "forces" (the water
# preset's force solver, 1/1200 s steps), "pbd:IT:HZ" (the realtime preset's position-based
# solver, IT iterations, 1/HZ s steps) or "accurate" (the accurate preset, its step scaled with
# the spacing), each with optional ":NAME*=FACTOR" / ":NAME=VALUE" overrides. The smoke run takes
# only the coarsest resolution. The force solver stops at `--force-max-across`.
func _convergence_settings() -> Array:
	var across: Array[int] = []
	for part in _args["across"].split(",", false):
		across.append(int(part))
	across.sort()
	if _smoke:
		across = [across[0]]
	var list := []
	for set_name: String in _args["conv-sets"].split(",", false):
		var parts: Array[String] = []
		var overrides := []
		for part in set_name.split(":"):
			if "=" in part:
				overrides.append(part)
			else:
				parts.append(part)
		for n in across:
			if n > _cap(set_name):
				continue
			var setting := {"spacing": A / n, "k_scale": 1.0, "across": n, "set": set_name}
			setting["overrides"] = overrides
			if parts[0] == "forces":
				# "forces": 1/1200 s steps at every spacing; "forces:cfl": 1/1200 s at 6.4 cm,
				# scaled with the spacing (the same Courant number); "forces:HZ": 1/HZ s.
				var hz := 1200.0
				if parts.size() > 1:
					hz = 1200.0 * S0 / setting["spacing"] if parts[1] == "cfl" else float(parts[1])
				setting["dt"] = 1.0 / hz
				setting["label"] = "water (forces) dt 1/%.0f %d across" % [hz, n]
			elif parts[0] == "accurate":
				var preset := FluidParameters2D.preset("accurate")
				setting["preset"] = "accurate"
				setting["solver"] = preset.solver
				setting["iterations"] = preset.iterations
				setting["dt"] = preset.time_step * setting["spacing"] / S0
				setting["label"] = "accurate dt 1/%.0f %d across" % [1.0 / setting["dt"], n]
			else:
				setting["solver"] = 1
				setting["iterations"] = int(parts[1]) if parts.size() > 1 else 2
				var hz := int(parts[2]) if parts.size() > 2 else 120
				setting["dt"] = 1.0 / hz
				setting["label"] = (
					"position-based it %d dt 1/%d %d across" % [setting["iterations"], hz, n]
				)
			if not overrides.is_empty():
				setting["label"] += " " + " ".join(overrides)
			list.append(setting)
	return list


# The most particles across a row set is measured at (the force solver's sets are capped).
func _cap(set_name: String) -> int:
	if set_name.begins_with("forces:cfl") or set_name.begins_with("accurate"):
		return int(_args["cfl-max-across"])
	if set_name.begins_with("forces"):
		return int(_args["force-max-across"])
	return 1 << 30


# Per row: the front's RMS of Z, that over the mean Z of the experiment points compared, the
# hydrostatic compressibility at the same setting, and the cost per simulated second (GPU
# timestamps of the dam break, and its wall clock with the per-frame readbacks).
func _convergence(settings: Array) -> Dictionary:
	var rows := []
	for setting in settings:
		var dam := await _dam_break(setting)
		var hydro := await _hydrostatic(setting)
		var mean_z := 0.0
		for point in dam["points"]:
			mean_z += point[1]
		mean_z /= maxi(1, dam["points"].size())
		(
			rows
			. append(
				{
					"setting": setting,
					"set": setting["set"],
					"across": setting["across"],
					"particles": dam["particles"],
					"spacing_m": setting["spacing"] / CM,
					"a_m": dam["a_m"],
					"time_step": dam["time_step"],
					"iterations": setting.get("iterations", 0),
					"solver": setting.get("solver", 0),
					"rms_z": dam["rms_z"],
					"points": dam["points"],
					"compared": dam["compared"],
					"mean_z": mean_z,
					"rms_rel": dam["rms_z"] / mean_z if mean_z > 0.0 else -1.0,
					"compressibility": hydro["compressibility"],
					"density_offset": hydro["density_offset"],
					"hydro_particles": hydro["particles"],
					"ms_per_step": dam["ms_per_step"],
					"ms_per_sim_s": dam["ms_per_sim_s"],
					"wall_s_per_sim_s": dam["wall_s"] / dam["simulated_s"],
					"rejected": dam["rejected"] + hydro["rejected"],
					"T": dam["T"],
					"Z": dam["Z"],
				}
			)
		)
	var caps := {}
	for set_name: String in _args["conv-sets"].split(",", false):
		caps[set_name] = _cap(set_name)
	return {
		"rows": rows,
		"caps": caps,
		"force_max_across": int(_args["force-max-across"]),
		"cfl_max_across": int(_args["cfl-max-across"]),
		"sets": _args["conv-sets"].split(",", false),
	}


func _with(base: Dictionary, changes: Dictionary) -> Dictionary:
	var d := base.duplicate()
	d.merge(changes, true)
	return d


# SI water at the setting's spacing: h = 2.5 s, rho0 = 1.065 / s^2, the sound speed and viscous
# relaxation of the s = 0.064 m values kept (k, kn, mu scale by s^2), one frame = 1/60 s.
# A setting with "solver": 1 or a "preset" starts from that preset (default realtime: the
# position-based solver, in px, which is cm here) and keeps its own h and rho0 (scaled with s),
# k, kn and mu (by s^2) and speed limit, with "iterations". Then the "overrides"
# ("NAME*=FACTOR" scales a property, "NAME=VALUE" sets it; true/false for a bool).
func _si_params(setting: Dictionary) -> FluidParameters2D:
	var s: float = setting["spacing"]
	var r2 := (s / S0) * (s / S0)
	var solver: int = setting.get("solver", 0)
	var preset: String = setting.get("preset", "realtime" if solver == 1 else "water")
	var p := FluidParameters2D.preset(preset)
	p.particle_mass = 1.0
	if preset != "water":
		p.smoothing_radius *= s / S0
		p.target_density /= r2
		p.pressure_multiplier *= r2 * setting["k_scale"]
		p.near_pressure_multiplier *= r2
		p.viscosity_strength *= r2
		p.iterations = setting["iterations"]
	else:
		p.smoothing_radius = 2.5 * s
		p.target_density = 1.065 / (s * s)
		p.pressure_multiplier = K0 * r2 * setting["k_scale"]
		p.near_pressure_multiplier = KN0 * r2
		p.viscosity_strength = MU0 * r2
		p.max_speed = 100.0 * CM
	p.solver = solver
	p.gravity = Vector2(0, G)
	p.acceleration_scale = 1.0
	p.adaptive_substeps = false
	p.time_step = setting["dt"]
	p.substeps = maxi(1, roundi(1.0 / 60.0 / setting["dt"]))
	p.particle_spacing = s
	for override: String in setting.get("overrides", []):
		var pair := override.split("=", true, 1)
		var value: Variant = pair[1] == "true" if pair[1] in ["true", "false"] else float(pair[1])
		if pair[0].ends_with("*"):
			var name := pair[0].trim_suffix("*")
			p.set(name, p.get(name) * value)
		else:
			p.set(pair[0], value)
	return p


func _si_sim(setting: Dictionary, bounds: Rect2, region: Rect2, cpu: bool) -> FluidSimulation2D:
	var s: float = setting["spacing"]
	var spawner := _lattice_spawn(ParticleSpawner2D.new(), region, s, s * 0.05)
	var sim := FluidSimulation2D.new()
	_add_paused(sim, bounds, spawner, _si_params(setting), cpu)
	return sim


# The column's width a is the spawned one, not the spawn region's A: the grid fits whole spacings
# (at 0.064 m, 15 columns, 0.96 m), so a = max x - min x + one spacing (the width the particles
# represent), measured from the spawned positions; Z = z / a and T = t sqrt(2 g / a) use it.
func _dam_break(setting: Dictionary) -> Dictionary:
	var t0 := Time.get_ticks_msec()
	var s: float = setting["spacing"]
	var floor_y := TANK_H * A
	var sim := _si_sim(
		setting, Rect2(0, 0, TANK * A, TANK_H * A), Rect2(0, floor_y - 2.0 * A, A, 2.0 * A), false
	)
	# Starts the simulation (spawns) without a step.
	sim.step(0)
	var spawned := sim.get_positions()
	var lo := Vector2(INF, INF)
	var hi := Vector2(-INF, -INF)
	for p in spawned:
		lo = lo.min(p)
		hi = hi.max(p)
	var a := hi.x - lo.x + s
	var frame_t: float = sim.parameters.substeps * sim.parameters.time_step
	var t_end := 0.25 if _smoke else 1.2
	var frames := ceili(t_end / frame_t)
	var scale := sqrt(2.0 * G / a)
	var curve_t: Array[float] = [0.0]
	# At T = 0 the front is the spawned column's edge.
	var curve_z: Array[float] = [BenchMath.front_2d(spawned, floor_y, s) / a]
	var ms_samples: Array[float] = []
	var wall0 := Time.get_ticks_usec()
	# The first frames (T < 0.5, before the experiment's first point) time the step from GPU
	# timestamps; reading positions back every frame after that hides the timestamps.
	var timed := mini(frames, ceili(0.5 / scale / frame_t))
	for frame in frames:
		sim.step(1)
		await process_frame
		if frame < timed:
			var ms: float = sim.get_step_ms()
			if frame >= 2 and ms > 0.0:
				ms_samples.append(ms)
			continue
		curve_t.append((frame + 1) * frame_t * scale)
		curve_z.append(BenchMath.front_2d(sim.get_positions(), floor_y, s) / a)
	var wall_s := (Time.get_ticks_usec() - wall0) / 1e6
	var finite := BenchMath.all_finite(sim.get_positions())
	var out := {
		"particles": sim.get_particle_count(),
		"backend": sim.get_backend(),
		"substeps": sim.parameters.substeps,
		"time_step": sim.parameters.time_step,
		"simulated_s": frames * frame_t,
		"ms_per_step": BenchMath.median(ms_samples),
		"ms_per_sim_s": BenchMath.median(ms_samples) * sim.parameters.substeps / frame_t,
		"wall_s": wall_s,
		"wall_ms_per_step": wall_s * 1000.0 / (frames * sim.parameters.substeps),
		"rejected": sim.get_rejected_count(),
		"finite": finite,
		"T": curve_t,
		"Z": curve_z,
		"front_definition":
		"max x of particles within 3 spacings of the floor, plus half a spacing",
		"a_m": a / CM,
		"column_height_m": (hi.y - lo.y + s) / CM,
		"spawn_region_m": [A / CM, 2.0 * A / CM],
		"a_definition": "spawned max x - min x + one spacing",
	}
	out.merge(BenchMath.compare_front(curve_t, curve_z, TANK * A / a))
	sim.free()
	await process_frame
	_progress(
		(
			"dam break %s (N=%d, a=%.3f m) RMS Z %.3f over %d points"
			% [setting["label"], out.particles, out.a_m, out.rms_z, out.compared]
		),
		t0
	)
	return out


# The settled tank. Interior: particles at least one smoothing radius from the walls, the floor
# and the free surface (the topmost particle). Three separate numbers for the density:
#   offset: the signed mean of (rho - rho0) / rho0 over the interior (a fixed shift, the same at
#     every depth: in the force solver the near pressure's background, see offset_from_near);
#   compressibility: (rho_bottom - rho_top) / rho0 from a straight-line fit of rho against depth
#     over the interior, evaluated at the free surface (depth 0) and the floor;
#   residual: the RMS of rho about that line, / rho0 (particle-level noise).
# The force solver's pressure gradient against the model's own hydrostatic balance. Per
# particle, F_i = -sum_j (Q_i + Q_j) / 2 grad W_ij (spiky^2 for P, spiky^3 for Pn, no m_j/rho_j)
# with Q = P + Pn = k (rho - rho0) + kn rho_near, and a_i = F_i / rho_i. Continuum limit with the
# number density n = rho / m: sum_j Q_j grad W_ij -> grad(n Q), sum_j grad W_ij -> grad n, so
# a = -(grad Q / 2 + Q grad rho / rho) / m. At rest a balances g:
#   dQ/d(depth) = 2 m g - 2 Q drho/d(depth) / rho,
# the first term the column's weight rho g converted to the model's pressure (rho g = n/2 dQ/dd
# in a uniform column), the second (small) from the Q_i grad n part. Both from the measured
# means; the measured slope is fitted over the interior. pressure_accel_over_g checks the
# particle-level balance the continuum step stands for: the mean downward pressure acceleration
# of the interior particles, from the model's own force sum over the read-back state, over g.
# The position-based solver has no equation of state (get_densities() gives near density 0): no
# pressure comparison there.
func _hydrostatic(setting: Dictionary) -> Dictionary:
	var t0 := Time.get_ticks_msec()
	var sim := _si_sim(
		setting, Rect2(0, 0, HYDRO_W, HYDRO_H), Rect2(0, HYDRO_H - HYDRO_D, HYDRO_W, HYDRO_D), false
	)
	var params := sim.parameters
	var frame_t := params.substeps * params.time_step
	var settle := 0.1 if _smoke else 3.0
	var frames := ceili(settle / frame_t)
	var done := 0
	while done < frames:
		var chunk := mini(30, frames - done)
		sim.step(chunk)
		done += chunk
		await process_frame
	var positions := sim.get_positions()
	var densities := sim.get_densities()
	var velocities := sim.get_velocities()
	var h := params.smoothing_radius
	var rho0 := params.target_density
	var k := params.pressure_multiplier
	var kn := params.near_pressure_multiplier
	var forces := params.solver == 0
	var surface := HYDRO_H
	for p in positions:
		surface = minf(surface, p.y)
	# Depth of the column, free surface to floor, in m.
	var column := (HYDRO_H - surface) / CM
	var depth: Array[float] = []
	var rho: Array[float] = []
	var q: Array[float] = []
	var inner: Array[int] = []
	var sums := {"rho": 0.0, "near": 0.0, "p": 0.0, "pn": 0.0}
	var speed_max := 0.0
	var speed_sum := 0.0
	for i in positions.size():
		var p := positions[i]
		var v := velocities[i].length()
		speed_max = maxf(speed_max, v)
		speed_sum += v
		if p.x < h or p.x > HYDRO_W - h or p.y > HYDRO_H - h or p.y - surface < h:
			continue
		var d := densities[i]
		inner.append(i)
		depth.append((p.y - surface) / CM)
		rho.append(d.x)
		sums["rho"] += d.x
		sums["near"] += d.y
		sums["p"] += k * (d.x - rho0)
		sums["pn"] += kn * d.y
		q.append(k * (d.x - rho0) + kn * d.y)
	var n := depth.size()
	for key in sums:
		sums[key] /= maxi(1, n)
	var rho_mean: float = sums["rho"]
	var rho_fit := BenchMath.line_fit(depth, rho)
	var residual := 0.0
	for i in n:
		var r := (rho[i] - rho_fit[1] - rho_fit[0] * depth[i]) / rho0
		residual += r * r
	var rel: Array[float] = []
	for r in rho:
		rel.append(r / rho0 - 1.0)
	var out := {
		"particles": sim.get_particle_count(),
		"solver": params.solver,
		"settle_s": frames * frame_t,
		"interior": n,
		"column_depth_m": column,
		"rho0": rho0,
		"density_mean": rho_mean,
		"density_offset": rho_mean / rho0 - 1.0 if n > 0 else 0.0,
		# Density per m of depth (model units), and the fitted line at the top and the bottom.
		"density_slope": rho_fit[0],
		"density_top_rel": rho_fit[1] / rho0 - 1.0,
		"density_bottom_rel": (rho_fit[1] + rho_fit[0] * column) / rho0 - 1.0,
		"compressibility": rho_fit[0] * column / rho0,
		"density_residual_rms": sqrt(residual / n) if n > 0 else 0.0,
		"pressure_applicable": forces,
		"mean_speed": speed_sum / maxi(1, positions.size()),
		"max_speed": speed_max,
		"rejected": sim.get_rejected_count(),
		"depth": BenchMath.thin(depth),
		"density_rel": BenchMath.thin(rel),
		"pressure": [],
	}
	# Not applicable (position-based): null, not a number.
	for key in [
		"near_density_mean",
		"pressure_mean",
		"near_pressure_mean",
		"offset_from_near",
		"pressure_slope",
		"pressure_intercept",
		"predicted_slope",
		"predicted_slope_uniform",
		"gradient_term",
		"slope_ratio",
		"weight_slope",
		"pressure_accel_over_g",
	]:
		out[key] = null
	if forces and n > 1:
		var q_fit := BenchMath.line_fit(depth, q)
		var q_mean: float = sums["p"] + sums["pn"]
		# Slopes per m of depth, pressure in the model's units.
		var uniform := 2.0 * params.particle_mass * G * CM
		var gradient := -2.0 * q_mean * rho_fit[0] / rho_mean
		out["near_density_mean"] = sums["near"]
		out["pressure_mean"] = sums["p"]
		out["near_pressure_mean"] = sums["pn"]
		# The offset at which the mean P cancels the mean Pn: Q = 0 on average.
		out["offset_from_near"] = -sums["pn"] / (k * rho0)
		out["pressure_slope"] = q_fit[0]
		out["pressure_intercept"] = q_fit[1]
		out["predicted_slope_uniform"] = uniform
		out["gradient_term"] = gradient
		out["predicted_slope"] = uniform + gradient
		out["slope_ratio"] = q_fit[0] / (uniform + gradient)
		# The column's weight per area per m of depth, rho g (model mass per area).
		out["weight_slope"] = rho_mean * G * CM
		out["pressure_accel_over_g"] = _pressure_balance(positions, densities, params, inner) / G
		out["pressure"] = BenchMath.thin(q)
	sim.free()
	await process_frame
	var said := "offset %+.4f, compressibility %.4f" % [out.density_offset, out.compressibility]
	if out.slope_ratio != null:
		said += ", d(P+Pn)/ddepth measured/predicted %.2f" % out.slope_ratio
	_progress("hydrostatic %s (N=%d) %s" % [setting["label"], out.particles, said], t0)
	return out


# The mean over the particles `inner` of the pressure acceleration along +y (down), -a_y, from
# the force solver's sum a_i = -sum_j ((P_i + P_j) / 2 spiky2'(d) + (Pn_i + Pn_j) / 2
# spiky3'(d)) (x_i - x_j) / d / rho_i (2D kernels of core/src/kernels.rs), neighbours from a grid
# of cells h wide. Reads the densities as get_densities() returns them (the last step's).
func _pressure_balance(
	positions: PackedVector2Array,
	densities: PackedVector2Array,
	params: FluidParameters2D,
	inner: Array[int]
) -> float:
	var h := params.smoothing_radius
	var c2 := -12.0 / (PI * pow(h, 4))
	var c3 := -30.0 / (PI * pow(h, 5))
	var k := params.pressure_multiplier
	var kn := params.near_pressure_multiplier
	var rho0 := params.target_density
	var cells := {}
	for j in positions.size():
		var key := Vector2i(floori(positions[j].x / h), floori(positions[j].y / h))
		if not cells.has(key):
			cells[key] = []
		cells[key].append(j)
	var sum := 0.0
	for i: int in inner:
		var xi := positions[i]
		var p_i := k * (densities[i].x - rho0)
		var pn_i := kn * densities[i].y
		var fy := 0.0
		var cell := Vector2i(floori(xi.x / h), floori(xi.y / h))
		for dx in [-1, 0, 1]:
			for dy in [-1, 0, 1]:
				for j: int in cells.get(cell + Vector2i(dx, dy), []):
					var off := xi - positions[j]
					var d := off.length()
					if j == i or d >= h or d <= 0.0:
						continue
					var pj := k * (densities[j].x - rho0)
					var pnj := kn * densities[j].y
					var w := (
						(p_i + pj) * 0.5 * c2 * (h - d)
						+ (pn_i + pnj) * 0.5 * c3 * (h - d) * (h - d)
					)
					fy -= w * off.y / d
		sum += -fy / maxf(densities[i].x, 1e-12)
	return sum / maxi(1, inner.size())


func _divergence() -> Dictionary:
	var t0 := Time.get_ticks_msec()
	var setting := {"spacing": 12.8 if _smoke else S0, "dt": 1.0 / 1200.0, "k_scale": 1.0}
	var bounds := Rect2(0, 0, TANK * A, TANK_H * A)
	var region := Rect2(0, TANK_H * A - 2.0 * A, A, 2.0 * A)
	var gpu := _si_sim(setting, bounds, region, false)
	var cpu := _si_sim(setting, bounds, region, true)
	gpu.parameters.substeps = 1
	cpu.parameters.substeps = 1
	var rho0: float = gpu.parameters.target_density
	var rows := []
	var done := 0
	var marks := [1, 10, 100] if _smoke else [1, 10, 100, 1000]
	for k in marks:
		gpu.step(k - done)
		cpu.step(k - done)
		done = k
		await process_frame
		var pg := gpu.get_positions()
		var pc := cpu.get_positions()
		var dg := gpu.get_densities()
		var dc := cpu.get_densities()
		var max_d := 0.0
		var sum_d := 0.0
		var sum_rho := 0.0
		for i in mini(pg.size(), pc.size()):
			var d := pg[i].distance_to(pc[i])
			max_d = maxf(max_d, d)
			sum_d += d
			sum_rho += absf(dg[i].x - dc[i].x) / rho0
		var m := maxi(1, mini(pg.size(), pc.size()))
		(
			rows
			. append(
				{
					"K": k,
					"max_position_m": max_d / CM,
					"mean_position_m": sum_d / m / CM,
					"mean_density_rel": sum_rho / m,
				}
			)
		)
	var out := {
		"particles": gpu.get_particle_count(),
		"backends": [gpu.get_backend(), cpu.get_backend()],
		"spacing_m": setting["spacing"] / CM,
		"rows": rows,
	}
	gpu.free()
	cpu.free()
	await process_frame
	_progress("divergence GPU vs CPU (N=%d) K=%s" % [out.particles, str(marks)], t0)
	return out
