extends "res://tests/support/fluid_checks.gd"
## FluidSimulation2D on the GPU (lavapipe in CI, so the counts stay small): physics sanity of a
## dam break, hash vs brute force, the MultiMesh written by the GPU, live parameters, the node's
## life cycle, bad input and edge counts.
##
## Every simulation here is `paused` and advanced with step(), so that physics frames of the
## runner cannot add steps behind the test's back; only the tests of `paused` itself unpause.

# --- dam break -------------------------------------------------------------------------------


func test_dam_break_stays_finite_bounded_and_settles() -> void:
	await check_dam_break("gpu")


# --- neighbour search ------------------------------------------------------------------------


## Hash and brute force give the same densities and accelerations for the same state: two
## simulations from the same jittered spawn at rest, one per search, take one substep. From rest
## the velocity after it is a dt (gravity, pressure and near pressure; viscosity is 0 between
## equal velocities), so a = v / dt is compared directly, not through positions. Only the order
## of the neighbour sums differs (u = 2^-24, the f32 unit roundoff; n the particle's neighbours):
## - density: two sums of n positive terms, each off by at most (n + 4) u of the sum (the order,
##   and a few roundings per term): |drho| <= 2 (n + 4) u rho.
## - acceleration: two sums of n pressure terms that mostly cancel, each off by (n + 4) u of
##   the sum of their magnitudes S; the pressures k (rho - rho0) carry the densities'
##   tolerances (large: rho - rho0 is small), sum_j |dW_ij| k (tol_i + tol_j) / 2, and a few
##   roundings of the velocity store, 4 u |a|. All over rho_i; S in f64 from the spawn.
func test_hash_and_brute_force_agree_on_densities_and_accelerations() -> void:
	var bounds := Rect2(0, 0, 300, 200)
	var regions: Array[Rect2] = [Rect2(2, 40, 160, 158)]
	var a := _make_sim(bounds, regions, WATER_SPACING, 1.5)
	var b := _make_sim(bounds, regions, WATER_SPACING, 1.5)
	for sim in [a, b]:
		sim.parameters.substeps = 1
	b.neighbour_search = 1  # BruteForce
	a.step(1)
	b.step(1)
	var spawn: PackedVector2Array = a.spawner.get_spawn_data()["positions"]
	var da := a.get_densities()
	var db := b.get_densities()
	var va := a.get_velocities()
	var vb := b.get_velocities()
	assert_gt(spawn.size(), 500)
	assert_eq(da.size(), spawn.size())
	assert_eq(db.size(), spawn.size())
	if da.size() != spawn.size() or db.size() != spawn.size():
		a.free()
		b.free()
		return
	var params := a.parameters
	var u := pow(2.0, -24.0)
	var dt: float = params.time_step
	var k: float = params.pressure_multiplier
	var kn: float = params.near_pressure_multiplier
	var rho0: float = params.target_density
	# Each particle's neighbours (f64 distances of the spawn) and density tolerances first: the
	# acceleration's tolerance takes its neighbours' ones.
	var neighbours: Array[PackedInt32Array] = []
	var tol_density := PackedFloat64Array()
	var tol_near := PackedFloat64Array()
	for i in spawn.size():
		var mine := PackedInt32Array()
		for j in spawn.size():
			if j != i and spawn[i].distance_to(spawn[j]) < H:
				mine.append(j)
		neighbours.append(mine)
		tol_density.append(2.0 * (mine.size() + 4) * u * da[i].x)
		tol_near.append(2.0 * (mine.size() + 4) * u * da[i].y)
	var worst_density := 0.0  # |drho| over its tolerance
	var worst_acceleration := 0.0  # |da| over its tolerance
	var largest_da := 0.0
	var zero := 0
	for i in spawn.size():
		if da[i].x <= 0.0:
			zero += 1
			continue
		worst_density = maxf(worst_density, absf(da[i].x - db[i].x) / tol_density[i])
		worst_density = maxf(worst_density, absf(da[i].y - db[i].y) / tol_near[i])
		var magnitudes := 0.0
		var from_density := 0.0
		var p_i := k * (da[i].x - rho0)
		var pn_i := kn * da[i].y
		for j in neighbours[i]:
			var d := spawn[i].distance_to(spawn[j])
			var d2w := absf(_spiky2_derivative(d, H))
			var d3w := absf(_spiky3_derivative(d, H))
			magnitudes += d2w * absf(p_i + k * (da[j].x - rho0)) / 2.0
			magnitudes += d3w * absf(pn_i + kn * da[j].y) / 2.0
			from_density += d2w * k * (tol_density[i] + tol_density[j]) / 2.0
			from_density += d3w * kn * (tol_near[i] + tol_near[j]) / 2.0
		var acceleration := vb[i] / dt
		var difference := (va[i] / dt).distance_to(acceleration)
		var n := neighbours[i].size()
		var tol := (
			(2.0 * (n + 4) * u * magnitudes + from_density) / da[i].x
			+ 4.0 * u * acceleration.length()
		)
		worst_acceleration = maxf(worst_acceleration, difference / tol)
		largest_da = maxf(largest_da, difference)
	assert_eq(zero, 0, "every particle counts itself at least")
	assert_lt(worst_density, 1.0, "densities: hash vs brute force, worst |drho| / its tolerance")
	assert_lt(worst_acceleration, 1.0, "accelerations: hash vs brute force, worst |da| / tolerance")
	print(
		(
			"  hash vs brute: N=%d, worst density %s of its tolerance, acceleration %s (%s px/s^2)"
			% [spawn.size(), _sci(worst_density), _sci(worst_acceleration), _sci(largest_da)]
		)
	)
	a.free()
	b.free()


