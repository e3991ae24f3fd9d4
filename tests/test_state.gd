extends "res://tests/support/fluid_checks.gd"
## Save and restore on both backends and in both dimensions: a state taken with get_state(),
## saved with ResourceSaver (.tres and .res, under user://), loaded into a fresh node with
## set_state() continues as the run that was never saved (on the CPU bit for bit, on the GPU
## within f32's rounding), with particles added and removed before and after; and states of
## another setup or malformed are refused with an error naming the problem, changing nothing.

const BOUNDS_2D := Rect2(0, 0, 300, 200)
const REGION_2D := Rect2(2, 60, 150, 138)
const TANK_3D := Vector3(0.8, 0.6, 0.3)
const REGION_3D := AABB(Vector3(0.01, 0.01, 0.01), Vector3(0.2, 0.2, 0.2))
## The budget, beyond the spawner's particles (about 500) and those added.
const BUDGET := 700
## Frames before the state is taken, and after.
const BEFORE := 12
const AFTER := 20


## A paused node of `dim` dimensions on the GPU or the CPU, with `preset` (adaptive substeps on
## or off) and a budget of BUDGET (`budget` where given); not started (it starts on the first
## step() or set_state()).
func _make(
	dim: int, cpu: bool, preset: String, adaptive: bool, region: Variant = null, budget := BUDGET
) -> Node:
	var sim: Node
	if dim == 2:
		sim = FluidSimulation2D.new()
		sim.parameters = FluidParameters2D.preset(preset)
		sim.bounds = BOUNDS_2D
		var spawner := ParticleSpawner2D.new()
		spawner.regions = [REGION_2D if region == null else region]
		spawner.jitter = 0.5
		spawner.random_seed = 7
		sim.spawner = spawner
	else:
		sim = FluidSimulation3D.new()
		sim.parameters = FluidParameters3D.preset(preset)
		sim.bounds = AABB(Vector3.ZERO, TANK_3D)
		var spawner := ParticleSpawner3D.new()
		spawner.regions = [REGION_3D if region == null else region]
		spawner.jitter = 0.1 * sim.parameters.particle_spacing
		spawner.random_seed = 7
		sim.spawner = spawner
	sim.parameters.adaptive_substeps = adaptive
	if adaptive:
		# The substeps planned from the last frame's top speed (time_step no longer binds).
		sim.parameters.time_step = 1.0 / 60.0
		sim.parameters.cfl_number = 0.1
	sim.paused = true
	sim.force_cpu = cpu
	add_child(sim)
	sim.max_particles = budget
	return sim


## A row of particles above the water, falling (in 2D each at the top: the row before has fallen
## below it by then).
func _add_row(sim: Node, dim: int, n: int) -> void:
	if dim == 2:
		var positions := PackedVector2Array()
		var velocities := PackedVector2Array()
		for k in 8:
			positions.append(Vector2(170.0 + 13.0 * k, 20.0))
			velocities.append(Vector2(0.0, 40.0))
		sim.add_particles(positions, velocities)
	else:
		var positions := PackedVector3Array()
		var velocities := PackedVector3Array()
		for k in 8:
			positions.append(Vector3(0.4 + 0.035 * k, 0.5 - 0.05 * n, 0.15))
			velocities.append(Vector3(0.0, -0.4, 0.0))
		sim.add_particles(positions, velocities)


## Removes the particles in a ball in the water's lower corner.
func _remove_ball(sim: Node, dim: int) -> void:
	if dim == 2:
		var circle := CircleShape2D.new()
		circle.radius = 20.0
		sim.remove_particles_in(circle, Transform2D(0.0, Vector2(40.0, 180.0)))
	else:
		var sphere := SphereShape3D.new()
		sphere.radius = 0.06
		sim.remove_particles_in(sphere, Transform3D(Basis(), Vector3(0.07, 0.05, 0.11)))


## `frames` frames of `sim` with a row added in the second and a ball removed in the fifth
## (particles come and go on both sides of a save).
func _run(sim: Node, dim: int, frames: int, n: int) -> void:
	for frame in frames:
		if frame == 1:
			_add_row(sim, dim, n)
		if frame == 4:
			_remove_ball(sim, dim)
		sim.step(1)


## The state's arrays and counts, for comparing two states exactly.
func _exact(state: Resource) -> Array:
	return [
		state.positions,
		state.velocities,
		state.ids,
		state.next_id,
		[state.spawned, state.added, state.dropped, state.removed],
		state.simulated_time,
		state.steps,
	]


