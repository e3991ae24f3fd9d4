extends "res://tests/support/fluid_checks.gd"
## The fluid meets the scene (FluidSimulation2D on the GPU): Godot physics bodies as colliders
## with no fluid-specific setup, bodies that move the water, layers, bodies freed or moved by a
## script, the GPU against its CPU twin, and rigid bodies that float or sink.

const TANK := Rect2(0, 0, 600, 300)
const COLUMN := Rect2(4, 40, 150, 256)


## A body of `type` (StaticBody2D, AnimatableBody2D, RigidBody2D...) at `at`, turned by
## `angle`, with one collision shape (or polygon) child.
func _body(type: String, shape_node: Node2D, at: Vector2, angle := 0.0) -> PhysicsBody2D:
	var body: PhysicsBody2D = ClassDB.instantiate(type)
	body.position = at
	body.rotation = angle
	body.add_child(shape_node)
	add_child(body)
	return body


func _shape(shape: Shape2D) -> CollisionShape2D:
	var node := CollisionShape2D.new()
	node.shape = shape
	return node


func _circle(radius: float) -> CollisionShape2D:
	var c := CircleShape2D.new()
	c.radius = radius
	return _shape(c)


func _rectangle(size: Vector2) -> CollisionShape2D:
	var r := RectangleShape2D.new()
	r.size = size
	return _shape(r)


## A solid V (concave at its notch), 100 px wide and 100 px high about its origin.
func _chevron() -> CollisionPolygon2D:
	var p := CollisionPolygon2D.new()
	p.polygon = PackedVector2Array(
		[
			Vector2(-50, -50),
			Vector2(-30, -50),
			Vector2(0, 10),
			Vector2(30, -50),
			Vector2(50, -50),
			Vector2(0, 50)
		]
	)
	return p


## Signed distance (px) from `p` to the surface of `body`'s one shape, negative inside.
func _distance(body: PhysicsBody2D, p: Vector2) -> float:
	var child := body.get_child(0)
	var q: Vector2 = child.global_transform.affine_inverse() * p
	if child is CollisionPolygon2D:
		var outline: PackedVector2Array = child.polygon
		var nearest := INF
		for i in outline.size():
			var a := outline[i]
			var b := outline[(i + 1) % outline.size()]
			nearest = minf(nearest, q.distance_to(Geometry2D.get_closest_point_to_segment(q, a, b)))
		return -nearest if Geometry2D.is_point_in_polygon(q, outline) else nearest
	var shape: Shape2D = child.shape
	if shape is CircleShape2D:
		return q.length() - (shape as CircleShape2D).radius
	var d: Vector2 = q.abs() - (shape as RectangleShape2D).size * 0.5
	return Vector2(maxf(d.x, 0.0), maxf(d.y, 0.0)).length() + minf(maxf(d.x, d.y), 0.0)


func _dam_break(preset: String, cpu := false) -> FluidSimulation2D:
	var sim := _make_sim(TANK, [COLUMN], WATER_SPACING, 0.5)
	sim.parameters = FluidParameters2D.preset(preset)
	sim.force_cpu = cpu
	return sim


## A dam break against a static circle, a turned rectangle and a concave polygon, with both
## solvers: at every check at most 0.2% of the particles are deeper than half a spacing in any
## of them, and the water reaches each (a particle within a spacing of its surface).
func test_water_stays_out_of_static_colliders() -> void:
	var obstacles: Array[PhysicsBody2D] = [
		_body("StaticBody2D", _circle(25), Vector2(230, 250)),
		_body("StaticBody2D", _rectangle(Vector2(90, 14)), Vector2(340, 255), deg_to_rad(30)),
		_body("StaticBody2D", _chevron(), Vector2(480, 248)),
	]
	for preset in ["realtime", "water"]:
		var sim := _dam_break(preset)
		var reached: Array[bool] = [false, false, false]
		var worst := 0
		for check in 12:
			sim.step(10)
			var positions := sim.get_positions()
			for k in obstacles.size():
				var deep := 0
				for p in positions:
					var d := _distance(obstacles[k], p)
					if d < -0.5 * WATER_SPACING:
						deep += 1
					if d < WATER_SPACING:
						reached[k] = true
				worst = maxi(worst, deep)
		var allowed := int(0.002 * sim.get_particle_count())
		assert_true(worst <= allowed, "%s: at most %d deep, was %d" % [preset, allowed, worst])
		assert_eq(reached, [true, true, true], preset + ": the water reached every obstacle")
		assert_eq(await settled_rejected_count(sim), 0, preset + ": nothing rejected")
		print("  %s: deepest check %d of %d particles" % [preset, worst, sim.get_particle_count()])
		sim.free()
	for body in obstacles:
		body.free()