## The densities are seed eq. 1 and 2 evaluated at the right positions, in id order: at rest,
## without gravity, the first substep predicts the spawn positions themselves, and an f64 sum
## over every pair in GDScript must match the GPU to f32 rounding (relative 1e-4).
func test_densities_match_kernel_sums_in_spawn_order() -> void:
	var sim := _make_sim(Rect2(0, 0, 200, 200), [Rect2(20, 20, 140, 120)], WATER_SPACING, 1.5)
	sim.parameters.gravity = Vector2.ZERO
	sim.parameters.substeps = 1
	sim.step(1)
	var spawn: PackedVector2Array = sim.spawner.get_spawn_data()["positions"]
	var densities := sim.get_densities()
	assert_eq(densities.size(), spawn.size())
	var mass: float = sim.parameters.particle_mass
	var worst := 0.0
	var worst_near := 0.0
	for i in mini(spawn.size(), densities.size()):
		var density := 0.0
		var near := 0.0
		for j in spawn.size():
			var d := spawn[i].distance_to(spawn[j])
			if d < H:
				density += _spiky2(d, H)
				near += _spiky3(d, H)
		worst = maxf(worst, absf(densities[i].x - mass * density) / (mass * density))
		worst_near = maxf(worst_near, absf(densities[i].y - mass * near) / (mass * near))
	assert_lt(worst, 1e-4, "density vs the f64 kernel sum, worst relative difference")
	assert_lt(worst_near, 1e-4, "near density vs the f64 kernel sum")
	print(
		(
			"  kernel sums: N=%d, worst relative density %s, near %s"
			% [spawn.size(), _sci(worst), _sci(worst_near)]
		)
	)
	sim.free()


# --- rendering -------------------------------------------------------------------------------


