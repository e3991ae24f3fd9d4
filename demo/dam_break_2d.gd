# The dam-break demo: a column of water collapses in a tank, around a rock and a plank, and
# carries a floating crate. Left mouse button pulls the fluid towards the cursor (or drags the
# crate when it starts on it), right button pushes it away, R starts again, S switches between
# particles and a water surface (render_mode). A hose in the tank's corner aims at the mouse (H
# turns it on and off) and a drain in the opposite bottom corner takes water away.
extends Node2D

const DemoHud := preload("res://demo/demo_hud.gd")
const PULL := 6000.0  # px/s^2
const RADIUS := 90.0  # px

var _hud := DemoHud.new()
var _dragged: RigidBody2D = null

@onready var _sim: FluidSimulation2D = $Fluid
@onready var _stats: Label = $Hud/Stats
@onready var _crate: RigidBody2D = $Crate
@onready var _hose: FluidEmitter2D = $Fluid/Hose
@onready var _crate_start := _crate.position


func _ready() -> void:
	_sim.interaction_radius = RADIUS
	_hud.follow_movie_time(_sim)


func _unhandled_input(event: InputEvent) -> void:
	var button := event as InputEventMouseButton
	if button and button.button_index == MOUSE_BUTTON_LEFT:
		_dragged = _rigid_body_at(get_global_mouse_position()) if button.pressed else null
	var key := event as InputEventKey
	if key == null or not key.pressed or key.echo:
		return
	if key.keycode == KEY_R:
		_sim.reset()
		_crate.position = _crate_start
		_crate.linear_velocity = Vector2.ZERO
		_hud.restart_clock()
	elif key.keycode == KEY_H:
		_hose.enabled = not _hose.enabled
	elif key.keycode == KEY_S:
		var surface := _sim.render_mode == FluidSimulation2D.SURFACE
		_sim.render_mode = FluidSimulation2D.PARTICLES if surface else FluidSimulation2D.SURFACE


func _physics_process(_delta: float) -> void:
	if _dragged:
		# A stiff spring to the cursor: the crate pushes the water it is dragged through.
		_dragged.linear_velocity = (get_global_mouse_position() - _dragged.global_position) * 12.0
		_sim.interaction_strength = 0.0
	else:
		_sim.interaction_strength = DemoHud.pointer_strength(PULL)
	_sim.interaction_point = _sim.get_local_mouse_position()
	_hose.look_at(get_global_mouse_position())


func _rigid_body_at(point: Vector2) -> RigidBody2D:
	var query := PhysicsPointQueryParameters2D.new()
	query.position = point
	for hit in get_world_2d().direct_space_state.intersect_point(query, 1):
		if hit.collider is RigidBody2D:
			return hit.collider
	return null


func _process(delta: float) -> void:
	_stats.text = _hud.stats_text(_sim, delta)
	_hud.save_still_if_due(get_viewport())
