# The 3D rows of `make bench` (benchmarks, not tests), after bench/validate_2d.gd: the frame series
# of a rendered 3D dam break, speed against N (hash vs brute force, GPU vs CPU), the GPU against
# the f64 CPU in 3D, and a dam break in a tank one column deep (a 2D flow in the 3D node) against
# the 2D node's at the same resolution and physics. Everything is measured in this one run and
# written as raw numbers to <out>/benchmarks_3d.json; bench/report.py renders it as the "3D"
# section of benchmarks.md. Arguments after `--`:
#   --out=res://docs  --smoke (tiny N, few steps: same code paths, for CI)
#   --max-step-ms=1000 (a series stops when its next N would pass this per substep)
#   --max-n=262144 (the GPU hash series' largest N)  --cpu-max-n=32768  --brute-max-n=16384
#   --shadows (the frame series' light casts shadows; default off, DirectionalLight3D's default)
#   --only=column|frame (only the one-column runs or the frame series, for probes; not a full
#     benchmarks_3d.json)
#   --only=surface (only the render-mode series, into <out>/surface_3d.json instead)
#   --column-jitter=0.05 (the one-column run's spawn jitter, in spacings)
#   --column-cpu (the one-column run on the f64 CPU backend, both nodes; for probes)
#   --column-viscosity=1 (a factor on both nodes' viscosity in the one-column run; for probes)
extends "res://bench/suite.gd"

# The render-mode series: SURFACE at these resolution scales (shares of the viewport's).
const SURFACE_SCALES := [1.0, 0.5, 0.25]
# The 3D presets' spawn spacing (m).
const SPACING := 0.025
# The frame series: the realtime preset's tank (m) at N = FRAME_N, scaled by cbrt(N / FRAME_N).
const FRAME_N := 16384
const FRAME_TANK := Vector3(1.6, 1.0, 0.6)
# The one-column dam break: a column A wide and 2 A high in a tank TANK A long, TANK_H A high
# (m), as validate_2d.gd's; the 2D node gets the same lengths in cm (1 px = 1 cm).
const A := 1.0
const TANK := 8.0
const TANK_H := 2.5
const CM := 100.0
const G := 9.8
# The second one-column run's tank depth, in spacings: the layer cannot leave its plane.
const PLANAR_DEPTH := 0.01
# The relaxation rate of relative velocities of the presets (mu rho0 / m, 1/s).
const VISCOUS_RATE := 13.0


func _arg_defaults() -> Dictionary:
	var speed := {"max-step-ms": "1000", "max-n": "262144", "cpu-max-n": "32768"}
	speed["brute-max-n"] = "16384"
	var column := {"column-jitter": "0.05", "column-cpu": "false", "column-viscosity": "1"}
	return speed.merged(column).merged({"shadows": "false"})


func _run() -> void:
	var result := _result()
	result["spacing_m"] = SPACING
	var frame_sizes: Array[int] = [4096, 16384]
	if _smoke:
		frame_sizes = [1024]
	var series := _speed_series()
	_cases = frame_sizes.size() + 1 + 2
	for s in series:
		_cases += _sizes(s["max_n"]).size()
	if _args["only"] == "column":
		_cases = 2
		result["column"] = await _one_column(1.0)
		result["column_planar"] = await _one_column(PLANAR_DEPTH)
		_finish("benchmarks_3d.json", result)
		return
	if _args["only"] == "surface":
		var view := _frame_view()
		var sim := _frame_sim(1024 if _smoke else FRAME_N, view.get_node("Camera") as Camera3D)
		await _surface_probe(result, "surface_3d.json", sim, SURFACE_SCALES, 0.1, _min_frames())
		view.free()
		return
	if _args["only"] == "frame":
		_cases = frame_sizes.size()
		result["frame"] = await _frame_series(frame_sizes)
		_finish("benchmarks_3d.json", result)
		return
	# First: what a user sees, before anything else has warmed the device up.
	result["frame"] = await _frame_series(frame_sizes)
	result["speed"] = await _speed(series)
	result["divergence"] = await _divergence()
	result["column"] = await _one_column(1.0)
	result["column_planar"] = await _one_column(PLANAR_DEPTH)
	result["experiment"] = BenchMath.martin_moyce()
	_finish("benchmarks_3d.json", result)


