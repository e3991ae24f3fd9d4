# Writes the shipped presets from the physics crate's definitions (their one source):
# tools/run_in_env.sh godot --path . -s res://tools/make_presets.gd
extends SceneTree


func _initialize() -> void:
	var status := 0
	for preset_name in ["water", "realtime", "accurate", "seed", "viscous"]:
		var path := "res://addons/sph_fluid/presets/%s.tres" % preset_name
		var err := ResourceSaver.save(FluidParameters2D.preset(preset_name), path)
		print("%s: %s" % [path, error_string(err)])
		if err != OK:
			status = 1
	quit(status)
