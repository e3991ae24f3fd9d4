# The cave demo: water poured into a cave of tiles (a TileMapLayer with collision polygons, no
# fluid-specific setup) runs down its ledges and pools in its hollows. Left mouse button pulls
# the water towards the cursor, right button pushes it away, R starts again, H turns the spring
# at the top on and off.
extends Node2D

const DemoHud := preload("res://demo/demo_hud.gd")
const TILE := 32
const CELLS := Vector2i(36, 20)
const PULL := 6000.0  # px/s^2

var _hud := DemoHud.new()
var _sim := FluidSimulation2D.new()
var _spring := FluidEmitter2D.new()
var _stats := Label.new()


func _ready() -> void:
	var cave := TileMapLayer.new()
	cave.tile_set = _rock_tiles()
	for cell in _rock_cells():
		cave.set_cell(cell, 0, Vector2i.ZERO)
	add_child(cave)
	var spawner := ParticleSpawner2D.new()
	spawner.regions = [Rect2(40, 40, 300, 150)] as Array[Rect2]
	spawner.spacing = 6.4
	spawner.jitter = 0.5
	_sim.spawner = spawner
	_sim.bounds = Rect2(Vector2.ZERO, Vector2(CELLS * TILE))
	_sim.max_particles = 12000
	_sim.interaction_radius = 90.0
	_spring.position = Vector2(90, 20)
	_spring.rotation = PI * 0.15
	_spring.rate = 300.0
	_spring.speed = 200.0
	_spring.width = 40.0
	_sim.add_child(_spring)
	add_child(_sim)
	_hud.follow_movie_time(_sim)
	var layer := CanvasLayer.new()
	_stats.position = Vector2(8, 8)
	layer.add_child(_stats)
	add_child(layer)


## One rock tile: a brown square with a darker rim, solid on physics layer 1.
func _rock_tiles() -> TileSet:
	var tiles := TileSet.new()
	tiles.tile_size = Vector2i(TILE, TILE)
	tiles.add_physics_layer()
	var image := Image.create(TILE, TILE, false, Image.FORMAT_RGBA8)
	image.fill(Color(0.32, 0.24, 0.17))
	image.fill_rect(Rect2i(2, 2, TILE - 4, TILE - 4), Color(0.45, 0.35, 0.25))
	var source := TileSetAtlasSource.new()
	source.texture = ImageTexture.create_from_image(image)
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


## The cave: a floor that rises and falls in two hollows, a ledge under the spring and a pillar.
func _rock_cells() -> Array[Vector2i]:
	var cells: Array[Vector2i] = []
	for i in CELLS.x:
		var ground := int(15.5 + 2.5 * sin(i * 0.35) + 1.5 * cos(i * 0.9))
		for j in range(ground, CELLS.y):
			cells.append(Vector2i(i, j))
	for i in range(0, 12):
		cells.append(Vector2i(i, 7 + i / 4))
	for j in range(4, 12):
		cells.append(Vector2i(22, j))
	return cells


func _unhandled_input(event: InputEvent) -> void:
	var key := event as InputEventKey
	if key == null or not key.pressed or key.echo:
		return
	if key.keycode == KEY_R:
		_sim.reset()
		_hud.restart_clock()
	elif key.keycode == KEY_H:
		_spring.enabled = not _spring.enabled


func _physics_process(_delta: float) -> void:
	_sim.interaction_strength = DemoHud.pointer_strength(PULL)
	_sim.interaction_point = _sim.get_local_mouse_position()


func _process(delta: float) -> void:
	_stats.text = _hud.stats_text(_sim, delta)
	_hud.save_still_if_due(get_viewport())
