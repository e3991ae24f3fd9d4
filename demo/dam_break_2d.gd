# The dam-break demo: a column of water collapses in a tank. Left mouse button pulls the fluid
# towards the cursor, right button pushes it away, R starts again.
# With `-- --still=PATH --still-frame=N` it saves frame N as a PNG (used by tools/demo.sh).
extends Node2D

const PULL := 6000.0  # px/s^2
const RADIUS := 90.0  # px
const SOLVERS := ["FORCES", "POSITION_BASED"]

var _frame := 0
var _still_path := ""
var _still_frame := -1
# Real time since the start or the last reset (s): the wall clock, or under the movie writer,
# which runs slower than real time, the movie's own time.
var _real_s := 0.0
var _wall0 := 0

@onready var _sim: FluidSimulation2D = $Fluid
@onready var _stats: Label = $Hud/Stats


func _ready() -> void:
	for arg in OS.get_cmdline_user_args():
		if arg.begins_with("--still="):
			_still_path = arg.trim_prefix("--still=")
		elif arg.begins_with("--still-frame="):
			_still_frame = int(arg.trim_prefix("--still-frame="))
	_sim.interaction_radius = RADIUS
	if OS.has_feature("movie"):
		# The movie's frames are evenly spaced in its own time, however long each takes to
		# render: simulate every physics tick of that time, whatever the frame budget.
		_sim.max_ticks_per_frame = Engine.max_physics_steps_per_frame
		_sim.frame_budget_ms = 1000.0
	_wall0 = Time.get_ticks_usec()


func _unhandled_input(event: InputEvent) -> void:
	if event is InputEventKey and event.pressed and not event.echo and event.keycode == KEY_R:
		_sim.reset()
		_real_s = 0.0
		_wall0 = Time.get_ticks_usec()


func _physics_process(_delta: float) -> void:
	var strength := 0.0
	if Input.is_mouse_button_pressed(MOUSE_BUTTON_LEFT):
		strength = PULL
	elif Input.is_mouse_button_pressed(MOUSE_BUTTON_RIGHT):
		strength = -PULL
	_sim.interaction_strength = strength
	_sim.interaction_point = _sim.get_local_mouse_position()


func _process(delta: float) -> void:
	_real_s += delta
	var real_s := _real_s
	if not OS.has_feature("movie"):
		real_s = (Time.get_ticks_usec() - _wall0) / 1e6
	var ms := _sim.get_step_ms()
	var ms_text := "%.3f ms" % ms
	if ms < 0.0:
		# The movie writer reads every frame back, which keeps GPU timestamps from arriving.
		ms_text = "n/a while recording" if OS.has_feature("movie") else "measuring..."
	var solver: int = _sim.parameters.solver
	_stats.text = (
		"FPS: %d   fluid %.2fx real time   solver: %s   particles: %d   backend: %s   step: %s"
		% [
			Engine.get_frames_per_second(),
			_sim.get_simulated_time() / maxf(real_s, 1e-3),
			SOLVERS[solver] if solver < SOLVERS.size() else str(solver),
			_sim.get_particle_count(),
			_sim.get_backend(),
			ms_text,
		]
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
