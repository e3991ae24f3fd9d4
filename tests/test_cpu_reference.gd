extends "res://tests/support/fluid_checks.gd"
## The GPU (f32) against the CPU reference solver (f64, the oracle) from one spawned state:
## per particle after one substep, and on statistics of a dam break after K substeps.

const F32_EPS := 1.1920929e-07  # 2^-23
const DAM_BOUNDS := Rect2(0, 0, 400, 300)


## Two paused twins, one per backend, from the same spawn and parameters, one substep a frame.
func _make_twins() -> Array[FluidSimulation2D]:
	var twins: Array[FluidSimulation2D] = []
	for backend in ["gpu", "cpu"]:
		var sim := _make_sim(DAM_BOUNDS, [Rect2(10, 20, 160, 270)])
		sim.force_cpu = backend == "cpu"
		sim.parameters.substeps = 1
		sim.step(0)
		assert_eq(sim.get_backend(), backend)
		twins.append(sim)
	return twins


## One substep from the spawn. Tolerances from f32 (eps = 2^-23) against f64:
## - density: a sum of ~30 positive terms, each rounded: relative n * eps = 4e-6; allow 1e-5.
## - velocity: the force sums ~30 pressure terms that mostly cancel, so its f32 error is eps
##   times the sum of their magnitudes, up to ~20x the net force in a lattice at rest: allow
##   1e-4 of the largest speed the step produced (~800 eps).
## - position: the GPU stores positions in f32, so a position is off by up to half an ulp of
##   its magnitude (|x| < 512 px: 3e-5 px); allow 4 ulps plus dt times the velocity tolerance.
func test_one_substep_agrees_per_particle() -> void:
	_check_one_substep(false)


## The same with clamp_negative_pressure: particles below the rest density (the spawned
## lattice is 1.2% below it) feel no pull, and both backends agree on it. The clamp must change
## the step, or this would test nothing.
func test_one_substep_agrees_with_negative_pressure_clamped() -> void:
	var clamped := _check_one_substep(true)
	var unclamped := _make_sim(DAM_BOUNDS, [Rect2(10, 20, 160, 270)])
	unclamped.force_cpu = true
	unclamped.parameters.substeps = 1
	unclamped.step(1)
	var changed := _max_distance(clamped, unclamped.get_velocities())
	assert_gt(changed, 1.0, "the clamp changes some velocity (px/s)")
	unclamped.free()


## One substep on both twins, compared as above; returns the CPU's velocities.
func _check_one_substep(clamp_negative_pressure: bool) -> PackedVector2Array:
	var twins := _make_twins()
	for sim in twins:
		sim.parameters.clamp_negative_pressure = clamp_negative_pressure
		sim.step(1)
	var gpu := twins[0]
	var cpu := twins[1]
	var dg := gpu.get_densities()
	var dc := cpu.get_densities()
	var worst_density := 0.0
	for i in dc.size():
		worst_density = maxf(worst_density, absf(dg[i].x - dc[i].x) / dc[i].x)
	var vmax := _max_length(cpu.get_velocities())
	var v_tol := 1e-4 * vmax
	var dv := _max_distance(gpu.get_velocities(), cpu.get_velocities())
	var ulp := 512.0 * F32_EPS
	var x_tol := 4.0 * ulp + gpu.parameters.time_step * v_tol
	var dx := _max_distance(gpu.get_positions(), cpu.get_positions())
	assert_lt(worst_density, 1e-5, "density, relative")
	assert_lt(dv, v_tol, "velocity (px/s), largest speed %.1f px/s" % vmax)
	assert_lt(dx, x_tol, "position (px)")
	var label := (
		"  1 substep, N=%d, negative pressure clamped %s:" % [dc.size(), clamp_negative_pressure]
	)
	print(
		(
			"%s density %s rel, velocity %s px/s (of %.0f), position %s px"
			% [label, _sci(worst_density), _sci(dv), vmax, _sci(dx)]
		)
	)
	var velocities := cpu.get_velocities()
	for sim in twins:
		sim.free()
	return velocities


## A dam break run K substeps on both: the trajectories part (SPH is chaotic: f32 rounding
## grows), but the statistics that matter stay together. Tolerances: mean density 0.5%,
## centre of mass 1 px, kinetic energy 5%, front position 2 px (a third of the spacing). The
## per-particle divergence is printed for each K: it grows with K, which is the point.
func test_dam_break_statistics_agree_after_k_substeps() -> void:
	var twins := _make_twins()
	var done := 0
	for k in [10, 50, 200, 400]:
		for sim in twins:
			sim.step(k - done)
		done = k
		var g := _flow_stats(twins[0])
		var c := _flow_stats(twins[1])
		var label := "K=%d: " % k
		_assert_flows_agree(g, c, label)
		var dx := _max_distance(twins[0].get_positions(), twins[1].get_positions())
		print(
			(
				(
					"  K=%d: max particle divergence %s px; density %s rel, centre %s px,"
					+ " energy %s rel, front %s px"
				)
				% [
					k,
					dx,
					absf(g.mean_density / c.mean_density - 1.0),
					g.centre.distance_to(c.centre),
					absf(g.energy / c.energy - 1.0),
					absf(g.front - c.front),
				]
			)
		)
	for sim in twins:
		sim.free()


## The GPU compiles near pressure and viscosity out of its hot loop when their multipliers are 0
## (the CPU computes every term always). Each variant must still match the reference: 5
## substeps from the spawn (the first substep has uniform velocities, so viscosity acts from the
## second on), velocities within 1e-3 of the largest speed (five substeps of the one-substep
## bound, with room for their growth). And switching a feature off must change the flow by far
## more than that tolerance, or a variant that ignored its switch would pass unseen.
func test_compiled_out_features_match_the_reference() -> void:
	var cpu_velocities := {}
	for variant in [[3e7, 500.0], [0.0, 500.0], [3e7, 0.0], [0.0, 0.0]]:
		var twins := _make_twins()
		for sim in twins:
			sim.parameters.near_pressure_multiplier = variant[0]
			sim.parameters.viscosity_strength = variant[1]
			sim.step(5)
		var reference := twins[1].get_velocities()
		var vmax := _max_length(reference)
		var dv := _max_distance(twins[0].get_velocities(), reference)
		assert_lt(dv, 1e-3 * vmax, "near %s, viscosity %s: velocity (px/s)" % variant)
		cpu_velocities[str(variant)] = reference
		for sim in twins:
			sim.free()
	var all_on: PackedVector2Array = cpu_velocities[str([3e7, 500.0])]
	for off in [[0.0, 500.0], [3e7, 0.0]]:
		var changed := _max_distance(cpu_velocities[str(off)], all_on)
		var tolerance := 1e-3 * _max_length(all_on)
		assert_gt(changed, 10.0 * tolerance, "switching %s off changes the flow" % [off])
		print("  switching %s off changes velocities by %.1f px/s" % [off, changed])
