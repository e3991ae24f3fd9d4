extends "res://tests/support/fluid_checks.gd"
## Level geometry in 3D, baked into distance grids: water rests on a trimesh slab, an extruded
## CollisionPolygon3D, a CSG box and a GridMap floor (none through, none deep inside), slides down
## a trimesh ramp and pools at its foot, the GPU follows its CPU twin down that ramp, water pools
## in a height-map valley as in the same V of boxes, an open plane holds falling water, and
## geometry outside the tank costs nothing (the checks can fail).

const SPACING_3D := 0.025
const TANK_3D := AABB(Vector3.ZERO, Vector3(0.4, 0.5, 0.2))
const SHELF_3D := Vector2(0.2, 0.25)  # its bottom and top (m)
# The ramp: its surface falls RAMP_SLOPE towards +x from RAMP_TOP (m) at the tank's x = 0 wall
# and meets the floor at x = RAMP_TOP / tan(RAMP_SLOPE) = 0.59 m; the water starts above its
# upper part.
const RAMP_TANK := AABB(Vector3.ZERO, Vector3(0.8, 0.5, 0.4))
const RAMP_SLOPE := 27.0 * PI / 180.0
const RAMP_TOP := 0.3
const RAMP_WATER := AABB(Vector3(0.02, 0.31, 0.0125), Vector3(0.25, 0.15, 0.375))


func _sim_3d(cpu := false) -> FluidSimulation3D:
	var sim := FluidSimulation3D.new()
	sim.parameters = FluidParameters3D.preset("realtime")
	sim.paused = true
	sim.force_cpu = cpu
	sim.bounds = TANK_3D
	var spawner := ParticleSpawner3D.new()
	spawner.regions = [AABB(Vector3(0.1, 0.3, 0.05), Vector3(0.2, 0.15, 0.1))] as Array[AABB]
	spawner.spacing = SPACING_3D
	spawner.jitter = 0.1 * SPACING_3D
	spawner.random_seed = 7
	sim.spawner = spawner
	add_child(sim)
	return sim


## A StaticBody3D whose ConcavePolygonShape3D is a closed box of `size` (a BoxMesh's faces),
## centred on the body's origin.
func _trimesh_box(size: Vector3) -> StaticBody3D:
	var mesh := BoxMesh.new()
	mesh.size = size
	var shape := ConcavePolygonShape3D.new()
	shape.set_faces(mesh.get_faces())
	var collision := CollisionShape3D.new()
	collision.shape = shape
	var body := StaticBody3D.new()
	body.add_child(collision)
	return body


## StaticBody3Ds with a closed trimesh box of `size` each, centred at `centres`, in the tree.
func _trimesh_boxes(size: Vector3, centres: Array[Vector3]) -> Array[StaticBody3D]:
	var boxes: Array[StaticBody3D] = []
	for centre in centres:
		var box := _trimesh_box(size)
		box.position = centre
		add_child(box)
		boxes.append(box)
	return boxes


## How many of `positions` are below SHELF_3D's bottom (through the slab) and how many deeper
## than half a spacing inside it.
func _through_and_deep_3d(positions: PackedVector3Array) -> Vector2i:
	var counts := Vector2i.ZERO
	for p in positions:
		if p.y < SHELF_3D.x:
			counts.x += 1
		elif minf(p.y - SHELF_3D.x, SHELF_3D.y - p.y) > 0.5 * SPACING_3D:
			counts.y += 1
	return counts


## A slab across the 3D tank from SHELF_3D's bottom to its top, as `node` (a body's trimesh or
## CollisionPolygon3D, a CSG box or a grid map).
func _slab_3d(kind: String) -> Node3D:
	var size := Vector3(TANK_3D.size.x + 0.1, SHELF_3D.y - SHELF_3D.x, TANK_3D.size.z + 0.1)
	var middle := Vector3(
		TANK_3D.size.x * 0.5, (SHELF_3D.x + SHELF_3D.y) * 0.5, TANK_3D.size.z * 0.5
	)
	var node: Node3D
	if kind == "trimesh":
		node = _trimesh_box(size)
	elif kind == "polygon":
		var prism := CollisionPolygon3D.new()
		var w := size.x * 0.5
		var t := size.y * 0.5
		prism.polygon = PackedVector2Array(
			[Vector2(-w, -t), Vector2(w, -t), Vector2(w, t), Vector2(-w, t)]
		)
		prism.depth = size.z
		node = StaticBody3D.new()
		node.add_child(prism)
	elif kind == "csg":
		var csg := CSGBox3D.new()
		csg.size = size
		csg.use_collision = true
		node = csg
	else:
		var library := MeshLibrary.new()
		library.create_item(0)
		var box := BoxShape3D.new()
		box.size = Vector3(0.1, size.y, 0.1)
		library.set_item_shapes(0, [box, Transform3D.IDENTITY])
		var map := GridMap.new()
		map.mesh_library = library
		map.cell_size = Vector3(0.1, size.y, 0.1)
		map.cell_center_y = false
		for i in 6:
			for k in 4:
				map.set_cell_item(Vector3i(i - 1, 0, k - 1), 0)
		middle = Vector3(0.0, SHELF_3D.x + size.y * 0.5, 0.0)
		node = map
	node.position = middle
	add_child(node)
	return node