## The MultiMesh has one instance per particle, and the buffer the GPU writes holds the
## positions as the transforms' origins, the particle size as the scale and colours in [0, 1].
## Godot's own getters (which read the same buffer) must see the same, which checks the layout.
func test_multimesh_instances_follow_positions() -> void:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 120, 150)])
	sim.particle_size = 2.5
	sim.step(5)
	var positions := sim.get_positions()
	var n := positions.size()
	var mm := sim.get_multimesh()
	assert_not_null(mm)
	if mm == null:
		return
	assert_eq(mm.instance_count, n, "one instance per particle")
	assert_eq(mm.transform_format, MultiMesh.TRANSFORM_2D)
	assert_true(mm.use_colors)
	var buffer := RenderingServer.multimesh_get_buffer(mm.get_rid())
	assert_eq(buffer.size(), n * INSTANCE_FLOATS, "12 floats per instance")
	if buffer.size() != n * INSTANCE_FLOATS:
		return
	# The same bytes as the RenderingDevice buffer the compute pass writes.
	var rd := RenderingServer.get_rendering_device()
	var rd_buffer := RenderingServer.multimesh_get_buffer_rd_rid(mm.get_rid())
	var raw := rd.buffer_get_data(rd_buffer).to_float32_array()
	assert_eq(raw.slice(0, buffer.size()) == buffer, true, "multimesh_get_buffer reads the GPU")
	var wrong_origin := 0
	var wrong_basis := 0
	var bad_colour := 0
	# The instances are in slot order (the last step's sorted order), the positions in id order:
	# each origin must be one particle's position, each position one origin.
	var unmatched := {}
	for p in positions:
		unmatched[p] = unmatched.get(p, 0) + 1
	for i in n:
		var at := i * INSTANCE_FLOATS
		var origin := Vector2(buffer[at + 3], buffer[at + 7])
		if unmatched.get(origin, 0) == 0:
			wrong_origin += 1
		else:
			unmatched[origin] -= 1
		var basis := [buffer[at], buffer[at + 1], buffer[at + 4], buffer[at + 5]]
		if basis != [2.5, 0.0, 0.0, 2.5]:
			wrong_basis += 1
		for c in range(at + 8, at + 12):
			if not (buffer[c] >= 0.0 and buffer[c] <= 1.0):
				bad_colour += 1
	assert_eq(wrong_origin, 0, "origins equal get_positions() exactly (the same f32)")
	assert_eq(wrong_basis, 0, "scale particle_size, no rotation")
	assert_eq(bad_colour, 0, "colour channels in [0, 1]")
	# What Godot expects: a MultiMesh written by Godot itself, through its own setters, with the
	# same transforms and colours, must hold the very same buffer. (Not the getters of the
	# simulation's MultiMesh: in Godot 4.6, get_instance_transform_2d() on it returns zeros and
	# makes a CPU copy, which multimesh_get_buffer() returns from then on instead of what the
	# GPU writes; the drawing itself is not affected.)
	var reference := MultiMesh.new()
	reference.transform_format = MultiMesh.TRANSFORM_2D
	reference.use_colors = true
	reference.mesh = mm.mesh
	reference.instance_count = n
	for i in n:
		var at := i * INSTANCE_FLOATS
		var origin := Vector2(buffer[at + 3], buffer[at + 7])
		var scale := Transform2D(0.0, Vector2(2.5, 2.5), 0.0, origin)
		reference.set_instance_transform_2d(i, scale)
		var colour := Color(buffer[at + 8], buffer[at + 9], buffer[at + 10], buffer[at + 11])
		reference.set_instance_color(i, colour)
	var expected := RenderingServer.multimesh_get_buffer(reference.get_rid())
	assert_eq(expected.size(), buffer.size())
	var differ := 0
	for k in mini(expected.size(), buffer.size()):
		if expected[k] != buffer[k]:
			differ += 1
			if differ <= 3:
				fail_test("float %d: GPU %f, Godot %f" % [k, buffer[k], expected[k]])
	assert_eq(differ, 0, "the GPU wrote exactly what Godot's setters would have")
	# The layout itself, with a transform whose four basis entries differ.
	reference.set_instance_transform_2d(0, Transform2D(Vector2(1, 2), Vector2(3, 4), Vector2(5, 6)))
	var layout := RenderingServer.multimesh_get_buffer(reference.get_rid()).slice(0, 8)
	assert_eq(
		layout,
		PackedFloat32Array([1, 3, 0, 5, 2, 4, 0, 6]),
		"Godot's 2D layout: x.x, y.x, pad, origin.x, x.y, y.y, pad, origin.y"
	)
	reference = null
	mm = null
	sim.free()


# --- live parameters -------------------------------------------------------------------------


## Gravity turned sideways while running takes effect at the next frame, without a restart.
## Two identical simulations fall 10 frames; then B's gravity points +x for 12 frames more.
func test_gravity_change_applies_live_without_reset() -> void:
	var bounds := Rect2(0, 0, 300, 200)
	var regions: Array[Rect2] = [Rect2(80, 20, 120, 100)]
	var a := _make_sim(bounds, regions)
	var b := _make_sim(bounds, regions)
	a.step(10)
	b.step(10)
	var before := b.get_positions()
	b.parameters.gravity = Vector2(980, 0)
	a.step(1)
	b.step(1)
	var after := b.get_positions()
	var jump := 0.0
	for i in before.size():
		jump = maxf(jump, before[i].distance_to(after[i]))
	# A frame moves a particle by at most its speed (< ~300 px/s here) times 1/60 s; a restart
	# would put it back at its spawn point, 10 frames of fall (~14 px) away.
	assert_lt(jump, 6.0, "no particle jumped: the simulation went on, it did not respawn")
	a.step(11)
	b.step(11)
	var shift := _centroid(b.get_positions()).x - _centroid(a.get_positions()).x
	var vx := 0.0
	for v in b.get_velocities():
		vx += v.x
	vx /= maxi(b.get_particle_count(), 1)
	# Free fall sideways for 0.2 s is 0.5 g t^2 = 19.6 px and 196 px/s; the walls and the
	# pressure take part of it.
	assert_gt(shift, 5.0, "B's centroid moved +x relative to A (px)")
	assert_gt(vx, 30.0, "B flows +x (mean px/s)")
	print("  gravity sideways: centroid shift %.1f px, mean vx %.1f px/s" % [shift, vx])
	a.free()
	b.free()


