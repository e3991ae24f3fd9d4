extends "res://tests/support/fluid_checks.gd"
## Conservation laws on the GPU (f32), for both solvers, as sph_core's tests/conservation.rs
## checks them on the CPU twin: in a closed tank under gravity alone the mechanical energy never
## grows; without gravity, away from the walls, the total momentum stays what it was; a settled
## pool sits at its rest density.

const TANK := Rect2(0, 0, 300, 200)
const COLUMN := Rect2(0, 40, 100, 160)  # on the floor, against the left wall
const PRESETS := ["water", "realtime"]


## A paused GPU simulation of `preset` in TANK, the spawner filling `region` at the preset's
## spacing (both presets': WATER_SPACING) with `jitter` (px).
func _gpu_sim(preset: String, region: Rect2, jitter: float) -> FluidSimulation2D:
	var sim := _make_sim(TANK, [region], WATER_SPACING, jitter)
	sim.parameters = FluidParameters2D.preset(preset)
	sim.step(0)
	assert_eq(sim.get_backend(), "gpu")
	return sim


## Kinetic plus gravitational potential energy per particle (mass 1), (px/s)^2.
func _mechanical_energy(sim: FluidSimulation2D) -> float:
	var g: Vector2 = sim.parameters.gravity
	var potential := 0.0
	for p in sim.get_positions():
		potential -= g.dot(p)
	var n := sim.get_particle_count()
	return _mean_kinetic_energy(sim.get_velocities()) + potential / n


## A dam break from a settled column (conservation.rs's): COLUMN settles for 1 s behind a wall at
## its right side, then the wall goes and it collapses for 2 s in the closed tank, checked every
## frame. The largest rise of the mechanical energy above its value at the release, over the
## column's potential energy above the floor then, stays below 0.03: the CPU twin's measured rises
## are 0.0036 (forces) and 0.015 (position-based), the GPU's 0.0030 and 0.014, and a step that
## gained energy gains tenths of it.
func test_mechanical_energy_never_grows() -> void:
	for preset in PRESETS:
		var sim := _gpu_sim(preset, COLUMN, 0.0)
		sim.bounds = Rect2(TANK.position, Vector2(COLUMN.end.x, TANK.size.y))
		sim.step(60)
		sim.bounds = TANK
		var start := _mechanical_energy(sim)
		var g: float = sim.parameters.gravity.y
		var above_floor := 0.0
		for p in sim.get_positions():
			above_floor += g * (TANK.end.y - p.y)
		above_floor /= sim.get_particle_count()
		var top := start
		var low := start
		for frame in 120:
			sim.step(1)
			var e := _mechanical_energy(sim)
			top = maxf(top, e)
			low = minf(low, e)
		var rise := (top - start) / above_floor
		assert_lt(rise, 0.03, preset + ": energy rise over the potential energy")
		assert_gt((start - low) / above_floor, 0.1, preset + ": the column did collapse")
		assert_eq(await settled_rejected_count(sim), 0, preset + ": nothing rejected")
		print(
			(
				"  %s: energy rise %s, released %.3f of the potential energy"
				% [preset, _sci(rise), (start - low) / above_floor]
			)
		)
		sim.free()


## Total momentum per particle (mass 1), px/s.
func _momentum(sim: FluidSimulation2D) -> Vector2:
	return _mean_position(sim.get_velocities())


## A jittered blob in the middle of the tank, given one velocity, flies for 0.5 s without gravity
## and never nears a wall (h): its total momentum is what it started with. The position-based
## solver's corrections and viscosity act in equal and opposite pairs, so only f32 rounding moves
## it (measured 5e-6 of the blob's momentum; 1e-4 allows it, and a correction that is not
## antisymmetric drifts by a tenth on the CPU twin). The force solver divides each pair's
## pressure by the particle's own density, so a pair of different densities (the jitter, the
## blob's edge) exchanges momentum unequally: measured 0.018 here; 0.05 allows it, and a pair
## force of the wrong sign drifts by far more.
func test_momentum_is_conserved_away_from_the_walls() -> void:
	var limits := {"water": 0.05, "realtime": 1e-4}
	var velocity := Vector2(120, 40)
	for preset in PRESETS:
		var sim := _gpu_sim(preset, Rect2(110, 60, 80, 80), 0.1 * WATER_SPACING)
		sim.parameters.gravity = Vector2.ZERO
		sim.spawner.initial_velocity = velocity
		sim.step(0)
		var start := _momentum(sim)
		assert_almost_eq(start, velocity, Vector2(1e-3, 1e-3), "every particle at the velocity")
		var drift := 0.0
		var closest := INF
		for frame in 6:
			sim.step(5)
			drift = maxf(drift, (_momentum(sim) - start).length() / velocity.length())
			for p in sim.get_positions():
				closest = minf(closest, minf(minf(p.x, TANK.end.x - p.x), minf(p.y, TANK.end.y - p.y)))
		assert_gt(closest, H, preset + ": no particle came within h of a wall (px)")
		assert_lt(drift, limits[preset], preset + ": momentum drift over the blob's")
		assert_eq(await settled_rejected_count(sim), 0, preset + ": nothing rejected")
		print("  %s: momentum drift %s, closest to a wall %.1f px" % [preset, _sci(drift), closest])
		sim.free()


## A pool spanning the tank, 100 px deep, settled for 1 s: the mean density of its interior (2h
## from the walls, the floor and the spawn's surface) within 3% of rho0, as its CPU twin's (0.983
## of it for the force solver, 1.011 for the position-based one).
func test_settled_pool_sits_at_its_rest_density() -> void:
	for preset in PRESETS:
		var sim := _gpu_sim(preset, Rect2(0, 100, 300, 100), 0.1 * WATER_SPACING)
		sim.step(60)
		var interior := Rect2(2.0 * H, 100 + 2.0 * H, TANK.size.x - 4.0 * H, 100 - 4.0 * H)
		var positions := sim.get_positions()
		var densities := sim.get_densities()
		var sum := 0.0
		var count := 0
		for i in positions.size():
			if interior.has_point(positions[i]):
				sum += densities[i].x
				count += 1
		assert_gt(count, 50, preset + ": interior particles to average")
		var ratio := sum / maxi(count, 1) / float(sim.parameters.target_density)
		assert_almost_eq(ratio, 1.0, 0.03, preset + ": interior density over rho0")
		assert_eq(await settled_rejected_count(sim), 0, preset + ": nothing rejected")
		print("  %s: interior density %.4f of rho0 (%d particles)" % [preset, ratio, count])
		sim.free()
