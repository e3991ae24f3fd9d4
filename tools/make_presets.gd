# Writes the shipped presets (2D, and 3D under presets/3d/) from the physics crate's definitions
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
	DirAccess.make_dir_recursive_absolute("res://addons/sph_fluid/presets/3d")
	for preset_name in ["water", "realtime", "seed", "viscous"]:
		var path := "res://addons/sph_fluid/presets/3d/%s.tres" % preset_name
		var err := ResourceSaver.save(FluidParameters3D.preset(preset_name), path)
		print("%s: %s" % [path, error_string(err)])
		if err != OK:
			status = 1
	quit(status)