## Viscosity changed live changes the flow: two identical dam breaks, one switched to 40x the
## viscosity after 5 frames, differ in kinetic energy 20 frames later.
func test_viscosity_change_applies_live() -> void:
	var bounds := Rect2(0, 0, 300, 200)
	var regions: Array[Rect2] = [Rect2(2, 20, 120, 178)]
	var a := _make_sim(bounds, regions)
	var b := _make_sim(bounds, regions)
	a.step(5)
	b.step(5)
	b.parameters.viscosity_strength = 20000.0
	a.step(20)
	b.step(20)
	var ke_a := _mean_kinetic_energy(a.get_velocities())
	var ke_b := _mean_kinetic_energy(b.get_velocities())
	assert_eq(_count_non_finite(b.get_velocities()), 0)
	assert_lt(ke_b, 0.8 * ke_a, "the more viscous flow has less kinetic energy")
	print("  viscosity 500 -> 20000 live: KE %.0f vs %.0f" % [ke_b, ke_a])
	a.free()
	b.free()


## The interaction point pulls the fluid live: with gravity off, a strong pull at the right of
## the block moves the block's centroid towards it.
func test_interaction_pulls_towards_the_point() -> void:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(40, 60, 80, 80)])
	sim.parameters.gravity = Vector2.ZERO
	sim.step(0)
	var start := _centroid(sim.get_positions())
	sim.interaction_point = Vector2(200, 100)
	sim.interaction_radius = 200.0
	sim.interaction_strength = 3000.0
	sim.step(10)
	var moved := _centroid(sim.get_positions()) - start
	# 3000 px/s^2 at the centre, about a third of it at the block: ~1000 px/s^2 for 1/6 s is
	# ~14 px; the pull must win by far over any drift (there is no other force here).
	assert_gt(moved.x, 5.0, "pulled towards +x (px)")
	assert_lt(absf(moved.y), 0.5 * moved.x, "mostly along the line to the point")
	print("  interaction: centroid moved %s px" % moved)
	sim.free()


## Bounds changed while running apply at the next step: every particle is inside the new,
## smaller tank right after it.
func test_bounds_shrunk_live_contain_the_particles() -> void:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 120, 150)])
	sim.step(3)
	var smaller := Rect2(20, 60, 80, 120)
	sim.bounds = smaller
	sim.step(1)
	assert_eq(_count_outside(sim.get_positions(), smaller, 1e-3), 0, "inside the new bounds")
	assert_eq(_count_non_finite(sim.get_velocities()), 0)
	sim.free()


## A new spawner while running restarts the simulation with the new particles.
func test_changing_the_spawner_restarts() -> void:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 120, 150)])
	sim.step(2)
	var before := sim.get_particle_count()
	var spawner := ParticleSpawner2D.new()
	spawner.regions = [Rect2(150, 20, 40, 40)]
	spawner.spacing = WATER_SPACING
	sim.spawner = spawner
	sim.step(0)
	assert_ne(sim.get_particle_count(), before)
	assert_eq(sim.get_particle_count(), spawner.get_spawn_data()["positions"].size())
	assert_eq(sim.get_positions(), spawner.get_spawn_data()["positions"], "the new spawn")
	sim.free()


## A spawner with spacing 0 and particle_count 0 fills its regions at the parameters'
## particle_spacing, the spacing their rest density assumes: a 64 x 64 px region at 8 px is an
## 8 x 8 grid, at 4 px a 16 x 16 one (and a new spawn, since the spawn changed).
func test_spawner_without_spacing_or_count_uses_the_parameters_spacing() -> void:
	var sim := _make_sim(Rect2(0, 0, 200, 200), [Rect2(20, 20, 64, 64)], 0.0, 0.0)
	sim.spawner.particle_count = 0
	for spacing in [8.0, 4.0]:
		sim.parameters.particle_spacing = spacing
		sim.step(0)
		var side := roundi(64.0 / spacing)
		assert_eq(sim.get_particle_count(), side * side, "a grid at %.0f px" % spacing)
		var positions := sim.get_positions()
		if positions.size() > 1:
			assert_almost_eq(positions[0].distance_to(positions[1]), spacing, 1e-4, "its spacing")
	sim.free()


