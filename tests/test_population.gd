extends "res://tests/support/fluid_checks.gd"
## The particle budget on both backends and in both dimensions: particles added and removed
## between steps (add_particles, remove_particles_in), the counts that add up (spawned + added -
## dropped - removed = live), the GPU's packed slots against its CPU twin particle by particle,
## the budget that drops what does not fit and takes particles again once room frees, the free
## slots drawn at scale 0, and bad input refused with nothing lost.

const BOUNDS_2D := Rect2(0, 0, 300, 200)
const REGION_2D := Rect2(2, 60, 150, 138)
const TANK_3D := Vector3(0.8, 0.6, 0.3)
const REGION_3D := AABB(Vector3(0.01, 0.01, 0.01), Vector3(0.2, 0.2, 0.2))
## New particles per add: a row above the water, spaced wider than the spawn spacing.
const ROW := 10


## A paused simulation of `dim` dimensions on the GPU or its CPU twin, with `preset` (2D: its
## near pressure replaced by `near_pressure` where that is not negative), its budget `extra`
## particles beyond the spawner's.
func _make(dim: int, cpu: bool, preset: String, extra: int, near_pressure := -1.0) -> Node:
	var sim: Node
	if dim == 2:
		sim = _make_sim(BOUNDS_2D, [REGION_2D])
		sim.parameters = FluidParameters2D.preset(preset)
		if near_pressure >= 0.0:
			sim.parameters.near_pressure_multiplier = near_pressure
	else:
		sim = FluidSimulation3D.new()
		sim.parameters = FluidParameters3D.preset(preset)
		sim.paused = true
		sim.bounds = AABB(Vector3.ZERO, TANK_3D)
		var spawner := ParticleSpawner3D.new()
		spawner.regions = [REGION_3D]
		spawner.spacing = 0.025
		spawner.jitter = 0.0025
		spawner.random_seed = 7
		sim.spawner = spawner
		add_child(sim)
	sim.force_cpu = cpu
	# The spawner's count is known before the start: the budget is set on the first step.
	sim.step(1)
	if extra > 0:
		sim.max_particles = sim.get_particle_count() + extra
		sim.step(1)
	return sim


## Row `n` of ROW particles above the water, falling: rows apart from each other (particles
## thrown into each other make the force solver's trajectories part far faster than f32's
## rounding does, and the GPU could no longer be held against its twin), three to a height.
func _add_row(sim: Node, dim: int, n := 0) -> void:
	if dim == 2:
		var positions := PackedVector2Array()
		var velocities := PackedVector2Array()
		for k in ROW:
			positions.append(Vector2(5.0 + 95.0 * (n % 3) + 9.0 * k, 20.0 + 12.0 * (n / 3)))
			velocities.append(Vector2(0.0, 50.0))
		sim.add_particles(positions, velocities)
	else:
		var positions := PackedVector3Array()
		var velocities := PackedVector3Array()
		for k in ROW:
			positions.append(Vector3(0.4 + 0.035 * k, 0.5 - 0.04 * (n / 3), 0.05 + 0.1 * (n % 3)))
			velocities.append(Vector3(0.0, -0.5, 0.0))
		sim.add_particles(positions, velocities)


## Removes the particles in a ball near the tank's lower corner, inside the water; returns the
## ids of the particles that were inside it (by the state read back just before).
func _remove_ball(sim: Node, dim: int) -> Array[int]:
	var ids: PackedInt64Array = sim.get_particle_ids()
	var positions: Variant = sim.get_positions()
	var inside: Array[int] = []
	if dim == 2:
		var circle := CircleShape2D.new()
		circle.radius = 20.0
		var centre := Vector2(40.0, 180.0)
		for i in ids.size():
			if positions[i].distance_to(centre) < circle.radius:
				inside.append(ids[i])
		sim.remove_particles_in(circle, Transform2D(0.0, centre))
	else:
		var sphere := SphereShape3D.new()
		sphere.radius = 0.06
		var centre := Vector3(0.07, 0.05, 0.11)
		for i in ids.size():
			if positions[i].distance_to(centre) < sphere.radius:
				inside.append(ids[i])
		sim.remove_particles_in(sphere, Transform3D(Basis(), centre))
	return inside


