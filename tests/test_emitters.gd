extends "res://tests/support/fluid_checks.gd"
## Emitters and drains on both backends: the counts that add up every frame (spawned + emitted -
## drained = live), a hose of known rate filling a closed tank to the count and the height its
## rate and spacing give, with no particle landing on another at the nozzle, a drain emptying a
## tank, a full budget that makes the emitters wait with one warning and go on once a drain
## frees room, and bad input warned about by name.

const FRAME := 1.0 / 60.0
## A 2D tank 200 px wide and 300 deep, empty.
const TANK_2D := Rect2(0, 0, 200, 300)
## A tank 0.3 m a side and 0.4 m high, empty.
const TANK_3D := Vector3(0.3, 0.4, 0.3)


## An empty closed tank (the realtime preset) of `dim` dimensions, on the CPU twin or the GPU,
## with a budget of `budget`, started (unless `start` is false).
func _tank(dim: int, cpu: bool, budget: int, start := true) -> Node:
	var sim: Node
	if dim == 2:
		sim = FluidSimulation2D.new()
		sim.parameters = FluidParameters2D.preset("realtime")
		sim.bounds = TANK_2D
		var spawner := ParticleSpawner2D.new()
		spawner.regions = []
		sim.spawner = spawner
	else:
		sim = FluidSimulation3D.new()
		sim.parameters = FluidParameters3D.preset("realtime")
		sim.bounds = AABB(Vector3.ZERO, TANK_3D)
		var spawner := ParticleSpawner3D.new()
		spawner.regions = []
		sim.spawner = spawner
	sim.paused = true
	sim.force_cpu = cpu
	sim.max_particles = budget
	add_child(sim)
	if start:
		sim.simulate(0.0)
	return sim


## A hose in `sim` near the top of its tank, in the middle, pointing down.
func _hose(sim: Node, dim: int, rate: float, speed: float) -> Node:
	var hose: Node
	if dim == 2:
		hose = FluidEmitter2D.new()
		hose.position = Vector2(TANK_2D.size.x * 0.5, 30.0)
		hose.rotation = PI / 2.0
		hose.width = 32.0
	else:
		hose = FluidEmitter3D.new()
		hose.position = Vector3(TANK_3D.x * 0.5, TANK_3D.y - 0.05, TANK_3D.z * 0.5)
		# -z turned to -y.
		hose.rotation = Vector3(-PI / 2.0, 0.0, 0.0)
		hose.radius = 0.04
	hose.rate = rate
	hose.speed = speed
	sim.add_child(hose)
	return hose


func _label(dim: int, cpu: bool) -> String:
	return "%dD %s" % [dim, "cpu" if cpu else "gpu"]


## The depth axis's bottom and the sign towards the top: 2D's y points down.
func _bottom(dim: int) -> float:
	return TANK_2D.size.y if dim == 2 else 0.0


func _up(dim: int) -> float:
	return -1.0 if dim == 2 else 1.0


## The closest two particles within three spacings of the nozzle at `nozzle`.
func _closest_at(sim: Node, nozzle: Variant, spacing: float) -> float:
	var near := []
	for p in sim.get_positions():
		if p.distance_to(nozzle) < 3.0 * spacing:
			near.append(p)
	var closest := INF
	for i in near.size():
		for j in range(i + 1, near.size()):
			closest = minf(closest, near[i].distance_to(near[j]))
	return closest


## Twice the depth under which half the particles lie: the water's height, whatever the top's
## waves.
func _median_height(sim: Node, dim: int) -> float:
	var depths: Array[float] = []
	for p in sim.get_positions():
		depths.append((p.y - _bottom(dim)) * _up(dim))
	depths.sort()
	return 2.0 * depths[depths.size() / 2]


## Makes `sim`'s solver iterate until its density error is under `error` (0: as the preset).
func _hold_density(sim: Node, error: float) -> void:
	if error > 0.0:
		sim.parameters.max_density_error = error
		sim.parameters.iterations = 60


## A few frames with nothing emitted, so that the GPU's counts (read back two or three frames
## late) catch up.
func _settle_counts(sim: Node, frames := 8) -> void:
	for i in frames:
		sim.simulate(FRAME)
		await wait_process_frames(1)


