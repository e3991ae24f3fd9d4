extends "res://tests/support/fluid_checks.gd"
## FluidSimulation3D on the GPU (lavapipe, so the counts stay small): the report's 3D bug (x, y
## and z through every buffer and pass), the GPU against its f64 CPU twin on a 3D dam break,
## stability, presets, bad input and the spawner. Every simulation is paused and advanced with
## step().

const SPACING := 0.025  # the 3D presets' spawn spacing (m)
const TANK := Vector3(0.8, 0.6, 0.3)


## A paused 3D simulation in the tree with the realtime preset, spawning `regions` at `spacing`.
func _make_sim_3d(
	regions: Array[AABB], spacing := SPACING, jitter := 0.1 * SPACING
) -> FluidSimulation3D:
	var sim := FluidSimulation3D.new()
	sim.parameters = FluidParameters3D.preset("realtime")
	sim.paused = true
	sim.bounds = AABB(Vector3.ZERO, TANK)
	var spawner := ParticleSpawner3D.new()
	spawner.regions = regions
	spawner.spacing = spacing
	spawner.jitter = jitter
	spawner.random_seed = 7
	sim.spawner = spawner
	add_child(sim)
	return sim


## The report's 3D failure was a CPU/GPU layout mismatch that garbled z. Particles 0.1 m apart
## with a jitter of 0.02 m (at least 0.06 m apart, beyond the 0.05 m smoothing radius: no
## neighbours, so no pressure) with distinct x, y and z, and distinct
## velocities per axis, go through spawn -> GPU -> every pass (the hash's reorder included) ->
## readback: with gravity off, each position must move by exactly v * dt per step, to f32
## rounding (5e-7 m at 1 m), and each velocity stay as it was, on each axis.
func test_distinct_xyz_survive_every_pass() -> void:
	for search in [0, 1]:
		var regions: Array[AABB] = [AABB(Vector3(0.1, 0.1, 0.05), Vector3(0.6, 0.4, 0.2))]
		var sim := _make_sim_3d(regions, 0.1, 0.02)
		sim.neighbour_search = search
		sim.parameters.gravity = Vector3.ZERO
		sim.parameters.viscosity_strength = 0.0
		sim.parameters.substeps = 1
		sim.spawner.initial_velocity = Vector3(0.3, -0.2, 0.1)
		sim.step(0)
		var start := sim.get_positions()
		assert_gt(start.size(), 8, "several particles")
		var label := "search %d: " % search
		var distinct := 0
		for p in start:
			if p.x != p.y and p.y != p.z and p.x != p.z:
				distinct += 1
		assert_eq(distinct, start.size(), label + "every spawned particle has distinct x, y, z")
		var steps := 3
		sim.step(steps)
		var dt: float = sim.parameters.time_step
		var moved := sim.get_positions()
		var velocities := sim.get_velocities()
		var worst := 0.0
		var worst_v := 0.0
		for i in start.size():
			var expected := start[i] + Vector3(0.3, -0.2, 0.1) * dt * steps
			worst = maxf(
				worst, (moved[i] - expected).abs()[(moved[i] - expected).abs().max_axis_index()]
			)
			worst_v = maxf(worst_v, velocities[i].distance_to(Vector3(0.3, -0.2, 0.1)))
		assert_lt(worst, 2e-6, label + "each axis moved by v dt (m)")
		assert_lt(worst_v, 1e-5, label + "each velocity kept (m/s)")
		print(
			(
				"  %sN=%d, position %s m, velocity %s m/s"
				% [label, start.size(), _sci(worst), _sci(worst_v)]
			)
		)
		sim.free()


