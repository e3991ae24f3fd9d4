extends "res://tests/support/fluid_checks.gd"
## Gameplay asks the water (FluidSimulation2D/3D's queries over the coarse field), on the GPU
## and on the CPU: a settled pool's fill and surface, a dam break's velocities against the
## particles' own, queries outside the bounds, and the node's parent frame.

const TANK := Rect2(0, 0, 400, 300)
## Where the node sits in its parent: every query is in the parent's coordinates.
const OFFSET := Vector2(120, -40)


## A realtime pool of `region` in TANK, offset by OFFSET, on the CPU or the GPU.
func _pool(regions: Array[Rect2], cpu: bool) -> FluidSimulation2D:
	var sim := _make_sim(TANK, regions)
	sim.parameters = FluidParameters2D.preset("realtime")
	sim.force_cpu = cpu
	sim.position = OFFSET
	return sim


## Asks for the field, runs `frames` frames, and waits for the last one's field to come back
## (the GPU's arrives a few rendered frames later).
func _settle_with_field(sim: FluidSimulation2D, frames: int) -> void:
	sim.sample_fill(Vector2.ZERO)
	sim.step(frames)
	for attempt in 10:
		await wait_process_frames(1)
	assert_true(sim.is_field_ready(), "the field arrived")


## The mean height (local y) of the highest particle of each 8 px column over x in [from, to]:
## the pool's top layer.
func _top_layer(positions: PackedVector2Array, from: float, to: float) -> float:
	var tops := {}
	for p in positions:
		if p.x >= from and p.x < to:
			var column := int(p.x / 8.0)
			tops[column] = minf(tops.get(column, INF), p.y)
	var sum := 0.0
	for y in tops.values():
		sum += y
	return sum / tops.size()


## A settled pool: full at mid-depth, empty above, and the surface where the top layer is.
func test_a_settled_pool_is_full_below_its_surface() -> void:
	for cpu in [false, true]:
		var label := "cpu" if cpu else "gpu"
		var sim := _pool([Rect2(2, 150, 396, 148)], cpu)
		await _settle_with_field(sim, 120)
		assert_eq(sim.get_backend(), label)
		var h: float = sim.parameters.smoothing_radius
		var positions := sim.get_positions()
		var worst_fill := 1.0
		var worst_surface := 0.0
		for x in [40.0, 120.0, 200.0, 280.0, 360.0]:
			var top := _top_layer(positions, x - 16.0, x + 16.0)
			var mid := Vector2(x, 0.5 * (top + TANK.end.y)) + OFFSET
			worst_fill = minf(worst_fill, sim.sample_fill(mid))
			assert_true(
				sim.is_submerged(mid), "%s: submerged at mid-depth at x = %.0f" % [label, x]
			)
			var above := Vector2(x, top - 2.0 * h) + OFFSET
			# The particles' shares reach half a cell past them: a trace, not water.
			assert_lt(sim.sample_fill(above), 0.01, "%s: no water two cells above the top" % label)
			assert_false(sim.is_submerged(above))
			var surface := sim.get_surface_height(x + OFFSET.x) - OFFSET.y
			worst_surface = maxf(worst_surface, absf(surface - top))
		print(
			(
				"  %s pool: lowest mid-depth fill %.3f, surface off by %.1f px"
				% [label, worst_fill, worst_surface]
			)
		)
		assert_gt(worst_fill, 0.9, label + ": full at mid-depth")
		# Cells are at most one smoothing radius high.
		assert_lt(worst_surface, h, label + ": the surface within one cell of the top layer")
		sim.free()


## A dam break in motion: in every full cell, the field's velocity at the cell's centre is the
## mean velocity of the particles in it (the GPU's sums against its full readback) within 10%.
func test_a_dam_break_flows_as_its_particles() -> void:
	for cpu in [false, true]:
		var label := "cpu" if cpu else "gpu"
		var sim := _pool([Rect2(2, 40, 150, 256)], cpu)
		await _settle_with_field(sim, 30)
		var h: float = sim.parameters.smoothing_radius
		var spacing: float = sim.parameters.particle_spacing
		var cells := Vector2i(ceili(TANK.size.x / h), ceili(TANK.size.y / h))
		var cell := TANK.size / Vector2(cells)
		var rest := cell.x * cell.y / (spacing * spacing)
		var counts := {}
		var sums := {}
		var positions := sim.get_positions()
		var velocities := sim.get_velocities()
		for i in positions.size():
			var c := Vector2i((positions[i] / cell).floor()).clamp(
				Vector2i.ZERO, cells - Vector2i.ONE
			)
			counts[c] = counts.get(c, 0) + 1
			sums[c] = sums.get(c, Vector2.ZERO) + velocities[i]
		var checked := 0
		var worst := 0.0
		for c in counts:
			var mean: Vector2 = sums[c] / counts[c]
			if counts[c] < rest or mean.length() < 20.0:
				continue
			var centre := (Vector2(c) + Vector2(0.5, 0.5)) * cell + OFFSET
			var error := sim.sample_velocity(centre).distance_to(mean) / mean.length()
			worst = maxf(worst, error)
			checked += 1
		print(
			(
				"  %s dam break: %d full moving cells, worst velocity error %.4f"
				% [label, checked, worst]
			)
		)
		assert_gt(checked, 10, label + ": full cells that move")
		assert_lt(worst, 0.1, label + ": the field's velocity is its particles' mean")
		sim.free()