## A hose of known rate fills a closed tank for 3 s, then the water settles: the emitted count
## is the rate's, every particle is alive, the water's height is what the count and the spacing
## give (a particle per spacing^DIM), no step was rejected, and no two particles near the
## nozzle came closer than a third of a spacing (read every frame). The realtime preset's few
## iterations leave the water a few per cent denser than the lattice; with max_density_error
## (the last case) it holds the lattice's height within 3%.
func test_a_hose_fills_a_closed_tank_at_its_rate() -> void:
	for c in [[2, true, 0.0], [2, false, 0.0], [3, true, 0.0], [3, false, 0.0], [3, false, 0.005]]:
		var dim: int = c[0]
		var cpu: bool = c[1]
		var density_error: float = c[2]
		var label := _label(dim, cpu) + (" max_density_error" if density_error > 0.0 else "")
		var sim := _tank(dim, cpu, 4096)
		_hold_density(sim, density_error)
		var spacing: float = sim.parameters.particle_spacing
		var rate := 120.0 if dim == 2 else 400.0
		var hose := _hose(sim, dim, rate, 150.0 if dim == 2 else 1.0)
		var seconds := 3.0
		var closest := INF
		for i in int(seconds / FRAME):
			sim.simulate(FRAME)
			await wait_process_frames(1)
			closest = minf(closest, _closest_at(sim, hose.position, spacing))
		hose.enabled = false
		for i in 120:
			sim.simulate(FRAME)
			await wait_process_frames(1)
		var emitted: int = hose.get_emitted_count()
		var expected := rate * seconds
		assert_almost_eq(float(emitted), expected, expected * 0.03, label + ": the rate's count")
		assert_eq(sim.get_particle_count(), emitted, label + ": every emitted particle is alive")
		assert_eq(sim.get_rejected_count(), 0, label + ": no step rejected")
		assert_gt(closest, spacing / 3.0, label + ": no particle lands on another at the nozzle")
		# The height the count gives, against the water's top: the mean of the highest
		# particles (one per spacing across the tank) plus half a spacing.
		var area: float = TANK_2D.size.x if dim == 2 else TANK_3D.x * TANK_3D.z
		var height := emitted * pow(spacing, dim) / area
		var depths: Array[float] = []
		for p in sim.get_positions():
			depths.append((p.y - _bottom(dim)) * _up(dim))
		depths.sort()
		var measured := _median_height(sim, dim)
		sim.free()
		# The preset's water at rest is a few per cent denser than the spawn lattice (its
		# particles a little closer than particle_spacing): the same count spawned on the
		# lattice and settled gives the height that the spacing and the preset give.
		var pool := _tank(dim, cpu, 0)
		_hold_density(pool, density_error)
		if dim == 2:
			var rects: Array[Rect2] = [
				Rect2(Vector2(0, TANK_2D.size.y - height), Vector2(TANK_2D.size.x, height))
			]
			pool.spawner.regions = rects
		else:
			var boxes: Array[AABB] = [AABB(Vector3.ZERO, Vector3(TANK_3D.x, height, TANK_3D.z))]
			pool.spawner.regions = boxes
		pool.spawner.jitter = 0.1
		pool.simulate(0.0)
		var count: int = pool.get_particle_count()
		for i in 120:
			pool.simulate(FRAME)
		var settled := _median_height(pool, dim) * emitted / count
		pool.free()
		print(
			(
				"%s: emitted %d, lattice height %.4f, settled %.4f, measured %.4f, closest %.3f spacings"
				% [label, emitted, height, settled, measured, closest / spacing]
			)
		)
		assert_almost_eq(measured, settled, settled * 0.03, label + ": the water's height")
		var off := 0.03 if density_error > 0.0 else 0.06
		assert_almost_eq(measured, height, height * off, label + ": near the lattice's")