## Water dropped on a trimesh slab, an extruded CollisionPolygon3D, a CSG box with collision and
## a GridMap of box cells, in 3D:
## at every check none is through the slab or deep in it, and it rests on the top.
func test_3d_level_geometry_holds_water() -> void:
	for kind in ["trimesh", "polygon", "csg", "gridmap"]:
		var slab := _slab_3d(kind)
		await get_tree().process_frame
		var sim := _sim_3d(kind == "csg")
		var held := Vector2i.ZERO
		for check in 8:
			sim.step(10)
			held += _through_and_deep_3d(sim.get_positions())
		var lowest := INF
		for p in sim.get_positions():
			lowest = minf(lowest, p.y)
		assert_eq(held, Vector2i.ZERO, kind + ": none through or deep in it")
		assert_almost_eq(
			lowest, SHELF_3D.y + 0.5 * SPACING_3D, 0.5 * SPACING_3D, kind + ": rests on top"
		)
		print(
			"  %s (%s): lowest %.4f m, top %.3f m" % [kind, sim.get_backend(), lowest, SHELF_3D.y]
		)
		sim.free()
		slab.free()


## A floor of 300 static bodies, each a trimesh tile, is one field: more level sources than the
## 256 shapes a fluid takes, none left out (no limit warning) and water resting on every part of
## it (none through, none deep in it).
func test_a_floor_of_300_trimesh_bodies_is_one_field() -> void:
	var size := Vector3(0.5 / 20.0, SHELF_3D.y - SHELF_3D.x, 0.3 / 15.0)
	var centres: Array[Vector3] = []
	for k in 300:
		centres.append(
			Vector3(
				-0.05 + size.x * (k % 20 + 0.5),
				(SHELF_3D.x + SHELF_3D.y) * 0.5,
				-0.05 + size.z * (k / 20 + 0.5)
			)
		)
	var tiles := _trimesh_boxes(size, centres)
	await get_tree().process_frame
	var log := WarningLog.new()
	OS.add_logger(log)
	var sim := _sim_3d()
	var held := Vector2i.ZERO
	for check in 6:
		sim.step(10)
		held += _through_and_deep_3d(sim.get_positions())
	OS.remove_logger(log)
	var stats: Dictionary = sim.get_level_stats()
	assert_eq(stats.grids, 1, "one field for the 300 bodies")
	assert_eq(log.joined().find("collider shapes are in range"), -1, "no limit reached")
	assert_eq(held, Vector2i.ZERO, "none through the floor or deep in it")
	print("  1 grid of %d KiB, baked in %.1f ms" % [stats.bytes / 1024, stats.last_bake_ms])
	sim.free()
	for tile in tiles:
		tile.free()


## A static trimesh body with a constant velocity (a conveyor) keeps a grid of its own, which
## carries that velocity, beside the still field; without the velocity it joins the field.
func test_a_trimesh_conveyor_keeps_a_grid_of_its_own() -> void:
	for moving in [false, true]:
		var slab: StaticBody3D = _slab_3d("trimesh")
		var belt := _trimesh_box(Vector3(0.1, 0.05, 0.1))
		belt.position = Vector3(0.3, 0.3, 0.1)
		if moving:
			belt.constant_linear_velocity = Vector3(0.2, 0, 0)
		add_child(belt)
		await get_tree().process_frame
		var sim := _sim_3d()
		sim.step(2)
		assert_eq(sim.get_level_stats().grids, 2 if moving else 1, "grids, moving: %s" % moving)
		sim.free()
		slab.free()
		belt.free()


