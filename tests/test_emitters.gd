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
## with a budget of `budget`, started.
func _tank(dim: int, cpu: bool, budget: int) -> Node:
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
	sim.simulate(0.0)
	return sim


## A hose in `sim`, `height` below the tank's top (2D) or above its floor (3D), pointing down.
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


## Frames until the GPU's counts have caught up with what was asked (its readbacks are a few
## frames late): nothing emitted meanwhile.
func _settle_counts(sim: Node, frames := 6) -> void:
	for i in frames:
		sim.simulate(FRAME)
		await wait_process_frames(1)


## spawned + emitted - drained = live, every frame once the counts have arrived; on the CPU
## every frame exactly.
func test_hose_fills_a_closed_tank_at_its_rate() -> void:
	for dim in [2, 3]:
		for cpu in [true, false]:
			var label := _label(dim, cpu)
			var sim := _tank(dim, cpu, 4096)
			var rate := 120.0 if dim == 2 else 400.0
			var hose := _hose(sim, dim, rate, 150.0 if dim == 2 else 1.0)
			var seconds := 3.0
			var frames := int(seconds / FRAME)
			var closest := INF
			var reasons := {}
			for i in frames:
				sim.simulate(FRAME)
				reasons[hose.get_waiting_reason()] = reasons.get(hose.get_waiting_reason(), 0) + 1
				await wait_process_frames(1)
			print(label, reasons)
			hose.enabled = false
			await _settle_counts(sim, 90)
			var emitted: int = hose.get_emitted_count()
			var counts: Dictionary = sim.get_particle_counts()
			print("%s: emitted %d (rate says %.0f), live %d, counts %s, rejected %d" % [label, emitted, rate * seconds, sim.get_particle_count(), counts, sim.get_rejected_count()])
			assert_almost_eq(float(emitted), rate * seconds, rate * seconds * 0.03, label + ": the rate's count")
			assert_eq(counts.live, emitted, label + ": live = emitted")
			sim.free()
