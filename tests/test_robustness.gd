extends "res://tests/support/fluid_checks.gd"
## Configurations that could hang the device or the game, and values that would make a step
## unstable: many particles in one cell, brute force at a large count, non-finite values in a
## preset resource, viscosities past the explicit term's stability limit, and what a failed GPU
## allocation does. Each check measures what the fluid did, not only that a clamp held.

## sph_core's Space2::MAX_VISITED: the most slots a walk over a particle's cells visits.
const MAX_VISITED_2D := 512
## sph_core's MAX_BRUTE_FORCE_PARTICLES.
const MAX_BRUTE_FORCE := 65536
## Dimension::CPU_FALLBACK_MAX in 2D: the most particles a failing GPU hands to the CPU.
const CPU_FALLBACK_MAX_2D := 16384


func _count_containing(messages: PackedStringArray, text: String) -> int:
	var count := 0
	for m in messages:
		if m.contains(text):
			count += 1
	return count


## `count` particles on one point (a zero-size spawn region) with the water preset's force
## solver, one substep: `cpu` picks the backend.
func _pile(count: int, cpu: bool) -> FluidSimulation2D:
	var sim := _make_sim(Rect2(0, 0, 200, 200), [Rect2(100, 100, 0, 0)], 0.0, 0.0)
	sim.spawner.particle_count = count
	sim.parameters.substeps = 1
	sim.force_cpu = cpu
	return sim


## 20000 particles on one point: every walk over the cells stops after MAX_VISITED slots, so a
## pass does 20000 x 512 visits, not 20000^2. Measured in the density itself: the first substep
## sums the kernel's peak over exactly the slots visited, so every particle's density is
## MAX_VISITED m W(0) (it would be 20000 m W(0) uncapped), on the GPU and on the CPU alike; a
## warning names the cause, and the state stays finite.
func test_a_pile_in_one_cell_is_walked_in_bounded_work() -> void:
	var n := 20000
	var h := H
	var peak := 6.0 / PI / (h * h)  # spiky2(0) in 2D: SPIKY2_NORM h^2 / h^4, mass 1
	for cpu in [false, true]:
		var log := WarningLog.new()
		OS.add_logger(log)
		var sim := _pile(n, cpu)
		sim.step(1)
		var densities := sim.get_densities()
		assert_eq(densities.size(), n)
		var lowest := INF
		var highest := 0.0
		for d in densities:
			lowest = minf(lowest, d.x)
			highest = maxf(highest, d.x)
		var label := "cpu" if cpu else "gpu"
		var expected := MAX_VISITED_2D * peak
		assert_almost_eq(lowest, expected, 1e-4 * expected, label + ": the lowest density")
		assert_almost_eq(highest, expected, 1e-4 * expected, label + ": the highest density")
		# The GPU's overflow count comes back with the statistics, a few frames late.
		await wait_frames(5)
		sim.step(2)
		OS.remove_logger(log)
		assert_eq(
			_count_containing(log.messages, "particles in the cells around them"),
			1,
			label + ": one warning names the crowded cells"
		)
		check_sound_state(sim, label + " pile, 3 frames")
		print(
			(
				"  %s: %d particles on one point: density %.4f to %.4f (capped %.4f, uncapped %.1f)"
				% [label, n, lowest, highest, expected, n * peak]
			)
		)
		sim.free()


## Brute force over more than MAX_BRUTE_FORCE particles searches with the hash instead, with a
## warning naming neighbour_search and the count: its densities are the hash twin's, bit for
## bit. A small simulation searches by brute force with no such warning.
func test_brute_force_past_its_limit_searches_with_the_hash() -> void:
	var region := Rect2(0, 0, 2000, 2000)
	var over := MAX_BRUTE_FORCE + 1
	var sims: Array[FluidSimulation2D] = []
	var log := WarningLog.new()
	OS.add_logger(log)
	for search in [1, 0]:
		var sim := _make_sim(region, [region], 0.0, 0.0)
		sim.spawner.particle_count = over
		sim.parameters.substeps = 1
		sim.neighbour_search = search
		sim.step(1)
		sims.append(sim)
	OS.remove_logger(log)
	var warned := _count_containing(log.messages, "neighbour_search = BruteForce with %d" % over)
	assert_eq(warned, 1, "one warning names neighbour_search and the count")
	assert_eq(sims[0].get_densities(), sims[1].get_densities(), "the hash's densities")
	for sim in sims:
		sim.free()

	var small := WarningLog.new()
	OS.add_logger(small)
	var at_limit := _make_sim(Rect2(0, 0, 200, 200), [Rect2(0, 0, 200, 200)])
	at_limit.neighbour_search = 1
	at_limit.step(1)
	OS.remove_logger(small)
	assert_eq(
		_count_containing(small.messages, "neighbour_search"), 0, "under the limit: no warning"
	)
	at_limit.free()
	print("  brute force with %d particles: %s" % [over, log.joined().split("\n")[0]])