# --- frame rate ----------------------------------------------------------------------------


# A rendered 3D dam break (a Camera3D looking at the tank, a directional light) in
# the real main loop (vsync off, no fps cap, the project's physics tick rate) with the realtime
# preset, for each N: frames per second and fluid seconds per wall second, then the same scene
# paused (drawing only).
func _frame_series(sizes: Array[int]) -> Array:
	var saved := _uncap_frame_rate()
	var view := _frame_view()
	var rows := []
	for n in sizes:
		var sim := _frame_sim(n, view.get_node("Camera") as Camera3D)
		var tank := sim.bounds.size
		var extra := {
			"tank_m": [tank.x, tank.y, tank.z],
			"particle_size_m": sim.particle_size,
			"shadows": _args["shadows"] == "true",
			"min_frames": _min_frames(),
		}
		rows.append(await _frame_row("frame 3D realtime", sim, n, "realtime", extra, _min_frames()))
	view.free()
	_restore_frame_rate(saved)
	return rows


# What the frame series' windows count at least (a frame can take a second on lavapipe).
func _min_frames() -> int:
	return 2 if _smoke else 8


# The frame series' Camera and Light (shadows with --shadows), under one node to free.
func _frame_view() -> Node3D:
	var view := Node3D.new()
	var light := DirectionalLight3D.new()
	light.name = "Light"
	light.shadow_enabled = _args["shadows"] == "true"
	view.add_child(light)
	var camera := Camera3D.new()
	camera.name = "Camera"
	view.add_child(camera)
	root.add_child(view)
	light.rotation_degrees = Vector3(-50, 30, 0)
	camera.current = true
	return view


# A block of N particles (volume N * 0.025^3 m^3, 0.8 of the tank high, the tank's full depth)
# at the left of the tank, running (not paused), drawn, and `camera` placed to see its tank.
func _frame_sim(n: int, camera: Camera3D) -> FluidSimulation3D:
	var tank := FRAME_TANK * pow(float(n) / FRAME_N, 1.0 / 3.0)
	var height := tank.y * 0.8
	var width := n * SPACING * SPACING * SPACING / (height * tank.z)
	var sim := FluidSimulation3D.new()
	sim.bounds = AABB(Vector3.ZERO, tank)
	sim.show_bounds = true
	var region := AABB(Vector3.ZERO, Vector3(width, height, tank.z))
	sim.spawner = _count_spawn(ParticleSpawner3D.new(), region, n)
	sim.parameters = FluidParameters3D.preset("realtime")
	root.add_child(sim)
	var centre := tank * 0.5
	camera.look_at_from_position(
		centre + Vector3(0.0, 0.35 * tank.y, 1.5 * tank.x), centre, Vector3.UP
	)
	return sim


# --- speed ---------------------------------------------------------------------------------


# The series measured: GPU hash up to --max-n, CPU hash up to --cpu-max-n, GPU brute force up to
# --brute-max-n (CPU brute force is the slowest of all and says nothing new: not measured).
func _speed_series() -> Array:
	var top := 4096 if _smoke else int(_args["max-n"])
	return [
		{"backend": "gpu", "search": "hash", "max_n": top},
		{"backend": "cpu", "search": "hash", "max_n": mini(top, int(_args["cpu-max-n"]))},
		{"backend": "gpu", "search": "brute", "max_n": mini(top, int(_args["brute-max-n"]))},
	]


func _sizes(max_n: int) -> Array[int]:
	var sizes: Array[int] = []
	var n := 1024
	while n <= max_n:
		sizes.append(n)
		n *= 2
	return sizes


