# Level geometry's cost (docs/usage.md, "Colliders and floating bodies", level geometry): the 16k
# realtime frame-series scene of bench/validate_2d.gd on the tank's own floor, then the same water
# on a floor of tiles (a TileMapLayer two tiles thick under it, the tank deeper by as much), in
# one run, as frames per second and fluid seconds per wall second; and the bake time, memory and
# points baked of a 200x100 tile level over a tank and of a 3D trimesh of 9,800 triangles under a
# 3D tank, each again after an edit (a tile dug out, a vertex raised).
# Writes <out>/level_geometry_2d.json.
#   tools/run_in_env.sh godot --path . -s res://bench/level_geometry_2d.gd -- --out=res://docs
extends "res://bench/validate_2d.gd"

const TILE := 16


## A tile set of full 16 px tiles with collision on layer 1.
func _tile_set() -> TileSet:
	var tiles := TileSet.new()
	tiles.tile_size = Vector2i(TILE, TILE)
	tiles.add_physics_layer()
	tiles.set_physics_layer_collision_layer(0, 1)
	var source := TileSetAtlasSource.new()
	source.texture = ImageTexture.create_from_image(
		Image.create(TILE, TILE, false, Image.FORMAT_RGBA8)
	)
	source.texture_region_size = Vector2i(TILE, TILE)
	tiles.add_source(source)
	source.create_tile(Vector2i.ZERO)
	var h := TILE * 0.5
	var data := source.get_tile_data(Vector2i.ZERO, 0)
	data.add_collision_polygon(0)
	data.set_collision_polygon_points(
		0, 0, PackedVector2Array([Vector2(-h, -h), Vector2(h, -h), Vector2(h, h), Vector2(-h, h)])
	)
	return tiles


## A layer of `columns` x `rows` tiles from cell `first`, in `parent`'s frame.
func _tiles(parent: Node, first: Vector2i, columns: int, rows: int) -> TileMapLayer:
	var layer := TileMapLayer.new()
	layer.tile_set = _tile_set()
	for i in columns:
		for j in rows:
			layer.set_cell(first + Vector2i(i, j), 0, Vector2i.ZERO)
	parent.add_child(layer)
	return layer


## The frame scene with its water on tiles: the tank two tiles deeper, tiles filling that.
func _on_tiles(n: int) -> FluidSimulation2D:
	var sim := _frame_sim(n, "realtime")
	var bounds: Rect2 = sim.bounds
	var rows := 2
	sim.bounds = Rect2(bounds.position, bounds.size + Vector2(0, rows * TILE))
	var columns := ceili(bounds.size.x / TILE) + 1
	_tiles(sim, Vector2i(0, ceili(bounds.size.y / TILE)), columns, rows)
	return sim


## One step of `sim` (paused), and the bake it ran as a row labelled `level`.
func _bake_row(sim: Node, level: String) -> Dictionary:
	sim.step(1)
	var stats: Dictionary = sim.get_level_stats()
	return {
		"level": level,
		"bytes": stats.bytes,
		"bake_ms": stats.last_bake_ms,
		"points": stats.last_bake_points
	}


## Bake time, memory and grid points baked of a 200x100 tile level whose corner holds the tank
## (2D), then of one of its tiles dug out (baked again near it only), and of a bumpy 71x71
## trimesh (9,800 triangles) under a 3D tank, then of one of its vertices raised.
func _bakes() -> Array:
	var rows := []
	var sim := _frame_sim(256 if _smoke else FRAME_N, "realtime")
	var bounds: Rect2 = sim.bounds
	var first := Vector2i(-20, ceili(bounds.size.y * 0.5 / TILE))
	var layer := _tiles(sim, first, 200, 100)
	sim.paused = true
	rows.append(_bake_row(sim, "tiles 200x100"))
	# A tile dug out of its top row under the tank's middle, as a game that digs does: baked
	# again only near it.
	layer.erase_cell(first + Vector2i(int(bounds.size.x * 0.5 / TILE) + 20, 0))
	# The source says it changed once the frame's processing has run.
	for frame in 2:
		await process_frame
	rows.append(_bake_row(sim, "tiles 200x100, one tile dug out"))
	sim.free()
	var fluid := FluidSimulation3D.new()
	fluid.bounds = AABB(Vector3.ZERO, Vector3(1.0, 0.6, 0.5))
	fluid.paused = true
	root.add_child(fluid)
	var faces := PackedVector3Array()
	var height := func(i: int, j: int) -> Vector3:
		return Vector3(
			i / 70.0 * 1.2 - 0.1, 0.1 + 0.03 * sin(i * 0.4) * cos(j * 0.3), j / 70.0 * 0.7 - 0.1
		)
	for i in 70:
		for j in 70:
			var a: Vector3 = height.call(i, j)
			var b: Vector3 = height.call(i + 1, j)
			var c: Vector3 = height.call(i + 1, j + 1)
			var d: Vector3 = height.call(i, j + 1)
			faces.append_array([a, b, c, a, c, d])
	var mesh := ConcavePolygonShape3D.new()
	mesh.set_faces(faces)
	var shape := CollisionShape3D.new()
	shape.shape = mesh
	var ground := StaticBody3D.new()
	ground.add_child(shape)
	root.add_child(ground)
	rows.append(_bake_row(fluid, "trimesh 9800 triangles"))
	# One vertex of it raised 2 cm (a dent made or filled): baked again near it only.
	var raised: Vector3 = height.call(35, 35)
	for k in faces.size():
		if faces[k] == raised:
			faces[k] = raised + Vector3(0, 0.02, 0)
	mesh.set_faces(faces)
	# The source says it changed once the frame's processing has run.
	for frame in 2:
		await process_frame
	rows.append(_bake_row(fluid, "trimesh 9800 triangles, one vertex raised"))
	fluid.free()
	ground.free()
	return rows


func _run() -> void:
	_uncap_frame_rate()
	var rows := []
	_cases = 4
	for floor_kind in ["tank", "tiles"]:
		var t0 := Time.get_ticks_msec()
		var n := 1024 if _smoke else FRAME_N
		var sim := _frame_sim(n, "realtime") if floor_kind == "tank" else _on_tiles(n)
		var run := await Frame.window(self, sim, true, _smoke)
		var row := {"floor": floor_kind, "particles": sim.get_particle_count()}
		row.merge(run)
		rows.append(row)
		sim.free()
		await process_frame
		_progress(
			(
				"on the %s floor: %.1f fps, %.3f fluid s per wall s"
				% [floor_kind, row.fps, row.fluid_per_wall]
			),
			t0
		)
	var t1 := Time.get_ticks_msec()
	var bakes := await _bakes()
	for bake in bakes:
		_progress(
			"%s: %.0f KiB, baked in %.1f ms" % [bake.level, bake.bytes / 1024.0, bake.bake_ms], t1
		)
	var result := _result()
	result["floors"] = rows
	result["bakes"] = bakes
	result["frame_ratio"] = rows[0].fps / rows[1].fps if rows[1].fps > 0.0 else -1.0
	_finish("level_geometry_2d.json", result)
