extends "res://tests/support/fluid_checks.gd"
## Conservation laws on the GPU (f32), for both solvers in 2D and 3D, as sph_core's
## tests/conservation.rs checks them on the CPU twin: in a closed tank under gravity alone the
## mechanical energy never grows; without gravity, away from the walls, the total momentum stays
## what it was; a settled pool sits at its rest density.

const TANK := Rect2(0, 0, 300, 200)
const COLUMN := Rect2(0, 40, 100, 160)  # on the floor, against the left wall
const SPACING_3D := 0.025  # the 3D presets' spawn spacing (m)
const H_3D := 0.05  # their smoothing radius (m)
const TANK_3D := AABB(Vector3.ZERO, Vector3(0.5, 0.4, 0.2))
const COLUMN_3D := AABB(Vector3.ZERO, Vector3(0.15, 0.25, 0.2))
const PRESETS := ["water", "realtime"]


## A paused GPU simulation of `preset` in `tank` (a Rect2: 2D, an AABB: 3D), the spawner filling
## `region` at the presets' spacing with `jitter` spacings.
func _gpu_sim(preset: String, tank: Variant, region: Variant, jitter: float) -> Node:
	var sim: Node
	if tank is AABB:
		sim = FluidSimulation3D.new()
		sim.parameters = FluidParameters3D.preset(preset)
		sim.spawner = ParticleSpawner3D.new()
		sim.spawner.spacing = SPACING_3D
		sim.spawner.jitter = jitter * SPACING_3D
		var boxes: Array[AABB] = [region]
		sim.spawner.regions = boxes
	else:
		sim = FluidSimulation2D.new()
		sim.parameters = FluidParameters2D.preset(preset)
		sim.spawner = ParticleSpawner2D.new()
		sim.spawner.spacing = WATER_SPACING
		sim.spawner.jitter = jitter * WATER_SPACING
		var rects: Array[Rect2] = [region]
		sim.spawner.regions = rects
	sim.paused = true
	sim.bounds = tank
	sim.spawner.random_seed = 7
	add_child(sim)
	sim.step(0)
	assert_eq(sim.get_backend(), "gpu")
	return sim


## "2D" or "3D", and the preset, for labels.
func _label(sim: Node, preset: String) -> String:
	return "%s %s" % ["3D" if sim is FluidSimulation3D else "2D", preset]


## Kinetic plus gravitational potential energy per particle (mass 1), -g.x from the origin.
func _mechanical_energy(sim: Node) -> float:
	var g: Variant = sim.parameters.gravity
	var potential := 0.0
	for p in sim.get_positions():
		potential -= g.dot(p)
	return _mean_kinetic_energy(sim.get_velocities()) + potential / sim.get_particle_count()


## The potential energy per particle above the floor gravity points to (2D: y down, the floor at
## the tank's end; 3D: y up, at its start).
func _potential_above_floor(sim: Node) -> float:
	var g: float = sim.parameters.gravity.y
	var floor_y: float = sim.bounds.end.y if g > 0.0 else sim.bounds.position.y
	var sum := 0.0
	for p in sim.get_positions():
		sum += g * (floor_y - p.y)
	return sum / sim.get_particle_count()


## A dam break from a settled column (conservation.rs's): the column settles for 1 s behind a
## wall at its right side, then the wall goes and it collapses in the closed tank (2D: 2 s; 3D:
## 0.5 s for the force solver's 50 substeps a frame, 2 s for the position-based one), checked
## every frame. The largest rise of the mechanical energy above its value at the release, over
## the column's potential energy above the floor then, stays below 0.03: the CPU twin's rises are
## 0.0036 and 0.015 in 2D (forces, position-based), 0.011 and 0.0079 in 3D, the GPU's about the
## same (the test prints them), and a step that gained energy gains tenths of it.
func test_mechanical_energy_never_grows() -> void:
	for preset in PRESETS:
		for tank: Variant in [TANK, TANK_3D]:
			var column: Variant = COLUMN_3D if tank is AABB else COLUMN
			var frames := 30 if tank is AABB and preset == "water" else 120
			var sim := _gpu_sim(preset, tank, column, 0.0)
			var label := _label(sim, preset)
			var held: Variant = tank
			held.size.x = column.end.x
			sim.bounds = held
			sim.step(60)
			sim.bounds = tank
			var start := _mechanical_energy(sim)
			var above_floor := _potential_above_floor(sim)
			var top := start
			var low := start
			for frame in frames:
				sim.step(1)
				var e := _mechanical_energy(sim)
				top = maxf(top, e)
				low = minf(low, e)
			var rise := (top - start) / above_floor
			var released := (start - low) / above_floor
			assert_lt(rise, 0.03, label + ": energy rise over the potential energy")
			assert_gt(released, 0.1, label + ": the column did collapse")
			assert_eq(await settled_rejected_count(sim), 0, label + ": nothing rejected")
			print(
				(
					"  %s: energy rise %s, released %.3f of the potential energy"
					% [label, _sci(rise), released]
				)
			)
			sim.free()