# Each series until its next N would pass --max-step-ms per substep.
func _speed(series: Array) -> Array:
	var rows := []
	var limit := float(_args["max-step-ms"])
	for s in series:
		rows.append_array(
			await _speed_series_rows(
				"speed 3D", s["backend"], s["search"], _sizes(s["max_n"]), _measure_speed, limit
			)
		)
	return rows


# A cube of N particles (water preset, one substep per step) in a tank 1.6 x 1.3 x 1 of its side,
# paused and not drawn.
func _block_sim(n: int, cpu: bool, brute: bool) -> FluidSimulation3D:
	var side := pow(float(n), 1.0 / 3.0) * SPACING
	var region := AABB(Vector3(0.5 * SPACING, 0.2 * side, 0.0), Vector3(side, side, side))
	var params := FluidParameters3D.preset("water")
	params.substeps = 1
	var sim := FluidSimulation3D.new()
	sim.neighbour_search = 1 if brute else 0
	var bounds := AABB(Vector3.ZERO, Vector3(side * 1.6, side * 1.3, side))
	_add_paused(sim, bounds, _count_spawn(ParticleSpawner3D.new(), region, n), params, cpu)
	return sim


# A speed row (_speed_row) of the water preset cube, with its solver and dispatches per substep.
func _measure_speed(n: int, cpu: bool, brute: bool) -> Dictionary:
	var sim := _block_sim(n, cpu, brute)
	var row := await _speed_row(sim, n)
	row["solver"] = sim.parameters.solver
	row["dispatches_per_substep"] = sim.get_last_dispatches()
	sim.free()
	await process_frame
	return row


# --- GPU against the f64 CPU ----------------------------------------------------------------


# Twin 3D dam breaks (a 10 x 10 x 10 column at 0.025 m, one substep per step) from the same spawn
# on the GPU (f32) and the f64 CPU, for the water preset's force solver and the realtime
# preset's position-based one: after K steps, the differences per particle (by id) and of the
# statistics (mean density, centre of mass, kinetic energy, front).
func _divergence() -> Dictionary:
	var t0 := Time.get_ticks_msec()
	var out := {"spacing_m": SPACING, "solvers": []}
	var plans := [["water", [1, 10, 100, 1000]], ["realtime", [1, 10, 100]]]
	if _smoke:
		plans = [["water", [1, 10, 100]], ["realtime", [1, 10]]]
	var column := AABB(Vector3.ZERO, Vector3(10, 10, 10) * SPACING)
	var bounds := AABB(Vector3.ZERO, Vector3(0.6, 0.4, 10 * SPACING))
	for plan in plans:
		var twins: Array[FluidSimulation3D] = []
		for cpu in [false, true]:
			var params := FluidParameters3D.preset(plan[0])
			params.substeps = 1
			var spawner := _lattice_spawn(ParticleSpawner3D.new(), column, SPACING, 0.05 * SPACING)
			var sim := FluidSimulation3D.new()
			_add_paused(sim, bounds, spawner, params, cpu)
			twins.append(sim)
		var gpu := twins[0]
		var cpu_sim := twins[1]
		var rows := []
		var done := 0
		for k: int in plan[1]:
			gpu.step(k - done)
			cpu_sim.step(k - done)
			done = k
			await process_frame
			rows.append(_twin_row(k, gpu, cpu_sim))
		(
			out["solvers"]
			. append(
				{
					"preset": plan[0],
					"solver": gpu.parameters.solver,
					"time_step": gpu.parameters.time_step,
					"particles": gpu.get_particle_count(),
					"backends": [gpu.get_backend(), cpu_sim.get_backend()],
					"rows": rows,
				}
			)
		)
		gpu.free()
		cpu_sim.free()
		await process_frame
	_progress("divergence 3D GPU vs CPU (%d solvers)" % out["solvers"].size(), t0)
	return out


