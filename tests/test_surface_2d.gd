extends "res://tests/support/fluid_checks.gd"
## FluidSimulation2D.render_mode = SURFACE, judged on rendered frames read back from the window:
## a settled dam break must be a body of water (its interior fluid-coloured, no gaps between
## particles) and leave the background alone away from the particles, wherever the node and the
## camera put it; the mode switches live, and its GPU textures go when it does.

## Cells of the interior test (px): a cell whose 3 x 3 neighbourhood all holds particles is
## interior, so an interior pixel has particles on every side within two cells.
const CELL := 2.0 * WATER_SPACING
## A pixel with no particle within this distance (px) is far: the blobs reach two spacings.
const FAR := 3.0 * WATER_SPACING
## A fluid-coloured pixel is within this (per channel) of a colour of the gradient (the mean of
## neighbouring speed colours is off the gradient a little, and the display is 8 bits).
const FLUID_TOLERANCE := 0.06
const BACKGROUND_TOLERANCE := 2.5 / 255.0

const BOUNDS := Rect2(0, 0, 420, 320)
const DAM := Rect2(2, 12, 224, 307)

var _sim: FluidSimulation2D
var _fluid_colours := {}


## One settled dam break for the whole file (the settling is the slow part): the realtime
## preset, 300 frames (5 s of fluid time) from a column of 1700 particles.
func before_all() -> void:
	_sim = _make_sim(BOUNDS, [DAM])
	_sim.parameters = FluidParameters2D.preset("realtime")
	_sim.particle_size = 2.0
	# The tank's outline is drawn in the far pixels.
	_sim.show_bounds = false
	_sim.step(300)
	assert_eq(_sim.get_failure(), "")


func after_all() -> void:
	_sim.free()


func after_each() -> void:
	_sim.position = Vector2(40, 60)
	_sim.rotation = 0.0
	_sim.render_mode = FluidSimulation2D.PARTICLES
	_sim.surface_resolution_scale = 0.5


func before_each() -> void:
	after_each()


## The window's frame after the node's next process() and draw.
func _frame() -> Image:
	await wait_frames(2)
	await RenderingServer.frame_post_draw
	return get_viewport().get_texture().get_image()


func _background() -> Color:
	return ProjectSettings.get_setting("rendering/environment/defaults/default_clear_color")


## Whether `a` and `b` differ by at most `tolerance` in each of r, g and b.
func _near(a: Color, b: Color, tolerance: float) -> bool:
	return (
		absf(a.r - b.r) <= tolerance
		and absf(a.g - b.g) <= tolerance
		and absf(a.b - b.b) <= tolerance
	)


## The frame's pixels over the tank sorted into the interior and the far, through the node's
## canvas transform (so the node's transform and the camera are accounted for): the share of
## interior pixels that are fluid-coloured and of far pixels that are the background.
func _measure(image: Image, sim := _sim) -> Dictionary:
	var positions := sim.get_positions()
	var area := BOUNDS.grow(FAR + CELL)
	var cells := Vector2i((area.size / CELL).ceil())
	var occupied := PackedByteArray()
	occupied.resize(cells.x * cells.y)
	var near := PackedByteArray()
	near.resize(cells.x * cells.y)
	var reach := int(ceil(FAR / CELL))
	for p in positions:
		var c := Vector2i(((p - area.position) / CELL).floor())
		occupied[c.y * cells.x + c.x] = 1
		# A square of cells around the particle: a superset of its FAR disc, so a pixel left
		# out of every square is far for certain.
		for dy in range(-reach - 1, reach + 2):
			for dx in range(-reach - 1, reach + 2):
				var q := c + Vector2i(dx, dy)
				if q.x >= 0 and q.y >= 0 and q.x < cells.x and q.y < cells.y:
					near[q.y * cells.x + q.x] = 1
	var to_screen := sim.get_global_transform_with_canvas()
	var to_local := to_screen.affine_inverse()
	var box := Rect2(to_screen * area.position, Vector2.ZERO)
	for corner in [
		Vector2(area.end.x, area.position.y), area.end, Vector2(area.position.x, area.end.y)
	]:
		box = box.expand(to_screen * corner)
	box = box.intersection(Rect2(Vector2.ZERO, image.get_size()))
	# At most about 150k pixels in GDScript: every stride-th on each axis.
	var stride := maxi(1, ceili(sqrt(box.get_area() / 150000.0)))
	var background := _background()
	var counts := {"interior": 0, "fluid": 0, "far": 0, "kept": 0}
	for y in range(int(box.position.y), int(box.end.y), stride):
		for x in range(int(box.position.x), int(box.end.x), stride):
			var local := to_local * Vector2(x + 0.5, y + 0.5)
			var c := Vector2i(((local - area.position) / CELL).floor())
			if c.x < 1 or c.y < 1 or c.x >= cells.x - 1 or c.y >= cells.y - 1:
				continue
			var colour := image.get_pixel(x, y)
			if near[c.y * cells.x + c.x] == 0:
				counts.far += 1
				counts.kept += int(_near(colour, background, BACKGROUND_TOLERANCE))
			elif _interior(occupied, cells, c):
				counts.interior += 1
				counts.fluid += int(_fluid_coloured(colour))
	assert_gt(counts.interior, 1000, "the frame shows the water's interior (pixels)")
	assert_gt(counts.far, 1000, "the frame shows the empty part of the tank (pixels)")
	return {
		"fluid": counts.fluid / maxf(counts.interior, 1.0),
		"background": counts.kept / maxf(counts.far, 1.0),
	}


