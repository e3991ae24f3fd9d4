# The dam-break demo: a column of water collapses in a tank. Left mouse button pulls the fluid
# towards the cursor, right button pushes it away, R starts again.
# With `-- --still=PATH --still-frame=N` it saves frame N as a PNG (used by tools/demo.sh).
extends Node2D

const PULL := 6000.0  # px/s^2
const RADIUS := 90.0  # px

var _frame := 0
var _still_path := ""
var _still_frame := -1

@onready var _sim: FluidSimulation2D = $Fluid
@onready var _stats: Label = $Hud/Stats


func _ready() -> void:
	for arg in OS.get_cmdline_user_args():
		if arg.begins_with("--still="):
			_still_path = arg.trim_prefix("--still=")
		elif arg.begins_with("--still-frame="):
			_still_frame = int(arg.trim_prefix("--still-frame="))
	_sim.interaction_radius = RADIUS


func _unhandled_input(event: InputEvent) -> void:
	if event is InputEventKey and event.pressed and not event.echo and event.keycode == KEY_R:
		_sim.reset()


func _physics_process(_delta: float) -> void:
	var strength := 0.0
	if Input.is_mouse_button_pressed(MOUSE_BUTTON_LEFT):
		strength = PULL
	elif Input.is_mouse_button_pressed(MOUSE_BUTTON_RIGHT):
		strength = -PULL
	_sim.interaction_strength = strength
	_sim.interaction_point = _sim.get_local_mouse_position()


func _process(_delta: float) -> void:
	var ms := _sim.get_step_ms()
	var ms_text := "%.3f ms" % ms
	if ms < 0.0:
		# The movie writer reads every frame back, which keeps GPU timestamps from arriving.
		ms_text = "n/a while recording" if OS.has_feature("movie") else "measuring..."
	_stats.text = (
		"particles: %d   backend: %s   step: %s   FPS: %d"
		% [_sim.get_particle_count(), _sim.get_backend(), ms_text, Engine.get_frames_per_second()]
	)
	if _sim.get_failure() != "":
		_stats.text += "\nstopped: " + _sim.get_failure()
	_frame += 1
	if _frame == _still_frame and _still_path != "":
		await RenderingServer.frame_post_draw
		var err := get_viewport().get_texture().get_image().save_png(_still_path)
		var where := ProjectSettings.globalize_path(_still_path)
		if err == OK:
			print("still saved: ", where)
		else:
			push_error("could not save the still %s: %s" % [where, error_string(err)])