## A static trimesh body, or a CSG box, that a script moves every frame counts as moving after two
## frames: it gets a grid of its own, baked once and moved by its transform, not a bake every
## frame; once it has rested half a second it joins the still field again.
func test_a_trimesh_or_csg_moved_each_frame_is_not_baked_each_frame() -> void:
	var slab: StaticBody3D = _slab_3d("trimesh")
	for kind in ["trimesh", "csg"]:
		var lift: Node3D
		if kind == "trimesh":
			lift = _trimesh_box(Vector3(0.1, 0.05, 0.1))
		else:
			var csg := CSGBox3D.new()
			csg.size = Vector3(0.1, 0.05, 0.1)
			csg.use_collision = true
			lift = csg
		lift.position = Vector3(0.2, 0.3, 0.1)
		add_child(lift)
		await get_tree().process_frame
		var sim := _sim_3d()
		sim.step(1)
		var first: int = sim.get_level_stats().bakes
		for k in 20:
			lift.position.y += 0.002
			sim.step(1)
		var moving: Dictionary = sim.get_level_stats()
		assert_lt(
			moving.bakes - first, 5, kind + ": a few bakes, not one for each of the 20 frames"
		)
		assert_eq(moving.grids, 2, kind + ": its own grid beside the still field")
		for k in 35:
			sim.step(1)
		var rested: Dictionary = sim.get_level_stats()
		assert_eq(rested.grids, 1, kind + ": at rest it joins the field again")
		print(
			(
				"  %s: %d bakes over 20 frames of motion, %d grids; %d at rest"
				% [kind, moving.bakes - first, moving.grids, rested.grids]
			)
		)
		sim.free()
		lift.free()
	slab.free()


## Two static trimesh boxes at opposite corners of large bounds, with cells so fine that one
## field over both would pass the 16,777,216 points a grid may have (about 30 million), get a grid
## each instead, with no warning, and the first holds the water dropped on it.
func test_sparse_still_sources_in_large_bounds_get_a_grid_each() -> void:
	var corners: Array[Vector3] = [Vector3(0.1, 0.1, 0.1), Vector3(1.9, 0.1, 1.9)]
	var boxes := _trimesh_boxes(Vector3(0.2, 0.2, 0.2), corners)
	await get_tree().process_frame
	var log := WarningLog.new()
	OS.add_logger(log)
	var sim := _sim_3d()
	sim.bounds = AABB(Vector3.ZERO, Vector3(2.0, 0.6, 2.0))
	sim.level_cell = 0.15
	var inside := 0
	for check in 4:
		sim.step(10)
		for p in sim.get_positions():
			if p.x < 0.2 and p.z < 0.2 and p.y < 0.2 - 0.5 * SPACING_3D:
				inside += 1
	OS.remove_logger(log)
	var stats: Dictionary = sim.get_level_stats()
	assert_eq(stats.grids, 2, "a grid per box")
	assert_eq(log.joined().find("distance grid of"), -1, "no grid refused")
	assert_eq(inside, 0, "none inside the first box")
	print("  %d grids of %d KiB in all" % [stats.grids, stats.bytes / 1024])
	sim.free()
	for box in boxes:
		box.free()


## GridMap cells taken out of the slab under resting water (as a game that digs does), with
## nothing said (Godot's `changed` is the MeshLibrary's), are found and baked again only near
## them: under three quarters of the grid's points (the tank is only 2 cells deep, and a cell's
## box counts within its bounding sphere and the band), and the water runs through.
func test_grid_map_cells_taken_out_are_baked_again_near_them() -> void:
	var map: GridMap = _slab_3d("gridmap")
	await get_tree().process_frame
	var sim := _sim_3d()
	sim.step(40)
	var points: int = sim.get_level_stats().bytes / 8  # a distance and a share correction per point
	assert_eq(sim.get_level_stats().last_bake_points, points, "the first bake is whole")
	for k in 2:
		map.set_cell_item(Vector3i(2, 0, k), GridMap.INVALID_CELL_ITEM)
	sim.step(60)
	var stats: Dictionary = sim.get_level_stats()
	var through := _through_and_deep_3d(sim.get_positions()).x
	assert_lt(stats.last_bake_points, points * 3 / 4, "only the columns near the hole")
	assert_gt(through, 20, "the water runs through the hole")
	print(
		(
			"  the hole baked %d of %d points in %.1f ms; %d particles through"
			% [stats.last_bake_points, points, stats.last_bake_ms, through]
		)
	)
	sim.free()
	map.free()