## Without the colliders, the same dam break does run through where they stand: the check
## above can fail. A body on a layer outside the node's mask is such a body.
func test_a_body_on_another_layer_is_ignored() -> void:
	var circle := _body("StaticBody2D", _circle(25), Vector2(230, 250))
	circle.collision_layer = 2
	var sim := _dam_break("realtime")
	assert_gt(_deep_inside_while_flowing(sim, circle), 10, "particles flowed through layer 2")
	sim.collision_mask = 3
	sim.reset()
	assert_eq(_deep_inside_while_flowing(sim, circle), 0, "with layer 2 in the mask, none get in")
	sim.free()
	circle.free()


## The GPU's collider response follows its f64 twin in sph_core: a dam break against the
## three obstacles, after 40 frames, by the flow statistics (trajectories part with f32
## rounding; the tolerances are the GPU-against-CPU checks' own).
func test_gpu_follows_its_cpu_twin() -> void:
	var obstacles: Array[PhysicsBody2D] = [
		_body("StaticBody2D", _circle(25), Vector2(230, 250)),
		_body("StaticBody2D", _rectangle(Vector2(90, 14)), Vector2(340, 255), deg_to_rad(30)),
	]
	for preset in ["realtime", "water"]:
		var twins: Array[FluidSimulation2D] = [_dam_break(preset), _dam_break(preset, true)]
		for sim in twins:
			sim.step(25)
		assert_eq(twins[1].get_backend(), "cpu")
		var g := _flow_stats(twins[0])
		var c := _flow_stats(twins[1])
		_assert_flows_agree(g, c, preset + ": ")
		print(
			(
				"  %s: front %.1f vs %.1f px, energy %.0f vs %.0f"
				% [preset, g.front, c.front, g.energy, c.energy]
			)
		)
		for sim in twins:
			sim.free()
	for body in obstacles:
		body.free()


## More colliders than every GPU thread visits on its own (`UNCULLED_COLLIDERS`, 32): 40 pegs in
## a row on the floor, which each workgroup first culls to those near it. The dam break stays out
## of every peg and reaches the last, and the GPU follows its CPU twin as with the few above.
func test_many_colliders_are_culled_per_workgroup() -> void:
	var pegs: Array[PhysicsBody2D] = []
	for i in 40:
		pegs.append(_body("StaticBody2D", _circle(5), Vector2(175 + 10 * i, 290)))
	var twins: Array[FluidSimulation2D] = [_dam_break("realtime"), _dam_break("realtime", true)]
	for sim in twins:
		sim.step(25)
	var g := _flow_stats(twins[0])
	var c := _flow_stats(twins[1])
	_assert_flows_agree(g, c, "40 pegs: ")
	print(
		(
			"  40 pegs: front %.1f vs %.1f px, energy %.0f vs %.0f"
			% [g.front, c.front, g.energy, c.energy]
		)
	)
	twins[1].free()
	var sim := twins[0]
	var deep := 0
	var reached_last := false
	for check in 8:
		sim.step(10)
		for p in sim.get_positions():
			for peg in pegs:
				if _distance(peg, p) < -0.5 * WATER_SPACING:
					deep += 1
			reached_last = reached_last or _distance(pegs[-1], p) < WATER_SPACING
	assert_eq(deep, 0, "no particle half a spacing inside a peg")
	assert_true(reached_last, "the water reached the last peg")
	assert_eq(await settled_rejected_count(sim), 0, "nothing rejected")
	sim.free()
	for peg in pegs:
		peg.free()