## A 3D dam break on the GPU (f32) against the f64 CPU twin: the statistics agree after K steps
## of 1/120 s to the tolerances of 2D, scaled from its 6.4 px spacing to 0.025 m: mean density
## 0.5%, mean position per axis 0.004 m, the spread in z 0.004 m, kinetic energy 5%, front
## 0.008 m.
func test_dam_break_agrees_with_the_cpu_twin() -> void:
	var regions: Array[AABB] = [AABB(Vector3(0.01, 0.01, 0.01), Vector3(0.2, 0.3, 0.15))]
	var twins: Array[FluidSimulation3D] = []
	for backend in ["gpu", "cpu"]:
		var sim := _make_sim_3d(regions)
		sim.parameters.substeps = 1
		sim.force_cpu = backend == "cpu"
		sim.step(0)
		assert_eq(sim.get_backend(), backend)
		twins.append(sim)
	assert_gt(twins[0].get_particle_count(), 500)
	var done := 0
	for k in [10, 60]:
		for sim in twins:
			sim.step(k - done)
		done = k
		var g := _flow_stats(twins[0])
		var c := _flow_stats(twins[1])
		var label := "K=%d: " % k
		assert_almost_eq(g.mean_density, c.mean_density, 0.005 * c.mean_density, label + "density")
		for axis in 3:
			assert_almost_eq(
				g.centre[axis], c.centre[axis], 0.004, label + "mean position %d (m)" % axis
			)
		assert_almost_eq(_spread_z(twins[0]), _spread_z(twins[1]), 0.004, label + "spread in z (m)")
		assert_almost_eq(g.energy, c.energy, 0.05 * c.energy, label + "kinetic energy")
		assert_almost_eq(g.front, c.front, 0.008, label + "front (m)")
		print(
			(
				"  K=%d, N=%d: max divergence %s m; density %s rel, centre %s m, energy %s rel"
				% [
					k,
					twins[0].get_particle_count(),
					_sci(_max_distance(twins[0].get_positions(), twins[1].get_positions())),
					_sci(absf(g.mean_density / c.mean_density - 1.0)),
					_sci(g.centre.distance_to(c.centre)),
					_sci(absf(g.energy / c.energy - 1.0)),
				]
			)
		)
	assert_gt(
		twins[1].get_positions()[0].distance_to(twins[1].spawner.get_spawn_data()["positions"][0]),
		0.0
	)
	for sim in twins:
		sim.free()


## The standard deviation of z (m).
func _spread_z(sim: FluidSimulation3D) -> float:
	var positions := sim.get_positions()
	var mean := 0.0
	for p in positions:
		mean += p.z
	mean /= positions.size()
	var sum := 0.0
	for p in positions:
		sum += (p.z - mean) * (p.z - mean)
	return sqrt(sum / positions.size())


## A column collapses in the tank for 2 s: no NaN, everything inside the tank, nothing rejected,
## the top speed far below the clamp, the kinetic energy never above the potential energy the
## column started with, and the column spread along x.
func test_dam_break_is_stable() -> void:
	var regions: Array[AABB] = [AABB(Vector3(0.01, 0.01, 0.01), Vector3(0.25, 0.4, 0.28))]
	var sim := _make_sim_3d(regions)
	sim.step(0)
	var start := sim.get_positions()
	var g: float = -sim.parameters.gravity.y
	var potential := 0.0
	for p in start:
		potential += g * p.y
	potential /= start.size()
	var top_speed := 0.0
	var top_energy := 0.0
	for frame in 12:
		sim.step(10)
		top_speed = maxf(top_speed, _max_length(sim.get_velocities()))
		top_energy = maxf(top_energy, _mean_kinetic_energy(sim.get_velocities()))
	var positions := sim.get_positions()
	assert_eq(sim.get_failure(), "")
	assert_eq(_count_non_finite(positions) + _count_non_finite(sim.get_velocities()), 0, "finite")
	var outside := 0
	var grown := sim.bounds.grow(1e-4)
	var front := 0.0
	for p in positions:
		if not grown.has_point(p):
			outside += 1
		front = maxf(front, p.x)
	assert_eq(outside, 0, "inside the tank")
	assert_eq(await settled_rejected_count(sim), 0, "nothing rejected")
	assert_lt(top_speed, 0.3 * sim.parameters.max_speed, "top speed far below the clamp (m/s)")
	assert_lt(top_energy, potential, "kinetic energy below the starting potential energy")
	assert_gt(front, 0.5, "the surge crossed the tank (m)")
	print(
		(
			"  N=%d, top speed %.2f m/s, peak KE %.3f of PE %.3f, front %.3f m"
			% [start.size(), top_speed, top_energy, potential, front]
		)
	)
	sim.free()


