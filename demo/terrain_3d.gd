# The terrain demo: a column of water released on a hillside of a HeightMapShape3D terrain (no
# fluid-specific setup) runs down into its valleys. Left mouse button pulls the water towards
# the point under the cursor, right button pushes it away, R starts again, S switches between
# particles and a water surface.
extends Node3D

const DemoHud := preload("res://demo/demo_hud.gd")
const SIZE := Vector3(1.6, 0.8, 1.0)  # the tank (m)
const MAP := Vector2i(33, 21)  # height samples, 0.05 m apart
const STEP := 0.05
const PULL := 60.0  # m/s^2

var _hud := DemoHud.new()
var _sim := FluidSimulation3D.new()
var _camera := Camera3D.new()
var _stats := Label.new()


## The terrain's height (m) at sample (i, j): two valleys between hills.
func _height(i: int, j: int) -> float:
	return 0.12 + 0.08 * sin(i * 0.35) * cos(j * 0.3) + 0.1 * absf(i - 16.0) / 16.0


func _ready() -> void:
	var heights := PackedFloat32Array()
	for j in MAP.y:
		for i in MAP.x:
			heights.append(_height(i, j))
	var map := HeightMapShape3D.new()
	map.map_width = MAP.x
	map.map_depth = MAP.y
	map.map_data = heights
	var shape := CollisionShape3D.new()
	shape.shape = map
	shape.scale = Vector3(STEP, 1.0, STEP)
	var ground := StaticBody3D.new()
	ground.position = Vector3(SIZE.x * 0.5, 0.0, SIZE.z * 0.5)
	ground.add_child(shape)
	ground.add_child(_terrain_mesh())
	add_child(ground)
	var spawner := ParticleSpawner3D.new()
	spawner.regions = [AABB(Vector3(0.05, 0.35, 0.3), Vector3(0.3, 0.35, 0.4))] as Array[AABB]
	spawner.spacing = 0.025
	spawner.jitter = 0.0025
	_sim.spawner = spawner
	_sim.bounds = AABB(Vector3.ZERO, SIZE)
	_sim.interaction_radius = 0.25
	add_child(_sim)
	_hud.follow_movie_time(_sim)
	var sun := DirectionalLight3D.new()
	sun.rotation = Vector3(-0.9, 0.6, 0.0)
	sun.shadow_enabled = true
	add_child(sun)
	var environment := WorldEnvironment.new()
	environment.environment = Environment.new()
	environment.environment.background_mode = Environment.BG_COLOR
	environment.environment.background_color = Color(0.55, 0.68, 0.8)
	environment.environment.ambient_light_color = Color(0.6, 0.65, 0.7)
	add_child(environment)
	_camera.position = Vector3(SIZE.x * 0.5, 1.1, SIZE.z + 1.1)
	add_child(_camera)
	_camera.look_at(Vector3(SIZE.x * 0.5, 0.15, SIZE.z * 0.5))
	var layer := CanvasLayer.new()
	_stats.position = Vector2(8, 8)
	layer.add_child(_stats)
	add_child(layer)


## The terrain drawn from the same heights, two triangles a cell as the shape takes them.
func _terrain_mesh() -> MeshInstance3D:
	var tool := SurfaceTool.new()
	tool.begin(Mesh.PRIMITIVE_TRIANGLES)
	var point := func(i: int, j: int) -> Vector3:
		return Vector3(
			(i - (MAP.x - 1) * 0.5) * STEP, _height(i, j), (j - (MAP.y - 1) * 0.5) * STEP
		)
	for j in MAP.y - 1:
		for i in MAP.x - 1:
			for corner in [[i, j], [i + 1, j + 1], [i + 1, j], [i, j], [i, j + 1], [i + 1, j + 1]]:
				tool.add_vertex(point.call(corner[0], corner[1]))
	tool.generate_normals()
	var material := StandardMaterial3D.new()
	material.albedo_color = Color(0.36, 0.46, 0.25)
	# Seen from above and below alike.
	material.cull_mode = BaseMaterial3D.CULL_DISABLED
	var mesh := MeshInstance3D.new()
	mesh.mesh = tool.commit()
	mesh.material_override = material
	return mesh


func _unhandled_input(event: InputEvent) -> void:
	var key := event as InputEventKey
	if key == null or not key.pressed or key.echo:
		return
	if key.keycode == KEY_R:
		_sim.reset()
		_hud.restart_clock()
	elif key.keycode == KEY_S:
		var surface := _sim.render_mode == FluidSimulation3D.SURFACE
		_sim.render_mode = FluidSimulation3D.PARTICLES if surface else FluidSimulation3D.SURFACE


func _physics_process(_delta: float) -> void:
	_sim.interaction_strength = DemoHud.pointer_strength(PULL)
	var mouse := get_viewport().get_mouse_position()
	var from := _camera.project_ray_origin(mouse)
	var hit: Variant = Plane(Vector3.BACK, SIZE.z * 0.5).intersects_ray(
		from, _camera.project_ray_normal(mouse)
	)
	if hit != null:
		_sim.interaction_point = hit


func _process(delta: float) -> void:
	_stats.text = _hud.stats_text(_sim, delta)
	_hud.save_still_if_due(get_viewport())
