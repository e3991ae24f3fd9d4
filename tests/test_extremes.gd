extends "res://tests/support/fluid_checks.gd"
## Extreme values for FluidSimulation2D on the GPU: frame deltas from 0 to 1 s in adaptive and
## fixed mode, the ends of the force and radius ranges, degenerate spawns and bounds, and the
## particle counts 0, 1, 2, the device's largest and one more.
##
## Every case checks the same invariants (check_sound_state): no failure, no NaN/Inf in any
## position or velocity, every particle inside the bounds (1e-3 px), no speed above max_speed and
## a mean kinetic energy below 0.5 max_speed^2 per particle. Those hold by construction (the
## integrate passes clamp the speed and the position, and reject a non-finite state), so each case
## also asserts that no step was rejected: a step whose state went non-finite shows there. The
## forces, the radius, the degenerate spawns and bounds and the small counts run with both
## solvers (the water preset's force solver, the realtime preset's position-based one).

const BOUNDS := Rect2(0, 0, 300, 200)
const BLOCK := Rect2(40, 40, 100, 100)  # 256 particles at the water spacing
const ULP_1024 := 1.0 / 8192.0  # one f32 ulp at 1024
const PRESETS := ["water", "realtime"]


## A paused simulation of `count` particles placed at random in `region` (spacing 0).
## `count` particles in `region`; none for 0: no region (count and spacing 0 would spawn at the
## parameters' particle_spacing).
func _make_counted(bounds: Rect2, region: Rect2, count: int) -> FluidSimulation2D:
	var regions: Array[Rect2] = []
	if count > 0:
		regions.append(region)
	var sim := _make_sim(bounds, regions, 0.0, 0.0)
	sim.spawner.particle_count = count
	return sim


## check_sound_state, and no step rejected (the count once the GPU's statistics are back, put in
## the returned numbers).
func _check_extreme(sim: FluidSimulation2D, label: String) -> Dictionary:
	var s := check_sound_state(sim, label)
	s["rejected"] = await settled_rejected_count(sim)
	assert_eq(s["rejected"], 0, label + ": no step rejected")
	return s


func _summary(label: String, s: Dictionary) -> String:
	return (
		"  %s: N=%d, top speed %.1f px/s, mean KE %s, rejected %d"
		% [label, s["n"], s["top"], _sci(s["ke"]), s["rejected"]]
	)


func _count_containing(messages: PackedStringArray, text: String) -> int:
	var count := 0
	for m in messages:
		if m.contains(text):
			count += 1
	return count


# --- frame deltas ------------------------------------------------------------------------------


## Adaptive mode: a frame of 0 s takes no substep and changes nothing; 1e-6 s takes one; 1/30 s
## and 0.25 s take at least delta / time_step substeps and at most max_substeps. Then 1 s with a
## tiny time step needs 1e5 substeps: it runs exactly max_substeps and warns once, naming
## max_substeps (a second capped frame does not warn again).
func test_adaptive_frame_deltas() -> void:
	var sim := _make_sim(BOUNDS, [BLOCK])
	sim.parameters.adaptive_substeps = true
	sim.parameters.time_step = 0.01
	sim.parameters.max_substeps = 256
	sim.step(0)
	var log := WarningLog.new()
	OS.add_logger(log)
	var spawn := sim.get_positions()
	sim.simulate(0.0)
	assert_eq(sim.get_last_substeps(), 0, "delta 0: no substep")
	assert_eq(sim.get_positions(), spawn, "delta 0: nothing moved")
	sim.simulate(1e-6)
	assert_eq(sim.get_last_substeps(), 1, "delta 1e-6: one substep")
	var counts := [0, 1]
	for delta in [1.0 / 30.0, 0.25]:
		sim.simulate(delta)
		var n := sim.get_last_substeps()
		counts.append(n)
		# At least delta / time_step; more where the CFL bounds of the last frame ask for it.
		assert_between(n, ceili(delta / 0.01), 256, "delta %s: substeps" % delta)
		await _check_extreme(sim, "adaptive delta %s" % delta)
	var early_warnings := _count_containing(log.messages, "max_substeps")
	if counts.max() < 256:
		assert_eq(early_warnings, 0, "no cap warning while under the cap")

	sim.parameters.time_step = 1e-5
	sim.simulate(1.0)
	var capped := sim.get_last_substeps()
	assert_eq(capped, 256, "delta 1 s at time_step 1e-5: capped at max_substeps")
	sim.simulate(1.0)
	assert_eq(sim.get_last_substeps(), 256)
	OS.remove_logger(log)
	assert_eq(_count_containing(log.messages, "max_substeps"), 1, "one cap warning")
	var s := await _check_extreme(sim, "adaptive delta 1 s capped")
	print(
		(
			"  adaptive substeps for 0, 1e-6, 1/30, 0.25 s: %s (cap warnings so far %d); 1 s: %d"
			% [counts, early_warnings, capped]
		)
	)
	print(_summary("adaptive after the capped frames", s))
	sim.free()


