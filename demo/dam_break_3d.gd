# The 3D dam-break demo: a column of water collapses in a glass tank. Left mouse button pulls the
# fluid towards the point under the cursor (on the tank's middle plane), right button pushes it
# away; drag with the middle button or use the arrow keys to orbit, the wheel to zoom; R starts
# again, S switches between particles and a water surface (render_mode). A tap over the tank's
# far end pours water in (T turns it on and off) and a drain in its bottom corner takes it away.
extends Node3D

const DemoHud := preload("res://demo/demo_hud.gd")
const PULL := 60.0  # m/s^2
const RADIUS := 0.25  # m
const ORBIT_SPEED := 0.01  # rad per pixel of mouse drag
const KEY_ORBIT_SPEED := 1.5  # rad/s

var _hud := DemoHud.new()
var _yaw := -0.5
var _pitch := -0.45
var _distance := 2.6

@onready var _sim: FluidSimulation3D = $Fluid
@onready var _tap: FluidEmitter3D = $Fluid/Tap
@onready var _camera: Camera3D = $Camera
@onready var _stats: Label = $Hud/Stats


func _ready() -> void:
	_sim.interaction_radius = RADIUS
	_hud.follow_movie_time(_sim)
	_place_camera()
	# The tap's jet (local -z) turned straight down.
	_tap.rotation = Vector3(-PI / 2.0, 0.0, 0.0)


func _unhandled_input(event: InputEvent) -> void:
	if event is InputEventKey and event.pressed and not event.echo and event.keycode == KEY_R:
		_sim.reset()
		_hud.restart_clock()
	elif event is InputEventKey and event.pressed and not event.echo and event.keycode == KEY_T:
		_tap.enabled = not _tap.enabled
	elif event is InputEventKey and event.pressed and not event.echo and event.keycode == KEY_S:
		var surface := _sim.render_mode == FluidSimulation3D.SURFACE
		_sim.render_mode = FluidSimulation3D.PARTICLES if surface else FluidSimulation3D.SURFACE
	elif event is InputEventMouseMotion and event.button_mask & MOUSE_BUTTON_MASK_MIDDLE:
		_orbit(-event.relative.x * ORBIT_SPEED, -event.relative.y * ORBIT_SPEED)
	elif event is InputEventMouseButton and event.pressed:
		if event.button_index == MOUSE_BUTTON_WHEEL_UP:
			_distance = maxf(_distance * 0.9, 0.6)
		elif event.button_index == MOUSE_BUTTON_WHEEL_DOWN:
			_distance = minf(_distance * 1.1, 8.0)
		_place_camera()


func _physics_process(delta: float) -> void:
	var turn := Input.get_axis("ui_left", "ui_right")
	var tilt := Input.get_axis("ui_down", "ui_up")
	if turn != 0.0 or tilt != 0.0:
		_orbit(-turn * KEY_ORBIT_SPEED * delta, tilt * KEY_ORBIT_SPEED * delta)
	_sim.interaction_strength = DemoHud.pointer_strength(PULL)
	if _sim.interaction_strength != 0.0:
		_sim.interaction_point = _sim.to_local(_pointer_on_middle_plane())


func _process(delta: float) -> void:
	_stats.text = _hud.stats_text(_sim, delta)
	_hud.save_still_if_due(get_viewport())


func _orbit(yaw: float, pitch: float) -> void:
	_yaw += yaw
	_pitch = clampf(_pitch + pitch, -1.4, 0.2)
	_place_camera()


## The camera on a sphere around the tank's centre, looking at it.
func _place_camera() -> void:
	var centre := _sim.to_global(_sim.bounds.get_center())
	var offset := Vector3(0, 0, _distance).rotated(Vector3.RIGHT, _pitch).rotated(Vector3.UP, _yaw)
	_camera.look_at_from_position(centre + offset, centre)


## Where the ray under the mouse meets the tank's middle plane (facing the camera's axis, through
## the tank's centre).
func _pointer_on_middle_plane() -> Vector3:
	var mouse := get_viewport().get_mouse_position()
	var origin := _camera.project_ray_origin(mouse)
	var direction := _camera.project_ray_normal(mouse)
	var centre := _sim.to_global(_sim.bounds.get_center())
	var plane := Plane(-_camera.global_basis.z, centre)
	var hit: Variant = plane.intersects_ray(origin, direction)
	return hit if hit != null else centre