## Where two states' _exact() lists first differ ("" where they are the same bits), so that a
## failure names the entry instead of printing both arrays.
func _difference(a: Resource, b: Resource) -> String:
	var names := ["positions", "velocities", "ids", "next_id", "counts", "simulated_time", "steps"]
	var x := _exact(a)
	var y := _exact(b)
	for k in x.size():
		if typeof(x[k]) != typeof(y[k]) or x[k] != y[k]:
			if x[k] is PackedFloat64Array or x[k] is PackedInt64Array:
				if x[k].size() != y[k].size():
					return "%s: %d entries against %d" % [names[k], x[k].size(), y[k].size()]
				for i in x[k].size():
					if x[k][i] != y[k][i]:
						return "%s[%d]: %s against %s" % [names[k], i, x[k][i], y[k][i]]
			return "%s: %s against %s" % [names[k], x[k], y[k]]
	return ""


## The largest difference between two arrays of numbers of the same length.
func _max_difference(a: PackedFloat64Array, b: PackedFloat64Array) -> float:
	var worst := 0.0
	for i in a.size():
		worst = maxf(worst, absf(a[i] - b[i]))
	return worst


## A run saved after BEFORE frames to a file, loaded and continued in a fresh node for AFTER
## frames, against the same run never saved. From a .res (binary) file the state comes back
## bit for bit, and the CPU's continued run is the same bits (positions, velocities, ids, counts,
## time); adaptive substeps are planned from the saved frame's top speed (its adaptive cases
## have a time_step that no longer binds, so a state without it plans other substeps). Godot's
## .tres text rounds some f64 numbers in their last digit (and writes an f64 that is an f32 in
## f32's shortest digits): the state comes back
## within 1e-12 of a spacing, and the GPU takes its f32 values back exactly. The GPU,
## and the CPU from a .tres, continue within f32's rounding (1e-4 of a spacing), by id.
func test_a_saved_run_continues_as_one_never_saved() -> void:
	var cases := [
		[2, true, "realtime", true, "res"],
		[2, true, "water", false, "tres"],
		[3, true, "realtime", true, "res"],
		[2, false, "water", false, "tres"],
		[2, false, "realtime", false, "res"],
		[3, false, "realtime", false, "tres"],
	]
	for c in cases:
		var dim: int = c[0]
		var cpu: bool = c[1]
		var binary: bool = c[4] == "res"
		var label := (
			"%dD %s %s%s .%s"
			% [dim, "cpu" if cpu else "gpu", c[2], " adaptive" if c[3] else "", c[4]]
		)
		var original := _make(dim, cpu, c[2], c[3])
		var spacing: float = original.parameters.particle_spacing
		_run(original, dim, BEFORE, 0)
		var saved: Resource = original.get_state()
		assert_eq(saved.get_class(), "FluidState%dD" % dim, label)
		assert_gt(saved.removed, 0, label + ": the ball removed particles")
		assert_eq(saved.added, 8, label + ": a row was added")
		var path := "user://test_state_%dd.%s" % [dim, c[4]]
		assert_eq(ResourceSaver.save(saved, path), OK, label + ": saved")
		if not binary:
			var text := FileAccess.get_file_as_string(path)
			assert_true(
				text.contains('type="FluidState%dD"' % dim), label + ": the .tres names its class"
			)
			assert_true(text.contains("positions = PackedFloat64Array("), label + ": positions")
		_run(original, dim, AFTER, 1)

		var loaded: Resource = ResourceLoader.load(path, "", ResourceLoader.CACHE_MODE_IGNORE)
		if binary:
			assert_eq(_difference(loaded, saved), "", label + ": the file gives back every bit")
		else:
			assert_eq(loaded.ids, saved.ids, label + ": ids")
			# The GPU's values are f32s, which the text writes in f32's shortest digits.
			var f32_rounding: float = 1e-7 * (BOUNDS_2D.size.x if dim == 2 else TANK_3D.x)
			var rounding := _max_difference(loaded.positions, saved.positions)
			assert_lt(rounding, 1e-12 * spacing if cpu else f32_rounding, label + ": rounding")
		var fresh := _make(dim, cpu, c[2], c[3])
		assert_eq(fresh.get_backend(), "", label + ": the fresh node has not started")
		fresh.set_state(loaded)
		assert_eq(fresh.get_backend(), "cpu" if cpu else "gpu", label + ": set_state starts it")
		var held: Resource = fresh.get_state()
		if binary or not cpu:
			held.simulated_time = saved.simulated_time
			assert_eq(_difference(held, saved), "", label + ": the fresh node holds the state")
		assert_almost_eq(fresh.get_simulated_time(), saved.simulated_time, 1e-12, label + ": time")
		_run(fresh, dim, AFTER, 1)

		await wait_frames(4)
		var a: Resource = original.get_state()
		var b: Resource = fresh.get_state()
		assert_eq(b.ids, a.ids, label + ": the same particles live (ids after restore go on)")
		assert_eq(
			[b.spawned, b.added, b.dropped, b.removed],
			[a.spawned, a.added, a.dropped, a.removed],
			label + ": counts"
		)
		assert_almost_eq(b.simulated_time, a.simulated_time, 1e-12, label + ": time")
		assert_eq(b.steps, a.steps, label + ": steps")
		assert_eq(fresh.get_particle_counts(), original.get_particle_counts(), label)
		if cpu and binary:
			assert_eq(_difference(b, a), "", label + ": the continued run is the same bits")
		elif b.ids == a.ids:
			var divergence := _max_distance(fresh.get_positions(), original.get_positions())
			print(
				(
					"  %s: %d particles, continued vs never saved %s"
					% [label, a.ids.size(), _sci(divergence)]
				)
			)
			assert_lt(divergence, 1e-4 * spacing, label + ": within f32's rounding")
		original.free()
		fresh.free()
		DirAccess.remove_absolute(ProjectSettings.globalize_path(path))


