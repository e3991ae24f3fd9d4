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
extends SceneTree

const BenchMath := preload("res://bench/bench_math.gd")
const Frame := preload("res://bench/frame.gd")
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

var _args := {
	"out": "res://docs",
	"smoke": "false",
	"max-step-ms": "1000",
	"max-n": "262144",
	"cpu-max-n": "32768",
	"brute-max-n": "16384",
	"only": "",
	"column-jitter": "0.05",
	"column-cpu": "false",
	"column-viscosity": "1",
	"shadows": "false",
}
var _smoke := false
var _case := 0
var _cases := 0
var _started := 0


func _initialize() -> void:
	BenchMath.read_args(_args)
	_smoke = _args["smoke"] == "true"
	_run.call_deferred()


func _run() -> void:
	_started = Time.get_ticks_msec()
	var result := {
		"device": BenchMath.device_info(),
		"date": Time.get_datetime_string_from_system(true) + "Z",
		"smoke": _smoke,
		"spacing_m": SPACING,
	}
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
		_write(result)
		return
	if _args["only"] == "surface":
		_cases = 1 + SURFACE_SCALES.size()
		result["surface"] = await _surface_series()
		BenchMath.write_json(_args["out"], "surface_3d.json", result, _started)
		quit(0)
		return
	if _args["only"] == "frame":
		_cases = frame_sizes.size()
		result["frame"] = await _frame_series(frame_sizes)
		_write(result)
		return
	# First: what a user sees, before anything else has warmed the device up.
	result["frame"] = await _frame_series(frame_sizes)
	result["speed"] = await _speed(series)
	result["divergence"] = await _divergence()
	result["column"] = await _one_column(1.0)
	result["column_planar"] = await _one_column(PLANAR_DEPTH)
	result["experiment"] = BenchMath.martin_moyce()
	_write(result)


func _write(result: Dictionary) -> void:
	BenchMath.write_json(_args["out"], "benchmarks_3d.json", result, _started)
	quit(0)


func _progress(label: String, started_ms: int) -> void:
	_case += 1
	print(BenchMath.progress_line(_case, _cases, label, started_ms))


# --- frame rate ----------------------------------------------------------------------------


# A rendered 3D dam break (a Camera3D looking at the tank, a directional light) in
# the real main loop (vsync off, no fps cap, the project's physics tick rate) with the realtime
# preset, for each N: frames per second and fluid seconds per wall second, then the same scene
# paused (drawing only).
func _frame_series(sizes: Array[int]) -> Array:
	var vsync := DisplayServer.window_get_vsync_mode()
	var max_fps := Engine.max_fps
	DisplayServer.window_set_vsync_mode(DisplayServer.VSYNC_DISABLED)
	Engine.max_fps = 0
	var light := _frame_light()
	var camera := Camera3D.new()
	root.add_child(camera)
	camera.current = true
	# Each window counts at least this many frames (a frame can take a second on lavapipe).
	var min_frames := 2 if _smoke else 8
	var rows := []
	for n in sizes:
		var t0 := Time.get_ticks_msec()
		var sim := _frame_sim(n, camera)
		var tank := sim.bounds.size
		var run: Dictionary = await Frame.window(self, sim, true, _smoke, min_frames)
		sim.paused = true
		var still: Dictionary = await Frame.window(self, sim, false, _smoke, min_frames)
		sim.paused = false
		var passes: Dictionary = await Frame.pass_times(self, sim, _smoke)
		var row := {
			"n": n,
			"particles": sim.get_particle_count(),
			"preset": "realtime",
			"solver": sim.parameters.solver,
			"iterations": sim.parameters.iterations,
			"fps_paused": still["fps"],
			"sim_share": 1.0 - run["fps"] / still["fps"] if still["fps"] > 0.0 else -1.0,
			"backend": sim.get_backend(),
			"tank_m": [tank.x, tank.y, tank.z],
			"window": [root.get_visible_rect().size.x, root.get_visible_rect().size.y],
			"particle_size_m": sim.particle_size,
			"shadows": light.shadow_enabled,
			"min_frames": min_frames,
			"pass_ms": passes,
		}
		row.merge(run)
		rows.append(row)
		sim.free()
		await process_frame
		_progress(
			(
				"frame 3D realtime N=%d %.1f fps, %.3f fluid s per wall s, %.1f fps drawing only"
				% [row.particles, row.fps, row.fluid_per_wall, row.fps_paused]
			),
			t0
		)
	camera.free()
	light.free()
	DisplayServer.window_set_vsync_mode(vsync)
	Engine.max_fps = max_fps
	return rows