## Unpaused, drawn frames go by and the GPU timestamps give a step time.
func test_step_time_is_measured() -> void:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 120, 150)])
	assert_eq(sim.get_step_ms(), -1.0, "unknown before the start")
	sim.paused = false
	# The timestamps arrive a few frames late: wait for them, up to 60 frames.
	var ms := -1.0
	for attempt in 60:
		await wait_physics_frames(1)
		ms = sim.get_step_ms()
		if ms > 0.0:
			break
	assert_gt(ms, 0.0, "a positive time per substep (ms)")
	assert_lt(ms, 1000.0, "and a sane one")
	print("  step time: %.3f ms per substep (lavapipe)" % ms)
	sim.free()


## `paused` stops the physics frames from stepping; step() still steps.
func test_paused_stops_physics_frames_but_not_step() -> void:
	var sim := _make_sim(Rect2(0, 0, 200, 200), [Rect2(20, 20, 60, 60)])
	sim.step(0)
	var spawn := sim.get_positions()
	await wait_physics_frames(3)
	assert_eq(sim.get_positions(), spawn, "paused: physics frames do not step")
	sim.step(1)
	assert_ne(sim.get_positions(), spawn, "step() steps while paused")
	var stepped := sim.get_positions()
	sim.paused = false
	await wait_physics_frames(3)
	assert_ne(sim.get_positions(), stepped, "unpaused: physics frames step")
	sim.free()


# --- life cycle ------------------------------------------------------------------------------


## A running simulation freed, then a new one made and run: the second works (the first left
## nothing behind that breaks it), and the GPU buffer memory returns to what it was.
func test_free_running_sim_then_new_one_works() -> void:
	var rd := RenderingServer.get_rendering_device()
	# The first simulation drawn makes the canvas renderer allocate buffers of its own, once:
	# measure the baseline after a first simulation came and went.
	var warm_up := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 120, 150)])
	warm_up.step(1)
	await wait_frames(2)
	warm_up.free()
	await wait_frames(4)
	var baseline := rd.get_memory_usage(RenderingDevice.MEMORY_BUFFERS)
	var first := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 120, 150)])
	first.step(3)
	await wait_frames(2)
	var n := first.get_particle_count()
	assert_gt(n, 0)
	var running_memory := rd.get_memory_usage(RenderingDevice.MEMORY_BUFFERS)
	# At least the positions, velocities, predicted positions (8 bytes each per particle) and
	# the 48-byte instances.
	assert_gt(running_memory - baseline, n * (3 * 8 + 48), "the simulation holds GPU buffers")
	first.free()
	# The device frees resources once the frames that used them are done.
	await wait_frames(4)
	var after_free := rd.get_memory_usage(RenderingDevice.MEMORY_BUFFERS)
	assert_eq(after_free, baseline, "every GPU buffer released (bytes)")
	print(
		"  buffer memory: %d before, %d running, %d freed" % [baseline, running_memory, after_free]
	)

	var second := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 120, 150)])
	second.step(3)
	assert_eq(second.get_failure(), "")
	assert_gt(second.get_particle_count(), 0)
	assert_eq(_count_non_finite(second.get_positions()), 0)
	assert_gt(_centroid(second.get_positions()).y, _centroid(_spawn_of(second)).y, "it falls")
	second.queue_free()
	await wait_frames(1)


func _spawn_of(sim: FluidSimulation2D) -> PackedVector2Array:
	return sim.spawner.get_spawn_data()["positions"]


