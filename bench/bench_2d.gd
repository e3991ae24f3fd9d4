# Speed of one 2D substep: hash vs brute force, GPU vs CPU, for several particle counts, all
# measured in one run so the ratios mean something on a noisy machine. GPU times come from the
# device's timestamps, CPU times from the wall clock (the CPU solver uses every core).
# tools/bench.sh runs it; arguments after `--`:
#   --sizes=4096,16384,65536  --frames=4  --substeps=2  --out=res://docs/benchmarks_2d.md
extends SceneTree

const SPACING := 6.4

var _args := {
	"sizes": "4096,16384,65536",
	"frames": "4",
	"substeps": "2",
	"out": "res://docs/benchmarks_2d.md",
}


func _initialize() -> void:
	for arg in OS.get_cmdline_user_args():
		var parts: PackedStringArray = arg.trim_prefix("--").split("=", true, 1)
		if parts.size() == 2 and _args.has(parts[0]):
			_args[parts[0]] = parts[1]
	_run.call_deferred()


func _run() -> void:
	var rows: Array[Dictionary] = []
	for size_text in _args["sizes"].split(","):
		var n := int(size_text)
		for backend in ["gpu", "cpu"]:
			for mode in ["hash", "brute"]:
				var row := await _measure(n, backend == "cpu", mode == "brute")
				rows.append(row)
				print(
					(
						"N=%d %s %s: %.3f ms/step (%s)"
						% [row.requested, backend, mode, row.ms_per_step, row.note]
					)
				)
	_write(rows)
	quit(0)


func _measure(n: int, cpu: bool, brute: bool) -> Dictionary:
	var side := sqrt(float(n)) * SPACING
	var sim := FluidSimulation2D.new()
	sim.force_cpu = cpu
	sim.neighbour_search = 1 if brute else 0
	sim.bounds = Rect2(0, 0, side * 1.6, side * 1.2)
	sim.show_bounds = false
	var spawner := ParticleSpawner2D.new()
	var regions: Array[Rect2] = [Rect2(SPACING * 0.5, side * 0.2 - SPACING * 0.5, side, side)]
	spawner.regions = regions
	spawner.spacing = 0.0
	spawner.particle_count = n
	sim.spawner = spawner
	sim.parameters = FluidParameters2D.preset("water")
	sim.parameters.substeps = int(_args["substeps"])
	sim.paused = true
	root.add_child(sim)
	var samples: Array[float] = []
	# GPU timestamps arrive a few frames after the work: step once per frame and keep the
	# readings once they appear.
	var frames := int(_args["frames"])
	for frame in frames + 6:
		sim.step(1)
		await process_frame
		var ms: float = sim.get_step_ms()
		if frame >= 2 and ms > 0.0 and samples.size() < frames:
			samples.append(ms)
	var row := {
		"requested": n,
		"particles": sim.get_particle_count(),
		"backend": sim.get_backend(),
		"search": "brute force" if brute else "hash",
		"ms_per_step": _median(samples),
		"samples": samples.size(),
		"note": "median of %d" % samples.size(),
	}
	sim.free()
	await process_frame
	return row


func _median(values: Array[float]) -> float:
	if values.is_empty():
		return -1.0
	var sorted := values.duplicate()
	sorted.sort()
	return sorted[sorted.size() / 2]


func _write(rows: Array[Dictionary]) -> void:
	var rd := RenderingServer.get_rendering_device()
	var gpu_name: String = rd.get_device_name() if rd else "none"
	var lines: PackedStringArray = [
		"| N | GPU hash | GPU brute force | CPU hash | CPU brute force |",
		"|---:|---:|---:|---:|---:|",
	]
	var by_size := {}
	for row in rows:
		by_size.get_or_add(row.requested, {})["%s %s" % [row.backend, row.search]] = row.ms_per_step
	for n in by_size:
		var r: Dictionary = by_size[n]
		lines.append(
			(
				"| %d | %.2f | %.2f | %.2f | %.2f |"
				% [n, r["gpu hash"], r["gpu brute force"], r["cpu hash"], r["cpu brute force"]]
			)
		)
	var header := (
		"ms per substep, %s, measured %s. GPU: %s (timestamps). CPU: %s, %d threads (wall clock)."
		% [
			"water preset, a square block of particles",
			Time.get_date_string_from_system(),
			gpu_name,
			OS.get_processor_name(),
			OS.get_processor_count(),
		]
	)
	var text := header + "\n\n" + "\n".join(lines) + "\n"
	print(text)
	var path: String = _args["out"]
	DirAccess.make_dir_recursive_absolute(path.get_base_dir())
	var file := FileAccess.open(path, FileAccess.WRITE)
	file.store_string(text)
	file.close()
	print("wrote ", ProjectSettings.globalize_path(path))
