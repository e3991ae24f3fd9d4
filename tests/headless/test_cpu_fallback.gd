extends "res://tests/support/fluid_checks.gd"
## Run under --headless (tools/test.sh does), where Godot has no RenderingDevice: the node must
## fall back to the CPU reference solver, say why once, and keep the same physical invariants as
## the GPU (the dam break of tests/support/fluid_checks.gd). The main run skips this folder.


func test_headless_has_no_rendering_device() -> void:
	assert_null(RenderingServer.get_rendering_device(), "this suite only means something headless")


func test_fallback_warns_once_naming_the_reason() -> void:
	var warnings := WarningLog.new()
	OS.add_logger(warnings)
	var sim := _make_sim(Rect2(0, 0, 200, 200), [Rect2(10, 10, 60, 60)])
	sim.step(3)
	OS.remove_logger(warnings)
	assert_eq(sim.get_backend(), "cpu")
	assert_eq(sim.get_failure(), "", "a fallback is not a failure")
	var text := warnings.joined()
	assert_true(text.contains("no RenderingDevice"), "the warning names the reason: " + text)
	assert_eq(text.count("CPU reference solver"), 1, "one warning, not one per frame")
	assert_gt(sim.get_particle_count(), 0)
	assert_eq(sim.get_multimesh().instance_count, sim.get_particle_count(), "drawn as on the GPU")
	sim.free()


func test_dam_break_on_the_cpu_fallback() -> void:
	await check_dam_break("cpu")


## The mean height (y) of `positions`.
func _mean_height(positions: PackedVector3Array) -> float:
	var sum := 0.0
	for p in positions:
		sum += p.y
	return sum / maxi(positions.size(), 1)


## The 3D node falls back the same way, with the same one warning, and simulates: its particles'
## mean height drops (one particle may splash up a corner as the column lands).
func test_3d_falls_back_to_the_cpu_solver() -> void:
	var warnings := WarningLog.new()
	OS.add_logger(warnings)
	var sim := FluidSimulation3D.new()
	sim.paused = true
	add_child(sim)
	var spawner := ParticleSpawner3D.new()
	spawner.regions = [AABB(Vector3(0.02, 0.02, 0.02), Vector3(0.15, 0.2, 0.1))] as Array[AABB]
	sim.spawner = spawner
	var start := _mean_height(spawner.get_spawn_data()["positions"])
	sim.step(10)
	OS.remove_logger(warnings)
	assert_eq(sim.get_backend(), "cpu")
	assert_eq(sim.get_failure(), "")
	var text := warnings.joined()
	assert_true(text.contains("no RenderingDevice"), "the warning names the reason: " + text)
	assert_eq(text.count("CPU reference solver"), 1, "one warning")
	assert_gt(sim.get_particle_count(), 100)
	assert_lt(_mean_height(sim.get_positions()), start, "it falls")
	assert_eq(sim.get_multimesh().instance_count, sim.get_particle_count(), "drawn")
	sim.free()


## SURFACE without a RenderingDevice: no 3D surface is made (headless Godot draws no frames, so
## the node's pre-draw never asks for one), the 2D one (Godot drawing only) is built on the dummy
## renderer as anywhere, and both simulations run on the CPU solver.
func test_surface_mode_without_a_device() -> void:
	var camera := Camera3D.new()
	add_child(camera)
	camera.make_current()
	var sim := FluidSimulation3D.new()
	sim.paused = true
	sim.render_mode = FluidSimulation3D.SURFACE
	# 512 particles: within what the CPU takes over (a scene past it fails with a message).
	var spawner := ParticleSpawner3D.new()
	spawner.regions = [AABB(Vector3(0.05, 0.05, 0.05), Vector3(0.2, 0.2, 0.2))] as Array[AABB]
	spawner.spacing = 0.025
	sim.spawner = spawner
	add_child(sim)
	var flat := _make_sim(Rect2(0, 0, 200, 200), [Rect2(10, 10, 60, 60)])
	flat.render_mode = FluidSimulation2D.SURFACE
	sim.step(2)
	flat.step(2)
	await wait_frames(4)
	assert_null(sim.get_surface_texture(), "no surface")
	for node: Node in [sim, flat]:
		assert_eq(node.get_backend(), "cpu")
		assert_eq(node.get_failure(), "")
		assert_gt(node.get_particle_count(), 0)
	sim.free()
	flat.free()
	camera.free()


## Without a device, a 3D node that starts with an emitter and a budget of 0 gets the 4,096
## particles the CPU takes over (not the GPU's 16,384, which it would refuse), and runs.
func test_an_emitter_budget_fits_the_cpu_fallback() -> void:
	var sim := FluidSimulation3D.new()
	sim.paused = true
	var spawner := ParticleSpawner3D.new()
	spawner.regions = [AABB(Vector3(0.02, 0.02, 0.02), Vector3(0.1, 0.1, 0.1))] as Array[AABB]
	sim.spawner = spawner
	var hose := FluidEmitter3D.new()
	hose.position = Vector3(0.3, 0.5, 0.3)
	sim.add_child(hose)
	add_child(sim)
	sim.step(2)
	assert_eq(sim.get_failure(), "", "it runs")
	assert_eq(sim.get_backend(), "cpu")
	assert_eq(sim.get_particle_counts().budget, 4096, "the CPU's limit")
	sim.free()