## Whether `colour` is one of the (default) gradient's, sampled at 64 speeds, remembered by
## colour: the frame holds few distinct ones.
func _fluid_coloured(colour: Color) -> bool:
	var key := colour.to_rgba32()
	if not _fluid_colours.has(key):
		var found := false
		for i in 64:
			found = found or _near(colour, _sim.gradient.sample(i / 63.0), FLUID_TOLERANCE)
		_fluid_colours[key] = found
	return _fluid_colours[key]


func _interior(occupied: PackedByteArray, cells: Vector2i, c: Vector2i) -> bool:
	for dy in range(-1, 2):
		for dx in range(-1, 2):
			if occupied[(c.y + dy) * cells.x + c.x + dx] == 0:
				return false
	return true


func _assert_surface(shares: Dictionary, label: String) -> void:
	print(
		(
			"  %s: %.1f%% of the interior fluid-coloured, %.1f%% of the far pixels background"
			% [label, 100.0 * shares.fluid, 100.0 * shares.background]
		)
	)
	assert_gt(shares.fluid, 0.95, label + ": the interior is fluid-coloured")
	assert_gt(shares.background, 0.97, label + ": far from the particles the background stays")


## The same frame drawn as particles has gaps (2 px discs 6.4 px apart cover a third of it): the
## measure tells the two modes apart. Then SURFACE: a continuous body of water, the background
## kept away from the particles, at full and at a tenth of the resolution.
func test_surface_fills_the_interior_and_keeps_the_background() -> void:
	var particles := _measure(await _frame())
	print("  PARTICLES: %.1f%% of the interior fluid-coloured" % (100.0 * particles.fluid))
	assert_lt(particles.fluid, 0.6, "PARTICLES leaves gaps between the discs")
	assert_gt(particles.background, 0.97, "PARTICLES keeps the background too")
	_sim.render_mode = FluidSimulation2D.SURFACE
	for scale in [1.0, 0.1]:
		_sim.surface_resolution_scale = scale
		_assert_surface(_measure(await _frame()), "SURFACE at scale %.1f" % scale)


## The surface is drawn in the node's coordinates: moved and turned node, panned and zoomed
## camera, and it is still where the particles are.
func test_surface_follows_the_node_and_a_moved_zoomed_camera() -> void:
	_sim.render_mode = FluidSimulation2D.SURFACE
	var camera := Camera2D.new()
	add_child(camera)
	camera.make_current()
	camera.position = Vector2(150, 250)
	camera.zoom = Vector2(1.8, 1.8)
	_sim.position = Vector2(-60, 90)
	_sim.rotation = 0.2
	_assert_surface(_measure(await _frame()), "moved, turned, zoomed in")
	camera.position = Vector2(500, 300)
	camera.zoom = Vector2(0.6, 0.6)
	_assert_surface(_measure(await _frame()), "panned, zoomed out")
	camera.free()
	# A freed camera leaves its transform on the viewport.
	get_viewport().canvas_transform = Transform2D.IDENTITY


