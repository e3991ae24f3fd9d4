# What both demo scenes share: the stats line (FPS, fluid time against real time, solver), the
# real-time clock (the wall clock, or under the movie writer the movie's own time) and the
# `-- --still=PATH --still-frame=N` option that saves frame N as a PNG (used by tools/demo.sh).
extends RefCounted

const SOLVERS := ["FORCES", "POSITION_BASED"]

var still_path := ""
var still_frame := -1
var _frame := 0
var _real_s := 0.0
var _wall0 := 0


func _init() -> void:
	for arg in OS.get_cmdline_user_args():
		if arg.begins_with("--still="):
			still_path = arg.trim_prefix("--still=")
		elif arg.begins_with("--still-frame="):
			still_frame = int(arg.trim_prefix("--still-frame="))
	restart_clock()


## Lets `sim` run every physics tick of the movie's time under the movie writer (its frames are
## evenly spaced in its own time, however long each takes to render), whatever the frame budget.
func follow_movie_time(sim: Node) -> void:
	if OS.has_feature("movie"):
		sim.max_ticks_per_frame = Engine.max_physics_steps_per_frame
		sim.frame_budget_ms = 1000.0


## The interaction strength the mouse asks for: `pull` with the left button held, -`pull` (a
## push) with the right one, else 0.
static func pointer_strength(pull: float) -> float:
	if Input.is_mouse_button_pressed(MOUSE_BUTTON_LEFT):
		return pull
	if Input.is_mouse_button_pressed(MOUSE_BUTTON_RIGHT):
		return -pull
	return 0.0


## Real time starts again (after a reset).
func restart_clock() -> void:
	_real_s = 0.0
	_wall0 = Time.get_ticks_usec()


## The stats line of `sim` after a frame of `delta` seconds.
func stats_text(sim: Node, delta: float) -> String:
	_real_s += delta
	var real_s := _real_s
	if not OS.has_feature("movie"):
		real_s = (Time.get_ticks_usec() - _wall0) / 1e6
	var ms: float = sim.get_step_ms()
	var ms_text := "%.3f ms" % ms
	if ms < 0.0:
		# The movie writer reads every frame back, which keeps GPU timestamps from arriving.
		ms_text = "n/a while recording" if OS.has_feature("movie") else "measuring..."
	var solver: int = sim.parameters.solver
	var text := (
		"FPS: %d   fluid %.2fx real time   solver: %s   particles: %d   backend: %s   step: %s"
		% [
			Engine.get_frames_per_second(),
			sim.get_simulated_time() / maxf(real_s, 1e-3),
			SOLVERS[solver] if solver < SOLVERS.size() else str(solver),
			sim.get_particle_count(),
			sim.get_backend(),
			ms_text,
		]
	)
	if sim.get_failure() != "":
		text += "\nstopped: " + sim.get_failure()
	return text


## Saves the viewport as the still when this is the still's frame (call once per frame).
func save_still_if_due(viewport: Viewport) -> void:
	_frame += 1
	if _frame != still_frame or still_path == "":
		return
	await RenderingServer.frame_post_draw
	var err := viewport.get_texture().get_image().save_png(still_path)
	var where := ProjectSettings.globalize_path(still_path)
	if err == OK:
		print("still saved: ", where)
	else:
		push_error("could not save the still %s: %s" % [where, error_string(err)])
