extends "res://tests/framework/test_case.gd"
## What the fluid tests share: making a paused simulation, state checks, and the dam break whose
## physical invariants must hold on either backend (tests/test_fluid_simulation_2d.gd runs it on
## the GPU, tests/headless/test_cpu_fallback.gd on the CPU fallback under --headless).

const WATER_SPACING := 6.4
const H := 16.0  # the water preset's smoothing radius (px)

## Floats per MultiMesh instance in Godot's TRANSFORM_2D + colour layout:
## [x.x, y.x, pad, origin.x, x.y, y.y, pad, origin.y, r, g, b, a].
const INSTANCE_FLOATS := 12


## Logs the engine's messages of one kind (warnings by default) while attached with
## OS.add_logger().
class WarningLog:
	extends Logger

	var messages: PackedStringArray = []
	var _kind: int
	var _mutex := Mutex.new()

	## Logs messages of `kind` (a Logger.ErrorType): warnings unless told otherwise.
	func _init(kind := ERROR_TYPE_WARNING) -> void:
		_kind = kind

	func _log_error(
		_function: String,
		_file: String,
		_line: int,
		code: String,
		rationale: String,
		_editor_notify: bool,
		error_type: int,
		_script_backtraces: Array[ScriptBacktrace]
	) -> void:
		if error_type == _kind:
			_mutex.lock()
			messages.append(rationale if rationale != "" else code)
			_mutex.unlock()

	func joined() -> String:
		_mutex.lock()
		var text := "\n".join(messages)
		_mutex.unlock()
		return text


## A paused simulation in the tree (not started yet: it starts on the first step()), with the
## water preset: the force-based solver whose reference checks most tests make (a new node's own
## default is the realtime preset, tested in test_presets.gd and test_position_based.gd).
func _make_sim(
	bounds: Rect2, regions: Array[Rect2], spacing := WATER_SPACING, jitter := 0.5
) -> FluidSimulation2D:
	var sim := FluidSimulation2D.new()
	sim.parameters = FluidParameters2D.preset("water")
	sim.paused = true
	sim.bounds = bounds
	var spawner := ParticleSpawner2D.new()
	spawner.regions = regions
	spawner.spacing = spacing
	spawner.jitter = jitter
	spawner.random_seed = 7
	sim.spawner = spawner
	add_child(sim)
	return sim


## The largest distance between the same particle's entries of two state arrays (2D or 3D).
func _max_distance(a: Variant, b: Variant) -> float:
	var worst := 0.0
	for i in a.size():
		worst = maxf(worst, a[i].distance_to(b[i]))
	return worst


## The largest length in `values` (the top speed of a velocity array, 2D or 3D).
func _max_length(values: Variant) -> float:
	var worst := 0.0
	for v in values:
		worst = maxf(worst, v.length())
	return worst


## The statistics of a flow that GPU-against-CPU checks compare once trajectories have parted:
## mean density, centre of mass, mean kinetic energy and the front (largest x), in 2D or 3D.
func _flow_stats(sim: Node) -> Dictionary:
	var positions: Variant = sim.get_positions()
	var densities: PackedVector2Array = sim.get_densities()
	var front := 0.0
	var mean_density := 0.0
	for i in positions.size():
		front = maxf(front, positions[i].x)
		mean_density += densities[i].x
	return {
		"mean_density": mean_density / positions.size(),
		"centre": _mean_position(positions),
		"energy": _mean_kinetic_energy(sim.get_velocities()),
		"front": front,
	}


## Two flows' statistics (from _flow_stats) agree: mean density within 0.5%, kinetic energy
## within 5%, centre of mass within `centre` and front within `front` (in 2D by default 1 px and
## 2 px, a third of the spacing; the 3D collider checks pass 0.005 m and 0.01 m).
func _assert_flows_agree(
	g: Dictionary, c: Dictionary, label: String, centre := 1.0, front := 2.0
) -> void:
	assert_almost_eq(g.mean_density, c.mean_density, 0.005 * c.mean_density, label + "density")
	assert_lt(g.centre.distance_to(c.centre), centre, label + "centre of mass")
	assert_almost_eq(g.energy, c.energy, 0.05 * c.energy, label + "kinetic energy")
	assert_almost_eq(g.front, c.front, front, label + "front")


## The number of particles whose position or velocity is NaN or infinite (2D or 3D).
func _count_non_finite(values: Variant) -> int:
	var bad := 0
	for v in values:
		if not v.is_finite():
			bad += 1
	return bad


## The number of positions outside `bounds` grown by `tolerance`.
func _count_outside(positions: PackedVector2Array, bounds: Rect2, tolerance: float) -> int:
	var grown := bounds.grow(tolerance)
	var outside := 0
	for p in positions:
		if p.x < grown.position.x or p.y < grown.position.y:
			outside += 1
		elif p.x > grown.end.x or p.y > grown.end.y:
			outside += 1
	return outside