# The frame series' light (shadows with --shadows).
func _frame_light() -> DirectionalLight3D:
	var light := DirectionalLight3D.new()
	light.shadow_enabled = _args["shadows"] == "true"
	root.add_child(light)
	light.rotation_degrees = Vector3(-50, 30, 0)
	return light


# Drawing only at FRAME_N, 90 frames into the frame series' dam break, then paused: FPS of
# PARTICLES, then of SURFACE at each resolution scale, and what SURFACE adds to a frame.
func _surface_series() -> Array:
	DisplayServer.window_set_vsync_mode(DisplayServer.VSYNC_DISABLED)
	Engine.max_fps = 0
	var light := _frame_light()
	var camera := Camera3D.new()
	root.add_child(camera)
	camera.current = true
	var sim := _frame_sim(1024 if _smoke else FRAME_N, camera)
	sim.paused = true
	sim.step(90)
	var min_frames := 2 if _smoke else 8
	var rows := await Frame.render_mode_rows(
		self, sim, SURFACE_SCALES, 0.1, _smoke, min_frames, _progress
	)
	sim.free()
	camera.free()
	light.free()
	return rows


# A block of N particles (volume N * 0.025^3 m^3, 0.8 of the tank high, the tank's full depth)
# at the left of the tank, running (not paused), drawn, and `camera` placed to see its tank.
func _frame_sim(n: int, camera: Camera3D) -> FluidSimulation3D:
	var tank := FRAME_TANK * pow(float(n) / FRAME_N, 1.0 / 3.0)
	var height := tank.y * 0.8
	var width := n * SPACING * SPACING * SPACING / (height * tank.z)
	var sim := FluidSimulation3D.new()
	sim.bounds = AABB(Vector3.ZERO, tank)
	sim.show_bounds = true
	var spawner := ParticleSpawner3D.new()
	var regions: Array[AABB] = [AABB(Vector3.ZERO, Vector3(width, height, tank.z))]
	spawner.regions = regions
	spawner.spacing = 0.0
	spawner.particle_count = n
	sim.spawner = spawner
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


func _speed(series: Array) -> Array:
	var rows := []
	var limit := float(_args["max-step-ms"])
	for s in series:
		var brute: bool = s["search"] == "brute"
		var last := 0.0
		var stop := false
		for n in _sizes(s["max_n"]):
			var label := "speed 3D %s %s N=%d" % [s["backend"], s["search"], n]
			var t0 := Time.get_ticks_msec()
			# Stop a series when its next size would pass the per-substep limit (brute force
			# grows about 4x per doubling, the hash about 2x).
			var growth := 4.0 if brute else 2.0
			if stop or last * growth > limit:
				stop = true
				_progress(label + " skipped", t0)
				continue
			var row := await _measure_speed(n, s["backend"] == "cpu", brute)
			if row["ms_per_step"] <= 0.0 or row["particles"] < n:
				# Past the largest count the backend takes (get_max_particles).
				stop = true
				_progress(label + " skipped (%d particles taken)" % row["particles"], t0)
				continue
			row["backend"] = s["backend"]
			row["search"] = s["search"]
			rows.append(row)
			last = row["ms_per_step"]
			_progress(label + " %.2f ms/substep" % last, t0)
	return rows


# A cube of N particles (water preset, one substep per step) in a tank 1.6 x 1.3 x 1 of its side,
# paused and not drawn.
func _block_sim(n: int, cpu: bool, brute: bool) -> FluidSimulation3D:
	var side := pow(float(n), 1.0 / 3.0) * SPACING
	var sim := FluidSimulation3D.new()
	sim.force_cpu = cpu
	sim.neighbour_search = 1 if brute else 0
	sim.bounds = AABB(Vector3.ZERO, Vector3(side * 1.6, side * 1.3, side))
	sim.show_bounds = false
	sim.visible = false
	var spawner := ParticleSpawner3D.new()
	var regions: Array[AABB] = [
		AABB(Vector3(0.5 * SPACING, 0.2 * side, 0.0), Vector3(side, side, side))
	]
	spawner.regions = regions
	spawner.spacing = 0.0
	spawner.particle_count = n
	sim.spawner = spawner
	var params := FluidParameters3D.preset("water")
	params.substeps = 1
	sim.parameters = params
	sim.paused = true
	root.add_child(sim)
	return sim


