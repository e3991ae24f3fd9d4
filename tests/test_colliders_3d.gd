extends "res://tests/support/fluid_checks.gd"
## FluidSimulation3D meets the scene (on the GPU; lavapipe, so the counts stay small): Godot 3D
## physics bodies as colliders, the GPU against its CPU twin, and a rigid box that floats.

const SPACING := 0.025  # the 3D presets' spawn spacing (m)
const TANK := AABB(Vector3.ZERO, Vector3(0.8, 0.5, 0.2))
const COLUMN := AABB(Vector3(0.005, 0.005, 0.005), Vector3(0.25, 0.4, 0.19))
const BOX_SIZE := Vector3(0.12, 0.06, 0.12)  # the floating and submerged boxes (m)


func _sim_3d(regions: Array[AABB], cpu := false) -> FluidSimulation3D:
	var sim := FluidSimulation3D.new()
	sim.parameters = FluidParameters3D.preset("realtime")
	sim.paused = true
	sim.bounds = TANK
	sim.force_cpu = cpu
	var spawner := ParticleSpawner3D.new()
	spawner.regions = regions
	spawner.spacing = SPACING
	spawner.jitter = 0.1 * SPACING
	spawner.random_seed = 7
	sim.spawner = spawner
	add_child(sim)
	return sim


func _body_3d(type: String, shape: Shape3D, at: Transform3D) -> PhysicsBody3D:
	var body: PhysicsBody3D = ClassDB.instantiate(type)
	body.transform = at
	var node := CollisionShape3D.new()
	node.shape = shape
	body.add_child(node)
	add_child(body)
	return body


func _sphere(radius: float) -> SphereShape3D:
	var s := SphereShape3D.new()
	s.radius = radius
	return s


func _box(size: Vector3) -> BoxShape3D:
	var b := BoxShape3D.new()
	b.size = size
	return b


## A tetrahedron-like wedge as a convex polygon shape (its hull is computed from the points).
func _wedge() -> ConvexPolygonShape3D:
	var c := ConvexPolygonShape3D.new()
	c.points = PackedVector3Array(
		[
			Vector3(-0.06, 0, -0.1),
			Vector3(0.06, 0, -0.1),
			Vector3(0, 0.08, -0.1),
			Vector3(-0.06, 0, 0.1),
			Vector3(0.06, 0, 0.1),
			Vector3(0, 0.08, 0.1)
		]
	)
	return c


## Signed distance (m) from `p` to `body`'s one shape (sphere, box or the wedge's prism).
func _distance_3d(body: PhysicsBody3D, p: Vector3) -> float:
	var node := body.get_child(0) as CollisionShape3D
	var q: Vector3 = node.global_transform.affine_inverse() * p
	if node.shape is SphereShape3D:
		return q.length() - (node.shape as SphereShape3D).radius
	if node.shape is BoxShape3D:
		var d: Vector3 = q.abs() - (node.shape as BoxShape3D).size * 0.5
		var outside := Vector3(maxf(d.x, 0.0), maxf(d.y, 0.0), maxf(d.z, 0.0)).length()
		return outside + minf(maxf(d.x, maxf(d.y, d.z)), 0.0)
	# The wedge: the triangle (x, y) extruded along z; inside when behind all five faces.
	var faces := [
		[Vector3(0, -1, 0), 0.0],
		[Vector3(0.08, 0.06, 0).normalized(), 0.08 * 0.06 / Vector2(0.08, 0.06).length()],
		[Vector3(-0.08, 0.06, 0).normalized(), 0.08 * 0.06 / Vector2(0.08, 0.06).length()],
		[Vector3(0, 0, 1), 0.1],
		[Vector3(0, 0, -1), 0.1],
	]
	var worst := -INF
	for f in faces:
		worst = maxf(worst, (f[0] as Vector3).dot(q) - float(f[1]))
	return worst


## A 3D dam break past a static sphere, a turned box and a convex wedge: at every check at most
## 0.2% of the particles are deeper than half a spacing in any of them, and the water reaches
## each.
func test_water_stays_out_of_3d_colliders() -> void:
	var turned := Transform3D(Basis(Vector3.FORWARD, deg_to_rad(25)), Vector3(0.5, 0.05, 0.1))
	var obstacles: Array[PhysicsBody3D] = [
		_body_3d("StaticBody3D", _sphere(0.05), Transform3D(Basis(), Vector3(0.35, 0.06, 0.1))),
		_body_3d("StaticBody3D", _box(Vector3(0.12, 0.03, 0.2)), turned),
		_body_3d("StaticBody3D", _wedge(), Transform3D(Basis(), Vector3(0.68, 0.0, 0.1))),
	]
	var sim := _sim_3d([COLUMN])
	var reached: Array[bool] = [false, false, false]
	var worst := 0
	for check in 8:
		sim.step(10)
		var positions := sim.get_positions()
		for k in obstacles.size():
			var deep := 0
			for p in positions:
				var d := _distance_3d(obstacles[k], p)
				if d < -0.5 * SPACING:
					deep += 1
				if d < SPACING:
					reached[k] = true
			worst = maxi(worst, deep)
	var allowed := int(0.002 * sim.get_particle_count())
	assert_true(worst <= allowed, "at most %d deep, was %d" % [allowed, worst])
	assert_eq(reached, [true, true, true], "the water reached every obstacle")
	assert_eq(await settled_rejected_count(sim), 0, "nothing rejected")
	print("  deepest check %d of %d particles" % [worst, sim.get_particle_count()])
	sim.free()
	for body in obstacles:
		body.free()


