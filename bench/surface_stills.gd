# Stills of the 3D demo scene (res://demo/dam_break_3d.tscn, 16368 particles, 1280 x 720) in each
# render_mode, for docs/: the collapse at 1 s, and the pool once it has settled; and the collapse
# in SURFACE with spray (still_3d_surface_spray.png). Not a test.
#   tools/run_in_env.sh godot --path . -s res://bench/surface_stills.gd -- --out=res://build/stills
#   --modes=0,1  --settle=360 (ticks before the still pool)  --splash=60 (ticks before the splash)
#   --width=640 (the saved width, px: the frame is scaled down for the docs)
#   --spray=0.6 (the spray still's surface_spray_density; 0: no spray still)
extends SceneTree


func _initialize() -> void:
	var args := {"out": "res://build/stills", "modes": "0,1", "settle": "360", "splash": "60"}
	args["width"] = "640"
	args["spray"] = "0.6"
	for arg in OS.get_cmdline_user_args():
		var kv := arg.trim_prefix("--").split("=", true, 1)
		if kv.size() == 2:
			args[kv[0]] = kv[1]
	DirAccess.make_dir_recursive_absolute(ProjectSettings.globalize_path(args["out"]))
	_run.call_deferred(args)


func _run(args: Dictionary) -> void:
	var scene: Node = load("res://demo/dam_break_3d.tscn").instantiate()
	root.add_child(scene)
	var sim: FluidSimulation3D = scene.get_node("Fluid")
	sim.paused = true
	var spray := float(args["spray"])
	for n in [int(args["splash"]), int(args["settle"])]:
		sim.reset()
		sim.step(n)
		var moment := "splash" if n == int(args["splash"]) else "pool"
		for mode: String in args["modes"].split(","):
			var mode_name := "surface" if int(mode) == 1 else "particles"
			sim.render_mode = int(mode)
			await _save(args, "%s_%s" % [mode_name, moment])
		if moment == "splash" and spray > 0.0:
			sim.render_mode = FluidSimulation3D.SURFACE
			sim.surface_spray_density = spray
			await _save(args, "surface_spray")
			sim.surface_spray_density = 0.0
	quit()


## The window's frame, once the node has drawn it, as res://<out>/still_3d_<what>.png, scaled
## to the width asked for.
func _save(args: Dictionary, what: String) -> void:
	for i in 3:
		await process_frame
	await RenderingServer.frame_post_draw
	var name := "%s/still_3d_%s.png" % [args["out"], what]
	var image := root.get_texture().get_image()
	var width := int(args["width"])
	image.resize(width, image.get_height() * width / image.get_width(), Image.INTERPOLATE_LANCZOS)
	image.save_png(name)
	print("still saved: ", ProjectSettings.globalize_path(name))