## Bad deltas are refused with a warning and take no step, in either mode.
func test_negative_and_non_finite_deltas_are_rejected() -> void:
	var sim := _make_sim(BOUNDS, [BLOCK])
	sim.parameters.adaptive_substeps = true
	sim.step(2)
	var before := sim.get_positions()
	var log := WarningLog.new()
	OS.add_logger(log)
	for delta in [-1.0, -1e-9, NAN, INF, -INF]:
		sim.simulate(delta)
	sim.parameters.adaptive_substeps = false
	sim.simulate(NAN)
	OS.remove_logger(log)
	assert_eq(sim.get_positions(), before, "no step taken")
	assert_gt(_count_containing(log.messages, "simulate"), 0, "a warning names simulate")
	await _check_extreme(sim, "after bad deltas")
	sim.free()


## Fixed mode ignores the delta: whatever it is, a frame runs `substeps` substeps, and a run fed
## 0, 1e-6, 1/30, 0.25 and 1 s is bit-identical to one fed step(1) five times. Substeps 1 and 64
## (the ends of the range) give 1 and 64.
func test_fixed_mode_ignores_the_delta() -> void:
	var a := _make_sim(BOUNDS, [BLOCK])
	var b := _make_sim(BOUNDS, [BLOCK])
	a.parameters.substeps = 3
	b.parameters.substeps = 3
	for delta in [0.0, 1e-6, 1.0 / 30.0, 0.25, 1.0]:
		a.simulate(delta)
		b.step(1)
		assert_eq(a.get_last_substeps(), 3, "fixed mode, delta %s" % delta)
	assert_eq(a.get_positions(), b.get_positions(), "the same state whatever the deltas")
	assert_eq(a.get_velocities(), b.get_velocities())
	assert_ne(a.get_positions(), a.spawner.get_spawn_data()["positions"], "it did move")
	for substeps in [1, 64]:
		a.parameters.substeps = substeps
		a.simulate(1.0)
		assert_eq(a.get_last_substeps(), substeps, "substeps %d" % substeps)
		await _check_extreme(a, "fixed, substeps %d" % substeps)
	a.free()
	b.free()


# --- forces at the ends of their ranges ----------------------------------------------------------


## Pressure, near pressure and viscosity at 0 and at the top of their range (1e11, 1e11, and for
## viscosity 9000, under the explicit term's stability limit at the realtime preset's step, about
## 9,600 px^2/s; above it a value is clamped, tested in test_robustness.gd),
## gravity 0 and 100 g downwards, with both solvers: a dam break of 5 frames (of 20 substeps for
## the force solver, 2 steps for the position-based one) stays finite, inside and under max_speed,
## and no step is rejected.
func test_force_parameters_at_their_extremes() -> void:
	var cases := [
		["pressure_multiplier", 0.0],
		["pressure_multiplier", 1e11],
		["near_pressure_multiplier", 0.0],
		["near_pressure_multiplier", 1e11],
		["viscosity_strength", 0.0],
		["viscosity_strength", 9000.0],
		["gravity", Vector2.ZERO],
		["gravity", Vector2(0, 98000)],
	]
	var log := WarningLog.new()
	OS.add_logger(log)
	for preset in PRESETS:
		for c in cases:
			var sim := _make_sim(BOUNDS, [Rect2(2, 40, 100, 158)])
			sim.parameters = FluidParameters2D.preset(preset)
			sim.parameters.set(c[0], c[1])
			sim.step(5)
			var label := "%s, %s = %s" % [preset, c[0], c[1]]
			print(_summary(label, await _check_extreme(sim, label)))
			sim.free()
	OS.remove_logger(log)
	assert_eq(_count_containing(log.messages, "FluidParameters2D."), 0, "in range: no warning")