## A NaN in a resource made from a preset takes that preset's value, named in the warning: a
## viscous resource's NaN viscosity is viscous water's 4000 (not water's 500), and a realtime
## resource's NaN time step is realtime's 1/120 s (not water's 1/1200 s: ten times slower).
## Measured in what the node simulates: fluid seconds per frame, and the kinetic energy that
## viscosity leaves after a dam break against an untouched twin of each preset.
func test_a_nan_takes_the_resources_own_preset_value() -> void:
	var log := WarningLog.new()
	OS.add_logger(log)
	var realtime := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 100, 158)])
	realtime.parameters = FluidParameters2D.preset("realtime")
	realtime.parameters.time_step = NAN
	realtime.step(3)
	var frame_s := realtime.get_simulated_time() / 3.0
	assert_almost_eq(frame_s, 2.0 / 120.0, 1e-9, "realtime's two steps of 1/120 s per frame")
	var twins: Array[FluidSimulation2D] = []
	for broken in [true, false]:
		var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 100, 158)])
		sim.parameters = FluidParameters2D.preset("viscous")
		if broken:
			sim.parameters.viscosity_strength = NAN
		sim.step(20)
		twins.append(sim)
	OS.remove_logger(log)
	assert_eq(twins[0].get_velocities(), twins[1].get_velocities(), "viscous water's own viscosity")
	var text := log.joined()
	assert_has(text, "time_step = NaN is not finite: using the realtime preset's 0.00833", "")
	assert_has(text, "viscosity_strength = NaN is not finite: using the viscous preset's 4000", "")
	print("  realtime with a NaN time step: %.5f fluid s per frame" % frame_s)
	for sim in twins + [realtime]:
		sim.free()


## A viscosity above the explicit term's stability limit (realtime: about 9,600 px^2/s at its
## 1/120 s step) is clamped to the limit, with a warning naming viscosity_strength and the
## limit: the run is the one at the limit itself. get_viscosity_limit() reports it.
func test_a_viscosity_past_the_stability_limit_is_clamped() -> void:
	var params := FluidParameters2D.preset("realtime")
	var limit := params.get_viscosity_limit()
	assert_between(limit, 9500.0, 9700.0, "the realtime preset's limit (px^2/s)")
	assert_almost_eq(
		FluidParameters2D.preset("water").get_viscosity_limit(), 10.0 * limit, 1e-6 * limit
	)
	var log := WarningLog.new()
	OS.add_logger(log)
	var twins: Array[FluidSimulation2D] = []
	for mu in [1e5, limit]:
		var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 40, 100, 158)])
		sim.parameters = FluidParameters2D.preset("realtime")
		sim.parameters.viscosity_strength = mu
		sim.step(10)
		twins.append(sim)
	OS.remove_logger(log)
	assert_eq(twins[0].get_velocities(), twins[1].get_velocities(), "the run at the limit")
	assert_eq(
		_count_containing(log.messages, "viscosity_strength = 100000 is above the explicit"),
		1,
		"one warning names viscosity_strength"
	)
	print("  viscosity limit: realtime %.0f px^2/s, water %.0f" % [limit, 10.0 * limit])
	for sim in twins:
		sim.free()


## A GPU that cannot run the scene (here a shader that fails to compile, through the fault the
## fallback tests inject; a failed allocation takes the same path) hands it to the CPU only up
## to what the CPU runs in a frame (16384 particles in 2D): with one more the node fails with an
## error naming the count and the limit, and runs nothing; at the limit the CPU takes over, with
## a warning, and simulates.
func test_a_gpu_failure_falls_back_to_the_cpu_only_below_its_budget() -> void:
	OS.set_environment("SPH_FLUID_INJECT_SHADER_FAULT", "70_density")
	var region := Rect2(0, 0, 1000, 1000)
	var warnings := WarningLog.new()
	var errors := WarningLog.new(Logger.ERROR_TYPE_ERROR)
	OS.add_logger(warnings)
	OS.add_logger(errors)
	var over := _make_sim(region, [region], 0.0, 0.0)
	over.parameters = FluidParameters2D.preset("realtime")
	over.spawner.particle_count = CPU_FALLBACK_MAX_2D + 1
	over.step(1)
	var at := _make_sim(region, [region], 0.0, 0.0)
	at.parameters = FluidParameters2D.preset("realtime")
	at.spawner.particle_count = CPU_FALLBACK_MAX_2D
	at.step(2)
	OS.unset_environment("SPH_FLUID_INJECT_SHADER_FAULT")
	OS.remove_logger(warnings)
	OS.remove_logger(errors)
	var failure := over.get_failure()
	assert_has(failure, "%d particles" % (CPU_FALLBACK_MAX_2D + 1), "the failure names the count")
	assert_has(failure, "up to %d in 2D" % CPU_FALLBACK_MAX_2D, "and the CPU's limit")
	assert_eq(over.get_particle_count(), 0, "nothing runs")
	assert_eq(at.get_failure(), "")
	assert_eq(at.get_backend(), "cpu", "at the limit the CPU takes over")
	assert_eq(at.get_particle_count(), CPU_FALLBACK_MAX_2D)
	assert_gt(_mean_kinetic_energy(at.get_velocities()), 0.0, "and simulates")
	assert_eq(warnings.joined().count("CPU reference solver instead"), 1, "with one warning")
	print("  %d particles, the GPU failing: %s" % [CPU_FALLBACK_MAX_2D + 1, failure])
	over.free()
	at.free()
