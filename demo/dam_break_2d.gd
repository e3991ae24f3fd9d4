# The dam-break demo: a column of water collapses in a tank. Left mouse button pulls the fluid
# towards the cursor, right button pushes it away, R starts again, S switches between particles
# and a water surface (render_mode).
extends Node2D

const DemoHud := preload("res://demo/demo_hud.gd")
const PULL := 6000.0  # px/s^2
const RADIUS := 90.0  # px

var _hud := DemoHud.new()

@onready var _sim: FluidSimulation2D = $Fluid
@onready var _stats: Label = $Hud/Stats


func _ready() -> void:
	_sim.interaction_radius = RADIUS
	_hud.follow_movie_time(_sim)


func _unhandled_input(event: InputEvent) -> void:
	var key := event as InputEventKey
	if key == null or not key.pressed or key.echo:
		return
	if key.keycode == KEY_R:
		_sim.reset()
		_hud.restart_clock()
	elif key.keycode == KEY_S:
		var surface := _sim.render_mode == FluidSimulation2D.SURFACE
		_sim.render_mode = FluidSimulation2D.PARTICLES if surface else FluidSimulation2D.SURFACE


func _physics_process(_delta: float) -> void:
	_sim.interaction_strength = DemoHud.pointer_strength(PULL)
	_sim.interaction_point = _sim.get_local_mouse_position()


func _process(delta: float) -> void:
	_stats.text = _hud.stats_text(_sim, delta)
	_hud.save_still_if_due(get_viewport())
