# A long soak: the dam break for many substeps (default 100000 of the water preset), checking
# every few hundred frames that the state stays finite and inside the bounds; then the realtime
# preset (the position-based solver) for the same simulated time, which is far fewer of its
# larger steps. Run by tools/bench.sh, not by CI.
#   --substeps-total=100000  --out=res://docs/soak_2d.md  --cpu (CPU backend instead of the GPU)
extends SceneTree

const CHUNK := 250

var _args := {"substeps-total": "100000", "out": "res://docs/soak_2d.md", "cpu": "false"}


func _initialize() -> void:
	for arg in OS.get_cmdline_user_args():
		var parts: PackedStringArray = arg.trim_prefix("--").split("=", true, 1)
		if _args.has(parts[0]):
			_args[parts[0]] = parts[1] if parts.size() == 2 else "true"
	_run.call_deferred()


func _run() -> void:
	var water := FluidParameters2D.preset("water")
	var seconds := int(_args["substeps-total"]) / water.substeps * _frame_s(water)
	var results := [await _soak("water", seconds), await _soak("realtime", seconds)]
	var text := ""
	var failed := false
	for r in results:
		text += (
			(
				"Soak, %s: the dam break (%d particles, 420 x 320 px, %s preset, %s solver) for %d"
				+ " substeps (%.1f s simulated) on the %s backend, %s, in %.0f s wall time. Checked"
				+ " every %d frames: %d non-finite positions, %d outside the bounds, %d rejected"
				+ " steps, largest speed at a check %.0f px/s.\n\n"
			)
			% [
				Time.get_date_string_from_system(),
				r.particles,
				r.preset,
				r.solver,
				r.substeps,
				r.simulated_s,
				r.backend,
				_device_name(),
				r.wall_s,
				CHUNK,
				r.non_finite,
				r.outside,
				r.rejected,
				r.max_speed,
			]
		)
		failed = failed or r.non_finite > 0 or r.outside > 0
	text += (
		"Rejected steps over the same %.1f s simulated: water %d, realtime %d.\n"
		% [seconds, results[0].rejected, results[1].rejected]
	)
	print(text)
	var file := FileAccess.open(_args["out"], FileAccess.WRITE)
	file.store_string(text)
	file.close()
	quit(1 if failed else 0)


# Simulated seconds one frame (one physics tick) covers.
func _frame_s(params: FluidParameters2D) -> float:
	if params.adaptive_substeps:
		return 1.0 / Engine.physics_ticks_per_second
	return params.substeps * params.time_step


func _soak(preset: String, seconds: float) -> Dictionary:
	var sim := FluidSimulation2D.new()
	sim.paused = true
	sim.force_cpu = _args["cpu"] == "true"
	sim.bounds = Rect2(0, 0, 420, 320)
	var spawner := ParticleSpawner2D.new()
	var regions: Array[Rect2] = [Rect2(2, 12, 224, 307)]
	spawner.regions = regions
	sim.spawner = spawner
	sim.parameters = FluidParameters2D.preset(preset)
	root.add_child(sim)
	var frames := ceili(seconds / _frame_s(sim.parameters) - 1e-6)
	var worst := {"non_finite": 0, "outside": 0, "max_speed": 0.0}
	var substeps := 0
	var started := Time.get_ticks_msec()
	var done := 0
	while done < frames:
		var n := mini(CHUNK, frames - done)
		sim.step(n)
		done += n
		# Exact in fixed mode; in adaptive mode the chunk's last frame stands for all of it.
		substeps += n * sim.get_last_substeps()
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
				"soak %s: %d / %d frames, %d substeps, %.0f s, non-finite %d, outside %d, rejected %d"
				% [
					preset,
					done,
					frames,
					substeps,
					(Time.get_ticks_msec() - started) / 1000.0,
					worst.non_finite,
					worst.outside,
					sim.get_rejected_count(),
				]
			)
		)
	var out := {
		"preset": preset,
		"solver": ["FORCES", "POSITION_BASED"][sim.parameters.solver],
		"particles": sim.get_particle_count(),
		"substeps": substeps,
		"simulated_s": sim.get_simulated_time(),
		"backend": sim.get_backend(),
		"wall_s": (Time.get_ticks_msec() - started) / 1000.0,
		"rejected": sim.get_rejected_count(),
	}
	out.merge(worst)
	sim.free()
	await process_frame
	return out


func _device_name() -> String:
	if _args["cpu"] == "true":
		return "%s, %d threads" % [OS.get_processor_name(), OS.get_processor_count()]
	var rd := RenderingServer.get_rendering_device()
	return rd.get_device_name() if rd else "no device"
