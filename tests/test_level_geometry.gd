extends "res://tests/support/fluid_checks.gd"
## Level geometry baked into distance grids: water rests on a TileMapLayer shelf and on a
## trimesh shelf (no particle deep inside, none through), a tile one pixel thick holds a falling
## column, a CSG box and a GridMap floor hold water, the GPU follows its CPU twin over tiles,
## and tiles on a layer outside the mask are ignored (the checks can fail).

const TANK := Rect2(0, 0, 600, 300)
const TILE := 16
const SHELF_ROW := 12  # the shelf's tiles span y 192..208
const SHELF_TOP := 192.0
const SHELF_BOTTOM := 208.0
# The lowest particle's centre rests within twice this of a floor's top (the colliders' skin is
# 0.8 px at the realtime preset's smoothing radius).
const GAP := 0.15 * WATER_SPACING
const SPACING_3D := 0.025
const TANK_3D := AABB(Vector3.ZERO, Vector3(0.4, 0.5, 0.2))
const SHELF_3D := Vector2(0.2, 0.25)  # its bottom and top (m)


## A tile set of 16 px tiles on physics layer `layer`: tile (0, 0) full, tile (1, 0) a strip
## one pixel thick across its middle.
func _tile_set(layer := 1) -> TileSet:
	var tiles := TileSet.new()
	tiles.tile_size = Vector2i(TILE, TILE)
	tiles.add_physics_layer()
	tiles.set_physics_layer_collision_layer(0, layer)
	var source := TileSetAtlasSource.new()
	var image := Image.create(4 * TILE, TILE, false, Image.FORMAT_RGBA8)
	source.texture = ImageTexture.create_from_image(image)
	source.texture_region_size = Vector2i(TILE, TILE)
	tiles.add_source(source)
	var h := TILE * 0.5
	var outlines := [
		PackedVector2Array([Vector2(-h, -h), Vector2(h, -h), Vector2(h, h), Vector2(-h, h)]),
		PackedVector2Array(
			[Vector2(-h, -0.5), Vector2(h, -0.5), Vector2(h, 0.5), Vector2(-h, 0.5)]
		),
	]
	for k in outlines.size():
		source.create_tile(Vector2i(k, 0))
		var data := source.get_tile_data(Vector2i(k, 0), 0)
		data.add_collision_polygon(0)
		data.set_collision_polygon_points(0, 0, outlines[k])
	return tiles


## A row of `tile` tiles across the whole tank at SHELF_ROW.
func _shelf(tile: int, layer := 1) -> TileMapLayer:
	var shelf := TileMapLayer.new()
	shelf.tile_set = _tile_set(layer)
	for i in int(TANK.size.x / TILE) + 1:
		shelf.set_cell(Vector2i(i, SHELF_ROW), 0, Vector2i(tile, 0))
	add_child(shelf)
	return shelf


func _sim(regions: Array[Rect2], cpu := false) -> FluidSimulation2D:
	var sim := _make_sim(TANK, regions, WATER_SPACING, 0.5)
	sim.parameters = FluidParameters2D.preset("realtime")
	sim.force_cpu = cpu
	return sim


## How many particles are below `bottom` (through the shelf) and how many deeper than half a
## spacing inside the band from `top` to `bottom`.
func _through_and_deep(positions: PackedVector2Array, top: float, bottom: float) -> Vector2i:
	var through := 0
	var deep := 0
	for p in positions:
		if p.y > bottom:
			through += 1
		elif minf(p.y - top, bottom - p.y) > 0.5 * WATER_SPACING:
			deep += 1
	return Vector2i(through, deep)