## A simulation of `region`'s water in `tank`, on the GPU unless `cpu`.
func _pool_3d(region: AABB, tank := TANK_3D, cpu := false) -> FluidSimulation3D:
	var sim := _sim_3d(cpu)
	sim.bounds = tank
	var spawner: ParticleSpawner3D = sim.spawner
	spawner.regions = [region] as Array[AABB]
	return sim


## The surface of a pool: the top particle of the columns within `reach` of x = `middle`, half a
## spacing up, averaged.
func _surface_3d(sim: FluidSimulation3D, middle: float, reach: float) -> float:
	var tops := {}
	for p in sim.get_positions():
		if absf(p.x - middle) < reach:
			var column := Vector2i(roundi(p.x / SPACING_3D), roundi(p.z / SPACING_3D))
			tops[column] = maxf(tops.get(column, -INF), p.y)
	var sum := 0.0
	for top in tops.values():
		sum += top
	return sum / tops.size() + 0.5 * SPACING_3D


## How deep (m) `water` pools over the V valley of `ground` (its bottom at y 0.05, x 0.4) in
## `tank`, the top particles of its middle columns against sqrt(V / depth_z) (what its volume
## gives over sides of slope 1), and how many particles are deeper than half a spacing in it.
func _valley_pool(ground: Node3D, tank: AABB, water: AABB) -> Vector3:
	add_child(ground)
	var sim := _pool_3d(water, tank)
	sim.step(240)
	var deep := 0
	for p in sim.get_positions():
		if p.y < 0.05 + absf(p.x - 0.4) - 0.5 * SPACING_3D:
			deep += 1
	var volume := sim.get_particle_count() * pow(SPACING_3D, 3)
	var depth := _surface_3d(sim, 0.4, 0.06) - 0.05
	sim.free()
	ground.free()
	return Vector3(depth, sqrt(volume / tank.size.z), deep)


## Water pools in a HeightMapShape3D valley (a V across x, 45-degree sides) as deep as in the
## same V built of two turned boxes (analytic colliders), within 3%, and at most 0.2% of it is
## deeper than half a spacing in the ground; both against what the volume gives are printed.
func test_water_pools_in_a_height_map_valley() -> void:
	var tank := AABB(Vector3.ZERO, Vector3(0.8, 0.7, 0.2))
	var water := AABB(Vector3(0.1, 0.3, 0.0125), Vector3(0.6, 0.35, 0.175))
	var map := HeightMapShape3D.new()
	map.map_width = 17
	map.map_depth = 5
	var heights := PackedFloat32Array()
	for j in 5:
		for i in 17:
			heights.append(absf(i - 8.0))
	map.map_data = heights
	var shape := CollisionShape3D.new()
	shape.shape = map
	# 0.05 m a map cell across and a unit up.
	shape.scale = Vector3(0.05, 0.05, 0.05)
	var terrain := StaticBody3D.new()
	terrain.position = Vector3(0.4, 0.05, 0.1)
	terrain.add_child(shape)
	var grid := _valley_pool(terrain, tank, water)
	var boxes := StaticBody3D.new()
	for side in [-1.0, 1.0]:
		var box := BoxShape3D.new()
		box.size = Vector3(1.4, 0.6, 0.4)
		var half := CollisionShape3D.new()
		half.shape = box
		half.rotation.z = side * PI / 4.0
		var normal := Vector3(-side, 1.0, 0.0).normalized()
		half.position = Vector3(0.4, 0.05, 0.1) - 0.3 * normal
		boxes.add_child(half)
	var analytic := _valley_pool(boxes, tank, water)
	print(
		(
			"  depth %.4f m (height map) and %.4f (boxes) against %.4f by volume; %d and %d deep"
			% [grid.x, analytic.x, grid.y, grid.z, analytic.z]
		)
	)
	assert_almost_eq(grid.x, analytic.x, 0.03 * analytic.x, "as deep as over the analytic V")
	# 0.2% of the 1872 particles.
	assert_lt(grid.z, 4.0, "at most 0.2% deep in the ground")