## Outside the bounds every query answers 0 (false), whatever the point, and nothing errors.
func test_queries_outside_the_bounds_answer_nothing() -> void:
	for cpu in [false, true]:
		var sim := _pool([Rect2(2, 150, 396, 148)], cpu)
		await _settle_with_field(sim, 10)
		for p in [Vector2(-10, 200), Vector2(200, 400), Vector2(NAN, 200), Vector2(INF, 0)]:
			assert_eq(sim.sample_fill(p + OFFSET), 0.0)
			assert_eq(sim.sample_velocity(p + OFFSET), Vector2.ZERO)
			assert_false(sim.is_submerged(p + OFFSET))
		assert_eq(sim.get_surface_height(-50.0), 0.0)
		assert_eq(sim.get_surface_height(NAN), 0.0)
		sim.free()


## The 3D node's pool on the GPU and the CPU: full at mid-depth, empty above, and the surface
## where the water's top is.
func test_a_settled_pool_3d() -> void:
	for cpu in [false, true]:
		var label := "cpu" if cpu else "gpu"
		var sim := FluidSimulation3D.new()
		sim.parameters = FluidParameters3D.preset("realtime")
		sim.paused = true
		sim.force_cpu = cpu
		sim.bounds = AABB(Vector3.ZERO, Vector3(0.4, 0.5, 0.2))
		var spawner := ParticleSpawner3D.new()
		spawner.regions = [AABB(Vector3.ZERO, Vector3(0.4, 0.2, 0.2))]
		spawner.jitter = 0.3
		sim.spawner = spawner
		add_child(sim)
		sim.step(90)
		# A query keeps the field on for a second of wall time, which 90 CPU frames can outlast:
		# ask again before the frames that build the field read here.
		sim.sample_fill(Vector3.ZERO)
		sim.step(2)
		for attempt in 10:
			await wait_process_frames(1)
		var top := -INF
		for p in sim.get_positions():
			top = maxf(top, p.y)
		var h: float = sim.parameters.smoothing_radius
		var fill := sim.sample_fill(Vector3(0.2, 0.5 * top, 0.1))
		var surface := sim.get_surface_height(0.2, 0.1)
		print(
			(
				"  %s 3D pool: mid-depth fill %.3f, surface %.3f m, top particle %.3f m"
				% [label, fill, surface, top]
			)
		)
		assert_gt(fill, 0.9, label + ": full at mid-depth")
		assert_lt(sim.sample_fill(Vector3(0.2, top + 2.0 * h, 0.1)), 0.01, label + ": empty above")
		assert_lt(absf(surface - top), h, label + ": the surface within one cell of the top")
		sim.free()


## A character of half the water's density with FluidBuoyancy2D, let go with its bottom just
## above a pool (its own script's gravity and move_and_slide): it sinks less than its height
## below the surface, comes back up to float at it, and enters the water once. The surface is
## read beside the body: the water it displaces is not in its own column.
func test_a_character_floats_in_the_pool() -> void:
	for cpu in [false, true]:
		var label := "cpu" if cpu else "gpu"
		var sim := _pool([Rect2(2, 150, 396, 148)], cpu)
		sim.max_ticks_per_frame = 8
		sim.frame_budget_ms = 1000.0
		await _settle_with_field(sim, 60)
		var x := 200.0 + OFFSET.x
		var surface := _level_beside(sim, x)
		var size := Vector2(20, 30)
		var body := CharacterBody2D.new()
		var shape := CollisionShape2D.new()
		shape.shape = RectangleShape2D.new()
		shape.shape.size = size
		body.add_child(shape)
		body.position = Vector2(x, surface - 0.5 * size.y - 4.0)
		var buoyancy := FluidBuoyancy2D.new()
		buoyancy.fluid = sim
		buoyancy.density = 0.5 * sim.water_density
		body.add_child(buoyancy)
		add_child(body)
		var entered := [0]
		buoyancy.entered_fluid.connect(func() -> void: entered[0] += 1)
		sim.paused = false
		var deepest := -INF
		var late: Array[float] = []
		for frame in 240:
			await wait_physics_frames(1)
			body.velocity += body.get_gravity() * get_physics_process_delta_time()
			body.move_and_slide()
			deepest = maxf(deepest, body.position.y - surface)
			if frame >= 180:
				late.append(body.position.y - _level_beside(sim, x))
		sim.paused = true
		var floated := _mean(late)
		print(
			(
				"  %s character: sank %.1f px at most, floats %.1f px under the surface, entered %d time(s)"
				% [label, deepest, floated, entered[0]]
			)
		)
		assert_lt(deepest, size.y, label + ": sinks less than its height")
		assert_between(floated, -0.5 * size.y, 0.5 * size.y, label + ": floats at the surface")
		assert_eq(entered[0], 1, label + ": entered_fluid once")
		assert_true(buoyancy.is_in_fluid())
		body.free()
		sim.free()


## The water's surface 40 px either side of `x` (parent coordinates), averaged.
func _level_beside(sim: FluidSimulation2D, x: float) -> float:
	return 0.5 * (sim.get_surface_height(x - 40.0) + sim.get_surface_height(x + 40.0))