## Water dropped on a tile shelf that spans the tank rests on it, on both backends: at every
## check none is through the shelf or deep in it, and the lowest particles sit within a spacing
## of its top (no gap). With the tiles on a layer outside the mask, the water falls through.
func test_water_rests_on_a_tile_shelf() -> void:
	var shelf := _shelf(0)
	for cpu in [false, true]:
		var sim := _sim([Rect2(100, 40, 300, 140)], cpu)
		var worst := Vector2i.ZERO
		for check in 10:
			sim.step(15)
			var counted := _through_and_deep(sim.get_positions(), SHELF_TOP, SHELF_BOTTOM)
			worst = worst.max(counted)
		var lowest := 0.0
		for p in sim.get_positions():
			lowest = maxf(lowest, p.y)
		var label := "cpu" if cpu else "gpu"
		assert_eq(worst, Vector2i.ZERO, label + ": none through the shelf or deep in it")
		assert_almost_eq(lowest, SHELF_TOP - GAP, GAP, label + ": rests on the top, with no gap")
		assert_eq(await settled_rejected_count(sim), 0, label + ": nothing rejected")
		var stats: Dictionary = sim.get_level_stats()
		assert_eq(stats.grids, 1, label + ": one grid for the layer")
		print(
			(
				"  %s: lowest particle %.2f px above the shelf; grid %d KiB, baked in %.1f ms"
				% [label, SHELF_TOP - lowest, stats.bytes / 1024, stats.last_bake_ms]
			)
		)
		sim.free()
	shelf.free()
	var elsewhere := _shelf(0, 2)
	var sim := _sim([Rect2(100, 40, 300, 140)])
	sim.step(90)
	var counted := _through_and_deep(sim.get_positions(), SHELF_TOP, SHELF_BOTTOM)
	assert_gt(counted.x, 100, "tiles on layer 2 are ignored: the water fell through")
	sim.free()
	elsewhere.free()


## A column falling 150 px onto tiles one pixel thick (at 0.4 s, as fast as the dam break's
## front) stays above them.
func test_a_tile_one_pixel_thick_holds_falling_water() -> void:
	var shelf := _shelf(1)
	var sim := _sim([Rect2(200, 4, 200, 40)])
	var middle := SHELF_ROW * TILE + TILE * 0.5
	var top_speed := 0.0
	var through := 0
	for check in 12:
		sim.step(10)
		top_speed = maxf(top_speed, _max_length(sim.get_velocities()))
		through = maxi(through, _through_and_deep(sim.get_positions(), middle, middle).x)
	assert_eq(through, 0, "none through the thin tiles")
	assert_gt(top_speed, 150.0, "it fell fast (px/s)")
	print("  top speed %.0f px/s, none through" % top_speed)
	sim.free()
	shelf.free()


## Over a step of tiles, the GPU follows its CPU twin: after 25 frames the flows agree by the
## tolerances the analytic colliders' check uses.
func test_gpu_follows_its_cpu_twin_over_tiles() -> void:
	var step := TileMapLayer.new()
	step.tile_set = _tile_set()
	for i in range(14, 30):
		for j in range(17, 19):
			step.set_cell(Vector2i(i, j), 0, Vector2i(0, 0))
	add_child(step)
	var twins: Array[FluidSimulation2D] = [
		_sim([Rect2(4, 40, 150, 256)]), _sim([Rect2(4, 40, 150, 256)], true)
	]
	for sim in twins:
		sim.step(25)
	var g := _flow_stats(twins[0])
	var c := _flow_stats(twins[1])
	_assert_flows_agree(g, c, "tiles: ")
	print("  front %.1f vs %.1f px, energy %.0f vs %.0f" % [g.front, c.front, g.energy, c.energy])
	for sim in twins:
		sim.free()
	step.free()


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