## A hose and a drain together: spawned + emitted - drained = live, every frame on the CPU, and
## on the GPU every frame within what its two or three frames of late readbacks hold (then
## exactly once they have arrived); the drain counts what the fluid lost.
func test_counts_add_up_every_frame() -> void:
	for dim in [2, 3]:
		for cpu in [true, false]:
			var label := _label(dim, cpu)
			var sim := _tank(dim, cpu, 4096)
			var rate := 120.0 if dim == 2 else 400.0
			var hose := _hose(sim, dim, rate, 150.0 if dim == 2 else 1.0)
			var drain := _floor_drain(sim, dim)
			var per_frame := ceili(rate * FRAME) + 12
			var worst := 0
			for i in 150:
				sim.simulate(FRAME)
				await wait_process_frames(1)
				var c: Dictionary = sim.get_particle_counts()
				var gap: int = hose.get_emitted_count() - drain.get_drained_count() - c.live
				if cpu:
					assert_eq(
						gap, 0, "%s frame %d: spawned + emitted - drained = live" % [label, i]
					)
				worst = maxi(worst, absi(gap))
				assert_eq(c.dropped, 0, label + ": nothing dropped")
			hose.enabled = false
			await _settle_counts(sim, 60)
			var c: Dictionary = sim.get_particle_counts()
			print(
				(
					"%s: emitted %d drained %d live %d, worst gap %d"
					% [label, hose.get_emitted_count(), drain.get_drained_count(), c.live, worst]
				)
			)
			assert_gt(drain.get_drained_count(), 0, label + ": the drain took particles")
			assert_eq(
				c.spawned + hose.get_emitted_count() - drain.get_drained_count(),
				c.live,
				label + ": the counts add up"
			)
			assert_eq(
				drain.get_drained_count(), c.removed, label + ": the drain counts every removal"
			)
			assert_lt(
				worst, 4 * per_frame, label + ": the GPU's late counts stay within a few frames"
			)
			sim.free()


## A budget of 0 gives a node that starts with an emitter 16,384 slots, and one without
## emitters its spawner's count; an emitter added later does not restart the simulation.
func test_a_node_with_emitters_gets_room_by_default() -> void:
	for dim in [2, 3]:
		for cpu in [true, false]:
			var label := _label(dim, cpu)
			var sim := _tank(dim, cpu, 0, false)
			_hose(sim, dim, 100.0, 1.0)
			sim.simulate(0.0)
			assert_eq(sim.get_particle_counts().budget, 16384, label + ": room for the emitter")
			sim.free()
			var plain := _tank(dim, cpu, 0)
			assert_eq(plain.get_particle_counts().budget, 0, label + ": no emitter, no room")
			_hose(plain, dim, 100.0, 1.0)
			plain.simulate(FRAME)
			assert_eq(
				plain.get_particle_counts().budget, 0, label + ": a later emitter restarts nothing"
			)
			plain.free()


## A hose whose particles live 0.5 s: on the CPU every frame, the live particles are those
## emitted in the last 29 to 31 frames (the lifetime's 30, with the clock's rounding) and the
## counts add up (spawned + emitted - expired = live); on both backends, once the hose stops,
## every particle leaves and `expired` counts each. A state taken while particles are alive
## gives their leave times back: a node restored from it empties on the same frame as the
## original.
func test_particles_leave_when_their_lifetime_ends() -> void:
	for dim in [2, 3]:
		for cpu in [true, false]:
			var label := _label(dim, cpu)
			var sim := _tank(dim, cpu, 4096)
			var rate := 120.0 if dim == 2 else 400.0
			var hose := _hose(sim, dim, rate, 150.0 if dim == 2 else 1.0)
			hose.lifetime = 0.5
			var emitted: Array[int] = []
			for i in 90:
				emitted.append(hose.get_emitted_count())
				sim.simulate(FRAME)
				await wait_process_frames(1)
				if cpu and i >= 40:
					var c: Dictionary = sim.get_particle_counts()
					var live: int = c.live
					assert_eq(hose.get_emitted_count() - c.expired, live, label + ": counts add up")
					var newest: int = hose.get_emitted_count() - emitted[i - 28]
					var oldest: int = hose.get_emitted_count() - emitted[i - 30]
					if live < newest or live > oldest:
						assert_true(
							false,
							(
								"%s frame %d: %d live, not the %d to %d emitted in the last 29 to 31 frames"
								% [label, i, live, newest, oldest]
							)
						)
						break
			hose.enabled = false
			var state: Resource = sim.get_state() if cpu else null
			var restored: Node = null
			if cpu:
				assert_eq(state.leave_times.size(), state.ids.size(), label + ": a time each")
				assert_gt(state.leave_times[0], 0.0, label + ": hose water has a leave time")
				restored = _tank(dim, cpu, 4096)
				restored.set_state(state)
			var emptied := -1
			for i in 45:
				sim.simulate(FRAME)
				if restored != null:
					restored.simulate(FRAME)
					assert_eq(
						restored.get_particle_count(),
						sim.get_particle_count(),
						label + ": restored"
					)
				await wait_process_frames(1)
				if emptied < 0 and sim.get_particle_count() == 0:
					emptied = i
			var c: Dictionary = sim.get_particle_counts()
			print(
				(
					"%s: emitted %d, expired %d, empty %d frames after the hose stopped"
					% [label, hose.get_emitted_count(), c.expired, emptied]
				)
			)
			assert_gt(hose.get_emitted_count(), int(rate), label + ": the hose ran")
			assert_eq(c.live, 0, label + ": every particle left")
			assert_eq(c.expired, hose.get_emitted_count(), label + ": each counted as expired")
			assert_eq(c.removed, c.expired, label + ": nothing else removed them")
			assert_between(
				emptied, 28, 36, label + ": empty about a lifetime after the hose stopped"
			)
			sim.free()
			if restored != null:
				restored.free()


