extends "res://tests/support/fluid_checks.gd"
## A random sweep of FluidParameters2D (fixed seed): every numeric parameter drawn from
## [min - span, max + span] (span = max - min, the exported range read from ClassDB), now and
## then NaN or +-Inf, gravity from +-100 g or non-finite, adaptive mode on or off, the force
## solver for even sets and the position-based one for odd sets. One simulation node of ~150
## particles is reset for each set and runs 2 frames. In every run: no failure, no step rejected,
## the state finite and inside the bounds, speeds within the (clamped) max_speed; every
## out-of-range or non-finite value warned, naming "FluidParameters2D.<name>", and an in-range
## value did not.

const SETS := 200
const SEED := 12345
const BOUNDS := Rect2(0, 0, 200, 150)
const FRAME_DELTA := 1.0 / 60.0

## Each range: name -> {min, max, int}.
var _ranges := {}
## The fallback of a non-finite value, by solver (0 FORCES, 1 POSITION_BASED): the preset it is
## tuned in.
var _defaults := [FluidParameters2D.preset("water"), FluidParameters2D.preset("realtime")]


func before_all() -> void:
	for prop in ClassDB.class_get_property_list("FluidParameters2D"):
		if prop["hint"] != PROPERTY_HINT_RANGE:
			continue
		var parts: PackedStringArray = prop["hint_string"].split(",")
		_ranges[prop["name"]] = {
			"min": float(parts[0]),
			"max": float(parts[1]),
			"int": prop["type"] == TYPE_INT,
		}


func after_all() -> void:
	_defaults = []


## A value for `name`: uniform in [min - span, max + span], or 1 in 12 NaN / Inf / -Inf for
## floats.
func _draw(rng: RandomNumberGenerator, name: String) -> Variant:
	var r: Dictionary = _ranges[name]
	var span: float = r["max"] - r["min"]
	if r["int"]:
		return rng.randi_range(int(r["min"] - span), int(r["max"] + span))
	var pick := rng.randi_range(0, 35)
	if pick == 0:
		return NAN
	if pick == 1:
		return INF
	if pick == 2:
		return -INF
	return rng.randf_range(r["min"] - span, r["max"] + span)


## What the node must use for `value` under `solver`: its solver's preset's value for NaN/Inf,
## else clamped into the range.
func _effective(name: String, value: Variant, solver: int) -> float:
	var r: Dictionary = _ranges[name]
	if not is_finite(float(value)):
		return float(_defaults[solver].get(name))
	return clampf(float(value), r["min"], r["max"])


func _needs_warning(name: String, value: Variant) -> bool:
	var r: Dictionary = _ranges[name]
	var v := float(value)
	return not is_finite(v) or v < r["min"] or v > r["max"]


## The warning is printed once per distinct message and node: a value warned before on the same
## node (the same NaN, say) is not warned again.
func _value_key(name: String, value: Variant) -> String:
	return "%s=%s" % [name, var_to_str(value)]