## A slab across the 3D tank from SHELF_3D's bottom to its top, as `node` (a body's trimesh or
## CollisionPolygon3D, a CSG box or a grid map).
func _slab_3d(kind: String) -> Node3D:
	var size := Vector3(TANK_3D.size.x + 0.1, SHELF_3D.y - SHELF_3D.x, TANK_3D.size.z + 0.1)
	var middle := Vector3(
		TANK_3D.size.x * 0.5, (SHELF_3D.x + SHELF_3D.y) * 0.5, TANK_3D.size.z * 0.5
	)
	var node: Node3D
	if kind == "trimesh":
		var mesh := BoxMesh.new()
		mesh.size = size
		var shape := ConcavePolygonShape3D.new()
		shape.set_faces(mesh.get_faces())
		var collision := CollisionShape3D.new()
		collision.shape = shape
		node = StaticBody3D.new()
		node.add_child(collision)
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
		var through := 0
		var deep := 0
		for check in 8:
			sim.step(10)
			for p in sim.get_positions():
				if p.y < SHELF_3D.x:
					through += 1
				elif minf(p.y - SHELF_3D.x, SHELF_3D.y - p.y) > 0.5 * SPACING_3D:
					deep += 1
		var lowest := INF
		for p in sim.get_positions():
			lowest = minf(lowest, p.y)
		assert_eq(Vector2i(through, deep), Vector2i.ZERO, kind + ": none through or deep in it")
		assert_almost_eq(
			lowest, SHELF_3D.y + 0.5 * SPACING_3D, 0.5 * SPACING_3D, kind + ": rests on top"
		)
		print(
			"  %s (%s): lowest %.4f m, top %.3f m" % [kind, sim.get_backend(), lowest, SHELF_3D.y]
		)
		sim.free()
		slab.free()


## A GPU simulation of `region`'s water in `tank`.
func _pool_3d(region: AABB, tank := TANK_3D) -> FluidSimulation3D:
	var sim := _sim_3d()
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


## Flipped and transposed tiles stand where Godot's physics puts them: a row of half tiles (the
## lower half of the cell, flipped vertically; the left half, transposed) is solid in the cell's
## upper half for a ray cast from above, and water rests on that top, not half a tile lower.
func test_flipped_and_transposed_tiles_stand_where_physics_has_them() -> void:
	var tiles := _tile_set()
	var source: TileSetAtlasSource = tiles.get_source(0)
	var h := TILE * 0.5
	var halves := [
		PackedVector2Array([Vector2(-h, 0), Vector2(h, 0), Vector2(h, h), Vector2(-h, h)]),
		PackedVector2Array([Vector2(-h, -h), Vector2(0, -h), Vector2(0, h), Vector2(-h, h)]),
	]
	var flags := [TileSetAtlasSource.TRANSFORM_FLIP_V, TileSetAtlasSource.TRANSFORM_TRANSPOSE]
	for k in 2:
		source.create_tile(Vector2i(2 + k, 0))
		var data := source.get_tile_data(Vector2i(2 + k, 0), 0)
		data.add_collision_polygon(0)
		data.set_collision_polygon_points(0, 0, halves[k])
	for k in 2:
		var shelf := TileMapLayer.new()
		shelf.tile_set = tiles
		for i in int(TANK.size.x / TILE) + 1:
			shelf.set_cell(Vector2i(i, SHELF_ROW), 0, Vector2i(2 + k, 0), flags[k])
		add_child(shelf)
		await get_tree().physics_frame
		await get_tree().physics_frame
		var query := PhysicsRayQueryParameters2D.create(Vector2(300, 0), Vector2(300, 300))
		var hit := get_viewport().world_2d.direct_space_state.intersect_ray(query)
		assert_false(hit.is_empty(), "the ray hits the tiles")
		var top: float = hit.position.y if not hit.is_empty() else INF
		assert_almost_eq(top, SHELF_TOP, 0.01, "physics has the half tile in the cell's top half")
		var sim := _sim([Rect2(100, 40, 300, 140)])
		sim.step(120)
		var lowest := 0.0
		for p in sim.get_positions():
			lowest = maxf(lowest, p.y)
		var label := "flipped" if k == 0 else "transposed"
		assert_almost_eq(lowest, top - GAP, GAP, label + ": rests on it, with no gap")
		print("  %s: physics top %.1f px, lowest particle %.2f px" % [label, top, lowest])
		sim.free()
		shelf.free()
