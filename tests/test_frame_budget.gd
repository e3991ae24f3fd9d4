extends "res://tests/support/fluid_checks.gd"
## The frame budget: after an injected slow frame Godot runs several physics ticks before the
## next draw (up to Engine.max_physics_steps_per_frame); the node simulates at most its budget
## of them and skips the rest, so one slow frame does not make the next ones slower.

const TICK := 1.0 / 60.0


## A running (unpaused) simulation with `max_ticks` ticks and `budget_ms` of simulation per
## rendered frame.
func _running_sim(max_ticks: int, budget_ms: float) -> FluidSimulation2D:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 60, 120, 130)])
	sim.max_ticks_per_frame = max_ticks
	sim.frame_budget_ms = budget_ms
	sim.paused = false
	return sim


## Simulated time over the frame that follows a 250 ms stall (about 15 ticks due).
func _after_a_slow_frame(sim: FluidSimulation2D) -> Dictionary:
	await wait_frames(3)
	var before := sim.get_simulated_time()
	var skipped := sim.get_skipped_ticks()
	OS.delay_msec(250)
	await get_tree().process_frame
	return {
		"ticks": (sim.get_simulated_time() - before) / TICK,
		"skipped": sim.get_skipped_ticks() - skipped,
	}


func test_a_slow_frame_runs_at_most_max_ticks() -> void:
	var log := WarningLog.new()
	OS.add_logger(log)
	var sim := _running_sim(2, 1000.0)
	var seen: Dictionary = await _after_a_slow_frame(sim)
	OS.remove_logger(log)
	print("  after a 250 ms frame: %.2f ticks simulated, %d skipped" % [seen.ticks, seen.skipped])
	assert_lt(seen.ticks, 2.0 + 1e-6, "at most max_ticks_per_frame = 2 ticks in that frame")
	assert_gt(seen.ticks, 1.0 - 1e-6, "and at least one")
	assert_gt(seen.skipped, 0, "the ticks past the budget were skipped")
	assert_has(log.joined(), "frame budget", "one warning says so")
	sim.free()


## A tiny time budget: once the step time is measured, only the first tick of a late frame runs.
func test_a_time_budget_keeps_one_tick() -> void:
	var sim := _running_sim(8, 0.1)
	await wait_frames(6)
	assert_gt(sim.get_step_ms(), 0.0, "the step time is known")
	var seen: Dictionary = await _after_a_slow_frame(sim)
	print("  after a 250 ms frame: %.2f ticks simulated, %d skipped" % [seen.ticks, seen.skipped])
	assert_almost_eq(seen.ticks, 1.0, 1e-6, "one tick")
	assert_gt(seen.skipped, 0)
	sim.free()


## Without a late frame nothing is skipped, and the simulated time follows the ticks run.
func test_simulated_time_counts_the_steps() -> void:
	var sim := _make_sim(Rect2(0, 0, 300, 200), [Rect2(2, 60, 120, 130)])
	sim.step(3)
	assert_almost_eq(sim.get_simulated_time(), 3 * 20 / 1200.0, 1e-12, "3 frames of 20 substeps")
	sim.parameters = FluidParameters2D.preset("realtime")
	sim.step(2)
	assert_almost_eq(sim.get_simulated_time(), 0.05 + 2 * 2 / 120.0, 1e-12, "plus 2 of 2 steps")
	sim.reset()
	assert_eq(sim.get_simulated_time(), 0.0, "reset() starts the clock again")
	assert_eq(sim.get_skipped_ticks(), 0)
	sim.free()


func test_bad_budgets_are_clamped_with_a_warning() -> void:
	var log := WarningLog.new()
	OS.add_logger(log)
	var sim := _running_sim(-3, -1.0)
	await wait_frames(3)
	OS.remove_logger(log)
	assert_has(log.joined(), "max_ticks_per_frame", "names the parameter")
	assert_has(log.joined(), "frame_budget_ms", "names the parameter")
	assert_gt(sim.get_simulated_time(), 0.0, "and the fluid still runs")
	sim.free()