## An open mesh (one quad, both faces open) across the tank holds water falling 0.25 m onto it:
## it is a wall a spacing thick.
func test_an_open_plane_mesh_holds_falling_water() -> void:
	var plane := ConcavePolygonShape3D.new()
	var a := Vector3(-0.1, 0.2, -0.1)
	var b := Vector3(0.5, 0.2, -0.1)
	var c := Vector3(0.5, 0.2, 0.3)
	var d := Vector3(-0.1, 0.2, 0.3)
	plane.set_faces(PackedVector3Array([a, b, c, a, c, d]))
	var shape := CollisionShape3D.new()
	shape.shape = plane
	var floor_body := StaticBody3D.new()
	floor_body.add_child(shape)
	add_child(floor_body)
	var sim := _pool_3d(AABB(Vector3(0.1, 0.4, 0.05), Vector3(0.2, 0.09, 0.1)))
	var through := 0
	var top_speed := 0.0
	for check in 10:
		sim.step(6)
		top_speed = maxf(top_speed, _max_length(sim.get_velocities()))
		for p in sim.get_positions():
			if p.y < 0.2:
				through += 1
	assert_eq(through, 0, "none through the open plane")
	assert_gt(top_speed, 1.5, "it fell fast (m/s)")
	print("  top speed %.2f m/s, none through" % top_speed)
	sim.free()
	floor_body.free()


## A trimesh of 10,000 triangles far outside the tank and 300 bodies beside it cost nothing:
## no grid is kept, and the bodies do not count against the 256 colliders.
func test_geometry_outside_the_tank_is_culled() -> void:
	var faces := PackedVector3Array()
	for k in 10000:
		var o := Vector3(5.0 + 0.01 * (k % 100), 0.0, 0.01 * (k / 100))
		faces.append_array([o, o + Vector3(0.01, 0, 0), o + Vector3(0, 0, 0.01)])
	var mesh := ConcavePolygonShape3D.new()
	mesh.set_faces(faces)
	var far := StaticBody3D.new()
	var shape := CollisionShape3D.new()
	shape.shape = mesh
	far.add_child(shape)
	add_child(far)
	var bodies: Array[StaticBody3D] = []
	for k in 300:
		var body := StaticBody3D.new()
		var ball := CollisionShape3D.new()
		ball.shape = SphereShape3D.new()
		body.add_child(ball)
		body.position = Vector3(-2.0 - 0.1 * k, 0.2, 0.1)
		add_child(body)
		bodies.append(body)
	var log := WarningLog.new()
	OS.add_logger(log)
	var sim := _sim_3d()
	sim.step(5)
	OS.remove_logger(log)
	var stats: Dictionary = sim.get_level_stats()
	assert_eq(stats.grids, 0, "no grid for geometry out of reach")
	assert_eq(log.joined().find("collider shapes are in range"), -1, "no limit reached")
	print("  grids %d, bake %.1f ms for the far trimesh" % [stats.grids, stats.last_bake_ms])
	sim.free()
	far.free()
	for body in bodies:
		body.free()


## The trimesh ramp across RAMP_TANK: a box 0.05 m thick turned down towards +x, its top face
## the ramp's surface; past the foot it runs on under the floor, and at x = 0 beyond the wall.
func _ramp() -> StaticBody3D:
	var down := Vector3(cos(RAMP_SLOPE), -sin(RAMP_SLOPE), 0.0)
	var ramp := _trimesh_box(Vector3(1.0, 0.05, RAMP_TANK.size.z + 0.1))
	ramp.transform = Transform3D(
		Basis(Vector3.BACK, -RAMP_SLOPE),
		Vector3(0.0, RAMP_TOP, RAMP_TANK.size.z * 0.5) - 0.025 * _ramp_normal() + 0.35 * down
	)
	add_child(ramp)
	return ramp


func _ramp_normal() -> Vector3:
	return Vector3(sin(RAMP_SLOPE), cos(RAMP_SLOPE), 0.0)


## How far `p` is above the plane of the ramp's surface (m), negative below it.
func _above_ramp(p: Vector3) -> float:
	return (p - Vector3(0.0, RAMP_TOP, 0.0)).dot(_ramp_normal())


