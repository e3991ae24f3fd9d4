# The autoload of the install-test project that tools/install_test.sh generates (and of the game
# exported from it): once the scene's FluidSimulation2D, a node with its defaults and nothing
# else, has run FRAMES frames, prints one "install_probe:" line of what it did and quits.
extends Node

const FRAMES := 90

var _frames := 0
var _start := PackedVector2Array()


func _process(_delta: float) -> void:
	_frames += 1
	var sim := get_tree().current_scene as FluidSimulation2D
	if sim == null:
		print("install_probe: no FluidSimulation2D at the root of the main scene")
		get_tree().quit(1)
		return
	if _frames == 2:
		_start = sim.get_positions()
	if _frames < FRAMES:
		return
	var end := sim.get_positions()
	var moved := 0.0
	for i in mini(_start.size(), end.size()):
		moved += _start[i].distance_to(end[i])
	moved /= maxi(end.size(), 1)
	var line := "install_probe: version=%s backend=%s particles=%d simulated=%.3f moved=%.2f"
	line += " failure='%s'"
	print(
		(
			line
			% [
				FluidDeviceCheck.get_version(),
				sim.get_backend(),
				sim.get_particle_count(),
				sim.get_simulated_time(),
				moved,
				sim.get_failure(),
			]
		)
	)
	get_tree().quit(0)