func _twin_row(k: int, gpu: FluidSimulation3D, cpu: FluidSimulation3D) -> Dictionary:
	var pg := gpu.get_positions()
	var pc := cpu.get_positions()
	var max_d := 0.0
	var sum_d := 0.0
	var m := mini(pg.size(), pc.size())
	for i in m:
		var d := pg[i].distance_to(pc[i])
		max_d = maxf(max_d, d)
		sum_d += d
	var sg := _stats(gpu)
	var sc := _stats(cpu)
	var com_d: float = (sg["com"] as Vector3).distance_to(sc["com"])
	return {
		"K": k,
		"simulated_s": k * gpu.parameters.time_step,
		"max_position_m": max_d,
		"mean_position_m": sum_d / maxi(1, m),
		"gpu": _plain(sg),
		"cpu": _plain(sc),
		"density_rel": _rel(sg["density"], sc["density"]),
		"com_m": com_d,
		"com_over_spacing": com_d / SPACING,
		"kinetic_rel": _rel(sg["kinetic"], sc["kinetic"]),
		"front_rel": _rel(sg["front"], sc["front"]),
		"finite": BenchMath.all_finite_3d(pg) and BenchMath.all_finite_3d(pc),
	}


# Mean density, centre of mass (m), kinetic energy (J, mass m per particle) and the front (the
# largest x of particles within 3 spacings of the floor, plus half a spacing).
func _stats(sim: FluidSimulation3D) -> Dictionary:
	var positions := sim.get_positions()
	var velocities := sim.get_velocities()
	var densities := sim.get_densities()
	var com := Vector3.ZERO
	var kinetic := 0.0
	var density := 0.0
	for i in positions.size():
		com += positions[i]
		kinetic += 0.5 * sim.parameters.particle_mass * velocities[i].length_squared()
		density += densities[i].x
	var n := maxi(1, positions.size())
	return {
		"density": density / n,
		"com": com / n,
		"kinetic": kinetic,
		"front": BenchMath.front_3d(positions, SPACING),
	}


func _plain(stats: Dictionary) -> Dictionary:
	var com: Vector3 = stats["com"]
	return {
		"density": stats["density"],
		"com_m": [com.x, com.y, com.z],
		"kinetic": stats["kinetic"],
		"front_m": stats["front"],
	}


func _rel(a: float, b: float) -> float:
	return absf(a - b) / absf(b) if b != 0.0 else absf(a - b)


# --- one column deep against 2D -------------------------------------------------------------


