extends "res://tests/support/fluid_checks.gd"
## FluidSimulation2D's life cycle under stress: freed while running (queue_free and free, with
## GPU work in flight), removed and re-added, its spawner swapped while running, the scene
## changed under it, and two nodes at once with different parameters (no cross-talk: each
## evolves bit-identically to a solo run). tools/godot_tests.sh fails the run on any leak at exit.

const BOUNDS := Rect2(0, 0, 300, 200)
const BLOCK := Rect2(2, 40, 120, 150)


func _buffer_memory() -> int:
	return RenderingServer.get_rendering_device().get_memory_usage(RenderingDevice.MEMORY_BUFFERS)


func _check_state(sim: FluidSimulation2D, label: String) -> void:
	assert_gt(sim.get_particle_count(), 0, label + ": running")
	check_sound_state(sim, label)


## Unpaused simulations freed mid-run: queue_free() while physics frames step it, free() right
## after a step() (its GPU work still in flight), free() of an unpaused one between physics
## frames. Afterwards the GPU buffer memory is back to the baseline and a new one runs.
func test_free_while_running() -> void:
	var warm_up := _make_sim(BOUNDS, [BLOCK])
	warm_up.step(1)
	await wait_frames(2)
	warm_up.free()
	await wait_frames(4)
	var baseline := _buffer_memory()

	var queued := _make_sim(BOUNDS, [BLOCK])
	queued.paused = false
	await wait_physics_frames(3)
	assert_gt(queued.get_particle_count(), 0, "it runs unpaused")
	queued.queue_free()
	await wait_physics_frames(2)
	assert_false(is_instance_valid(queued), "queue_free()d")

	var stepped := _make_sim(BOUNDS, [BLOCK])
	stepped.step(5)
	stepped.free()  # no readback: the last frames are still queued

	var unpaused := _make_sim(BOUNDS, [BLOCK])
	unpaused.paused = false
	await wait_physics_frames(2)
	unpaused.free()

	# Several at once, freed in the order they were made and the reverse.
	var many: Array[FluidSimulation2D] = []
	for k in 4:
		many.append(_make_sim(BOUNDS, [BLOCK]))
		many[k].step(2)
	many[0].free()
	many[3].free()
	many[2].free()
	many[1].free()
	many.clear()

	await wait_frames(4)
	assert_eq(_buffer_memory(), baseline, "every GPU buffer released (bytes)")
	var after := _make_sim(BOUNDS, [BLOCK])
	after.step(3)
	_check_state(after, "a new one after the frees")
	print("  buffer memory baseline %d, after the frees %d" % [baseline, _buffer_memory()])
	after.free()


## Removed while running unpaused and re-added (under another parent, then back, then quickly
## several times without a frame in between): it restarts from the spawn each time and runs.
func test_remove_and_readd_while_running() -> void:
	var sim := _make_sim(BOUNDS, [BLOCK])
	sim.paused = false
	await wait_physics_frames(3)
	var n := sim.get_particle_count()
	assert_gt(n, 0)
	var holder := Node2D.new()
	add_child(holder)
	remove_child(sim)
	assert_eq(sim.get_particle_count(), 0, "stopped out of the tree")
	holder.add_child(sim)
	sim.paused = true
	sim.step(0)
	assert_eq(sim.get_positions(), sim.spawner.get_spawn_data()["positions"], "restarted")
	sim.step(2)
	_check_state(sim, "under another parent")
	for k in 5:
		sim.get_parent().remove_child(sim)
		(self if k % 2 == 0 else holder).add_child(sim)
		sim.step(1)
	_check_state(sim, "after 5 quick moves")
	assert_eq(sim.get_particle_count(), n)
	sim.paused = false
	await wait_physics_frames(2)
	_check_state(sim, "running unpaused again")
	sim.free()
	holder.free()


## The spawner swapped while running unpaused, to more particles, fewer, none, and back: the
## count follows each spawner, the state stays sound.
func test_swap_spawner_while_running() -> void:
	var sim := _make_sim(BOUNDS, [BLOCK])
	sim.paused = false
	await wait_physics_frames(2)
	var counts: Array[int] = []
	for count in [3000, 50, 0, 1, 800]:
		var spawner := ParticleSpawner2D.new()
		# None: no region (count and spacing 0 would spawn at the parameters' particle_spacing).
		var regions: Array[Rect2] = []
		if count > 0:
			regions.append(Rect2(10, 10, 280, 180))
		spawner.regions = regions
		spawner.particle_count = count
		spawner.spacing = 0.0
		sim.spawner = spawner
		await wait_physics_frames(2)
		assert_eq(sim.get_particle_count(), count, "count after the swap to %d" % count)
		var positions := sim.get_positions()
		assert_eq(positions.size(), count)
		assert_eq(_count_non_finite(positions) + _count_non_finite(sim.get_velocities()), 0)
		assert_eq(_count_outside(positions, sim.bounds, 1e-3), 0)
		assert_eq(sim.get_failure(), "")
		counts.append(sim.get_particle_count())
	print("  particle counts after each swap: %s" % [counts])
	sim.free()