## Hidden, the surface is gone; modulate tints it (a CanvasItem's rules, through the parent).
func test_surface_obeys_visibility_and_modulate() -> void:
	_sim.render_mode = FluidSimulation2D.SURFACE
	_sim.hide()
	var hidden := _measure(await _frame())
	_sim.show()
	assert_lt(hidden.fluid, 0.01, "nothing drawn while hidden")
	_sim.modulate = Color(1, 0, 0)
	var image := await _frame()
	_sim.modulate = Color.WHITE
	var centre := _sim.get_global_transform_with_canvas() * Vector2(210, 290)
	var tinted := image.get_pixelv(Vector2i(centre))
	assert_lt(tinted.b, 0.05, "modulate (1, 0, 0) takes the blue out: %s" % tinted)
	assert_gt(tinted.r, 0.02, "and leaves the red: %s" % tinted)


## PARTICLES -> SURFACE -> PARTICLES and back, live: the simulation goes on (same particles,
## no restart), each frame shows the mode asked for, and SURFACE's field texture is freed on
## each switch back (texture memory returns to what PARTICLES used).
func test_switching_modes_live_frees_the_surface() -> void:
	var rd := RenderingServer.get_rendering_device()
	var time := _sim.get_simulated_time()
	await _frame()
	var baseline := rd.get_memory_usage(RenderingDevice.MEMORY_TEXTURES)
	for round in 3:
		_sim.render_mode = FluidSimulation2D.SURFACE
		var surface := _measure(await _frame())
		assert_gt(surface.fluid, 0.95, "round %d: SURFACE drawn" % round)
		assert_gt(
			rd.get_memory_usage(RenderingDevice.MEMORY_TEXTURES),
			baseline,
			"round %d: SURFACE holds its field texture" % round
		)
		_sim.render_mode = FluidSimulation2D.PARTICLES
		var particles := _measure(await _frame())
		assert_lt(particles.fluid, 0.6, "round %d: PARTICLES drawn" % round)
		await wait_frames(3)
		assert_eq(
			rd.get_memory_usage(RenderingDevice.MEMORY_TEXTURES),
			baseline,
			"round %d: the field texture freed (bytes)" % round
		)
	assert_eq(_sim.get_simulated_time(), time, "no restart: the same simulation")
	assert_eq(_sim.get_failure(), "")


## A resolution scale out of its range is clamped, with a warning naming the parameter; the
## surface is still drawn.
func test_bad_resolution_scale_is_clamped_with_a_warning() -> void:
	var warning_log := WarningLog.new()
	OS.add_logger(warning_log)
	_sim.render_mode = FluidSimulation2D.SURFACE
	_sim.surface_resolution_scale = 50.0
	var shares := _measure(await _frame())
	OS.remove_logger(warning_log)
	var text := warning_log.joined()
	assert_true(
		text.contains("surface_resolution_scale = 50 is outside its range"), "warned: " + text
	)
	assert_gt(shares.fluid, 0.95, "drawn at the clamped scale")


## The CPU backend fills the same MultiMesh, so SURFACE draws it too: a block of water at rest
## (two steps after its spawn, so every cell of its inside holds particles). Freed in SURFACE
## mode, the node takes its field texture with it.
func test_surface_of_the_cpu_backend_and_freed_in_surface_mode() -> void:
	_sim.hide()
	var rd := RenderingServer.get_rendering_device()
	await _frame()
	var baseline := rd.get_memory_usage(RenderingDevice.MEMORY_TEXTURES)
	var cpu := _make_sim(BOUNDS, [Rect2(100, 150, 220, 170)])
	cpu.position = _sim.position
	cpu.show_bounds = false
	cpu.force_cpu = true
	cpu.render_mode = FluidSimulation2D.SURFACE
	cpu.step(2)
	assert_eq(cpu.get_backend(), "cpu")
	_assert_surface(_measure(await _frame(), cpu), "the CPU backend")
	cpu.free()
	await wait_frames(3)
	assert_eq(
		rd.get_memory_usage(RenderingDevice.MEMORY_TEXTURES), baseline, "texture freed (bytes)"
	)
	_sim.show()
