extends "res://tests/support/fluid_checks.gd"
## The position-based solver (the realtime preset) on the GPU (f32) against its CPU twin in
## sph_core (f64, the oracle), per particle after one step and on statistics after K steps, for
## each side of its ping-pong (odd and even iteration counts), both neighbour searches and the
## viscosity variant; plus its own stability at the realtime preset's large steps.

const DAM_BOUNDS := Rect2(0, 0, 400, 300)


## Two paused twins, one per backend, with the realtime preset and one step a frame.
func _make_twins(iterations := 3, brute := false) -> Array[FluidSimulation2D]:
	var twins: Array[FluidSimulation2D] = []
	for backend in ["gpu", "cpu"]:
		var sim := _make_sim(DAM_BOUNDS, [Rect2(10, 20, 160, 270)])
		sim.parameters = FluidParameters2D.preset("realtime")
		sim.parameters.substeps = 1
		sim.parameters.iterations = iterations
		sim.neighbour_search = 1 if brute else 0
		sim.force_cpu = backend == "cpu"
		sim.step(0)
		assert_eq(sim.get_backend(), backend)
		twins.append(sim)
	return twins


## One step from the spawn, for 1, 2 and 3 iterations (the latest iterate ends on either side of
## the ping-pong) and brute force. Tolerances from f32 against f64 (eps = 2^-23):
## - position: f32 positions near 400 px hold half an ulp, 2.4e-5 px; each iteration adds a
##   correction summed over ~20 neighbours whose terms mostly cancel, rounded at eps times their
##   magnitudes (a few px): allow 1e-3 px.
## - velocity: the distance moved over dt = 1/120 s carries the position error times 120, plus
##   viscosity's sum: allow 0.2 px/s, against speeds of about 10 px/s after one step (gravity).
## A solver that took the wrong side of the ping-pong would be off by a whole correction
## (up to 1.6 px), far outside these.
func test_one_step_agrees_per_particle() -> void:
	for setting in [[1, false], [2, false], [3, false], [3, true]]:
		var twins := _make_twins(setting[0], setting[1])
		for sim in twins:
			sim.step(1)
		var label := "iterations %d, brute force %s: " % setting
		var dx := _max_distance(twins[0].get_positions(), twins[1].get_positions())
		var dv := _max_distance(twins[0].get_velocities(), twins[1].get_velocities())
		var vmax := _max_length(twins[1].get_velocities())
		assert_lt(dx, 1e-3, label + "position (px)")
		assert_lt(dv, 0.2, label + "velocity (px/s)")
		assert_eq(await settled_rejected_count(twins[0]), 0, label + "nothing rejected")
		print(
			(
				"  %sposition %s px, velocity %s px/s (largest speed %.1f px/s)"
				% [label, _sci(dx), _sci(dv), vmax]
			)
		)
		for sim in twins:
			sim.free()


## With a max_density_error the iterations stop on the device: the GPU runs the CPU's number of
## iterations, fewer than the cap, more for a tighter error, and the step agrees per particle (a
## stop that left the iterate on the wrong side of the ping-pong, or skipped a needed correction,
## would be off by a whole correction). The column is spawned squeezed (at 0.96 of the rest
## spacing: 8% denser), so its first step iterates; tolerance as
## test_the_correction_moves_particles'.
func test_density_error_stops_on_the_device() -> void:
	var counts := {}
	for error in [0.01, 0.004]:
		var twins := _make_twins(40)
		for sim in twins:
			sim.parameters.max_density_error = error
			sim.spawner.spacing = 0.96 * WATER_SPACING
			sim.step(1)
		var dx := _max_distance(twins[0].get_positions(), twins[1].get_positions())
		var ran: Array[int] = [await settled_iterations(twins[0]), twins[1].get_last_iterations()]
		var label := "max_density_error %s: " % error
		print("  %siterations GPU %d, CPU %d; position %s px" % [label, ran[0], ran[1], _sci(dx)])
		assert_between(ran[1], 1, 39, label + "the CPU stopped before the cap")
		assert_between(ran[0], ran[1] - 1, ran[1] + 1, label + "the GPU ran the CPU's iterations")
		assert_lt(dx, 1e-2, label + "position (px)")
		counts[error] = ran[1]
		for sim in twins:
			sim.free()
	assert_gt(counts[0.004], counts[0.01], "a tighter error runs more iterations")


