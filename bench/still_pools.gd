# Still pools of the 2D presets, by depth: how high each stands and how much it moves from 1 s to
# 3 s, the constraint iterations its steps ran, and the GPU time per step: the realtime preset
# with its two fixed iterations and with a max_density_error (the iterations then stop once the
# mean compression is within it, `iterations` = 100 only a cap), and the force solver's water and
# accurate presets. Written as a markdown table to --out. Run by tools/bench.sh, not by CI (its
# smoke run takes one shallow pool).
#   --out=res://docs/still_pools.md  --depths=32,64,128,256  --cpu (the CPU backend)  --smoke
extends SceneTree

const WIDTH := 400.0
# Label, preset, max_density_error, iterations (the last two for the position-based solver).
const SETTINGS := [
	["realtime (2 iterations)", "realtime", 0.0, 2],
	["realtime, max_density_error 1%", "realtime", 0.01, 100],
	["water (force solver)", "water", 0.0, 2],
	["accurate (force solver)", "accurate", 0.0, 2],
]

var _args := {
	"out": "res://docs/still_pools.md", "depths": "32,64,128,256", "cpu": "false", "smoke": "false"
}


func _initialize() -> void:
	for arg in OS.get_cmdline_user_args():
		var parts: PackedStringArray = arg.trim_prefix("--").split("=", true, 1)
		if _args.has(parts[0]):
			_args[parts[0]] = parts[1] if parts.size() == 2 else "true"
	_run.call_deferred()


func _run() -> void:
	var smoke: bool = _args["smoke"] == "true"
	var depths: PackedStringArray = ["8"] if smoke else _args["depths"].split(",")
	var seconds := 1.5 if smoke else 3.0
	var lines := PackedStringArray()
	lines.append(
		(
			"| depth (particles) | setting | height / spawned | peak to peak"
			+ " | iterations per step (most) | ms per step | rejected |"
		)
	)
	lines.append("|---:|---|---|---:|---|---:|---:|")
	var failed := false
	for depth in depths:
		for setting in SETTINGS:
			var r := await _pool(int(depth), setting[1], setting[2], setting[3], seconds)
			print("still pool %s deep, %s: %s" % [depth, setting[0], r])
			(
				lines
				. append(
					(
						"| %s | %s | %.4f to %.4f | %.4f | %.2f (%d) | %.2f | %d |"
						% [
							depth,
							setting[0],
							r.low,
							r.high,
							r.high - r.low,
							r.iterations,
							r.most,
							r.ms,
							r.rejected,
						]
					)
				)
			)
			failed = failed or r.rejected > 0 or not is_finite(r.low)
	var backend := "CPU" if _args["cpu"] == "true" else RenderingServer.get_video_adapter_name()
	var text := (
		(
			"Still pools of the 2D presets, %s, on %s: %s px wide, spawned at rest on the"
			+ " lattice, measured from 1 s to %.0f s. Height: the mean of the top layer's particles"
			+ " (the highest 1/depth of them) plus half a spacing, over the spawned height (the 2D"
			+ " presets' rest density is 1.2%% above the spawn lattice's, so water at exactly rest"
			+ " density stands at 0.994). Iterations: get_last_iterations() per frame (the most of"
			+ " its two steps), averaged: each costs about two neighbour passes (the force solver"
			+ " runs none). ms per step: get_step_ms(), which on a software device swings with the"
			+ " machine's load; the force solver runs 20 steps a frame, the realtime preset 2.\n\n"
		)
		% [Time.get_date_string_from_system(), backend, WIDTH, seconds]
	)
	text += "\n".join(lines) + "\n"
	print(text)
	var file := FileAccess.open(_args["out"], FileAccess.WRITE)
	file.store_string(text)
	file.close()
	quit(1 if failed else 0)


func _pool(depth: int, preset: String, error: float, cap: int, seconds: float) -> Dictionary:
	var sim := FluidSimulation2D.new()
	sim.paused = true
	sim.force_cpu = _args["cpu"] == "true"
	sim.parameters = FluidParameters2D.preset(preset)
	sim.parameters.max_density_error = error
	sim.parameters.iterations = cap
	var s: float = sim.parameters.particle_spacing
	var height := depth * s
	sim.bounds = Rect2(0, 0, WIDTH, height + 20.0 * s)
	var spawner := ParticleSpawner2D.new()
	var regions: Array[Rect2] = [Rect2(0, sim.bounds.end.y - height, WIDTH, height)]
	spawner.regions = regions
	spawner.spacing = s
	spawner.jitter = 0.0
	sim.spawner = spawner
	root.add_child(sim)
	var frame_s: float = sim.parameters.substeps * sim.parameters.time_step
	var frames := roundi(seconds / frame_s)
	var r := {"low": INF, "high": -INF, "iterations": 0.0, "most": 0, "ms": 0.0, "rejected": 0}
	var counted := 0
	var times: Array[float] = []
	for f in range(1, frames + 1):
		sim.step(1)
		await process_frame
		if f * frame_s < 1.0:
			continue
		var ups: Array[float] = []
		for p in sim.get_positions():
			ups.append(sim.bounds.end.y - p.y)
		ups.sort()
		ups.reverse()
		var top := ups.slice(0, maxi(ups.size() / depth, 1))
		var mean := 0.0
		for u in top:
			mean += u
		var ratio := (mean / top.size() + 0.5 * s) / height
		r.low = minf(r.low, ratio)
		r.high = maxf(r.high, ratio)
		# The GPU's statistics and timestamps arrive a few frames late: the same lag for every row.
		var ran := sim.get_last_iterations()
		r.iterations += ran
		r.most = maxi(r.most, ran)
		counted += 1
		var ms := sim.get_step_ms()
		if ms > 0.0:
			times.append(ms)
	r.iterations /= maxi(counted, 1)
	times.sort()
	r.ms = times[times.size() / 2] if not times.is_empty() else -1.0
	for i in 5:
		await process_frame
	r.rejected = sim.get_rejected_count()
	sim.free()
	return r
