extends "res://tests/framework/test_case.gd"
## The shipped presets: FluidParameters2D.preset(name) and the .tres files of
## addons/sph_fluid/presets/ hold the same values, each carries the particle spacing its rest
## density assumes, and the seed preset has the seed paper's constants exactly.

const PRESET_DIR := "res://addons/sph_fluid/presets/"
const PRESETS: PackedStringArray = ["water", "realtime", "accurate", "seed", "viscous"]
# The spiky^2 density sum of a square lattice of spacing s, times s^2 (params.rs, water()).
const LATTICE_DENSITY := 1.052


## Names of the stored physical properties of `type_name` (not Resource's own, nor preset_name,
## which names the preset a resource was made from, not a physical value).
func _parameter_names(type_name := "FluidParameters2D") -> PackedStringArray:
	var names: PackedStringArray = []
	for property in ClassDB.class_get_property_list(type_name, true):
		if property["usage"] & PROPERTY_USAGE_STORAGE and property["name"] != "preset_name":
			names.append(property["name"])
	return names


## "name: a != b" for every property that differs. Floats compare to 1e-12 relative: Godot's
## .tres parser may read a decimal one ulp away from the nearest double (1/120 s does).
func _differences(a: Resource, b: Resource) -> PackedStringArray:
	var out: PackedStringArray = []
	for property in _parameter_names(a.get_class()):
		var x: Variant = a.get(property)
		var y: Variant = b.get(property)
		var same: bool = x == y
		if x is float and y is float:
			same = absf(x - y) <= 1e-12 * maxf(absf(x), absf(y))
		if not same:
			out.append("%s: %s != %s" % [property, x, y])
	return out


func test_parameter_list_is_complete() -> void:
	var names := _parameter_names()
	for expected in [
		"smoothing_radius",
		"target_density",
		"particle_spacing",
		"particle_mass",
		"gravity",
		"acceleration_scale",
		"pressure_multiplier",
		"near_pressure_multiplier",
		"viscosity_strength",
		"collision_damping",
		"time_step",
		"substeps",
		"solver",
		"iterations",
		"relaxation",
		"wall_fill",
	]:
		assert_has(names, expected, "a stored property the comparisons below cover")


func test_seed_preset_has_the_papers_constants_exactly() -> void:
	var from_code := FluidParameters2D.preset("seed")
	var from_file := load(PRESET_DIR + "seed.tres") as FluidParameters2D
	assert_not_null(from_code)
	assert_not_null(from_file)
	if from_code == null or from_file == null:
		return
	for params: FluidParameters2D in [from_code, from_file]:
		assert_eq(params.acceleration_scale, 0.0005, "seed eq. 8's acceleration scale, exactly")
		assert_eq(params.viscosity_strength, 0.06, "seed eq. 8's viscosity constant, exactly")
	# Everything else is the water preset's.
	var water := FluidParameters2D.preset("water")
	var others := _differences(from_code, water)
	assert_eq(others.size(), 2, "seed differs from water in exactly two values: %s" % [others])


func test_every_tres_equals_its_preset() -> void:
	for preset_name in PRESETS:
		var path := PRESET_DIR + preset_name + ".tres"
		assert_true(ResourceLoader.exists(path), path + " ships")
		var from_file := load(path) as FluidParameters2D
		var from_code := FluidParameters2D.preset(preset_name)
		assert_not_null(from_file, path + " is a FluidParameters2D")
		assert_not_null(from_code)
		if from_file == null or from_code == null:
			continue
		var differences := _differences(from_file, from_code)
		assert_eq(differences.size(), 0, "%s.tres vs preset: %s" % [preset_name, differences])
		# What a NaN in it falls back to.
		assert_eq(from_file.preset_name, preset_name, path + " names its preset")
		assert_eq(from_code.preset_name, preset_name)