## The same script of adds and removals on `sim`: 12 frames, a row added in frames 1, 5 and 9,
## a ball removed in frames 3 and 7. Returns the ids removed and, per frame, whether the state
## read back (ids unique, as many as positions, none of the removed) was sound.
func _run_script(sim: Node, dim: int) -> Dictionary:
	var removed: Array[int] = []
	var problems: PackedStringArray = []
	for frame in 12:
		if frame % 4 == 1:
			_add_row(sim, dim, frame / 4)
		if frame % 4 == 3:
			removed.append_array(_remove_ball(sim, dim))
		sim.step(1)
		var ids: PackedInt64Array = sim.get_particle_ids()
		var unique := {}
		for id in ids:
			unique[id] = true
		if unique.size() != ids.size() or sim.get_positions().size() != ids.size():
			problems.append("frame %d: %d ids, %d unique" % [frame, ids.size(), unique.size()])
		for id in removed:
			if unique.has(id):
				problems.append("frame %d: removed id %d is back" % [frame, id])
	return {"removed": removed, "problems": problems}


## Every particle that was inside a removal shape is gone, every other one is there, the counts
## add up, and the GPU's survivors move as its CPU twin's do: a packing that swapped two
## particles' states, or lost or doubled one, would be far off.
func test_added_and_removed_particles_agree_with_the_cpu_twin() -> void:
	# The ids are compared exactly, so no particle may lie within the twins' drift of a ball's
	# surface when it is removed. With the water preset's kn one does (inside on the GPU only);
	# with 0.1.0's kn (3e7) none does.
	for c in [[2, "water", 1.0, 3e7], [2, "realtime", 0.05, -1.0], [3, "realtime", 0.002, -1.0]]:
		var dim: int = c[0]
		var label := "%dD %s" % [dim, c[1]]
		var runs := {}
		for cpu in [false, true]:
			var sim := _make(dim, cpu, c[1], 100, c[3])
			var spawned: int = sim.get_particle_count()
			var script := _run_script(sim, dim)
			var backend := "cpu" if cpu else "gpu"
			assert_eq(sim.get_backend(), backend, label)
			assert_eq(script.problems, PackedStringArray(), label + " " + backend + ": sound state")
			assert_gt(script.removed.size(), 10, label + ": the balls held particles")
			# The GPU's counts arrive a few frames late.
			await wait_frames(4)
			var counts: Dictionary = sim.get_particle_counts()
			var ids: PackedInt64Array = sim.get_particle_ids()
			assert_eq(counts.spawned, spawned, label + " " + backend)
			assert_eq(counts.added, 3 * ROW, label + " " + backend + ": added")
			assert_eq(counts.dropped, 0, label + " " + backend + ": within the budget")
			assert_eq(counts.removed, script.removed.size(), label + " " + backend + ": removed")
			assert_eq(
				counts.live, ids.size(), label + " " + backend + ": live = particles read back"
			)
			assert_eq(
				counts.spawned + counts.added - counts.dropped - counts.removed,
				counts.live,
				label + " " + backend + ": the counts add up"
			)
			runs[backend] = {
				"ids": ids, "positions": sim.get_positions(), "removed": script.removed
			}
			sim.free()
		var gpu: Dictionary = runs.gpu
		var cpu_run: Dictionary = runs.cpu
		assert_eq(gpu.removed, cpu_run.removed, label + ": the same particles removed")
		assert_eq(gpu.ids, cpu_run.ids, label + ": the same particles live")
		if gpu.ids == cpu_run.ids:
			var divergence := _max_distance(gpu.positions, cpu_run.positions)
			print(
				(
					"  %s: %d live, GPU vs CPU max divergence %s"
					% [label, gpu.ids.size(), _sci(divergence)]
				)
			)
			assert_lt(divergence, c[2], label + ": GPU against its CPU twin, by id")


## A budget 20 above the spawner's: 50 added give 20 more live and 30 dropped; after a removal
## frees room, the next adds take it again. On both backends and in both dimensions.
func test_a_full_budget_drops_and_takes_again_once_room_frees() -> void:
	for dim in [2, 3]:
		for cpu in [false, true]:
			var label := "%dD %s" % [dim, "cpu" if cpu else "gpu"]
			var sim := _make(dim, cpu, "realtime", 20)
			var spawned: int = sim.get_particle_count()
			for k in 5:
				_add_row(sim, dim, k)
			sim.step(1)
			await wait_frames(4)
			var counts: Dictionary = sim.get_particle_counts()
			assert_eq(counts.budget, spawned + 20, label + ": budget")
			assert_eq(counts.live, spawned + 20, label + ": full")
			assert_eq(counts.dropped, 30, label + ": dropped")
			var removed := _remove_ball(sim, dim).size()
			sim.step(1)
			# Below the first rows, which the new one would overlap.
			_add_row(sim, dim, 6)
			sim.step(1)
			await wait_frames(4)
			counts = sim.get_particle_counts()
			var taken := mini(ROW, removed)
			assert_eq(counts.live, spawned + 20 - removed + taken, label + ": room taken again")
			assert_eq(counts.dropped, 30 + ROW - taken, label + ": dropped after")
			assert_eq(sim.get_particle_ids().size(), counts.live, label + ": read back")
			sim.free()