## A drain a few spacings deep across the floor.
func _floor_drain(sim: Node, dim: int) -> Node:
	var drain: Node
	if dim == 2:
		drain = FluidDrain2D.new()
		var rect := RectangleShape2D.new()
		rect.size = Vector2(TANK_2D.size.x, 30.0)
		drain.shape = rect
		drain.position = Vector2(TANK_2D.size.x * 0.5, TANK_2D.size.y)
	else:
		drain = FluidDrain3D.new()
		var box := BoxShape3D.new()
		box.size = Vector3(TANK_3D.x, 0.1, TANK_3D.z)
		drain.shape = box
		drain.position = Vector3(TANK_3D.x * 0.5, 0.0, TANK_3D.z * 0.5)
	sim.add_child(drain)
	return drain


## A tank of spawned water over a drain across its floor: it empties, and the drain counts
## every particle.
func test_a_drain_empties_a_tank() -> void:
	for dim in [2, 3]:
		for cpu in [true, false]:
			var label := _label(dim, cpu)
			var sim := _tank(dim, cpu, 0)
			if dim == 2:
				var rects: Array[Rect2] = [Rect2(2, 200, 196, 60)]
				sim.spawner.regions = rects
			else:
				var boxes: Array[AABB] = [AABB(Vector3(0, 0.1, 0), Vector3(0.3, 0.06, 0.3))]
				sim.spawner.regions = boxes
			sim.simulate(0.0)
			var spawned: int = sim.get_particle_counts().spawned
			var drain := _floor_drain(sim, dim)
			for i in 120:
				sim.simulate(FRAME)
				await wait_process_frames(1)
			await _settle_counts(sim)
			print(
				(
					"%s: spawned %d, drained %d, live %d"
					% [label, spawned, drain.get_drained_count(), sim.get_particle_count()]
				)
			)
			assert_gt(spawned, 100, label + ": water to drain")
			assert_eq(sim.get_particle_count(), 0, label + ": the tank is empty")
			assert_eq(
				drain.get_drained_count(), spawned, label + ": the drain counted every particle"
			)
			sim.free()


## A hose into a small budget: once it is full the hose waits ("full"), with one warning
## however long it stays full, and drops nothing; a drain then frees room and the hose goes on.
func test_a_full_budget_pauses_the_hose_until_a_drain_frees_room() -> void:
	for cpu in [true, false]:
		var label := _label(2, cpu)
		var sim := _tank(2, cpu, 300)
		var hose := _hose(sim, 2, 120.0, 150.0)
		var warnings := WarningLog.new()
		OS.add_logger(warnings)
		for i in 240:
			sim.simulate(FRAME)
			await wait_process_frames(1)
		var at_full: int = hose.get_emitted_count()
		assert_eq(hose.get_waiting_reason(), "full", label + ": the hose waits for room")
		for i in 60:
			sim.simulate(FRAME)
			await wait_process_frames(1)
		assert_eq(hose.get_emitted_count(), at_full, label + ": nothing emitted while full")
		var drain := _floor_drain(sim, 2)
		for i in 120:
			sim.simulate(FRAME)
			await wait_process_frames(1)
		OS.remove_logger(warnings)
		var full_warnings := 0
		for m in warnings.messages:
			if m.contains("is full"):
				full_warnings += 1
		var c: Dictionary = sim.get_particle_counts()
		print(
			(
				"%s: at full %d, then %d, drained %d, counts %s"
				% [label, at_full, hose.get_emitted_count(), drain.get_drained_count(), c]
			)
		)
		assert_between(at_full, 290, 300, label + ": the hose filled the budget")
		assert_eq(full_warnings, 1, label + ": one warning says the budget is full")
		assert_eq(c.dropped, 0, label + ": nothing dropped")
		assert_gt(
			hose.get_emitted_count(),
			at_full + 100,
			label + ": the hose goes on once the drain frees room"
		)
		sim.free()