## The most iterations a step of the last frame ran, once the GPU's statistics have arrived.
func settled_iterations(sim: FluidSimulation2D) -> int:
	await wait_frames(5)
	return sim.get_last_iterations()


## The corrections must matter: the same step without any pressure response (iterations have
## a constraint only where the fluid is compressed) moves particles by far more than the
## tolerance above, so a GPU that skipped its correction passes could not pass unseen.
func test_the_correction_moves_particles() -> void:
	var twins := _make_twins(3)
	var spawn := twins[1].get_positions()
	for sim in twins:
		sim.parameters.gravity = Vector2(0, 20000)
		sim.step(1)
	var gpu := twins[0].get_positions()
	var free_fall := 20000.0 / 120.0 / 120.0
	var worst := 0.0
	for i in spawn.size():
		worst = maxf(worst, absf((gpu[i].y - spawn[i].y) - free_fall))
	assert_gt(worst, 0.05, "some particle moved otherwise than in free fall (px)")
	var dx := _max_distance(gpu, twins[1].get_positions())
	assert_lt(dx, 1e-2, "and the GPU matches the CPU there (px)")
	print("  correction up to %s px; GPU vs CPU %s px" % [_sci(worst), _sci(dx)])
	for sim in twins:
		sim.free()


## A dam break K steps of 1/120 s (up to 1 s, the surge reaching the far wall): trajectories
## part as f32 rounding grows, the statistics stay together. Tolerances as the force solver's:
## mean density 0.5%, centre of mass 1 px, kinetic energy 5%, front 2 px. Past the splash the
## statistics follow the chaos too (measured once: energy 3.8% apart at 1.5 s, 7.3% at 2 s, where
## particles have parted by 300 px), so they are not compared there.
func test_dam_break_statistics_agree_after_k_steps() -> void:
	var twins := _make_twins(3)
	var done := 0
	for k in [10, 60, 120]:
		for sim in twins:
			sim.step(k - done)
		done = k
		var g := _flow_stats(twins[0])
		var c := _flow_stats(twins[1])
		var label := "K=%d: " % k
		_assert_flows_agree(g, c, label)
		print(
			(
				"  K=%d: max divergence %s px; density %s rel, centre %s px, energy %s rel"
				% [
					k,
					_sci(_max_distance(twins[0].get_positions(), twins[1].get_positions())),
					_sci(absf(g.mean_density / c.mean_density - 1.0)),
					_sci(g.centre.distance_to(c.centre)),
					_sci(absf(g.energy / c.energy - 1.0)),
				]
			)
		)
	for sim in twins:
		sim.free()


## Viscosity compiled out (strength 0) still matches the reference after 5 steps (0.05 px/s:
## five times the one-step velocity error with room for its growth), and switching it off
## changes the flow by more than ten times that tolerance.
func test_viscosity_variant_matches_the_reference() -> void:
	var reference := {}
	for mu in [500.0, 0.0]:
		var twins := _make_twins(3)
		for sim in twins:
			sim.parameters.viscosity_strength = mu
			sim.step(5)
		var dv := _max_distance(twins[0].get_velocities(), twins[1].get_velocities())
		assert_lt(dv, 0.05, "viscosity %s: velocity (px/s)" % mu)
		print("  viscosity %s: GPU vs CPU %s px/s" % [mu, _sci(dv)])
		reference[mu] = twins[1].get_velocities()
		for sim in twins:
			sim.free()
	var changed := _max_distance(reference[500.0], reference[0.0])
	assert_gt(changed, 0.5, "switching viscosity off changes velocities (px/s)")
	print("  switching viscosity off changes velocities by %.2f px/s" % changed)