func test_random_parameter_sets_stay_finite_and_warn() -> void:
	var rng := RandomNumberGenerator.new()
	rng.seed = SEED
	assert_gt(_ranges.size(), 10, "the exported ranges were read")
	for needed in ["smoothing_radius", "time_step", "substeps", "max_speed", "max_substeps"]:
		assert_true(_ranges.has(needed), "range of " + needed)
	var names: Array = _ranges.keys()
	names.sort()
	print("  swept: %s + gravity, adaptive_substeps" % ", ".join(PackedStringArray(names)))

	var sim := _make_sim(BOUNDS, [Rect2(10, 30, 100, 80)], 0.0)
	sim.spawner.particle_count = 150
	sim.step(0)
	var warned_before := {}
	var stats := {
		"sets": 0,
		"out_of_range": 0,
		"warnings": 0,
		"missing": 0,
		"spurious": 0,
		"bad_state": 0,
		"substeps": 0,
		"rejected": [0, 0],
		"sets_per_solver": [0, 0],
		"adaptive": 0,
	}
	var started := Time.get_ticks_msec()
	var log := WarningLog.new()
	OS.add_logger(log)
	for set_index in SETS:
		var params := FluidParameters2D.new()
		var values := {}
		for name in names:
			values[name] = _draw(rng, name)
			params.set(name, values[name])
		var g := Vector2(rng.randf_range(-98000, 98000), rng.randf_range(-98000, 98000))
		if rng.randi_range(0, 11) == 0:
			g[rng.randi_range(0, 1)] = [NAN, INF, -INF][rng.randi_range(0, 2)]
		params.gravity = g
		params.adaptive_substeps = rng.randi_range(0, 1) == 1
		# 0 FORCES, 1 POSITION_BASED: half the sets each.
		params.solver = set_index % 2
		log.messages = []
		sim.parameters = params
		sim.reset()
		for frame in 2:
			sim.simulate(FRAME_DELTA)
			stats["substeps"] += sim.get_last_substeps()
		var messages := log.messages.duplicate()
		stats["sets"] += 1
		stats["warnings"] += messages.size()
		stats["adaptive"] += 1 if params.adaptive_substeps else 0
		var label := (
			"set %d (%s, gravity %s, adaptive %s, solver %d)"
			% [set_index, values, g, params.adaptive_substeps, params.solver]
		)

		# Warnings: one per out-of-range or non-finite value, naming the parameter; none for an
		# in-range one.
		var expected_names := names.duplicate()
		expected_names.append("gravity")
		for name in expected_names:
			var needs: bool
			var key: String
			if name == "gravity":
				needs = not (is_finite(g.x) and is_finite(g.y))
				key = _value_key(name, g)
			else:
				needs = _needs_warning(name, values[name])
				key = _value_key(name, values[name])
			# Past the explicit term's stability limit at the set's step, radius and spacing, a
			# viscosity is clamped to it, with a warning.
			if name == "viscosity_strength":
				var mu := _effective(name, values[name], params.solver)
				needs = needs or mu > params.get_viscosity_limit()
			var named := 0
			for m in messages:
				if m.contains("FluidParameters2D.%s " % name):
					named += 1
			if needs:
				stats["out_of_range"] += 1
				if named == 0 and not warned_before.has(key):
					stats["missing"] += 1
					fail_test("%s: no warning for %s" % [label, key])
				warned_before[key] = true
			elif named > 0:
				stats["spurious"] += 1
				fail_test("%s: warning for in-range %s: %s" % [label, key, messages])

		# State.
		var positions := sim.get_positions()
		var velocities := sim.get_velocities()
		var max_speed := _effective("max_speed", values["max_speed"], params.solver)
		var top := 0.0
		for v in velocities:
			top = maxf(top, v.length())
		var problems: PackedStringArray = []
		if sim.get_failure() != "":
			problems.append("failure: " + sim.get_failure())
		if positions.size() != 150:
			problems.append("%d particles" % positions.size())
		if _count_non_finite(positions) + _count_non_finite(velocities) > 0:
			problems.append("NaN/Inf")
		if _count_outside(positions, BOUNDS, 1e-3) > 0:
			problems.append("%d outside" % _count_outside(positions, BOUNDS, 1e-3))
		if not top < max_speed * (1.0 + 1e-5):
			problems.append("top speed %s > max_speed %s" % [top, max_speed])
		# Every particle at the speed limit is allowed: then the mean KE is 0.5 max_speed^2
		# (to f32 rounding of the speeds).
		if not _mean_kinetic_energy(velocities) <= 0.5 * max_speed * max_speed * (1.0 + 1e-5):
			problems.append("mean KE %s" % _mean_kinetic_energy(velocities))
		var cap := (
			int(_effective("max_substeps", values["max_substeps"], params.solver))
			if params.adaptive_substeps
			else int(_effective("substeps", values["substeps"], params.solver))
		)
		if sim.get_last_substeps() > cap:
			problems.append("%d substeps > %d" % [sim.get_last_substeps(), cap])
		var rejected := await settled_rejected_count(sim)
		stats["rejected"][params.solver] += rejected
		stats["sets_per_solver"][params.solver] += 1
		if rejected > 0:
			problems.append("%d particle-substeps rejected" % rejected)
		if not problems.is_empty():
			stats["bad_state"] += 1
			fail_test("%s: %s" % [label, ", ".join(problems)])
	OS.remove_logger(log)
	var elapsed_s := (Time.get_ticks_msec() - started) / 1000.0
	assert_eq(stats["sets"], SETS)
	assert_gt(stats["out_of_range"], SETS, "the sweep did go out of range")
	assert_eq(stats["missing"], 0, "every out-of-range or non-finite value warned")
	assert_eq(stats["spurious"], 0, "no in-range value warned")
	assert_eq(stats["bad_state"], 0, "every run finite, inside, under max_speed, nothing rejected")
	assert_eq(stats["sets_per_solver"], [SETS / 2, SETS / 2], "half the sets on each solver")
	assert_eq(stats["rejected"], [0, 0], "no step rejected, [forces, position-based]")
	print(
		(
			(
				"  sweep: %d sets (%d adaptive), %d out-of-range/non-finite values, %d warnings,"
				+ " %d substeps, rejected particle-substeps %s ([forces, position-based]), %.1f s"
			)
			% [
				stats["sets"],
				stats["adaptive"],
				stats["out_of_range"],
				stats["warnings"],
				stats["substeps"],
				str(stats["rejected"]),
				elapsed_s
			]
		)
	)
	sim.free()