## States that cannot continue here, each refused with an error naming the problem: the other
## dimension, more particles than the budget, another particle spacing, malformed arrays
## (lengths that differ, NaN, ids out of order, a count that does not add up), null and a
## resource of another class. The running state is the same bits afterwards, and a node that
## had not started is not started.
func test_states_that_cannot_continue_are_refused_and_change_nothing() -> void:
	for cpu in [false, true]:
		var label := "cpu" if cpu else "gpu"
		var sim := _make(2, cpu, "realtime", false)
		_run(sim, 2, 6, 0)
		var good: Resource = sim.get_state()
		var bigger := _make(2, cpu, "realtime", false, Rect2(2, 20, 290, 178), 0)
		bigger.step(1)
		var too_many: Resource = bigger.get_state()
		bigger.free()
		assert_gt(too_many.ids.size(), BUDGET, label + ": the bigger state is over the budget")
		var short: Resource = good.duplicate()
		short.velocities = short.velocities.slice(0, short.velocities.size() - 2)
		var odd: Resource = good.duplicate()
		odd.positions = odd.positions.slice(0, odd.positions.size() - 1)
		var nan: Resource = good.duplicate()
		var numbers: PackedFloat64Array = nan.positions
		numbers[3] = NAN
		nan.positions = numbers
		var swapped: Resource = good.duplicate()
		var ids: PackedInt64Array = swapped.ids
		var first := ids[0]
		ids[0] = ids[1]
		ids[1] = first
		swapped.ids = ids
		var uncounted: Resource = good.duplicate()
		uncounted.removed += 1
		var spaced: Resource = good.duplicate()
		spaced.particle_spacing *= 2.0
		var refusals := [
			[FluidState3D.new(), "a 3D simulation, this node is 2D"],
			[too_many, "particles do not fit the budget of %d" % BUDGET],
			[spaced, "made with particle_spacing = %s" % spaced.particle_spacing],
			[short, "velocities and"],
			[odd, "positions holds"],
			[nan, "is not finite"],
			[swapped, "does not follow"],
			[uncounted, "the counts give"],
			[null, "the state is null"],
			[FluidParameters2D.new(), "a FluidParameters2D is not a FluidState2D"],
		]
		var errors := WarningLog.new(Logger.ERROR_TYPE_ERROR)
		OS.add_logger(errors)
		for r in refusals:
			sim.set_state(r[0])
		OS.remove_logger(errors)
		for r in refusals:
			assert_true(errors.joined().contains(r[1]), "%s: an error says '%s'" % [label, r[1]])
		assert_eq(errors.messages.size(), refusals.size(), label + ": one error each")
		assert_eq(
			_difference(sim.get_state(), good), "", label + ": the running state is unchanged"
		)
		assert_eq(sim.get_particle_count(), good.ids.size(), label + ": nothing lost")

		var unstarted := _make(2, cpu, "realtime", false)
		OS.add_logger(errors)
		unstarted.set_state(nan)
		OS.remove_logger(errors)
		assert_eq(unstarted.get_backend(), "", label + ": a refused state starts nothing")
		unstarted.free()
		sim.free()