## The MultiMesh holds the budget; its free slots are instances of scale 0 and its live ones
## are drawn at their positions.
func test_free_slots_are_drawn_at_scale_zero() -> void:
	for cpu in [false, true]:
		var sim := _make(2, cpu, "realtime", 40)
		var live: int = sim.get_particle_count()
		var multimesh: MultiMesh = sim.get_multimesh()
		assert_eq(multimesh.instance_count, live + 40, "one instance per slot of the budget")
		var buffer := RenderingServer.multimesh_get_buffer(multimesh.get_rid())
		var positions: PackedVector2Array = sim.get_positions()
		var drawn := 0
		var hidden := 0
		for i in multimesh.instance_count:
			var scale := buffer[i * INSTANCE_FLOATS]
			if scale > 0.0:
				drawn += 1
			elif buffer[i * INSTANCE_FLOATS + 5] == 0.0 and buffer[i * INSTANCE_FLOATS + 3] == 0.0:
				hidden += 1
		assert_eq(drawn, positions.size(), "live particles drawn")
		assert_eq(hidden, 40, "free slots at scale 0")
		sim.free()


## Bad input to add_particles and remove_particles_in: each an error naming the problem, and
## nothing added or removed; a budget below the spawner's is raised to it with a warning.
func test_bad_input_is_refused_with_nothing_lost() -> void:
	for cpu in [false, true]:
		var label := "cpu" if cpu else "gpu"
		var sim := _make(2, cpu, "realtime", 10)
		var live: int = sim.get_particle_count()
		var errors := WarningLog.new(Logger.ERROR_TYPE_ERROR)
		OS.add_logger(errors)
		var one := PackedVector2Array([Vector2(100, 50)])
		var nan := PackedVector2Array([Vector2(NAN, 50)])
		sim.add_particles(one, PackedVector2Array())
		sim.add_particles(nan, one)
		sim.add_particles(one, PackedVector2Array([Vector2(INF, 0)]))
		sim.add_particles(PackedVector2Array([Vector2(400, 50)]), one)
		sim.remove_particles_in(null, Transform2D())
		var polygon := ConvexPolygonShape2D.new()
		polygon.points = PackedVector2Array([Vector2(0, 0), Vector2(50, 0), Vector2(0, 50)])
		# Above the water: the CPU takes any shape but finds none inside.
		sim.remove_particles_in(polygon, Transform2D(0.0, Vector2(200, 5)))
		sim.step(1)
		await wait_frames(4)
		OS.remove_logger(errors)
		var text := errors.joined()
		for expected in [
			"1 positions and 0 velocities",
			"positions[0] is not finite",
			"velocities[0] is not finite",
			"positions[0] = ",
			"shape is null",
		]:
			assert_true(text.contains(expected), "%s: an error says '%s'" % [label, expected])
		if not cpu:
			assert_true(text.contains("polygon cannot remove"), "gpu: a polygon is refused")
		assert_eq(sim.get_particle_count(), live, label + ": nothing lost")
		assert_eq(sim.get_particle_counts().added, 0, label + ": nothing added")
		sim.free()

	var warnings := WarningLog.new()
	OS.add_logger(warnings)
	var small := _make(2, false, "realtime", 0)
	var spawned: int = small.get_particle_count()
	small.max_particles = 10
	small.step(1)
	OS.remove_logger(warnings)
	assert_true(
		warnings.joined().contains("max_particles = 10 is below"), "a warning names the budget"
	)
	assert_eq(small.get_particle_counts().budget, spawned, "the budget is the spawner's count")
	small.free()