## The mean of `values`.
func _mean(values: Array[float]) -> float:
	return values.reduce(func(a: float, b: float) -> float: return a + b, 0.0) / values.size()


## A floating body's shared checks (2D and 3D): `floated` of its height under the water line,
## half within 0.15 for a box of half the water's density (the CPU solver, given each push in
## the frame that made it, floats one within 0.05: core/tests/floating.rs; here the pushes
## arrive a few frames late, and where the box settles varies from run to run: 0.39 to 0.46 in
## 2D, 0.45 to 0.61 in 3D), and its top speed over `speeds` (one per physics frame) lower after
## frame 240 than in frames 20-80. Returns those two top speeds, [early, late], for the test's
## report.
func _assert_floats_and_settles(floated: float, speeds: Array[float]) -> Array[float]:
	var early: float = speeds.slice(20, 80).max()
	var late: float = speeds.slice(240).max()
	assert_almost_eq(floated, 0.5, 0.15, "the light box floats half under")
	assert_lt(late, early, "its motion settles")
	return [early, late]


## Mean kinetic energy per particle (mass 1): 0.5 |v|^2, in (units/s)^2 (2D or 3D).
func _mean_kinetic_energy(velocities: Variant) -> float:
	var sum := 0.0
	for v in velocities:
		sum += 0.5 * v.length_squared()
	return sum / maxi(velocities.size(), 1)


func _sci(value: float) -> String:
	return String.num_scientific(value)


func _centroid(positions: PackedVector2Array) -> Vector2:
	var sum := Vector2.ZERO
	for p in positions:
		sum += p
	return sum / maxi(positions.size(), 1)


## The mean position of a 2D or 3D state (a Vector2 or a Vector3, as the array holds).
func _mean_position(positions: Variant) -> Variant:
	var sum: Variant = Vector3.ZERO if positions is PackedVector3Array else Vector2.ZERO
	for p in positions:
		sum += p
	return sum / maxi(positions.size(), 1)


## The 2D density kernel of seed eq. 1 (common.glsl's spiky2), in f64.
func _spiky2(d: float, h: float) -> float:
	var v := maxf(h - d, 0.0)
	return 6.0 * v * v / (PI * pow(h, 4.0))


func _spiky3(d: float, h: float) -> float:
	var v := maxf(h - d, 0.0)
	return 10.0 * v * v * v / (PI * pow(h, 5.0))


## d/dd of spiky2 and spiky3 (common.glsl's, the pressure and near-pressure terms of eq. 5).
func _spiky2_derivative(d: float, h: float) -> float:
	return -12.0 * maxf(h - d, 0.0) / (PI * pow(h, 4.0))


func _spiky3_derivative(d: float, h: float) -> float:
	var v := maxf(h - d, 0.0)
	return -30.0 * v * v / (PI * pow(h, 5.0))