## The smallest distance from any of `positions` to a wall of `tank` (2D or 3D).
func _closest_to_a_wall(positions: Variant, tank: Variant) -> float:
	var closest := INF
	for p in positions:
		var near: Variant = (p - tank.position).min(tank.end - p)
		for axis in 3 if tank is AABB else 2:
			closest = minf(closest, near[axis])
	return closest


## A jittered blob in the middle of the tank, given one velocity, flies for 0.5 s without gravity
## and never nears a wall (h): its total momentum is what it started with. The position-based
## solver's corrections and viscosity act in equal and opposite pairs, so only f32 rounding moves
## it (measured 5e-6 and 4e-6 of the blob's momentum in 2D and 3D; 1e-4 allows it, and a
## correction that is not antisymmetric drifts by 4e-3 here). The force solver divides each
## pair's pressure by the particle's own density, so a pair of different densities exchanges
## momentum unequally; the jittered spawn's pressures, in the first few frames, are where it
## shows: measured 0.018 of the blob's momentum in 2D and 0.245 in 3D (the CPU twin the same; 2e-3
## without the jitter), a property of that formulation the limits 0.05 and 0.4 only hold at. A
## pair force of the wrong sign drifts by several times the blob's momentum.
func test_momentum_is_conserved_away_from_the_walls() -> void:
	var limits := {"2D water": 0.05, "3D water": 0.4, "2D realtime": 1e-4, "3D realtime": 1e-4}
	var cases := [
		[TANK, Rect2(110, 60, 80, 80), Vector2(120, 40), H],
		[
			AABB(Vector3.ZERO, Vector3(0.6, 0.4, 0.35)),
			AABB(Vector3(0.1, 0.125, 0.1), Vector3(0.15, 0.15, 0.15)),
			Vector3(0.3, 0.1, 0.05),
			H_3D
		],
	]
	for preset in PRESETS:
		for c in cases:
			var sim := _gpu_sim(preset, c[0], c[1], 0.1)
			var label := _label(sim, preset)
			sim.parameters.gravity *= 0.0
			sim.spawner.initial_velocity = c[2]
			sim.step(0)
			var n: int = sim.get_particle_count()
			var start: Variant = _mean_position(sim.get_velocities())
			assert_lt(
				(start - c[2]).length(), 1e-5 * c[2].length(), label + ": all at the velocity"
			)
			var drift := 0.0
			var closest := INF
			for frame in 6:
				sim.step(5)
				var change: Variant = _mean_position(sim.get_velocities()) - start
				drift = maxf(drift, change.length() / c[2].length())
				closest = minf(closest, _closest_to_a_wall(sim.get_positions(), c[0]))
			assert_gt(closest, c[3], label + ": no particle came within h of a wall")
			assert_lt(drift, limits[label], label + ": momentum drift over the blob's")
			assert_eq(await settled_rejected_count(sim), 0, label + ": nothing rejected")
			print(
				(
					"  %s: N=%d, momentum drift %s, closest to a wall %s"
					% [label, n, _sci(drift), _sci(closest)]
				)
			)
			sim.free()


## A pool spanning the tank settled for 1 s (3D force solver: 0.5 s): the mean density of its
## interior (2h from the walls, the floor and the spawn's surface) within 3% of rho0, as its CPU
## twin's (0.983 and 0.981 of it for the force solver in 2D and 3D, 1.011 and 1.017 for the
## position-based one).
func test_settled_pool_sits_at_its_rest_density() -> void:
	var cases := [
		[TANK, Rect2(0, 100, 300, 100), Rect2(2 * H, 100 + 2 * H, 300 - 4 * H, 100 - 4 * H)],
		[
			AABB(Vector3.ZERO, Vector3(0.3, 0.35, 0.25)),
			AABB(Vector3.ZERO, Vector3(0.3, 0.25, 0.25)),
			AABB(Vector3.ONE * 2 * H_3D, Vector3(0.3, 0.25, 0.25) - Vector3.ONE * 4 * H_3D),
		],
	]
	for preset in PRESETS:
		for c in cases:
			var sim := _gpu_sim(preset, c[0], c[1], 0.1)
			var label := _label(sim, preset)
			sim.step(30 if c[0] is AABB and preset == "water" else 60)
			var positions: Variant = sim.get_positions()
			var densities: PackedVector2Array = sim.get_densities()
			var sum := 0.0
			var count := 0
			for i in positions.size():
				if c[2].has_point(positions[i]):
					sum += densities[i].x
					count += 1
			assert_gt(count, 10, label + ": interior particles to average")
			var ratio := sum / maxi(count, 1) / float(sim.parameters.target_density)
			assert_almost_eq(ratio, 1.0, 0.03, label + ": interior density over rho0")
			assert_eq(await settled_rejected_count(sim), 0, label + ": nothing rejected")
			print("  %s: interior density %.4f of rho0 (%d particles)" % [label, ratio, count])
			sim.free()