## The realtime preset at its own two steps per frame, 4 s of a dam break on the GPU: nothing
## rejected, the top speed far below the clamp, kinetic energy never above the potential energy
## the column started with, everything finite and in the tank.
func test_realtime_dam_break_is_stable() -> void:
	var sim := _make_sim(DAM_BOUNDS, [Rect2(0, 20, 160, 280)], WATER_SPACING, 0.1)
	sim.parameters = FluidParameters2D.preset("realtime")
	sim.step(0)
	var start := sim.get_positions()
	var g: float = sim.parameters.gravity.y
	var potential := 0.0
	for p in start:
		potential += g * (DAM_BOUNDS.end.y - p.y)
	potential /= start.size()
	var top_speed := 0.0
	var top_energy := 0.0
	for frame in 24:
		sim.step(10)
		top_speed = maxf(top_speed, _max_length(sim.get_velocities()))
		top_energy = maxf(top_energy, _mean_kinetic_energy(sim.get_velocities()))
	var s := check_sound_state(sim, "realtime dam break")
	assert_eq(await settled_rejected_count(sim), 0, "nothing rejected")
	assert_lt(top_speed, 0.2 * sim.parameters.max_speed, "top speed (px/s)")
	assert_lt(top_energy, potential, "kinetic energy per particle below the starting potential")
	assert_almost_eq(sim.get_simulated_time(), 240 * 2.0 / 120.0, 1e-9, "simulated time (s)")
	print(
		(
			"  4 s: top speed %.0f px/s, top kinetic energy %.3f of the potential, %s"
			% [top_speed, top_energy / potential, s]
		)
	)
	sim.free()


## The dispatches a frame records follow the pipeline: per step predict (with the count), the
## hash's scan blocks, scan totals, scatter and reorder (5), then density, forces
## and integrate (3) for the force solver, or per iteration a constraint and a correction and
## then the integrate pass (2 k + 1) for the position-based one; and one instance pass per
## frame. A pass added or lost shows here (the bench measures what they cost).
func test_dispatches_per_frame_follow_the_pipeline() -> void:
	var sim := _make_sim(DAM_BOUNDS, [Rect2(10, 20, 160, 270)])
	sim.parameters.substeps = 3
	sim.step(1)
	assert_eq(sim.get_last_dispatches(), 3 * (5 + 3) + 1, "forces, 3 substeps")
	sim.parameters = FluidParameters2D.preset("realtime")
	for iterations in [1, 2, 4]:
		sim.parameters.iterations = iterations
		sim.step(1)
		var expected: int = 2 * (5 + 2 * iterations + 1) + 1
		assert_eq(sim.get_last_dispatches(), expected, "position-based, %d iterations" % iterations)
	sim.free()


## With profile_passes on, get_pass_times() has one entry per pass of a step, in the pipeline's
## order, each with a GPU time; off, it is empty again.
func test_pass_times_follow_the_pipeline() -> void:
	var sim := _make_sim(DAM_BOUNDS, [Rect2(10, 20, 160, 270)])
	sim.parameters = FluidParameters2D.preset("realtime")
	sim.profile_passes = true
	# The timestamps arrive a few frames after the frame that recorded them.
	for frame in 6:
		sim.step(1)
		await wait_process_frames(1)
	var times: Dictionary = sim.get_pass_times()
	var names: Array = times.keys()
	print("  %s" % times)
	var iterations: int = sim.parameters.iterations
	assert_eq(names.size(), 5 + 2 * iterations + 1, "one entry per pass of a step")
	if names.size() == 5 + 2 * iterations + 1:
		assert_true(names[0].ends_with("10_predict.glsl"), "first: %s" % names[0])
		assert_true(names[5].ends_with("72_pbf_constraint.glsl"), "sixth: %s" % names[5])
		assert_true(names[-1].ends_with("94_pbf_integrate.glsl"), "last: %s" % names[-1])
	for name: String in names:
		assert_gt(times[name], 0.0, name)
	sim.profile_passes = false
	for frame in 6:
		sim.step(1)
		await wait_process_frames(1)
	assert_eq(sim.get_pass_times().size(), 0, "no pass times with profile_passes off")
	sim.free()