# The dam break of validate_2d.gd (a column 1 m wide and 2 m high in a tank 8 m long) with the
# realtime settings (position-based, 3 iterations, two 1/120 s steps per frame, h = 2 spacings,
# g = 9.8) at one spacing, twice: in the 3D node in a tank one spacing deep (one layer of
# particles: a 2D flow), and in the 2D node in cm (1 px = 1 cm). The rest density of each is its
# own kernel's sum over the square lattice of the spawn (the 3D kernel over one plane), so each
# starts at rest; with it, the position-based density constraint (rho / rho0 - 1, its gradient
# over rho0) is the same function of the positions in both (the spiky^2 kernel has the same
# shape in 2D and 3D). The viscosity's weight (poly6) differs by a constant between 2D and 3D:
# mu is set from each kernel's lattice sum so that both relax relative velocities at the
# 3D preset's 13/s (mu rho0 / m). The front (largest x within 3 spacings of the floor, plus half a
# spacing) is reported for both on the same frames, with their difference, and each against
# Martin & Moyce. `depth`: the 3D tank's z extent in spacings, centred on the layer (1: the tank
# one column deep; PLANAR_DEPTH: the layer held in its plane, a 2D flow in the 3D pipeline).
# How far the particles left the layer's plane is reported (off_plane_*). The tank's walls count
# as empty space in both nodes (wall_fill 0): counted as water at rest, the 3D tank's front and
# back walls, half a spacing from the layer, would stand for more layers (a 3D bulk, far denser
# than the plane's rest density).
func _one_column(depth: float) -> Dictionary:
	var t0 := Time.get_ticks_msec()
	var s := 0.05 if _smoke else SPACING
	var h := 2.0 * s
	var rho3 := BenchMath.plane_lattice_sum(h, s, 3, "spiky2")
	var rho2 := BenchMath.plane_lattice_sum(h * CM, s * CM, 2, "spiky2")
	var mu3 := VISCOUS_RATE / rho3 * float(_args["column-viscosity"])
	var rate := mu3 * BenchMath.plane_lattice_sum(h, s, 3, "poly6")
	var mu2 := rate / BenchMath.plane_lattice_sum(h * CM, s * CM, 2, "poly6")
	var p3 := FluidParameters3D.preset("realtime")
	p3.smoothing_radius = h
	p3.target_density = rho3
	p3.viscosity_strength = mu3
	p3.particle_mass = 1.0
	p3.wall_fill = 0.0
	var jitter := float(_args["column-jitter"]) * s
	var cpu: bool = _args["column-cpu"] == "true"
	var z0 := 0.5 * s * (1.0 - depth)
	var bounds3 := AABB(Vector3(0.0, 0.0, z0), Vector3(TANK * A, TANK_H * A, depth * s))
	var region3 := AABB(Vector3.ZERO, Vector3(A, 2.0 * A, s))
	var sim3 := FluidSimulation3D.new()
	_add_paused(sim3, bounds3, _lattice_spawn(ParticleSpawner3D.new(), region3, s, jitter), p3, cpu)
	var p2 := FluidParameters2D.preset("realtime")
	p2.solver = p3.solver
	p2.iterations = p3.iterations
	p2.relaxation = p3.relaxation
	p2.wall_fill = p3.wall_fill
	p2.time_step = p3.time_step
	p2.substeps = p3.substeps
	p2.smoothing_radius = h * CM
	p2.target_density = rho2
	p2.particle_mass = 1.0
	p2.viscosity_strength = mu2
	p2.gravity = Vector2(0, G * CM)
	p2.acceleration_scale = 1.0
	p2.collision_damping = p3.collision_damping
	p2.max_speed = p3.max_speed * CM
	p2.adaptive_substeps = false
	var floor_y := TANK_H * A * CM
	var bounds2 := Rect2(0, 0, TANK * A * CM, floor_y)
	var region2 := Rect2(0, floor_y - 2.0 * A * CM, A * CM, 2.0 * A * CM)
	var sp2 := _lattice_spawn(ParticleSpawner2D.new(), region2, s * CM, jitter * CM)
	var sim2 := FluidSimulation2D.new()
	_add_paused(sim2, bounds2, sp2, p2, cpu)
	sim3.step(0)
	sim2.step(0)
	var start3 := sim3.get_positions()
	var start2 := sim2.get_positions()
	var a3 := _width(start3) + s
	var a2 := _width(start2) / CM + s
	var frame_t: float = p3.substeps * p3.time_step
	var t_end := 0.25 if _smoke else 1.2
	var frames := ceili(t_end / frame_t)
	var t: Array[float] = [0.0]
	var z3: Array[float] = [BenchMath.front_3d(start3, s)]
	var z2: Array[float] = [BenchMath.front_2d(start2, floor_y, s * CM) / CM]
	for frame in frames:
		sim3.step(1)
		sim2.step(1)
		await process_frame
		t.append((frame + 1) * frame_t)
		z3.append(BenchMath.front_3d(sim3.get_positions(), s))
		z2.append(BenchMath.front_2d(sim2.get_positions(), floor_y, s * CM) / CM)
	var end3 := sim3.get_positions()
	var off := 0
	var z_sq := 0.0
	for p in end3:
		var dz := p.z - 0.5 * s
		z_sq += dz * dz
		if absf(dz) > 0.25 * s:
			off += 1
	var out := {
		"depth_spacings": depth,
		"off_plane_rms_m": sqrt(z_sq / maxi(1, end3.size())),
		"off_plane_fraction": float(off) / maxi(1, end3.size()),
		"spacing_m": s,
		"jitter_m": jitter,
		"smoothing_radius_m": h,
		"particles_3d": sim3.get_particle_count(),
		"particles_2d": sim2.get_particle_count(),
		"layers_3d": _layers(start3, s),
		"backends": [sim3.get_backend(), sim2.get_backend()],
		"solver": p3.solver,
		"iterations": p3.iterations,
		"time_step": p3.time_step,
		"substeps": p3.substeps,
		"rest_density_3d": rho3,
		"rest_density_2d_per_cm2": rho2,
		"viscosity_3d": mu3,
		"viscosity_2d_cm2": mu2,
		"viscous_rate": rate,
		"a_m": [a3, a2],
		"t": t,
		"front_3d_m": z3,
		"front_2d_m": z2,
		"rejected": [sim3.get_rejected_count(), sim2.get_rejected_count()],
		"finite": BenchMath.all_finite_3d(sim3.get_positions()),
		"front_definition":
		"max x of particles within 3 spacings of the floor, plus half a spacing",
	}
	out.merge(_front_difference(t, z3, z2, a3, a2))
	sim3.free()
	sim2.free()
	await process_frame
	_progress(
		(
			(
				"one column (3D tank %.2f spacings deep, N=%d) vs 2D (N=%d): front max diff %.3f m,"
				+ " RMS %.3f m; %.0f%% of the particles off the plane"
			)
			% [
				depth,
				out.particles_3d,
				out.particles_2d,
				out.max_diff_m,
				out.rms_diff_m,
				100.0 * out.off_plane_fraction
			]
		),
		t0
	)
	return out


