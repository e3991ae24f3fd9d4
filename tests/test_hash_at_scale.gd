extends "res://tests/support/fluid_checks.gd"
## The GPU's counting sort and neighbour search against the CPU reference at scale: the density
## and near density of every particle, at realistic neighbour counts (the water preset's h = 2.5
## spacings, about 20 neighbours) and at counts that are not powers of two, up to a million
## particles (a hash table of 2^21 keys: the block-total scan runs over several chunks). A
## particle that the sort dropped, duplicated or misfiled would lose or gain at least its own
## kernel term, a relative change of 5% or more, against f32 rounding of about 1e-6.

## Relative tolerance per particle: f32 sums of ~60 terms at positions up to 6400 px, whose
## half-ulp (2.4e-4 px) moves a density by about 1e-5 relative.
const TOLERANCE := 2e-4


## A still block of `n` particles at the water spacing (no gravity, so the hash is built on the
## spawn positions themselves), stepped once on `backend`. In a tank `tank_scale` times the
## block's size: at 1 the tank's grid of cells fits the hash table, so the GPU files cells in a
## dense grid; at 20 it does not, and the GPU hashes them.
func _block(n: int, cpu: bool, brute := false, tank_scale := 1.0) -> FluidSimulation2D:
	var side := sqrt(float(n)) * WATER_SPACING
	var tank := (side + 40.0) * tank_scale
	var sim := _make_sim(Rect2(0, 0, tank, tank), [Rect2(20, 20, side, side)], 0.0, 0.3)
	sim.spawner.particle_count = n
	sim.parameters.gravity = Vector2.ZERO
	sim.parameters.substeps = 1
	sim.neighbour_search = 1 if brute else 0
	sim.force_cpu = cpu
	sim.step(1)
	return sim


## The largest relative difference of density and of near density, and how many particles
## differ by more than the tolerance.
func _compare(gpu: PackedVector2Array, cpu: PackedVector2Array) -> Dictionary:
	var worst := 0.0
	var bad := 0
	for i in cpu.size():
		var d := maxf(
			absf(gpu[i].x - cpu[i].x) / cpu[i].x, absf(gpu[i].y - cpu[i].y) / maxf(cpu[i].y, 1e-30)
		)
		worst = maxf(worst, d)
		if d > TOLERANCE:
			bad += 1
	return {"worst": worst, "bad": bad}


func test_hash_densities_match_the_cpu_up_to_a_million() -> void:
	for setting in [[1000, 1.0], [65537, 1.0], [65537, 20.0], [1000003, 1.0]]:
		var n: int = setting[0]
		var gpu := _block(n, false, false, setting[1])
		var cpu := _block(n, true, false, setting[1])
		assert_eq(gpu.get_backend(), "gpu")
		assert_eq(gpu.get_particle_count(), n)
		assert_eq(cpu.get_particle_count(), n)
		var seen := _compare(gpu.get_densities(), cpu.get_densities())
		var label := "N=%d, tank %sx" % setting
		assert_eq(seen.bad, 0, "%s: particles off by more than %s" % [label, TOLERANCE])
		print("  %s: worst relative density difference %s" % [label, _sci(seen.worst)])
		gpu.free()
		cpu.free()


## GPU brute force against the CPU's (every pair), where the sort plays no part.
func test_brute_force_densities_match_the_cpu() -> void:
	var gpu := _block(3001, false, true)
	var cpu := _block(3001, true, true)
	var seen := _compare(gpu.get_densities(), cpu.get_densities())
	assert_eq(seen.bad, 0, "particles off by more than %s" % TOLERANCE)
	print("  N=3001 brute force: worst relative density difference %s" % _sci(seen.worst))
	gpu.free()
	cpu.free()


## The tank grows live until its grid no longer fits the table (the GPU hashes its cells), then
## shrinks back (a dense grid again): each step's densities still match the CPU's. The dense
## grid's steps count, scan and clear only its own keys, so a count left beyond them would
## misfile the hashed step after it.
func test_cells_switch_between_dense_grid_and_hash() -> void:
	var n := 1000
	var twins: Array[FluidSimulation2D] = [_block(n, false), _block(n, true)]
	var small := twins[0].bounds
	for tank in [small.grow(4000.0), small, small.grow(4000.0), small]:
		for sim in twins:
			sim.bounds = tank
			sim.step(1)
		var seen := _compare(twins[0].get_densities(), twins[1].get_densities())
		assert_eq(seen.bad, 0, "tank %s: particles off by more than %s" % [tank.size, TOLERANCE])
		print("  tank %s: worst relative density difference %s" % [tank.size, _sci(seen.worst)])
	for sim in twins:
		sim.free()