## More colliders than every GPU thread visits on its own (`UNCULLED_COLLIDERS`, 32): a bed of
## 40 balls on the floor, which each workgroup first culls to those near it. The dam break stays
## out of every ball and reaches the farthest.
func test_many_3d_colliders_are_culled_per_workgroup() -> void:
	var balls: Array[PhysicsBody3D] = []
	for i in 10:
		for k in 4:
			var at := Vector3(0.3 + 0.05 * i, 0.02, 0.025 + 0.05 * k)
			balls.append(_body_3d("StaticBody3D", _sphere(0.02), Transform3D(Basis(), at)))
	var sim := _sim_3d([COLUMN])
	var deep := 0
	var reached_last := false
	for check in 8:
		sim.step(10)
		for p in sim.get_positions():
			for ball in balls:
				if _distance_3d(ball, p) < -0.5 * SPACING:
					deep += 1
			reached_last = reached_last or _distance_3d(balls[-1], p) < SPACING
	assert_eq(deep, 0, "no particle half a spacing inside a ball")
	assert_true(reached_last, "the water reached the farthest ball")
	assert_eq(await settled_rejected_count(sim), 0, "nothing rejected")
	sim.free()
	for ball in balls:
		ball.free()


## The GPU's 3D collider response follows its f64 twin, by the flow statistics after 15 frames
## (the splash against the sphere parts their trajectories soon after).
func test_gpu_follows_its_cpu_twin_in_3d() -> void:
	var sphere := _body_3d(
		"StaticBody3D", _sphere(0.05), Transform3D(Basis(), Vector3(0.35, 0.06, 0.1))
	)
	var twins: Array[FluidSimulation3D] = [_sim_3d([COLUMN]), _sim_3d([COLUMN], true)]
	for sim in twins:
		sim.step(15)
	assert_eq(twins[1].get_backend(), "cpu")
	var g := _flow_stats(twins[0])
	var c := _flow_stats(twins[1])
	_assert_flows_agree(g, c, "", 0.005, 0.01)
	print("  front %.4f vs %.4f m, energy %.4f vs %.4f" % [g.front, c.front, g.energy, c.energy])
	for sim in twins:
		sim.free()
	sphere.free()


## A pool 0.2 m deep over the whole tank, settled for 60 frames, whose ticks are never skipped
## (a skipped fluid tick is a tick without the fluid's push on the bodies).
func _settled_pool_3d() -> FluidSimulation3D:
	var sim := _sim_3d([AABB(Vector3(0.005, 0.005, 0.005), Vector3(0.79, 0.2, 0.19))])
	sim.max_ticks_per_frame = 8
	sim.frame_budget_ms = 1000.0
	sim.step(60)
	return sim


## A RigidBody3D box of BOX_SIZE and half the water's density, its centre `height` up, in the
## middle of the tank's width and depth.
func _half_density_box(sim: FluidSimulation3D, height: float) -> RigidBody3D:
	var box: RigidBody3D = _body_3d(
		"RigidBody3D", _box(BOX_SIZE), Transform3D(Basis(), Vector3(0.4, height, 0.1))
	)
	box.mass = 0.5 * sim.water_density * BOX_SIZE.x * BOX_SIZE.y * BOX_SIZE.z
	box.can_sleep = false
	return box


## With its gravity off, a RigidBody3D box held under the surface and let go is pushed up by
## the water (nothing else moves it).
func test_water_lifts_a_submerged_box_in_3d() -> void:
	var sim := _settled_pool_3d()
	# One physics tick per rendered frame, as on a GPU that keeps 60 FPS: the pushes then
	# arrive the same few ticks late on any machine.
	var steps_per_frame := Engine.max_physics_steps_per_frame
	Engine.max_physics_steps_per_frame = 1
	var box := _half_density_box(sim, 0.04)
	box.gravity_scale = 0.0
	sim.step(20)
	sim.paused = false
	var start := box.position.y
	for frame in 40:
		await wait_physics_frames(1)
	sim.paused = true
	Engine.max_physics_steps_per_frame = steps_per_frame
	var rise := box.position.y - start
	print("  the submerged box rose %.4f m" % rise)
	assert_gt(rise, 0.005, "the water lifted the box (m)")
	sim.free()
	box.free()