## The centre of the still pool `n` particles (a spacing cubed each) fill at the ramp's foot:
## level across the tank's depth, over the floor beyond the foot and the wedge above the ramp.
func _still_pool_centre(n: int) -> Vector3:
	var area := n * pow(SPACING_3D, 3) / RAMP_TANK.size.z
	var run := 1.0 / tan(RAMP_SLOPE)  # how far the wedge reaches up the ramp per metre of depth
	var foot := RAMP_TOP * run
	var floor_length := RAMP_TANK.size.x - foot
	# The depth: floor_length d + run d^2 / 2 = area.
	var d := (sqrt(floor_length * floor_length + 2.0 * run * area) - floor_length) / run
	var rectangle := floor_length * d
	var wedge := 0.5 * run * d * d
	var x := (rectangle * (foot + 0.5 * floor_length) + wedge * (foot - run * d / 3.0)) / area
	var y := (rectangle * 0.5 * d + wedge * 2.0 * d / 3.0) / area
	return Vector3(x, y, RAMP_TANK.size.z * 0.5)


## Water dropped on the upper part of a trimesh ramp (27 degrees) slides down it and pools at
## its foot: at every check (each 10 frames) none is below the ramp's surface by more than half
## a spacing; after 4 s the centre of mass has come at least 85% of the way down the slope to
## the centre of the still pool its volume fills (water falling through the ramp onto the floor
## comes about two thirds of it), and at least 90% of the water is below half the ramp's height
## (a film stuck to the ramp stays above).
func test_water_slides_down_a_trimesh_ramp() -> void:
	var ramp := _ramp()
	var sim := _pool_3d(RAMP_WATER, RAMP_TANK)
	sim.step(0)
	var start: Vector3 = _mean_position(sim.get_positions())
	var lowest := INF
	for check in 24:
		sim.step(10)
		for p in sim.get_positions():
			lowest = minf(lowest, _above_ramp(p))
	var positions := sim.get_positions()
	var down := Vector3(cos(RAMP_SLOPE), -sin(RAMP_SLOPE), 0.0)
	var moved: float = (_mean_position(positions) - start).dot(down)
	var pooled := (_still_pool_centre(positions.size()) - start).dot(down)
	var low := 0
	for p in positions:
		if p.y < 0.5 * RAMP_TOP:
			low += 1
	assert_gt(lowest, -0.5 * SPACING_3D, "none below the ramp's surface by half a spacing")
	assert_gt(moved, 0.85 * pooled, "the centre of mass came down the slope (m)")
	assert_gt(low, int(0.9 * positions.size()), "the water ran down to the foot")
	print(
		(
			(
				"  N=%d: lowest %.4f m above the ramp; centre %.3f m down the slope (still pool %.3f);"
				+ " %d below half the ramp's height"
			)
			% [positions.size(), lowest, moved, pooled, low]
		)
	)
	sim.free()
	ramp.free()


## Down the trimesh ramp the GPU follows its CPU twin: after 12 frames (the water has landed on
## the ramp and runs down it, its front short of the foot; on the CPU none is below the ramp's
## surface and at least an eighth is within a spacing above it) the flows agree by the
## tolerances of the analytic colliders' 3D check (tests/test_colliders_3d.gd).
func test_gpu_follows_its_cpu_twin_down_a_trimesh_ramp() -> void:
	var ramp := _ramp()
	var twins: Array[FluidSimulation3D] = [
		_pool_3d(RAMP_WATER, RAMP_TANK), _pool_3d(RAMP_WATER, RAMP_TANK, true)
	]
	for sim in twins:
		sim.step(12)
	assert_eq(twins[1].get_backend(), "cpu")
	# Both flows on the ramp, not through it (were it lost on both, they would agree too).
	var touching := 0
	var below := 0
	for p in twins[1].get_positions():
		var above := _above_ramp(p)
		if above < -0.5 * SPACING_3D:
			below += 1
		elif above < SPACING_3D:
			touching += 1
	assert_eq(below, 0, "none below the ramp's surface by half a spacing")
	assert_gt(touching, twins[1].get_particle_count() / 8, "the water runs on the ramp")
	var g := _flow_stats(twins[0])
	var c := _flow_stats(twins[1])
	_assert_flows_agree(g, c, "trimesh ramp: ", 0.005, 0.01)
	print(
		(
			"  %d of %d on the ramp; front %.4f vs %.4f m, energy %.4f vs %.4f, density %+.2f%%"
			% [
				touching,
				twins[1].get_particle_count(),
				g.front,
				c.front,
				g.energy,
				c.energy,
				100.0 * (g.mean_density / c.mean_density - 1.0),
			]
		)
	)
	for sim in twins:
		sim.free()
	ramp.free()