## The smoothing radius at the bottom (1 px: every particle alone) and the top (200 px: one cell
## holds the whole tank) of its range, with both solvers.
func test_smoothing_radius_at_its_extremes() -> void:
	for preset in PRESETS:
		for h in [1.0, 200.0]:
			var sim := _make_sim(BOUNDS, [Rect2(2, 40, 100, 158)])
			sim.parameters = FluidParameters2D.preset(preset)
			sim.parameters.smoothing_radius = h
			sim.step(5)
			var label := "%s, smoothing_radius %s" % [preset, h]
			print(_summary(label, await _check_extreme(sim, label)))
			sim.free()


# --- degenerate spawns and bounds --------------------------------------------------------------


## 500 particles spawned at one point, where the kernel gradients have no direction: a region
## of one f32 ulp (1.2e-4 px) at (1024, 1024), whose grid points round to its 4 corners (~125
## exactly coincident at each), in both searches; then a zero-size region, which stacks all 500
## on its point. Checked after 1 and 10 frames, with both solvers.
func test_coincident_particles() -> void:
	for preset in PRESETS:
		await _check_coincident(preset)


func _check_coincident(preset: String) -> void:
	var point := Vector2(1024, 1024)
	var bounds := Rect2(924, 924, 200, 200)
	for search in [0, 1]:
		var sim := _make_counted(bounds, Rect2(point, Vector2(ULP_1024, ULP_1024)), 500)
		sim.parameters = FluidParameters2D.preset(preset)
		sim.neighbour_search = search
		sim.step(0)
		var spawn := sim.get_positions()
		assert_eq(spawn.size(), 500)
		var at_point := 0
		var spawn_spread := 0.0
		for p in spawn:
			at_point += 1 if p == point else 0
			spawn_spread = maxf(spawn_spread, p.distance_to(point))
		assert_gt(at_point, 100, "many start exactly at the one point")
		assert_lt(spawn_spread, 2.0 * ULP_1024, "all within 1 ulp per axis")
		var label := "%s, coincident, search %d" % [preset, search]
		sim.step(1)
		await _check_extreme(sim, label + ", 1 frame")
		sim.step(9)
		var s := await _check_extreme(sim, label + ", 10 frames")
		var spread := 0.0
		for p in sim.get_positions():
			spread = maxf(spread, p.distance_to(point))
		print(
			(
				_summary(label, s)
				+ (
					", %d exactly at the point at the start, spread %.1f px after 10 frames"
					% [at_point, spread]
				)
			)
		)
		sim.free()
	# A zero-size region stacks all its particles on its one point.
	var empty := _make_counted(bounds, Rect2(point, Vector2.ZERO), 500)
	empty.parameters = FluidParameters2D.preset(preset)
	empty.step(0)
	var stacked := 0
	for p in empty.get_positions():
		stacked += 1 if p == point else 0
	assert_eq(stacked, 500, "a zero-size region: all 500 exactly at its point")
	empty.step(10)
	var s := await _check_extreme(empty, preset + ", zero-size region, 10 frames")
	print(_summary("%s, zero-size region (%d stacked at the start)" % [preset, stacked], s))
	empty.free()


## Particles spawned outside the bounds (a region entirely outside, one across a wall) are
## inside after one frame, with both solvers.
func test_spawned_outside_the_bounds() -> void:
	var bounds := Rect2(0, 0, 200, 200)
	var regions: Array[Rect2] = [Rect2(300, -150, 60, 60), Rect2(-40, 100, 80, 50)]
	for preset in PRESETS:
		var sim := _make_sim(bounds, regions)
		sim.parameters = FluidParameters2D.preset(preset)
		sim.step(0)
		var outside := _count_outside(sim.get_positions(), bounds, 1e-3)
		assert_gt(outside, 100, "the spawn is (mostly) outside")
		sim.step(1)
		var s := await _check_extreme(sim, preset + ", spawned outside, 1 frame")
		sim.step(5)
		await _check_extreme(sim, preset + ", spawned outside, 6 frames")
		print(_summary("%s, spawned outside (%d of them)" % [preset, outside], s))
		sim.free()