## A PackedScene holding a FluidSimulation2D: the runner's tree has no current scene (its test
## nodes hang under root), so change_scene_to_packed() adds the scene under root next to them and
## later frees it. A (simulation) -> B (another simulation, different count) -> A again, each
## running unpaused; the replaced scene's simulation is freed. Finally the scene is unloaded.
func test_change_scene_with_a_simulation() -> void:
	var tree := get_tree()
	assert_null(tree.current_scene, "the runner has no current scene")
	var log := WarningLog.new()
	OS.add_logger(log)
	var scene_a := _packed_scene("SceneA", 400)
	var scene_b := _packed_scene("SceneB", 900)
	OS.remove_logger(log)
	# Packing warns that the node's default parameters/spawner are resource instances (Godot's
	# "Instantiated ... used as default value"); reported, not failed here.
	var pack_warnings := log.messages.size()
	var counts: Array[int] = []
	var sims: Array[FluidSimulation2D] = []
	for packed in [scene_a, scene_b, scene_a]:
		assert_eq(tree.change_scene_to_packed(packed), OK)
		await wait_frames(2)  # the change happens at the end of the frame
		await wait_physics_frames(3)
		var current := tree.current_scene
		assert_not_null(current, "the new scene is current")
		var sim := current.get_node("Fluid") as FluidSimulation2D
		assert_not_null(sim)
		if sim == null:
			return
		_check_state(sim, "in " + current.name)
		counts.append(sim.get_particle_count())
		for old in sims:
			assert_false(is_instance_valid(old), "the previous scene's simulation is freed")
		sims = [sim]
	assert_eq(counts, [400, 900, 400] as Array[int], "each scene's own count")
	tree.unload_current_scene()
	await wait_frames(2)
	assert_false(is_instance_valid(sims[0]), "unloaded")
	assert_null(tree.current_scene)
	# A node whose class defaults hold objects makes Godot warn on every pack: none must.
	assert_eq(pack_warnings, 0, "packing warned: " + log.joined())
	print(
		(
			"  scene changes A -> B -> A: counts %s; %d engine warnings while packing: %s"
			% [counts, pack_warnings, log.joined().get_slice("\n", 0)]
		)
	)


func _packed_scene(scene_name: String, count: int) -> PackedScene:
	var root := Node2D.new()
	root.name = scene_name
	var sim := FluidSimulation2D.new()
	sim.name = "Fluid"
	sim.bounds = BOUNDS
	var spawner := ParticleSpawner2D.new()
	spawner.regions = [BLOCK]
	spawner.particle_count = count
	spawner.spacing = 0.0
	sim.spawner = spawner
	root.add_child(sim)
	sim.owner = root
	var packed := PackedScene.new()
	assert_eq(packed.pack(root), OK)
	root.free()
	return packed


## Two nodes at once, one with gravity down, one sideways with more viscosity, stepped
## interleaved (alternating frames, then in runs of 3): each ends bit-identical to a solo run of
## its own setup on the same backend.
func test_two_nodes_no_cross_talk() -> void:
	var solo_down := _make_down()
	solo_down.step(12)
	var expected_down := solo_down.get_positions()
	var expected_down_v := solo_down.get_velocities()
	solo_down.free()
	var solo_side := _make_side()
	solo_side.step(12)
	var expected_side := solo_side.get_positions()
	solo_side.free()

	var down := _make_down()
	var side := _make_side()
	for k in 6:
		down.step(1)
		side.step(1)
	side.step(3)
	down.step(3)
	side.step(3)
	down.step(3)
	assert_eq(down.get_backend(), "gpu")
	assert_eq(side.get_backend(), "gpu")
	assert_eq(down.get_positions(), expected_down, "gravity down: as it ran alone")
	assert_eq(down.get_velocities(), expected_down_v)
	assert_eq(side.get_positions(), expected_side, "gravity sideways: as it ran alone")
	var shift := _centroid(side.get_positions()).x - _centroid(down.get_positions()).x
	assert_gt(shift, 5.0, "and they did evolve differently (px)")
	_check_state(down, "down")
	_check_state(side, "side")
	print("  two nodes: N=%d each, centroid x shift %.1f px" % [down.get_particle_count(), shift])
	down.free()
	side.free()


func _make_down() -> FluidSimulation2D:
	return _make_sim(BOUNDS, [Rect2(80, 20, 120, 100)])


func _make_side() -> FluidSimulation2D:
	var sim := _make_sim(BOUNDS, [Rect2(80, 20, 120, 100)])
	sim.parameters.gravity = Vector2(980, 0)
	sim.parameters.viscosity_strength = 2000.0
	return sim