## A box of half the water's density set on the surface (upright) floats and settles: over the
## last two seconds, its depth against the water line (the highest particles away from it, plus
## half a spacing) is 0.5 +- 0.15 of its height (Archimedes in water of exactly water_density;
## measured 0.45-0.61: the box is 2.4 spacings tall, so a tenth of a spacing is 0.04 of its
## height). Also the water above its bottom's level away from it (particle centres, this fluid's
## own mass per area) times its footprint, against its mass: 0.8 to 1.4 (measured 0.9-1.17 over
## fourteen runs: the count takes a layer of particles, 0.8 of the box's mass, whole or not at
## all, and the box still bobs).
func test_a_light_box_floats_in_3d() -> void:
	var sim := _settled_pool_3d()
	var steps_per_frame := Engine.max_physics_steps_per_frame
	Engine.max_physics_steps_per_frame = 1
	# The tank's floor for the box, on a layer the fluid leaves out (its own floor counts in its
	# density constraint already).
	var floor_body := _body_3d("StaticBody3D", WorldBoundaryShape3D.new(), Transform3D())
	floor_body.collision_layer = 2
	var box := _half_density_box(sim, 0.18)
	box.lock_rotation = true
	box.collision_mask = 3
	sim.paused = false
	var bottoms: Array[float] = []
	var displaced: Array[float] = []
	var speeds: Array[float] = []
	var particle_mass := sim.water_density * pow(SPACING, 3)
	for frame in 300:
		await wait_physics_frames(1)
		speeds.append(box.linear_velocity.length())
		if frame >= 180:
			var bottom := box.position.y - BOX_SIZE.y * 0.5
			bottoms.append(bottom)
			var above := 0
			for p in sim.get_positions():
				if absf(p.x - 0.4) > 0.15 and p.y > bottom:
					above += 1
			var per_area := above * particle_mass / ((TANK.size.x - 0.3) * TANK.size.z)
			displaced.append(per_area * BOX_SIZE.x * BOX_SIZE.z / box.mass)
	sim.paused = true
	Engine.max_physics_steps_per_frame = steps_per_frame
	var top := -INF
	for p in sim.get_positions():
		if absf(p.x - 0.4) > 0.15:
			top = maxf(top, p.y)
	var floated := (top + 0.5 * SPACING - _mean(bottoms)) / BOX_SIZE.y
	var archimedes := _mean(displaced)
	var speed_tops := _assert_floats_and_settles(floated, speeds)
	assert_between(archimedes, 0.8, 1.4, "the water it displaces against its mass")
	print(
		(
			(
				"  3D light box: %.2f of its height under, displaces %.3f of its mass;"
				+ " top speed %.2f m/s early, %.2f late"
			)
			% [floated, archimedes, speed_tops[0], speed_tops[1]]
		)
	)
	assert_eq(await settled_rejected_count(sim), 0)
	sim.free()
	box.free()
	floor_body.free()


## A particle at the very centre of a ball, where the distance has no gradient, leaves it
## upwards (+y), on the GPU and on the CPU: the normal falls back to the way out of the centre,
## and at the centre itself to up (it was -y, down in 3D). The centre's coordinates are exact in
## f32 and lie in binades that the normal's finite differences do not leave, so that their
## rounding is symmetric and the gradient vanishes on the GPU too.
func test_a_particle_at_a_balls_centre_leaves_it_upwards() -> void:
	var centre := Vector3(0.375, 0.375, 0.15625)
	var radius := 0.05
	var ball := _body_3d("StaticBody3D", _sphere(radius), Transform3D(Basis(), centre))
	for cpu in [false, true]:
		var sim := _sim_3d([AABB(centre, Vector3.ZERO)], cpu)
		sim.spawner.spacing = 0.0
		sim.spawner.jitter = 0.0
		sim.spawner.particle_count = 1
		sim.parameters.gravity = Vector3.ZERO
		sim.step(1)
		var moved := sim.get_positions()[0] - centre
		var label := "cpu" if cpu else "gpu"
		assert_gt(moved.y, 0.9 * radius, label + ": out of the ball, upwards (m)")
		assert_lt(Vector2(moved.x, moved.z).length(), 1e-3 * radius, label + ": straight up")
		print("  %s: a particle at the ball's centre moved %s m" % [label, moved])
		sim.free()
	ball.free()