## Bounds of 5 x 5 px, smaller than one cell (h = 16 px), holding 100 particles, with both
## solvers.
func test_bounds_smaller_than_a_cell() -> void:
	var bounds := Rect2(50, 50, 5, 5)
	for preset in PRESETS:
		var sim := _make_counted(bounds, Rect2(50, 50, 5, 5), 100)
		sim.parameters = FluidParameters2D.preset(preset)
		sim.step(5)
		var s := await _check_extreme(sim, preset + ", 5 x 5 px bounds")
		assert_eq(s["n"], 100)
		print(_summary(preset + ", 5 x 5 px bounds, h 16", s))
		sim.free()


# --- particle counts ---------------------------------------------------------------------------


## 0, 1 and 2 particles (2 both apart and coincident), in fixed and adaptive mode, with both
## solvers.
func test_zero_one_two_particles() -> void:
	var cases := [
		[0, Rect2(100, 50, 20, 20)],
		[1, Rect2(100, 50, 20, 20)],
		[2, Rect2(100, 50, 20, 20)],
		[2, Rect2(150, 150, 1.0 / 65536.0, 1.0 / 65536.0)],  # one ulp: coincident
	]
	for preset in PRESETS:
		for adaptive in [false, true]:
			for c in cases:
				var sim := _make_counted(BOUNDS, c[1], c[0])
				sim.parameters = FluidParameters2D.preset(preset)
				sim.parameters.adaptive_substeps = adaptive
				for delta in [1.0 / 60.0, 0.25, 0.0]:
					sim.simulate(delta)
				sim.step(10)
				var label := "%s, N=%d in %s, adaptive %s" % [preset, c[0], c[1], adaptive]
				var s := await _check_extreme(sim, label)
				assert_eq(s["n"], c[0], label + ": count")
				assert_eq(sim.get_particle_count(), c[0])
				sim.free()


## The largest count the device allows runs one frame of one fixed substep (spread thin, h 1 px,
## so that the neighbour sums stay small); one more is refused: the node does not start,
## get_failure() names the count and the limit, and nothing crashes.
func test_largest_particle_count_and_one_more() -> void:
	var probe := FluidSimulation2D.new()
	add_child(probe)
	var max_n := probe.get_device_max_particles()
	probe.free()
	assert_gt(max_n, 0, "a positive limit")
	print("  get_device_max_particles(): %d" % max_n)
	var bounds := Rect2(0, 0, 2048, 2048)
	var sim := _make_counted(bounds, bounds, max_n)
	sim.parameters.smoothing_radius = 1.0
	sim.parameters.substeps = 1
	var started := Time.get_ticks_msec()
	sim.step(0)
	var start_s := (Time.get_ticks_msec() - started) / 1000.0
	started = Time.get_ticks_msec()
	sim.step(1)
	var positions := sim.get_positions()
	var frame_s := (Time.get_ticks_msec() - started) / 1000.0
	assert_eq(sim.get_particle_count(), max_n, "all of them run")
	assert_eq(positions.size(), max_n)
	var s := await _check_extreme(sim, "N = get_device_max_particles()")
	print(
		(
			_summary("largest N", s)
			+ "; start %.1f s, one substep + readback %.1f s" % [start_s, frame_s]
		)
	)
	sim.free()

	var over := _make_counted(bounds, bounds, max_n + 1)
	over.step(1)
	var failure := over.get_failure()
	assert_ne(failure, "", "one more: a failure")
	assert_has(failure, str(max_n + 1), "it names the count asked for")
	assert_has(failure, str(max_n), "and the limit")
	assert_eq(over.get_particle_count(), 0, "nothing runs")
	assert_eq(over.get_positions().size(), 0)
	over.step(1)  # stepping a failed node is harmless
	print("  N = %d: %s" % [max_n + 1, failure])
	over.free()


## A tiny spacing over a huge region asks for about 1e12 particles: get_spawn_data() answers at
## once with empty arrays (and an error naming the count) instead of trying to build them.
func test_spawn_data_of_a_huge_request_returns_at_once() -> void:
	var spawner := ParticleSpawner2D.new()
	spawner.regions = [Rect2(0, 0, 10000, 10000)]
	spawner.spacing = 0.01
	var started := Time.get_ticks_msec()
	var data := spawner.get_spawn_data()
	var took := Time.get_ticks_msec() - started
	assert_eq(data["positions"].size(), 0, "nothing spawned")
	assert_eq(data["velocities"].size(), 0)
	assert_lt(took, 1000, "returned at once (ms)")