# The fronts' difference (3D - 2D, m) over the frames, relative to the 2D front's travel, and
# each against Martin & Moyce in (T, Z) with its own column width a.
func _front_difference(
	t: Array[float], z3: Array[float], z2: Array[float], a3: float, a2: float
) -> Dictionary:
	var max_d := 0.0
	var sum_d := 0.0
	for i in t.size():
		var d := z3[i] - z2[i]
		max_d = maxf(max_d, absf(d))
		sum_d += d * d
	var out := {
		"max_diff_m": max_d,
		"rms_diff_m": sqrt(sum_d / t.size()),
		"final_diff_m": z3[-1] - z2[-1],
		"final_diff_rel": (z3[-1] - z2[-1]) / maxf(1e-9, z2[-1] - z2[0]),
	}
	for pair in [["3d", z3, a3], ["2d", z2, a2]]:
		var big_t: Array[float] = []
		var big_z: Array[float] = []
		var a: float = pair[2]
		for i in t.size():
			big_t.append(t[i] * sqrt(2.0 * G / a))
			big_z.append(pair[1][i] / a)
		var cmp := BenchMath.compare_front(big_t, big_z, TANK * A / a)
		out["rms_z_" + pair[0]] = cmp["rms_z"]
		out["compared_" + pair[0]] = cmp["compared"]
	return out


## The extent in x of a 2D or 3D state.
func _width(positions: Variant) -> float:
	var lo := INF
	var hi := -INF
	for p in positions:
		lo = minf(lo, p.x)
		hi = maxf(hi, p.x)
	return hi - lo


# The spawn's layers in z, from its extent (a jitter under half a spacing): 1 for a one-column
# tank.
func _layers(positions: PackedVector3Array, s: float) -> int:
	var lo := INF
	var hi := -INF
	for p in positions:
		lo = minf(lo, p.z)
		hi = maxf(hi, p.z)
	return roundi((hi - lo) / s) + 1
