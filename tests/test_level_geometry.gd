extends "res://tests/support/fluid_checks.gd"
## Level geometry in 2D, baked into distance grids: water rests on a TileMapLayer shelf (no
## particle deep inside, none through), a tile one pixel thick holds a falling column, the GPU
## follows its CPU twin over tiles, tiles on a layer outside the mask are ignored, and flipped
## and transposed tiles stand where Godot's physics has them, and water keeps off a tile basin's
## corners as off a box basin's (the checks can fail). The 3D ones are in
## tests/test_level_geometry_3d.gd.

const TANK := Rect2(0, 0, 600, 300)
const TILE := 16
const SHELF_ROW := 12  # the shelf's tiles span y 192..208
const SHELF_TOP := 192.0
const SHELF_BOTTOM := 208.0
# The lowest particle's centre rests within twice this of a floor's top (the colliders' skin is
# 0.8 px at the realtime preset's smoothing radius).
const GAP := 0.15 * WATER_SPACING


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


## A row of `tile` tiles at SHELF_ROW, across the whole tank unless `columns` (first, end) says
## otherwise.
func _shelf(
	tile: int, layer := 1, columns := Vector2i(0, int(TANK.size.x / TILE) + 1)
) -> TileMapLayer:
	var shelf := TileMapLayer.new()
	shelf.tile_set = _tile_set(layer)
	for i in range(columns.x, columns.y):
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


## Tiles dug out of a shelf under resting water (as a game that digs does) are baked again only
## near the hole: the bake computes under a fifth of the grid's points, and the water runs
## through the hole, on both backends.
func test_tiles_dug_out_are_baked_again_where_they_changed() -> void:
	for cpu in [false, true]:
		var shelf := _shelf(0)
		var sim := _sim([Rect2(100, 40, 300, 140)], cpu)
		sim.step(60)
		var points: int = sim.get_level_stats().bytes / 8  # a distance and a share correction per point
		assert_eq(sim.get_level_stats().last_bake_points, points, "the first bake is whole")
		var through := _through_and_deep(sim.get_positions(), SHELF_TOP, SHELF_BOTTOM).x
		assert_eq(through, 0, "none through the shelf before the hole")
		for i in range(15, 18):
			shelf.erase_cell(Vector2i(i, SHELF_ROW))
		# The layer says it changed once its update has run, in the frame's processing.
		await wait_frames(2)
		sim.step(60)
		var stats: Dictionary = sim.get_level_stats()
		var label := "cpu" if cpu else "gpu"
		assert_lt(stats.last_bake_points, points / 5, label + ": only the columns near the hole")
		through = _through_and_deep(sim.get_positions(), SHELF_TOP, SHELF_BOTTOM).x
		assert_gt(through, 100, label + ": the water runs through the hole")
		print(
			(
				"  %s: the hole baked %d of %d points in %.2f ms; %d particles through"
				% [label, stats.last_bake_points, points, stats.last_bake_ms, through]
			)
		)
		sim.free()
		shelf.free()