## An AnimatableBody2D paddle swept through still water by a script pushes it: the water ahead
## gains speed along the sweep, and none gets inside the paddle.
func test_a_moving_paddle_pushes_water() -> void:
	var sim := _make_sim(Rect2(0, 0, 400, 200), [Rect2(2, 120, 396, 78)])
	sim.parameters = FluidParameters2D.preset("realtime")
	sim.max_ticks_per_frame = 8
	sim.frame_budget_ms = 1000.0
	var paddle := _body("AnimatableBody2D", _rectangle(Vector2(12, 120)), Vector2(60, 140))
	paddle.sync_to_physics = false
	sim.step(30)
	var still := _mean_velocity(sim)
	sim.paused = false
	var deep := 0
	for frame in 40:
		paddle.position.x += 4.0
		await wait_physics_frames(1)
		for p in sim.get_positions() if frame % 10 == 9 else PackedVector2Array():
			if _distance(paddle, p) < -0.5 * WATER_SPACING:
				deep += 1
	sim.paused = true
	var pushed := _mean_velocity(sim)
	assert_gt(pushed.x - still.x, 5.0, "the water moves along the sweep (px/s)")
	assert_eq(deep, 0, "none inside the paddle")
	print("  mean velocity %s px/s before, %s after" % [still, pushed])
	sim.free()
	paddle.free()


func _mean_velocity(sim: FluidSimulation2D) -> Vector2:
	var sum := Vector2.ZERO
	var velocities := sim.get_velocities()
	for v in velocities:
		sum += v
	return sum / maxi(velocities.size(), 1)


## Bodies are the scene's: one freed mid-run is dropped with no error, and one a script moves
## onto the water pushes the water out of itself within a few frames.
func test_bodies_freed_or_moved_by_a_script() -> void:
	var log := WarningLog.new(Logger.ERROR_TYPE_ERROR)
	OS.add_logger(log)
	var doomed := _body("StaticBody2D", _circle(25), Vector2(230, 250))
	var mover := _body("StaticBody2D", _rectangle(Vector2(60, 60)), Vector2(500, -100))
	var sim := _dam_break("realtime")
	sim.step(20)
	doomed.free()
	sim.step(20)
	mover.position = Vector2(100, 260)
	sim.step(5)
	var deep := 0
	for p in sim.get_positions():
		if _distance(mover, p) < -0.5 * WATER_SPACING:
			deep += 1
	OS.remove_logger(log)
	assert_eq(sim.get_failure(), "")
	assert_eq(log.joined(), "", "no error")
	assert_eq(deep, 0, "the water left the moved box")
	assert_eq(await settled_rejected_count(sim), 0)
	sim.free()
	mover.free()


