# A long soak: the dam break for many substeps (default 100000), checking every few hundred
# frames that the state stays finite and inside the bounds. Run by tools/bench.sh, not by CI.
#   --substeps-total=100000  --out=res://docs/soak_2d.md  --cpu (CPU backend instead of the GPU)
extends SceneTree

var _args := {"substeps-total": "100000", "out": "res://docs/soak_2d.md", "cpu": "false"}


func _initialize() -> void:
	for arg in OS.get_cmdline_user_args():
		var parts: PackedStringArray = arg.trim_prefix("--").split("=", true, 1)
		if _args.has(parts[0]):
			_args[parts[0]] = parts[1] if parts.size() == 2 else "true"
	_run.call_deferred()


func _run() -> void:
	var sim := FluidSimulation2D.new()
	sim.paused = true
	sim.force_cpu = _args["cpu"] == "true"
	sim.bounds = Rect2(0, 0, 420, 320)
	var spawner := ParticleSpawner2D.new()
	var regions: Array[Rect2] = [Rect2(2, 12, 224, 307)]
	spawner.regions = regions
	root.add_child(sim)
	var per_frame: int = sim.parameters.substeps
	var frames := int(_args["substeps-total"]) / per_frame
	var worst := {"non_finite": 0, "outside": 0, "max_speed": 0.0}
	var started := Time.get_ticks_msec()
	var chunk := 250
	var done := 0
	while done < frames:
		var n := mini(chunk, frames - done)
		sim.step(n)
		done += n
		await process_frame
		var positions := sim.get_positions()
		var bounds := sim.bounds.grow(1e-3)
		for p in positions:
			if not (is_finite(p.x) and is_finite(p.y)):
				worst.non_finite += 1
			elif (
				not bounds.has_point(p)
				and not p.is_equal_approx(p.clamp(bounds.position, bounds.end))
			):
				worst.outside += 1
		for v in sim.get_velocities():
			worst.max_speed = maxf(worst.max_speed, v.length())
		print(
			(
				"soak: %d / %d substeps, %.0f s, non-finite %d, outside %d, rejected %d"
				% [
					done * per_frame,
					frames * per_frame,
					(Time.get_ticks_msec() - started) / 1000.0,
					worst.non_finite,
					worst.outside,
					sim.get_rejected_count(),
				]
			)
		)
	var text := (
		(
			"Soak, %s: the dam break (%d particles, 420 x 320 px, water preset) for %d substeps"
			+ " (%.0f s simulated) on the %s backend, %s, in %.0f s wall time. Checked every %d"
			+ " frames: %d non-finite positions, %d outside the bounds, %d rejected steps, largest"
			+ " speed at a check %.0f px/s.\n"
		)
		% [
			Time.get_date_string_from_system(),
			sim.get_particle_count(),
			frames * per_frame,
			frames * per_frame * sim.parameters.time_step,
			sim.get_backend(),
			_device_name(),
			(Time.get_ticks_msec() - started) / 1000.0,
			chunk,
			worst.non_finite,
			worst.outside,
			sim.get_rejected_count(),
			worst.max_speed,
		]
	)
	print(text)
	var file := FileAccess.open(_args["out"], FileAccess.WRITE)
	file.store_string(text)
	file.close()
	sim.free()
	await process_frame
	quit(0 if worst.non_finite == 0 and worst.outside == 0 else 1)


func _device_name() -> String:
	if _args["cpu"] == "true":
		return "%s, %d threads" % [OS.get_processor_name(), OS.get_processor_count()]
	var rd := RenderingServer.get_rendering_device()
	return rd.get_device_name() if rd else "no device"