## Two tile layers are baked into one field: the shelf across the tank (with a column of tiles
## up its left wall) and a ledge above it, with a lip, that holds water. Taken out, the ledge's
## columns are baked again (the field keeps its area) and the water falls to the shelf.
func test_tile_layers_share_one_field() -> void:
	var shelf := _shelf(0)
	for j in SHELF_ROW:
		shelf.set_cell(Vector2i(0, j), 0, Vector2i(0, 0))
	var ledge := TileMapLayer.new()
	ledge.tile_set = shelf.tile_set
	for i in range(1, 19):
		ledge.set_cell(Vector2i(i, 6), 0, Vector2i(0, 0))
	for j in range(3, 6):
		ledge.set_cell(Vector2i(18, j), 0, Vector2i(0, 0))
	add_child(ledge)
	var sim := _sim([Rect2(24, 30, 240, 40)])
	for check in 6:
		sim.step(15)
		var held := _through_and_deep(sim.get_positions(), 96.0, 112.0)
		assert_eq(held, Vector2i.ZERO, "none through the ledge or deep in it")
	var stats: Dictionary = sim.get_level_stats()
	assert_eq(stats.grids, 1, "one field for both layers")
	var points: int = stats.bytes / 8  # a distance and a share correction per point
	ledge.free()
	await wait_frames(2)
	sim.step(60)
	stats = sim.get_level_stats()
	var fallen := _through_and_deep(sim.get_positions(), 96.0, 112.0).x
	assert_eq(stats.grids, 1, "the shelf's field is left")
	assert_lt(stats.last_bake_points, points * 3 / 4, "only the ledge's columns baked again")
	assert_gt(fallen, sim.get_particle_count() / 2, "the water falls once the ledge is gone")
	assert_eq(
		_through_and_deep(sim.get_positions(), SHELF_TOP, SHELF_BOTTOM),
		Vector2i.ZERO,
		"the shelf holds it"
	)
	print(
		(
			"  the ledge's removal baked %d of %d points; %d of %d particles fell"
			% [stats.last_bake_points, points, fallen, sim.get_particle_count()]
		)
	)
	sim.free()
	shelf.free()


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
## tolerances the analytic colliders' check uses, but for the front (the foremost particle):
## within two spacings. The front is a splash off the step's edge, where the position-based
## solver's minimum pair distance parts the crowded particles; the twins' fronts lie 8.4 px
## apart with it (1.9 px without), while their centres of mass and energies agree.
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
	_assert_flows_agree(g, c, "tiles: ", 1.0, 2.0 * WATER_SPACING)
	print("  front %.1f vs %.1f px, energy %.0f vs %.0f" % [g.front, c.front, g.energy, c.energy])
	for sim in twins:
		sim.free()
	step.free()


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


## A pool resting in a tile basin keeps off its bottom corners as in the same basin made of
## rectangle shapes (whose density term takes the corner's two walls exactly): the grid's share
## corrections give the corner its second wall. With the plane through the nearest point alone,
## the particles nearest the corners sit 2.3 px from them, against 3.3 px with the boxes.
func test_water_keeps_off_a_tile_basin_corners_as_off_a_box_basin_corners() -> void:
	var floor_top := 240.0
	var inner := Vector2(208.0, 400.0)  # the walls' inner faces
	var nearest := {}
	for kind in ["boxes", "tiles"]:
		var basin: Node = (
			_basin_tiles(Vector2i(12, 25), 5, 15) if kind == "tiles" else _basin_boxes()
		)
		await get_tree().physics_frame
		var sum := 0.0
		for cpu in [false, true]:
			var sim := _sim([Rect2(inner.x + 2, 100, inner.y - inner.x - 4, 136)], cpu)
			sim.step(300)
			for corner in [Vector2(inner.x, floor_top), Vector2(inner.y, floor_top)]:
				var closest := INF
				for p in sim.get_positions():
					closest = minf(closest, p.distance_to(corner))
				sum += closest
			assert_eq(await settled_rejected_count(sim), 0, kind + ": nothing rejected")
			sim.free()
		nearest[kind] = sum / 4.0
		basin.free()
	print(
		(
			"  nearest particle to a bottom corner: %.2f px (tiles) against %.2f px (boxes)"
			% [nearest.tiles, nearest.boxes]
		)
	)
	assert_gt(nearest.tiles, 0.85 * nearest.boxes, "the tiles' corners hold water off as boxes do")


## A basin of full tiles: a floor in `floor_row` from column `columns.x` to `columns.y` and a
## wall on each of those end columns from `top_row` down to the floor.
func _basin_tiles(columns: Vector2i, top_row: int, floor_row: int) -> TileMapLayer:
	var layer := TileMapLayer.new()
	layer.tile_set = _tile_set()
	for column in range(columns.x, columns.y + 1):
		layer.set_cell(Vector2i(column, floor_row), 0, Vector2i(0, 0))
	for row in range(top_row, floor_row):
		layer.set_cell(Vector2i(columns.x, row), 0, Vector2i(0, 0))
		layer.set_cell(Vector2i(columns.y, row), 0, Vector2i(0, 0))
	add_child(layer)
	return layer