## Leaving the tree stops the simulation (and frees its GPU state); entering again restarts it
## from the spawn.
func test_remove_from_tree_and_readd_restarts() -> void:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 120, 150)])
	sim.step(5)
	var n := sim.get_particle_count()
	assert_gt(n, 0)
	remove_child(sim)
	assert_eq(sim.get_particle_count(), 0, "stopped when out of the tree")
	assert_null(sim.get_multimesh(), "its MultiMesh released")
	assert_eq(sim.get_positions().size(), 0)
	await wait_frames(2)
	add_child(sim)
	sim.step(0)
	assert_eq(sim.get_particle_count(), n, "running again")
	assert_eq(sim.get_positions(), _spawn_of(sim), "restarted from the spawn")
	sim.step(3)
	assert_eq(_count_non_finite(sim.get_positions()), 0)
	assert_eq(sim.get_failure(), "")
	# reset() restarts in place too.
	sim.reset()
	assert_eq(sim.get_positions(), _spawn_of(sim), "reset() respawns")
	sim.free()


# --- bad input and edge counts ---------------------------------------------------------------


## A negative smoothing radius is clamped to its range's minimum (1 px) and a NaN gravity is
## replaced by the default (0, 980), each with a warning; the state stays finite.
func test_bad_parameters_are_clamped_with_warnings() -> void:
	var warning_log := WarningLog.new()
	OS.add_logger(warning_log)
	var sim := _make_sim(Rect2(0, 0, 200, 400), [Rect2(20, 20, 100, 60)])
	sim.parameters.smoothing_radius = -5.0
	sim.parameters.gravity = Vector2(NAN, 0.0)
	sim.step(10)
	OS.remove_logger(warning_log)
	var warnings := warning_log.joined()
	assert_has(warnings, "smoothing_radius", "warned about the smoothing radius")
	assert_has(warnings, "gravity", "warned about the gravity")
	assert_eq(sim.get_failure(), "")
	var positions := sim.get_positions()
	var velocities := sim.get_velocities()
	assert_gt(positions.size(), 0)
	assert_eq(_count_non_finite(positions) + _count_non_finite(velocities), 0, "finite state")
	# h = 1 px is below the spacing: every particle is alone, its density its own kernel value
	# 6 / (pi h^2) at h = 1, and it falls freely at 980 px/s^2: after 10 frames (1/6 s) its
	# velocity is (0, 163.3) (nothing reaches the floor 300 px below).
	var densities := sim.get_densities()
	var lone_density := 6.0 / PI
	var worst_density := 0.0
	var worst_velocity := 0.0
	for i in positions.size():
		worst_density = maxf(worst_density, absf(densities[i].x - lone_density))
		worst_velocity = maxf(worst_velocity, velocities[i].distance_to(Vector2(0, 980.0 / 6.0)))
	assert_lt(worst_density, 1e-4 * lone_density, "h clamped to exactly 1 px")
	assert_lt(worst_velocity, 0.05, "gravity replaced by (0, 980) px/s^2")
	sim.free()


## No particles at all (no regions): runs, draws and reads back empty arrays, without error.
func test_zero_particles_run() -> void:
	var sim := _make_sim(Rect2(0, 0, 200, 200), [])
	sim.step(5)
	assert_eq(sim.get_failure(), "")
	assert_eq(sim.get_particle_count(), 0)
	assert_eq(sim.get_positions().size(), 0)
	assert_eq(sim.get_velocities().size(), 0)
	assert_eq(sim.get_densities().size(), 0)
	var mm := sim.get_multimesh()
	assert_true(mm == null or mm.instance_count == 0, "nothing to draw")
	mm = null
	sim.paused = false
	await wait_physics_frames(2)
	await wait_frames(1)
	assert_eq(sim.get_particle_count(), 0)
	sim.free()


## One particle: alone (its density is its own kernel value 6 / (pi h^2)), it falls and lands
## inside the tank.
func test_one_particle_runs() -> void:
	var bounds := Rect2(0, 0, 100, 100)
	var sim := _make_sim(bounds, [Rect2(40, 10, 20, 20)], 0.0)
	sim.spawner.particle_count = 1
	sim.step(60)
	assert_eq(sim.get_failure(), "")
	assert_eq(sim.get_particle_count(), 1)
	var positions := sim.get_positions()
	assert_eq(positions.size(), 1)
	assert_eq(_count_non_finite(positions) + _count_non_finite(sim.get_velocities()), 0)
	assert_eq(_count_outside(positions, bounds, 1e-3), 0, "inside the tank")
	if positions.size() == 1:
		assert_almost_eq(positions[0].y, bounds.end.y, 1.0, "it fell to the floor in 1 s")
	var densities := sim.get_densities()
	if densities.size() == 1:
		assert_almost_eq(densities[0].x, 6.0 / (PI * H * H), 1e-7, "only itself in its density")
	sim.free()