## A nozzle under still water waits ("blocked") and places nothing; bad values warn naming the
## property, and nothing breaks: rate NaN or negative, a zero width, a nozzle outside the
## bounds, a negative burst, a drain without a shape.
func test_a_blocked_nozzle_waits_and_bad_input_warns() -> void:
	for cpu in [true, false]:
		var label := _label(2, cpu)
		var sim := _make_sim(Rect2(0, 0, 200, 200), [Rect2(2, 60, 196, 138)])
		sim.parameters = FluidParameters2D.preset("realtime")
		sim.force_cpu = cpu
		sim.max_particles = 4000
		sim.simulate(0.0)
		var spawned: int = sim.get_particle_counts().spawned
		var under := FluidEmitter2D.new()
		under.position = Vector2(100, 150)
		under.rate = 100.0
		sim.add_child(under)
		for i in 60:
			sim.simulate(FRAME)
			await wait_process_frames(1)
		assert_eq(
			under.get_waiting_reason(), "blocked", label + ": a nozzle under still water waits"
		)
		assert_eq(under.get_emitted_count(), 0, label + ": and places nothing")
		under.free()

		var warnings := WarningLog.new()
		OS.add_logger(warnings)
		var bad := {}
		for property in ["rate NaN", "rate -5", "speed", "width", "outside", "lifetime"]:
			var e := FluidEmitter2D.new()
			e.name = property.replace(" ", "_")
			e.position = Vector2(100, 20)
			e.rotation = PI / 2.0
			match property:
				"rate NaN":
					e.rate = NAN
				"rate -5":
					e.rate = -5.0
				"speed":
					e.speed = INF
				"width":
					e.width = 0.0
				"outside":
					e.position = Vector2(-50, 20)
				"lifetime":
					e.lifetime = NAN
			bad[property] = e
			sim.add_child(e)
		bad["outside"].emit(-3)
		var shapeless := FluidDrain2D.new()
		shapeless.name = "Shapeless"
		sim.add_child(shapeless)
		for i in 30:
			sim.simulate(FRAME)
			await wait_process_frames(1)
		OS.remove_logger(warnings)
		var text := warnings.joined()
		for expected in [
			"'rate_NaN'.rate = NaN is not a finite number >= 0",
			"'rate_-5'.rate = -5 is not a finite number >= 0",
			"'speed'.speed = inf is not a finite number >= 0",
			"'width'.width = 0 is not a finite number > 0",
			"'outside' is outside FluidSimulation2D's bounds",
			"'lifetime'.lifetime = NaN is not a finite number >= 0: its particles stay",
			"count = -3 is negative",
			"'Shapeless': shape is empty",
		]:
			assert_true(text.contains(expected), "%s: a warning says '%s'" % [label, expected])
		assert_eq(bad["rate NaN"].get_emitted_count(), 0, label + ": a NaN rate emits nothing")
		assert_eq(bad["outside"].get_emitted_count(), 0, label + ": outside emits nothing")
		assert_gt(bad["width"].get_emitted_count(), 0, label + ": a zero width emits a single file")
		assert_eq(_count_non_finite(sim.get_positions()), 0, label + ": no NaN in the state")
		await _settle_counts(sim)
		var emitted := 0
		for e in bad.values():
			emitted += e.get_emitted_count()
		assert_eq(sim.get_particle_count(), spawned + emitted, label + ": nothing lost")
		sim.free()