## Buoyancy: with its gravity off, a box held under the surface and let go is pushed up by the
## water (nothing else moves it); a box of half the water's density set afloat (upright) floats
## as Archimedes says: over the last two seconds, its depth against the water line is 0.5 +-
## 0.15 of its height (Archimedes in water of exactly water_density; measured 0.39-0.46 from run
## to run, the pushes arriving a few frames late), and the
## water its submerged part displaces (the water above its bottom's level away from it, this
## fluid's own mass per width, times its width) weighs as much as the box within 15%; its motion
## settles; a box of twice the water's density dropped in sinks to the floor, all of it under
## the surface.
func test_water_lifts_a_submerged_box_and_a_heavy_one_sinks() -> void:
	var tank := Rect2(0, 0, 400, 300)
	var sim := _make_sim(tank, [Rect2(2, 150, 396, 148)])
	sim.parameters = FluidParameters2D.preset("realtime")
	# The fluid keeps pace with the bodies' physics, however slow the machine: a skipped fluid
	# tick is a tick without the fluid's push.
	sim.max_ticks_per_frame = 8
	sim.frame_budget_ms = 1000.0
	sim.step(60)
	# One physics tick per rendered frame, as on a GPU that keeps 60 FPS: the pushes then
	# arrive the same few ticks late on any machine.
	var steps_per_frame := Engine.max_physics_steps_per_frame
	Engine.max_physics_steps_per_frame = 1
	var ground := WorldBoundaryShape2D.new()
	ground.normal = Vector2.UP
	# The tank's floor for the bodies, on a layer the fluid leaves out: the fluid's own floor
	# already counts in its density constraint.
	var floor_body := _body("StaticBody2D", _shape(ground), Vector2(0, tank.end.y))
	floor_body.collision_layer = 2
	var size := Vector2(60, 40)
	var buoy: RigidBody2D = _body("RigidBody2D", _rectangle(size), Vector2(200, 240))
	buoy.gravity_scale = 0.0
	buoy.mass = 0.5 * sim.water_density * size.x * size.y
	buoy.can_sleep = false
	buoy.collision_mask = 3
	# The water closes over it first.
	sim.step(30)
	sim.paused = false
	var start := buoy.position.y
	for frame in 40:
		await wait_physics_frames(1)
	var rise := start - buoy.position.y
	assert_gt(rise, 5.0, "the water lifted the box (px)")
	buoy.free()
	sim.reset()
	sim.step(60)
	var light: RigidBody2D = _body("RigidBody2D", _rectangle(size), Vector2(200, 125))
	light.mass = 0.5 * sim.water_density * size.x * size.y
	light.can_sleep = false
	light.collision_mask = 3
	light.lock_rotation = true
	var heights: Array[float] = []
	var displaced: Array[float] = []
	var speeds: Array[float] = []
	for frame in 300:
		await wait_physics_frames(1)
		speeds.append(light.linear_velocity.length())
		if frame >= 180:
			var bottom := light.position.y + size.y * 0.5
			heights.append(bottom)
			displaced.append(_water_above(sim, tank, bottom, 200.0) * size.x / light.mass)
	var floated := (_mean(heights) - _water_line(sim, 200.0)) / size.y
	var archimedes := _mean(displaced)
	assert_between(archimedes, 0.85, 1.15, "the water it displaces weighs as much as the box")
	var speed_tops := _assert_floats_and_settles(floated, speeds)
	print(
		(
			(
				"  light box: displaces %.3f of its mass, %.2f of its height under;"
				+ " top speed %.0f px/s early, %.0f late"
			)
			% [archimedes, floated, speed_tops[0], speed_tops[1]]
		)
	)
	light.free()
	sim.reset()
	sim.step(60)
	var heavy: RigidBody2D = _body("RigidBody2D", _rectangle(size), Vector2(200, 125))
	heavy.mass = 2.0 * sim.water_density * size.x * size.y
	heavy.can_sleep = false
	heavy.collision_mask = 3
	for frame in 180:
		await wait_physics_frames(1)
	sim.paused = true
	Engine.max_physics_steps_per_frame = steps_per_frame
	var surface := _water_line(sim, heavy.position.x)
	var bottom := heavy.position.y + size.y * 0.5
	print(
		(
			"  submerged box rose %.1f px; heavy box bottom %.1f px, surface %.1f px"
			% [rise, bottom, surface]
		)
	)
	# On the floor, give or take the particles caught under it and its bounce.
	assert_gt(bottom, tank.end.y - 4.0 * WATER_SPACING, "the heavy box sinks to the floor")
	assert_gt(heavy.position.y - size.y * 0.5, surface, "all of it under the surface")
	assert_eq(await settled_rejected_count(sim), 0)
	heavy.free()
	sim.free()
	floor_body.free()