# GPU timestamps arrive a few frames after the work: step once per frame and keep the readings
# once they appear (the CPU backend reports its wall clock the same way).
func _measure_speed(n: int, cpu: bool, brute: bool) -> Dictionary:
	var sim := _block_sim(n, cpu, brute)
	var wanted := 2 if _smoke else 3
	var samples: Array[float] = []
	var wall0 := Time.get_ticks_usec()
	var frames := 0
	for frame in wanted + 6:
		sim.step(1)
		frames += 1
		await process_frame
		var ms: float = sim.get_step_ms()
		if frame >= 2 and ms > 0.0:
			samples.append(ms)
			if samples.size() >= wanted:
				break
	var wall_ms := (Time.get_ticks_usec() - wall0) / 1000.0
	var ms_step := BenchMath.median(samples)
	var row := {
		"requested": n,
		"particles": sim.get_particle_count(),
		"backend_name": sim.get_backend(),
		"solver": sim.parameters.solver,
		"ms_per_step": ms_step,
		"particle_steps_per_s":
		sim.get_particle_count() * 1000.0 / ms_step if ms_step > 0 else -1.0,
		"samples": samples,
		"wall_ms_per_frame": wall_ms / frames,
		"dispatches_per_substep": sim.get_last_dispatches(),
	}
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
			var sim := FluidSimulation3D.new()
			sim.force_cpu = cpu
			sim.bounds = bounds
			sim.show_bounds = false
			sim.visible = false
			var spawner := ParticleSpawner3D.new()
			var regions: Array[AABB] = [column]
			spawner.regions = regions
			spawner.spacing = SPACING
			spawner.jitter = 0.05 * SPACING
			spawner.random_seed = 1
			sim.spawner = spawner
			var params := FluidParameters3D.preset(plan[0])
			params.substeps = 1
			sim.parameters = params
			sim.paused = true
			root.add_child(sim)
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
		"front": _front_3d(positions, SPACING),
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


func _front_3d(positions: PackedVector3Array, s: float) -> float:
	var front := 0.0
	for p in positions:
		if p.y < 3.0 * s and p.x > front:
			front = p.x
	return front + 0.5 * s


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
	var sim3 := FluidSimulation3D.new()
	var z0 := 0.5 * s * (1.0 - depth)
	sim3.bounds = AABB(Vector3(0.0, 0.0, z0), Vector3(TANK * A, TANK_H * A, depth * s))
	sim3.show_bounds = false
	sim3.visible = false
	var sp3 := ParticleSpawner3D.new()
	var regions3: Array[AABB] = [AABB(Vector3.ZERO, Vector3(A, 2.0 * A, s))]
	sp3.regions = regions3
	sp3.spacing = s
	var jitter := float(_args["column-jitter"]) * s
	var cpu: bool = _args["column-cpu"] == "true"
	sim3.force_cpu = cpu
	sp3.jitter = jitter
	sp3.random_seed = 1
	sim3.spawner = sp3
	sim3.parameters = p3
	sim3.paused = true
	root.add_child(sim3)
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
	var sim2 := FluidSimulation2D.new()
	sim2.bounds = Rect2(0, 0, TANK * A * CM, floor_y)
	sim2.show_bounds = false
	sim2.visible = false
	var sp2 := ParticleSpawner2D.new()
	var regions2: Array[Rect2] = [Rect2(0, floor_y - 2.0 * A * CM, A * CM, 2.0 * A * CM)]
	sp2.regions = regions2
	sp2.spacing = s * CM
	sp2.jitter = jitter * CM
	sim2.force_cpu = cpu
	sp2.random_seed = 1
	sim2.spawner = sp2
	sim2.parameters = p2
	sim2.paused = true
	root.add_child(sim2)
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
	var z3: Array[float] = [_front_3d(start3, s)]
	var z2: Array[float] = [_front_2d(start2, floor_y, s * CM) / CM]
	for frame in frames:
		sim3.step(1)
		sim2.step(1)
		await process_frame
		t.append((frame + 1) * frame_t)
		z3.append(_front_3d(sim3.get_positions(), s))
		z2.append(_front_2d(sim2.get_positions(), floor_y, s * CM) / CM)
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


func _front_2d(positions: PackedVector2Array, floor_y: float, s: float) -> float:
	var front := 0.0
	for p in positions:
		if p.y > floor_y - 3.0 * s and p.x > front:
			front = p.x
	return front + 0.5 * s
