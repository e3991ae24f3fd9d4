extends "res://tests/support/fluid_checks.gd"
## Faults must break nothing: a pass that does not compile makes the node fall back to the CPU
## solver, say why once, and keep simulating; the game (this test) goes on. The shader fault is
## injected through SPH_FLUID_INJECT_SHADER_FAULT, which names the pass to break.

const FAULT_VARIABLE := "SPH_FLUID_INJECT_SHADER_FAULT"


func after_each() -> void:
	OS.unset_environment(FAULT_VARIABLE)


func test_a_shader_that_fails_to_compile_falls_back_to_the_cpu() -> void:
	OS.set_environment(FAULT_VARIABLE, "70_density")
	var warnings := WarningLog.new()
	OS.add_logger(warnings)
	var bounds := Rect2(0, 0, 300, 200)
	var sim := _make_sim(bounds, [Rect2(10, 40, 100, 150)])
	sim.step(5)
	OS.remove_logger(warnings)
	var text := warnings.joined()
	assert_eq(sim.get_backend(), "cpu", "the CPU fallback took over")
	assert_eq(sim.get_failure(), "", "a fallback is not a failure")
	assert_true(text.contains("fluid/70_density.glsl"), "the warning names the shader: " + text)
	assert_eq(text.count("CPU reference solver"), 1, "reported once")
	var positions := sim.get_positions()
	assert_gt(positions.size(), 100)
	assert_eq(_count_non_finite(positions), 0)
	assert_eq(_count_outside(positions, bounds, 1e-3), 0)
	assert_gt(_mean_kinetic_energy(sim.get_velocities()), 0.0, "it is simulating")
	sim.free()


## A GPU error while running (here: a variant compiled on first use fails) stops the node,
## reports why once, frees its GPU resources, and the game runs on; reset() starts it again.
func test_a_gpu_error_while_running_stops_the_node_and_reports_once() -> void:
	var errors := WarningLog.new(Logger.ERROR_TYPE_ERROR)
	OS.add_logger(errors)
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(10, 40, 100, 150)])
	sim.step(2)
	assert_eq(sim.get_backend(), "gpu")
	OS.set_environment(FAULT_VARIABLE, "80_forces")
	sim.parameters.viscosity_strength = 0.0  # needs the variant without viscosity
	sim.step(3)
	OS.unset_environment(FAULT_VARIABLE)
	OS.remove_logger(errors)
	var failure := sim.get_failure()
	assert_true(failure.contains("fluid/80_forces.glsl"), "the reason names the shader: " + failure)
	assert_eq(sim.get_particle_count(), 0, "stopped, its GPU resources freed")
	assert_eq(errors.joined().count("stopped"), 1, "reported once: " + errors.joined())
	await wait_frames(2)
	assert_true(is_instance_valid(sim), "the game runs on")
	sim.reset()
	sim.step(1)
	assert_eq(sim.get_failure(), "", "reset() starts it again")
	assert_gt(sim.get_particle_count(), 0)
	sim.free()


func test_without_the_fault_the_gpu_runs_again() -> void:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(10, 40, 100, 150)])
	sim.step(1)
	assert_eq(sim.get_backend(), "gpu")
	sim.free()


## The seed preset at the seed's constants still behaves as the seed describes: a stable fluid
## that flows, in slow motion (gravity and pressure scaled by 0.0005), with its state finite.
func test_seed_preset_flows_in_slow_motion() -> void:
	var bounds := Rect2(0, 0, 300, 200)
	var regions: Array[Rect2] = [Rect2(2, 40, 100, 158)]
	var seed_sim := _make_sim(bounds, regions)
	seed_sim.parameters = FluidParameters2D.preset("seed")
	var water := _make_sim(bounds, regions)
	seed_sim.step(60)
	water.step(60)
	var seed_positions := seed_sim.get_positions()
	assert_eq(_count_non_finite(seed_positions), 0)
	assert_eq(_count_outside(seed_positions, bounds, 1e-3), 0)
	assert_eq(await settled_rejected_count(seed_sim), 0)
	var seed_energy := _mean_kinetic_energy(seed_sim.get_velocities())
	var water_energy := _mean_kinetic_energy(water.get_velocities())
	assert_gt(seed_energy, 0.0, "the seed fluid moves")
	assert_lt(seed_energy, water_energy / 100.0, "in slow motion next to water")
	print("  1 s: mean KE seed %.3f, water %.1f (px/s)^2" % [seed_energy, water_energy])
	seed_sim.free()
	water.free()