## The presets load, differ, and a new node gets the realtime one in metres.
func test_presets_are_distinct_and_in_metres() -> void:
	var seen := {}
	for name in ["water", "realtime", "seed", "viscous"]:
		var p := FluidParameters3D.preset(name)
		assert_ne(p, null, name)
		assert_almost_eq(p.gravity.y, -9.8, 1e-6, name + " gravity (m/s^2)")
		assert_lt(p.smoothing_radius, 0.1, name + " smoothing radius in metres")
		seen[[p.solver, p.viscosity_strength, p.acceleration_scale, p.time_step]] = name
	assert_eq(seen.size(), 4, "four distinct presets")
	var sim := FluidSimulation3D.new()
	add_child(sim)
	assert_eq(sim.parameters.solver, 1, "a new node runs the position-based solver")
	sim.free()


## The shipped 3D presets (addons/sph_fluid/presets/3d/, written by tools/make_presets.gd) hold
## what FluidParameters3D.preset() makes, to the .tres parser's rounding (1e-12 relative).
func test_shipped_presets_equal_the_code() -> void:
	for name in ["water", "realtime", "seed", "viscous"]:
		var from_file := (
			load("res://addons/sph_fluid/presets/3d/%s.tres" % name) as FluidParameters3D
		)
		var from_code := FluidParameters3D.preset(name)
		assert_not_null(from_file, name)
		if from_file == null:
			continue
		for property in ClassDB.class_get_property_list("FluidParameters3D", true):
			if not property["usage"] & PROPERTY_USAGE_STORAGE:
				continue
			var x: Variant = from_file.get(property["name"])
			var y: Variant = from_code.get(property["name"])
			var same: bool = x == y
			if x is float and y is float:
				same = absf(x - y) <= 1e-12 * maxf(absf(x), absf(y))
			assert_true(same, "%s.%s: %s != %s" % [name, property["name"], x, y])


## Bad input is clamped with a message naming the parameter, and the node keeps running.
func test_bad_values_warn_and_run() -> void:
	var log := WarningLog.new()
	OS.add_logger(log)
	var regions: Array[AABB] = [AABB(Vector3(0.01, 0.01, 0.01), Vector3(0.1, 0.1, 0.1))]
	var sim := _make_sim_3d(regions)
	sim.parameters.smoothing_radius = -1.0
	sim.parameters.gravity = Vector3(0, NAN, 0)
	sim.step(2)
	OS.remove_logger(log)
	var text := log.joined()
	assert_true(text.contains("FluidParameters3D.smoothing_radius"), text)
	assert_true(text.contains("FluidParameters3D.gravity"), text)
	assert_eq(sim.get_failure(), "")
	assert_eq(_count_non_finite(sim.get_positions()), 0, "finite")
	sim.free()


## The spawner fills boxes on a grid, and refuses at once to spawn billions.
func test_spawner_counts_and_limits() -> void:
	var spawner := ParticleSpawner3D.new()
	spawner.regions = [AABB(Vector3.ZERO, Vector3(0.1, 0.2, 0.3))] as Array[AABB]
	spawner.spacing = 0.05
	spawner.jitter = 0.0
	var data: Dictionary = spawner.get_spawn_data()
	assert_eq(data["positions"].size(), 2 * 4 * 6, "2 x 4 x 6 grid points")
	assert_eq(data["velocities"].size(), data["positions"].size())
	spawner.spacing = 1e-5
	var started := Time.get_ticks_msec()
	var none: Dictionary = spawner.get_spawn_data()
	assert_eq(none["positions"].size(), 0, "nothing spawned")
	assert_lt(Time.get_ticks_msec() - started, 1000, "at once (ms)")