## The basin of _basin_tiles(Vector2i(12, 25), 5, 15) (a floor at y 240 to 256 from x 192 to 416,
## walls up to y 80, x 208 to 400 inside) as three rectangle shapes of one static body.
func _basin_boxes() -> StaticBody2D:
	var body := StaticBody2D.new()
	for rect in [Rect2(192, 240, 224, 16), Rect2(192, 80, 16, 160), Rect2(400, 80, 16, 160)]:
		var shape := CollisionShape2D.new()
		var box := RectangleShape2D.new()
		box.size = rect.size
		shape.shape = box
		shape.position = rect.get_center()
		body.add_child(shape)
	add_child(body)
	return body


## A tile layer that a script moves every frame (a moving platform: a basin of tiles with water
## in it) counts as moving after two frames: all its tiles get a grid of their own, baked once and
## moved by its transform, not a bake every frame, and the water stays in it; once the layer has
## rested half a second it joins the still field again.
func test_a_tile_layer_moved_each_frame_is_not_baked_each_frame() -> void:
	var shelf := _shelf(0)
	var platform := _basin_tiles(Vector2i(13, 22), 5, 8)
	await get_tree().physics_frame
	var sim := _sim([Rect2(226, 84, 124, 40)])
	sim.step(60)
	var first: int = sim.get_level_stats().bakes
	var worst := 0
	for k in 20:
		platform.position.x += 1.0
		sim.step(1)
		# Below the basin's floor top (y 128) by more than half a spacing, within its span.
		var span := Vector2(208.0, 368.0) + Vector2.ONE * platform.position.x
		var through := 0
		for p in sim.get_positions():
			if p.x > span.x and p.x < span.y and p.y > 128.0 + 0.5 * WATER_SPACING:
				through += 1
		worst = maxi(worst, through)
	var moving: Dictionary = sim.get_level_stats()
	assert_lt(moving.bakes - first, 5, "a few bakes, not one for each of the 20 frames")
	assert_eq(moving.grids, 2, "its own grid beside the still field")
	assert_eq(worst, 0, "the moving basin holds its water")
	for k in 35:
		sim.step(1)
	var rested: Dictionary = sim.get_level_stats()
	assert_eq(rested.grids, 1, "at rest it joins the field again")
	print(
		(
			"  %d bakes over 20 frames of motion, %d grids; %d at rest; at most %d through"
			% [moving.bakes - first, moving.grids, rested.grids, worst]
		)
	)
	sim.free()
	shelf.free()
	platform.free()


## A tile layer too large for a grid of its own (12,500 tiles, 200,000 px wide, with cells of
## 0.1 spacings: about 40 million points) that a script lowers every frame stays in the still
## field, baked again where it is now, and keeps holding the water, which follows it down: it is
## not refused.
func test_a_large_tile_layer_moved_each_frame_still_holds_water() -> void:
	var shelf := _shelf(0, 1, Vector2i(-6000, 6500))
	await get_tree().physics_frame
	var log := WarningLog.new()
	OS.add_logger(log)
	var sim := _sim([Rect2(200, 120, 160, 60)])
	sim.level_cell = 0.1
	sim.step(30)
	var worst := Vector2i.ZERO
	for k in 30:
		shelf.position.y += 1.0
		sim.step(1)
		var top := SHELF_TOP + shelf.position.y
		worst = worst.max(_through_and_deep(sim.get_positions(), top, top + TILE))
	sim.step(30)
	OS.remove_logger(log)
	var lowest := 0.0
	for p in sim.get_positions():
		lowest = maxf(lowest, p.y)
	var top := SHELF_TOP + shelf.position.y
	assert_eq(worst, Vector2i.ZERO, "none through the moving shelf or deep in it")
	assert_almost_eq(lowest, top - GAP, 2.0 * GAP, "the water rests on the shelf where it is now")
	assert_eq(sim.get_level_stats().grids, 1, "the still field")
	assert_eq(log.joined().find("distance grid of"), -1, "nothing refused")
	print(
		(
			"  %d bakes; lowest particle %.2f px above the lowered shelf"
			% [sim.get_level_stats().bakes, top - lowest]
		)
	)
	sim.free()
	shelf.free()
