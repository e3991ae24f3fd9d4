# Level geometry's cost in 3D (docs/usage.md, "Colliders and floating bodies", level geometry):
# the 16k realtime frame-series scene of bench/validate_3d.gd on the tank's own floor, then the
# same water on a trimesh floor (a ConcavePolygonShape3D slab FLOOR thick under it, the tank deeper
# by as much) and on the same slab cut into TILES static bodies of a trimesh each (one still field
# either way), in one run, as frames per second and fluid seconds per wall second, with the
# ratios of both (the tank's floor over the trimesh's). Writes <out>/level_geometry_3d.json.
#   tools/run_in_env.sh godot --path . -s res://bench/level_geometry_3d.gd -- --out=res://docs
extends "res://bench/validate_3d.gd"

const FLOOR := 0.1  # the trimesh floor's thickness (m), four particle spacings
const TILES := Vector2i(20, 15)  # the tiled floor's bodies along x and z


## The frame scene with its water on a trimesh floor: the tank FLOOR deeper, a closed box's faces
## filling that (and reaching past the walls), as one body or as TILES bodies side by side.
func _on_trimesh(n: int, camera: Camera3D, tiled: bool) -> FluidSimulation3D:
	var sim := _frame_sim(n, camera)
	var tank: AABB = sim.bounds
	sim.bounds = AABB(tank.position - Vector3(0, FLOOR, 0), tank.size + Vector3(0, FLOOR, 0))
	var size := Vector3(tank.size.x + 0.1, FLOOR, tank.size.z + 0.1)
	var corner := Vector3(tank.position.x - 0.05, tank.position.y - FLOOR, tank.position.z - 0.05)
	var cuts := TILES if tiled else Vector2i.ONE
	var tile := Vector3(size.x / cuts.x, FLOOR, size.z / cuts.y)
	var mesh := BoxMesh.new()
	mesh.size = tile
	var shape := ConcavePolygonShape3D.new()
	shape.set_faces(mesh.get_faces())
	for k in cuts.x * cuts.y:
		var collision := CollisionShape3D.new()
		collision.shape = shape
		var ground := StaticBody3D.new()
		ground.position = corner + tile * Vector3(k % cuts.x + 0.5, 0.5, k / cuts.x + 0.5)
		ground.add_child(collision)
		sim.add_child(ground)
	return sim


func _run() -> void:
	var saved := _uncap_frame_rate()
	var view := _frame_view()
	var camera := view.get_node("Camera") as Camera3D
	var rows := []
	_cases = 3
	for floor_kind in ["tank", "trimesh", "tiled trimesh"]:
		var t0 := Time.get_ticks_msec()
		var n := 1024 if _smoke else FRAME_N
		var sim := (
			_frame_sim(n, camera)
			if floor_kind == "tank"
			else _on_trimesh(n, camera, floor_kind != "trimesh")
		)
		var run := await Frame.window(self, sim, true, _smoke, _min_frames())
		var row := {"floor": floor_kind, "particles": sim.get_particle_count()}
		row["bodies"] = {"tank": 0, "trimesh": 1}.get(floor_kind, TILES.x * TILES.y)
		row.merge(run)
		row["level"] = sim.get_level_stats()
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
	view.free()
	_restore_frame_rate(saved)
	var result := _result()
	result["floors"] = rows
	result["frame_ratio"] = rows[0].fps / rows[1].fps if rows[1].fps > 0.0 else -1.0
	var fluid: float = rows[1].fluid_per_wall
	result["fluid_ratio"] = rows[0].fluid_per_wall / fluid if fluid > 0.0 else -1.0
	_finish("level_geometry_3d.json", result)