## A new resource holds the realtime preset, in both dimensions: what a new node gets.
func test_realtime_is_the_default_and_presets_are_distinct() -> void:
	var pairs := [
		[FluidParameters2D.new(), FluidParameters2D.preset("realtime")],
		[FluidParameters3D.new(), FluidParameters3D.preset("realtime")],
	]
	for pair: Array in pairs:
		var others := _differences(pair[0], pair[1])
		assert_eq(others.size(), 0, "a new %s holds realtime: %s" % [pair[0].get_class(), others])
	var water := FluidParameters2D.preset("water")
	assert_eq(water.smoothing_radius, 16.0)
	assert_eq(water.target_density, 0.026)
	assert_eq(water.time_step, 1.0 / 1200.0)
	assert_eq(water.substeps, 20)
	assert_eq(water.gravity, Vector2(0, 980))
	var viscous := FluidParameters2D.preset("viscous")
	assert_gt(viscous.viscosity_strength, water.viscosity_strength, "viscous is more viscous")
	# Each call makes a new resource: editing one leaves the next preset untouched.
	water.gravity = Vector2.ZERO
	assert_eq(FluidParameters2D.preset("water").gravity, Vector2(0, 980))


## Every preset's rest density is that of a lattice at its particle_spacing, within the 2% that
## the near pressure's background settles the force solver's fluid below rest (water assumes
## 6.4 px): a spawn at that spacing starts near rest instead of collapsing or exploding.
func test_every_preset_carries_the_spacing_its_rest_density_assumes() -> void:
	assert_eq(FluidParameters2D.preset("water").particle_spacing, 6.4)
	for preset_name in PRESETS:
		var p := FluidParameters2D.preset(preset_name)
		var s: float = p.particle_spacing
		assert_gt(s, 0.0, preset_name + " has a particle spacing")
		var lattice := LATTICE_DENSITY * p.particle_mass / (s * s)
		assert_almost_eq(
			p.target_density / lattice, 1.0, 0.02, preset_name + ": rest density / lattice density"
		)


## The realtime preset is water advanced by the position-based solver in two steps of 1/120 s
## per 60 Hz frame: it differs from water in exactly those three values.
func test_realtime_is_water_with_large_position_based_steps() -> void:
	var realtime := FluidParameters2D.preset("realtime")
	assert_eq(realtime.solver, 1, "POSITION_BASED")
	assert_eq(realtime.substeps, 2)
	assert_almost_eq(realtime.time_step * realtime.substeps, 1.0 / 60.0, 1e-15, "one 60 Hz frame")
	var others := _differences(realtime, FluidParameters2D.preset("water"))
	assert_eq(others.size(), 3, "realtime differs from water in three values: %s" % [others])


## The accurate preset is water with half its near pressure (3e6, the dam break's closest front
## in make bench's convergence table), and it ships as accurate.tres.
func test_accurate_is_water_with_half_the_near_pressure() -> void:
	var accurate := FluidParameters2D.preset("accurate")
	var water := FluidParameters2D.preset("water")
	assert_true(ResourceLoader.exists(PRESET_DIR + "accurate.tres"), "accurate.tres ships")
	assert_eq(accurate.solver, 0, "FORCES")
	assert_almost_eq(accurate.near_pressure_multiplier, 3e6, 1e-6, "kn")
	assert_almost_eq(
		accurate.near_pressure_multiplier, water.near_pressure_multiplier / 2.0, 1e-6, "kn / 2"
	)
	var others := _differences(accurate, water)
	assert_eq(others.size(), 1, "accurate differs from water in one value: %s" % [others])


func test_a_new_node_gets_the_realtime_preset() -> void:
	var sim := FluidSimulation2D.new()
	add_child(sim)
	assert_not_null(sim.parameters)
	if sim.parameters != null:
		var others := _differences(sim.parameters, FluidParameters2D.preset("realtime"))
		assert_eq(
			others.size(), 0, "a new node's parameters are the realtime preset: %s" % [others]
		)
	sim.free()


## A node whose parameters are emptied runs the realtime preset (two substeps a frame) in both
## dimensions, not the force-based water preset (twenty or fifty).
func test_a_node_without_parameters_runs_realtime() -> void:
	for sim: Node in [FluidSimulation2D.new(), FluidSimulation3D.new()]:
		sim.paused = true
		add_child(sim)
		sim.parameters = null
		sim.spawner.spacing = 0.0
		sim.spawner.particle_count = 200
		sim.step(1)
		assert_eq(sim.get_failure(), "", sim.get_class() + " runs")
		assert_eq(
			sim.get_last_substeps(), 2, sim.get_class() + " without parameters: realtime's substeps"
		)
		sim.free()


func test_unknown_preset_is_null() -> void:
	# Also push_errors "unknown preset" (an engine ERROR line in the log, expected).
	assert_null(FluidParameters2D.preset("lava"))