## Over six checks 10 frames apart, the particles more than half a spacing inside `body`.
func _deep_inside_while_flowing(sim: FluidSimulation2D, body: PhysicsBody2D) -> int:
	var inside := 0
	for check in 6:
		sim.step(10)
		for p in sim.get_positions():
			if _distance(body, p) < -0.5 * WATER_SPACING:
				inside += 1
	return inside


## The fluid's mass (Godot mass, water_density per spacing^2 a particle) per px of width above
## the level y, away from x: in the strips more than 80 px from it.
func _water_above(sim: FluidSimulation2D, tank: Rect2, y: float, x: float) -> float:
	var count := 0
	for p in sim.get_positions():
		if absf(p.x - x) > 80.0 and p.y < y:
			count += 1
	var spacing: float = sim.parameters.particle_spacing
	return count * sim.water_density * spacing * spacing / (tank.size.x - 160.0)


## The water line (px, y down) away from x: the mean of the highest particle of each strip two
## spacings wide more than 80 px from x, less half a spacing (the free surface lies half a
## spacing above the centres of its particles).
func _water_line(sim: FluidSimulation2D, x: float) -> float:
	var tops := {}
	for p in sim.get_positions():
		if absf(p.x - x) > 80.0:
			var strip := int(p.x / (2.0 * WATER_SPACING))
			tops[strip] = minf(tops.get(strip, INF), p.y)
	var sum := 0.0
	for strip in tops:
		sum += tops[strip]
	return sum / tops.size() - 0.5 * WATER_SPACING


## A paddle swept faster than max_speed (240 px/s against 100) cannot fling water past the speed
## limit, with either solver: the clamp comes after the colliders' response, which passes the
## paddle's speed on to the water it hits.
func test_a_body_faster_than_max_speed_cannot_fling_water_past_it() -> void:
	for preset in ["water", "realtime"]:
		var sim := _make_sim(Rect2(0, 0, 400, 200), [Rect2(2, 120, 396, 78)])
		sim.parameters = FluidParameters2D.preset(preset)
		sim.parameters.max_speed = 100.0
		sim.max_ticks_per_frame = 8
		sim.frame_budget_ms = 1000.0
		var paddle := _body("AnimatableBody2D", _rectangle(Vector2(12, 120)), Vector2(60, 140))
		paddle.sync_to_physics = false
		sim.step(10)
		sim.paused = false
		var top := 0.0
		for frame in 20:
			paddle.position.x += 4.0
			await wait_physics_frames(1)
			top = maxf(top, _max_length(sim.get_velocities()))
		sim.paused = true
		assert_between(top, 50.0, 100.0 * (1.0 + 1e-5), preset + ": pushed, at most max_speed")
		print("  %s: top speed %.1f px/s behind a 240 px/s paddle, max_speed 100" % [preset, top])
		sim.free()
		paddle.free()


## Bodies that enter the tree while the fluid runs count from then on, and those that leave stop
## counting: a floor added under falling water holds it, and once it is freed the water falls on
## past where it stood.
func test_bodies_that_come_and_go_while_it_runs() -> void:
	var sim := _make_sim(Rect2(0, 0, 200, 300), [Rect2(40, 10, 120, 50)])
	sim.parameters = FluidParameters2D.preset("realtime")
	sim.step(2)
	var top := 150.0
	var floor_body := _body("StaticBody2D", _rectangle(Vector2(200, 20)), Vector2(100, top + 10))
	sim.step(90)
	var held := _lowest(sim)
	floor_body.free()
	sim.step(60)
	var fallen := _lowest(sim)
	print(
		(
			"  lowest particle: %.1f px on the floor (its top at %.0f), %.1f px once it is freed"
			% [held, top, fallen]
		)
	)
	assert_lt(held, top, "the floor added while the fluid runs holds the water")
	assert_gt(fallen, top + 40.0, "the freed floor no longer holds it")
	sim.free()


## The largest y of the particles (2D's y points down: the lowest one).
func _lowest(sim: FluidSimulation2D) -> float:
	var lowest := -INF
	for p in sim.get_positions():
		lowest = maxf(lowest, p.y)
	return lowest