## add_particles keeps new particles off the water and off each other unless asked: copies of 40
## of the water's particles, a fifth of a spacing off, and a second copy of a row in the same call
## are dropped and counted; the row itself, above the water, is added whole; with allow_overlap
## the copies go in too. On both backends and in both dimensions.
func test_added_particles_keep_off_the_water() -> void:
	for dim in [2, 3]:
		for cpu in [false, true]:
			var label := "%dD %s" % [dim, "cpu" if cpu else "gpu"]
			var sim := _make(dim, cpu, "realtime", 200)
			var spawned: int = sim.get_particle_count()
			var shift: float = 0.2 * sim.parameters.particle_spacing
			var water: Variant = sim.get_positions()
			var copies: Variant = water.slice(0, 40)
			var still: Variant = water.slice(0, 40)
			for i in copies.size():
				copies[i] += (Vector2(shift, 0.0) if dim == 2 else Vector3(shift, 0.0, 0.0))
				still[i] *= 0.0
			sim.add_particles(copies, still)
			_add_row(sim, dim)
			# The row twice in one call: the second copy lies on the first.
			var row: Variant = PackedVector2Array() if dim == 2 else PackedVector3Array()
			var row_velocities: Variant = row.duplicate()
			for k in ROW:
				var p: Variant = (
					Vector2(5.0 + 9.0 * k, 40.0)
					if dim == 2
					else Vector3(0.4 + 0.035 * k, 0.4, 0.25)
				)
				row.append(p)
				row_velocities.append(p * 0.0)
			sim.add_particles(row + row, row_velocities + row_velocities)
			sim.step(1)
			await wait_frames(4)
			var counts: Dictionary = sim.get_particle_counts()
			assert_eq(counts.added, 40 + 3 * ROW, label + ": asked for")
			assert_eq(counts.dropped, 40 + ROW, label + ": the copies and the second row dropped")
			assert_eq(counts.live, spawned + 2 * ROW, label + ": the rows added")
			assert_eq(sim.get_particle_ids().size(), counts.live, label + ": read back")
			sim.add_particles(copies, still, true)
			sim.step(1)
			await wait_frames(4)
			counts = sim.get_particle_counts()
			assert_eq(counts.live, spawned + 2 * ROW + 40, label + ": allow_overlap adds them all")
			sim.free()


## remove_outside_bounds: a dam break on a floor (a StaticBody2D) that reaches past the tank's
## right side runs over it and leaves, counted, on both backends alike; what stays is within a
## step of the bounds. With the walls closed, none leaves.
func test_open_bounds_let_a_dam_break_leave_over_the_side() -> void:
	var body := StaticBody2D.new()
	var floor_shape := CollisionShape2D.new()
	var floor_rect := RectangleShape2D.new()
	floor_rect.size = Vector2(400, 20)
	floor_shape.shape = floor_rect
	floor_shape.position = Vector2(150, BOUNDS_2D.end.y + 10)
	body.add_child(floor_shape)
	add_child(body)
	var fractions := {}
	for cpu in [false, true]:
		var left := []
		for open in [false, true]:
			var label := "%s open %s" % ["cpu" if cpu else "gpu", open]
			var sim := _make_sim(Rect2(0, 0, 200, 200), [Rect2(0, 60, 80, 140)])
			sim.parameters = FluidParameters2D.preset("realtime")
			sim.force_cpu = cpu
			sim.remove_outside_bounds = open
			var spawned := 0
			for frame in 90:
				sim.step(1)
				if frame == 0:
					spawned = sim.get_particle_count()
			await wait_frames(4)
			var counts: Dictionary = sim.get_particle_counts()
			var positions: PackedVector2Array = sim.get_positions()
			var reach: float = sim.parameters.max_speed * sim.parameters.time_step
			var far := 0
			for p in positions:
				if not Rect2(0, 0, 200, 200).grow(reach).has_point(p):
					far += 1
			assert_eq(far, 0, label + ": what stays is within a step of the bounds")
			assert_eq(counts.spawned, spawned, label)
			assert_eq(counts.live, positions.size(), label + ": live = particles read back")
			assert_eq(counts.spawned - counts.removed, counts.live, label + ": the counts add up")
			left.append(float(counts.removed) / spawned)
			sim.free()
		print(
			(
				"  %s: %.0f%% left over the open side in 1.5 s"
				% ["cpu" if cpu else "gpu", 100.0 * left[1]]
			)
		)
		assert_eq(left[0], 0.0, "closed bounds hold the water")
		assert_gt(left[1], 0.2, "open bounds: the water runs over the side")
		fractions[cpu] = left[1]
	assert_almost_eq(
		fractions[false], fractions[true], 0.05, "the GPU's share that left, as its twin's"
	)
	body.free()