## A water column of 1680 particles (35 x 48 at 6.4 px) collapses in a 420 x 320 px tank for
## 240 frames = 4800 substeps = 4 s simulated. Checked every 10 frames: no NaN/Inf, every
## particle inside the tank, the top speed far below the clamp and the kinetic energy never above
## the potential energy the column started with (the integrate pass's clamps and rejections
## make the first two hold by construction; these two and no rejected step are what a stable run
## shows). At the end: interior density near the rest density, and the kinetic energy well below
## the collapse peak.
func check_dam_break(backend: String) -> void:
	var bounds := Rect2(0, 0, 420, 320)
	var sim := _make_sim(bounds, [Rect2(2, 12, 224, 307)])
	sim.force_cpu = backend == "cpu"
	sim.step(0)
	var n := sim.get_particle_count()
	assert_between(n, 1500, 2500, "a dam break of 1500-2500 particles")
	assert_eq(sim.get_backend(), backend)
	var target: float = sim.parameters.target_density
	var energies: PackedFloat64Array = []
	var non_finite := 0
	var outside := 0
	var potential := 0.0
	for p in sim.get_positions():
		potential += sim.parameters.gravity.y * (bounds.end.y - p.y)
	potential /= n
	var top_speed := 0.0
	var top_energy := 0.0
	var started := Time.get_ticks_msec()
	for chunk in 24:
		sim.step(10)
		var positions := sim.get_positions()
		var velocities := sim.get_velocities()
		non_finite += _count_non_finite(positions) + _count_non_finite(velocities)
		outside += _count_outside(positions, bounds, 1e-3)
		energies.append(_mean_kinetic_energy(velocities))
		top_energy = maxf(top_energy, energies[-1])
		for v in velocities:
			top_speed = maxf(top_speed, v.length())
	var elapsed_s := (Time.get_ticks_msec() - started) / 1000.0
	assert_eq(sim.get_failure(), "")
	assert_eq(await settled_rejected_count(sim), 0, "no step rejected")
	# A 300 px column falls at most sqrt(2 g H) = 770 px/s; splashes reach about twice that.
	assert_lt(top_speed, 0.3 * sim.parameters.max_speed, "top speed far below the clamp (px/s)")
	assert_lt(top_energy, potential, "mean kinetic energy below the starting potential energy")
	assert_eq(non_finite, 0, "no NaN/Inf in any position or velocity, at any check")
	assert_eq(outside, 0, "every particle inside the tank (1e-3 px) at every check")

	# Interior: more than 2h from the walls and below the settled surface by 2h, where a particle
	# has a full neighbourhood. The surface of a fluid at rest is where N particles of spacing^2
	# each fill the tank's width from the floor.
	var surface_y := bounds.end.y - n * WATER_SPACING * WATER_SPACING / bounds.size.x
	var interior := Rect2(
		Vector2(bounds.position.x + 2.0 * H, surface_y + 2.0 * H),
		Vector2(bounds.size.x - 4.0 * H, bounds.end.y - 2.0 * H - (surface_y + 2.0 * H))
	)
	var positions := sim.get_positions()
	var densities := sim.get_densities()
	var interior_sum := 0.0
	var interior_count := 0
	for i in positions.size():
		if interior.has_point(positions[i]):
			interior_sum += densities[i].x
			interior_count += 1
	assert_gt(interior_count, 200, "enough interior particles to average")
	var interior_mean := interior_sum / maxi(interior_count, 1)
	# The water preset settles 1.6-1.8% below rho0 (its near pressure acts as a background
	# pressure, see FluidParams::water), and after 4 s the tank still sloshes a little, which
	# changes the hydrostatic column by about 1%: 4% covers both with a margin, while a broken
	# pressure (no incompressibility, or a kernel off by a factor) misses it by far.
	assert_almost_eq(interior_mean, target, 0.04 * target, "interior mean density near rho0")

	# Energy: the collapse peaks in the first second (frames 0-60); the last 0.5 s (frames
	# 210-240) must hold at most a fifth of that peak: viscosity and the wall damping drain it.
	var peak := 0.0
	for k in 6:
		peak = maxf(peak, energies[k])
	var late := (energies[21] + energies[22] + energies[23]) / 3.0
	assert_gt(peak, 1000.0, "the column did collapse (mean KE per particle, (px/s)^2)")
	assert_lt(late, peak / 5.0, "kinetic energy decays once settled")
	print(
		(
			(
				"  dam break (%s): N=%d, %.1f s for 240 frames; top speed %.0f px/s, top KE %.2f"
				+ " of the potential; interior %d particles, mean density %.5f"
				+ " (target %.5f, %+.2f%%); KE peak %.0f, late %.0f (ratio %.1f)"
			)
			% [
				backend,
				n,
				elapsed_s,
				top_speed,
				top_energy / potential,
				interior_count,
				interior_mean,
				target,
				100.0 * (interior_mean / target - 1.0),
				peak,
				late,
				peak / maxf(late, 1e-9)
			]
		)
	)
	print("  KE per 10 frames: ", energies)
	sim.free()


## The rejected count once the statistics of every step so far have come back: the GPU's arrive
## without a stall, a few rendered frames late.
func settled_rejected_count(sim: Node) -> int:
	await wait_frames(5)
	return sim.get_rejected_count()


## The invariants any run must keep, however extreme its settings: no failure, no NaN/Inf, every
## particle inside the bounds, no speed above max_speed, mean kinetic energy at most
## 0.5 max_speed^2. The clamps and the rejection of non-finite states make these hold by
## construction; a broken step shows in settled_rejected_count() instead. Returns the numbers
## worth printing.
func check_sound_state(sim: FluidSimulation2D, label: String) -> Dictionary:
	var positions := sim.get_positions()
	var velocities := sim.get_velocities()
	var max_speed: float = sim.parameters.max_speed
	var top := 0.0
	for v in velocities:
		top = maxf(top, v.length())
	var energy := _mean_kinetic_energy(velocities)
	assert_eq(sim.get_failure(), "", label + ": no failure")
	assert_eq(
		_count_non_finite(positions) + _count_non_finite(velocities), 0, label + ": no NaN/Inf"
	)
	assert_eq(_count_outside(positions, sim.bounds.abs(), 1e-3), 0, label + ": inside the bounds")
	assert_lt(top, max_speed * (1.0 + 1e-5), label + ": no speed above max_speed (px/s)")
	# (All at the speed limit would be 0.5 max_speed^2, to f32 rounding.)
	var energy_cap := 0.5 * max_speed * max_speed * (1.0 + 1e-5)
	assert_lt(energy, energy_cap, label + ": mean KE at most 0.5 max_speed^2")
	return {
		"n": positions.size(),
		"top": top,
		"ke": energy,
		"rejected": sim.get_rejected_count(),
	}
