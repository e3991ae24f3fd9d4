extends "res://tests/support/fluid_checks.gd"
## FluidSimulation3D.render_mode = SURFACE (screen-space fluid rendering), judged on rendered
## frames read back from the window: a block of water seen from the front is drawn where its
## particles are and nowhere else, its silhouette stays sharp through the depth-aware filter,
## and the mode switches live with its GPU textures freed on the way back.

const SPACING := 0.025  # the 3D presets' spawn spacing (m)
const TANK := Vector3(0.8, 0.6, 0.3)
const BLOCK := AABB(Vector3(0.02, 0.02, 0.02), Vector3(0.4, 0.3, 0.26))
## Screen cells (px) of the interior test: a cell whose 3 x 3 neighbourhood all holds projected
## particles is inside the water's picture.
const CELL := 12.0
## A pixel with no projected particle within this many pixels is far from the water.
const FAR := 24.0
const BACKGROUND_TOLERANCE := 3.0 / 255.0

var _sim: FluidSimulation3D
var _camera: Camera3D


## A paused node of the realtime preset holding BLOCK's water, spawned moving at `velocity`,
## with its bounds not drawn; not yet in the tree.
func _block_sim(velocity := Vector3.ZERO) -> FluidSimulation3D:
	var sim := FluidSimulation3D.new()
	sim.parameters = FluidParameters3D.preset("realtime")
	sim.paused = true
	sim.show_bounds = false
	sim.bounds = AABB(Vector3.ZERO, TANK)
	var spawner := ParticleSpawner3D.new()
	var regions: Array[AABB] = [BLOCK]
	spawner.regions = regions
	spawner.spacing = SPACING
	spawner.jitter = 0.1 * SPACING
	spawner.random_seed = 7
	spawner.initial_velocity = velocity
	sim.spawner = spawner
	return sim


## One block of about 1600 particles, 20 frames after its spawn, seen from the front.
func before_all() -> void:
	_sim = _block_sim()
	add_child(_sim)
	_sim.step(20)
	_camera = Camera3D.new()
	add_child(_camera)
	_camera.position = Vector3(0.3, 0.25, 1.3)
	_camera.look_at(Vector3(0.3, 0.18, 0.15))
	_camera.make_current()


func after_all() -> void:
	_camera.free()
	_sim.free()


func after_each() -> void:
	_sim.render_mode = FluidSimulation3D.PARTICLES


## The window's frame after the node's next process() and draw.
func _frame() -> Image:
	await wait_frames(2)
	await RenderingServer.frame_post_draw
	return get_viewport().get_texture().get_image()


func _background() -> Color:
	return ProjectSettings.get_setting("rendering/environment/defaults/default_clear_color")


func _is_background(colour: Color) -> bool:
	var b := _background()
	return (
		absf(colour.r - b.r) <= BACKGROUND_TOLERANCE
		and absf(colour.g - b.g) <= BACKGROUND_TOLERANCE
		and absf(colour.b - b.b) <= BACKGROUND_TOLERANCE
	)


## The radius (m) of the spheres SURFACE draws: particle_size, but at least 0.75 of the
## parameters' particle_spacing (as the property documents).
static func _sphere_radius(sim: FluidSimulation3D) -> float:
	return maxf(sim.particle_size, 0.75 * sim.parameters.particle_spacing)


## The particles' spheres (radius _sphere_radius) projected by `camera`: centre and radius in
## pixels, for every particle of `sim` in front of it.
func _discs(sim: FluidSimulation3D, camera: Camera3D) -> Array[Vector3]:
	var to_view := camera.global_transform.affine_inverse()
	var focal := (
		0.5 * camera.get_viewport().get_visible_rect().size.y / tan(deg_to_rad(camera.fov) * 0.5)
	)
	var radius := _sphere_radius(sim)
	var discs: Array[Vector3] = []
	for p in sim.get_positions():
		var world := sim.global_transform * p
		var depth := -(to_view * world).z
		if depth > radius:
			var centre := camera.unproject_position(world)
			discs.append(Vector3(centre.x, centre.y, radius * focal / depth))
	return discs


## The frame judged against the projected spheres of `sim` seen by `camera` (the node's block
## and the test's camera unless given): the shares of pixels well inside a sphere's
## disc (2 px in) that are water, of pixels just outside every disc (2 to 4 px out: the
## silhouette's neighbourhood) and of pixels far from every disc (FAR px) that are background,
## and of the interior (screen cells of CELL px whose 3 x 3 neighbourhood all holds a projected
## centre) that is water.
func _measure(image: Image, sim := _sim, camera := _camera) -> Dictionary:
	var size := image.get_size()
	# Per pixel: 1 more than 2 px inside a disc, 4 on a disc's edge (2 px in to 2 px out: the
	# rasterisation's tolerance), 2 from 2 to 4 px outside, 3 within FAR; each ring drawn over
	# the wider ones.
	var mask := PackedByteArray()
	mask.resize(size.x * size.y)
	var cells := Vector2i((Vector2(size) / CELL).ceil())
	var occupied := PackedByteArray()
	occupied.resize(cells.x * cells.y)
	var discs := _discs(sim, camera)
	for d in discs:
		occupied[int(d.y / CELL) * cells.x + int(d.x / CELL)] = 1
	for ring in [[FAR, 3], [4.0, 2], [2.0, 4], [-2.0, 1]]:
		for d in discs:
			var reach: float = d.z + ring[0]
			if reach <= 0.0:
				continue
			for y in range(maxi(0, int(d.y - reach)), mini(size.y, int(d.y + reach) + 1)):
				for x in range(maxi(0, int(d.x - reach)), mini(size.x, int(d.x + reach) + 1)):
					if Vector2(x + 0.5 - d.x, y + 0.5 - d.y).length_squared() <= reach * reach:
						mask[y * size.x + x] = ring[1]
	var counts := [0, 0, 0, 0, 0, 0, 0, 0]  # inside, inside water, near, near kept, far, far kept
	for y in size.y:
		for x in size.x:
			var m := mask[y * size.x + x]
			var kind := 2 if m == 0 else (0 if m == 1 else (1 if m == 2 else -1))
			var c := Vector2i(x / int(CELL), y / int(CELL))
			var interior := (
				c.x > 0
				and c.y > 0
				and c.x < cells.x - 1
				and c.y < cells.y - 1
				and _interior(occupied, cells, c)
			)
			if kind < 0 and not interior:
				continue
			var background := _is_background(image.get_pixel(x, y))
			if kind >= 0:
				counts[2 * kind] += 1
				counts[2 * kind + 1] += int(background != (kind == 0))
			if interior:
				counts[6] += 1
				counts[7] += int(not background)
	assert_gt(counts[0], 5000, "pixels inside the spheres")
	assert_gt(counts[6], 5000, "pixels inside the water")
	return {
		"inside": counts[1] / maxf(counts[0], 1.0),
		"silhouette": counts[3] / maxf(counts[2], 1.0),
		"far": counts[5] / maxf(counts[4], 1.0),
		"interior": counts[7] / maxf(counts[6], 1.0),
	}


func _interior(occupied: PackedByteArray, cells: Vector2i, c: Vector2i) -> bool:
	for dy in range(-1, 2):
		for dx in range(-1, 2):
			if occupied[(c.y + dy) * cells.x + c.x + dx] == 0:
				return false
	return true


## SURFACE draws the water where the particles are: 95% of its interior and 99% of the pixels
## well inside a sphere are water, 97% of the pixels far from every sphere are background. And
## the silhouette is sharp: the depth-aware filter does not spread the water past the spheres'
## outline (99% of the pixels 2 to 4 px outside every disc keep the background), where a
## filter that averaged in the empty pixels around it would smear the edge.
func test_surface_shows_the_water_where_the_particles_are_with_a_sharp_silhouette() -> void:
	_sim.render_mode = FluidSimulation3D.SURFACE
	var shares := _measure(await _frame())
	print(
		(
			(
				"  SURFACE: %.1f%% of the interior and %.1f%% inside the spheres water; %.1f%% just"
				+ " outside and %.1f%% far away background"
			)
			% [
				100 * shares.interior,
				100 * shares.inside,
				100 * shares.silhouette,
				100 * shares.far
			]
		)
	)
	assert_gt(shares.interior, 0.95, "the water's interior is drawn")
	assert_gt(shares.inside, 0.99, "inside the spheres is water")
	assert_gt(shares.silhouette, 0.99, "the silhouette is sharp: nothing past the spheres")
	assert_gt(shares.far, 0.97, "far from the particles the background stays")


## PARTICLES -> SURFACE -> PARTICLES, live, twice: the same simulation goes on, SURFACE holds its
## texture and buffers, and they are freed on each switch back.
func test_switching_modes_live_frees_the_surface() -> void:
	var rd := RenderingServer.get_rendering_device()
	var time := _sim.get_simulated_time()
	# The device frees resources once the frames that used them are done (an earlier test's).
	await _frame()
	await wait_frames(3)
	var textures := rd.get_memory_usage(RenderingDevice.MEMORY_TEXTURES)
	var buffers := rd.get_memory_usage(RenderingDevice.MEMORY_BUFFERS)
	for round in 2:
		_sim.render_mode = FluidSimulation3D.SURFACE
		var shares := _measure(await _frame())
		assert_gt(shares.interior, 0.95, "round %d: SURFACE drawn" % round)
		assert_gt(rd.get_memory_usage(RenderingDevice.MEMORY_TEXTURES), textures, "its texture")
		assert_gt(rd.get_memory_usage(RenderingDevice.MEMORY_BUFFERS), buffers, "its buffers")
		_sim.render_mode = FluidSimulation3D.PARTICLES
		await _frame()
		await wait_frames(3)
		assert_eq(rd.get_memory_usage(RenderingDevice.MEMORY_TEXTURES), textures, "texture freed")
		assert_eq(rd.get_memory_usage(RenderingDevice.MEMORY_BUFFERS), buffers, "buffers freed")
	assert_eq(_sim.get_simulated_time(), time, "no restart: the same simulation")
	assert_eq(_sim.get_failure(), "")


## The depth-aware filter keeps a depth edge sharp: a small block of water 0.14 m in front of a
## wide one, read back from the surface texture along the rows that cross both, over the small
## block's left and right edges. The smoothed depth steps from one block to the other within
## 2 px; the same filter blind to depth blends them over about 13 px an edge (26 px a row, tried).
func test_the_filter_keeps_a_depth_edge_sharp() -> void:
	_sim.hide()
	var sim := FluidSimulation3D.new()
	sim.parameters = FluidParameters3D.preset("realtime")
	sim.paused = true
	sim.show_bounds = false
	sim.bounds = AABB(Vector3.ZERO, TANK)
	var spawner := ParticleSpawner3D.new()
	var regions: Array[AABB] = [
		AABB(Vector3(0.02, 0.05, 0.02), Vector3(0.7, 0.5, 0.06)),
		AABB(Vector3(0.25, 0.15, 0.2), Vector3(0.2, 0.2, 0.06)),
	]
	spawner.regions = regions
	spawner.spacing = SPACING
	spawner.jitter = 0.0
	sim.spawner = spawner
	add_child(sim)
	sim.step(0)
	sim.render_mode = FluidSimulation3D.SURFACE
	await _frame()
	var image := sim.get_surface_texture().get_image()
	var radius := _sphere_radius(sim)
	sim.free()
	_sim.show()
	var ramps := 0
	var rows := 0
	for y in range(0, image.get_height(), 4):
		var depths: PackedFloat32Array = []
		for x in image.get_width():
			depths.append(image.get_pixel(x, y).r)
		# The front block's depth, and the back one's: the row's nearest and furthest water.
		var front := INF
		var back := 0.0
		for d in depths:
			if d > 0.0:
				front = minf(front, d)
				back = maxf(back, d)
		# Only rows across both blocks (0.14 m apart, at least 0.1 m between their faces).
		if back - front < 0.1:
			continue
		# Pixels between the two, well away from either (a block's own bumps are a radius).
		for d in depths:
			ramps += int(d > front + 3.0 * radius and d < back - 3.0 * radius)
		rows += 1
	print("  %d rows: %.1f pixels a row between the two depths" % [rows, float(ramps) / rows])
	assert_gt(rows, 10, "rows across both blocks")
	assert_lt(float(ramps) / rows, 4.0, "each edge within 2 px")


## A still pool filling the tank's floor, seen from above its front, in SURFACE at `scale` of the
## viewport's resolution: its frame, the screen polygon of its flat top (inset 0.08 m from the
## walls), the frame's shares against its projected spheres (_measure), and a frame after each
## of `changes` (called in turn with the pool's node); `budget` is its max_particles (room to add).
func _still_pool(scale: float, changes: Array[Callable] = [], budget := 0) -> Dictionary:
	_sim.hide()
	var sim := FluidSimulation3D.new()
	sim.max_particles = budget
	sim.parameters = FluidParameters3D.preset("realtime")
	sim.paused = true
	sim.show_bounds = false
	sim.bounds = AABB(Vector3.ZERO, TANK)
	var spawner := ParticleSpawner3D.new()
	var regions: Array[AABB] = [AABB(Vector3(0.0125, 0.0125, 0.0125), Vector3(0.775, 0.15, 0.275))]
	spawner.regions = regions
	spawner.spacing = SPACING
	spawner.jitter = 0.1 * SPACING
	spawner.random_seed = 3
	sim.spawner = spawner
	add_child(sim)
	sim.step(150)
	sim.surface_resolution_scale = scale
	sim.render_mode = FluidSimulation3D.SURFACE
	var camera := Camera3D.new()
	add_child(camera)
	camera.fov = 40.0
	camera.look_at_from_position(Vector3(0.4, 0.75, 1.5), Vector3(0.4, 0.1, 0.15))
	camera.make_current()
	var image := await _frame()
	var shares := _measure(image, sim, camera)
	var later: Array[Image] = []
	for change in changes:
		change.call(sim)
		later.append(await _frame())
	var top := _pool_top(sim.get_positions(), _sphere_radius(sim))
	var inset := 0.08
	var corners: Array[Vector2] = []
	for c in [Vector2(0, 0), Vector2(1, 0), Vector2(1, 1), Vector2(0, 1)]:
		var x := lerpf(inset, TANK.x - inset, c.x)
		var z := lerpf(inset, TANK.z - inset, c.y)
		corners.append(camera.unproject_position(sim.global_transform * Vector3(x, top, z)))
	sim.free()
	camera.free()
	_camera.make_current()
	_sim.show()
	return {
		"image": image,
		"later": later,
		"top": PackedVector2Array(corners),
		"shares": shares,
	}


## The height (m) of a pool's top: the 99th percentile of its particles' heights (a stray
## particle is not the pool), plus a sphere's radius.
static func _pool_top(positions: PackedVector3Array, radius: float) -> float:
	var heights: Array[float] = []
	for p in positions:
		heights.append(p.y)
	heights.sort()
	return heights[int(0.99 * heights.size())] + radius


## The signed distance (px) from `point` to the convex polygon `polygon` (closed, either
## winding): negative inside.
static func _polygon_distance(polygon: PackedVector2Array, point: Vector2) -> float:
	var inside := Geometry2D.is_point_in_polygon(point, polygon)
	var nearest := INF
	for i in polygon.size() - 1:
		var on := Geometry2D.get_closest_point_to_segment(point, polygon[i], polygon[i + 1])
		nearest = minf(nearest, on.distance_to(point))
	return -nearest if inside else nearest


## The largest difference, over the pixels at least 3 px inside `polygon`, between a pixel's
## luminance and the mean of its 5 x 5 neighbourhood, relative to that mean; and their count.
static func _roughness(image: Image, polygon: PackedVector2Array) -> Vector2:
	var worst := 0.0
	var count := 0
	var luminance := func(x: int, y: int) -> float: return image.get_pixel(x, y).get_luminance()
	for y in range(2, image.get_height() - 2):
		for x in range(2, image.get_width() - 2):
			if _polygon_distance(polygon, Vector2(x + 0.5, y + 0.5)) > -3.0:
				continue
			var blur := 0.0
			for dy in range(-2, 3):
				for dx in range(-2, 3):
					blur += luminance.call(x + dx, y + dy)
			blur /= 25.0
			worst = maxf(worst, absf(luminance.call(x, y) - blur) / maxf(blur, 1e-3))
			count += 1
	return Vector2(worst, count)


## Under a sun and ambient light, the top of a still pool reads as one flat surface: over it, no
## pixel's luminance is 3% from the mean of its 5 x 5 neighbourhood (the spheres' bumps,
## unfiltered, light up one by one), at
## the viewport's resolution and at half of it (interpolated over the fluid's texels, not
## blocky). And its silhouette stays on the spheres' outline at both: 99% of the pixels 2 px
## inside a sphere are water, and 99% of those 2 to 4 px outside every sphere background.
func test_a_still_pool_has_a_flat_top_and_a_silhouette_on_its_edges() -> void:
	var light := _add_light()
	# The default clear colour as the background (the shares judge it), and ambient light.
	var environment := Environment.new()
	environment.background_mode = Environment.BG_COLOR
	environment.background_color = _background()
	environment.ambient_light_source = Environment.AMBIENT_SOURCE_COLOR
	environment.ambient_light_color = Color(0.6, 0.65, 0.7)
	var world := WorldEnvironment.new()
	world.environment = environment
	add_child(world)
	for scale in [1.0, 0.5]:
		var pool := await _still_pool(scale)
		var rough := _roughness(pool.image, pool.top)
		var shares: Dictionary = pool.shares
		print(
			(
				(
					"  scale %.1f: over the top (%d px) at most %.2f%% from the 5x5 mean; %.2f%% inside"
					+ " the spheres water, %.2f%% just outside background"
				)
				% [scale, rough.y, 100 * rough.x, 100 * shares.inside, 100 * shares.silhouette]
			)
		)
		assert_gt(rough.y, 5000.0, "scale %.1f: pixels over the top" % scale)
		assert_lt(rough.x, 0.03, "scale %.1f: no speckles on the flat top" % scale)
		assert_gt(shares.inside, 0.99, "scale %.1f: the spheres are water" % scale)
		assert_gt(shares.silhouette, 0.99, "scale %.1f: nothing past the spheres" % scale)
	light.free()
	world.free()


## A white sun, from above the camera's left.
func _add_light() -> DirectionalLight3D:
	var light := DirectionalLight3D.new()
	light.rotation_degrees = Vector3(-60.0, 20.0, 0.0)
	add_child(light)
	return light


## The mean colour of the pixels inside `polygon`.
static func _mean_colour(image: Image, polygon: PackedVector2Array) -> Color:
	var sum := Color(0, 0, 0, 0)
	var count := 0
	for y in image.get_height():
		for x in image.get_width():
			if Geometry2D.is_point_in_polygon(Vector2(x + 0.5, y + 0.5), polygon):
				sum += image.get_pixel(x, y)
				count += 1
	return sum / maxf(count, 1.0)


## The water is lit by the scene: a still pool under a DirectionalLight3D and a WorldEnvironment
## with a procedural sky. A red light makes its top redder (its red share of the mean colour
## grows by a tenth), and the same environment with the sky taken away (a black background)
## changes the top's mean luminance by more than 5% (what it reflects is gone). The unshaded
## constants it had before gave the same pixels in all three.
func test_the_water_is_lit_by_the_scene_light_and_reflects_its_sky() -> void:
	var light := _add_light()
	var environment := Environment.new()
	environment.background_mode = Environment.BG_SKY
	environment.sky = Sky.new()
	environment.sky.sky_material = ProceduralSkyMaterial.new()
	var world := WorldEnvironment.new()
	world.environment = environment
	add_child(world)
	var red := func(_pool: FluidSimulation3D) -> void: light.light_color = Color(1.0, 0.3, 0.2)
	var no_sky := func(_pool: FluidSimulation3D) -> void:
		light.light_color = Color.WHITE
		environment.background_mode = Environment.BG_COLOR
		environment.background_color = Color.BLACK
		environment.sky = null
	var changes: Array[Callable] = [red, no_sky]
	var pool := await _still_pool(1.0, changes)
	light.free()
	world.free()
	var white := _mean_colour(pool.image, pool.top)
	var reddened := _mean_colour(pool.later[0], pool.top)
	var skyless := _mean_colour(pool.later[1], pool.top)
	var red_share := func(c: Color) -> float: return c.r / maxf(c.r + c.g + c.b, 1e-6)
	print(
		(
			"  the top: %s under white light, %s under red, %s without the sky"
			% [white.to_html(false), reddened.to_html(false), skyless.to_html(false)]
		)
	)
	assert_gt(red_share.call(reddened), 1.1 * red_share.call(white), "a red light reddens it")
	var change := absf(skyless.get_luminance() - white.get_luminance()) / white.get_luminance()
	assert_gt(change, 0.05, "the sky's reflection is gone with the sky")


## The screen rectangle of the projected particle centres of `sim` seen by `camera`, `inset` px
## inside: pixels that show the water.
func _water_box(sim: FluidSimulation3D, camera: Camera3D, inset: float) -> Rect2i:
	var discs := _discs(sim, camera)
	var lo := Vector2(INF, INF)
	var hi := -lo
	for d in discs:
		lo = lo.min(Vector2(d.x, d.y))
		hi = hi.max(Vector2(d.x, d.y))
	return Rect2i(Vector2i(lo + Vector2.ONE * inset), Vector2i(hi - lo - 2.0 * Vector2.ONE * inset))


## The mean colour of the pixels in `box`.
static func _box_mean(image: Image, box: Rect2i) -> Color:
	var sum := Color(0, 0, 0, 0)
	for y in range(box.position.y, box.end.y):
		for x in range(box.position.x, box.end.x):
			sum += image.get_pixel(x, y)
	return sum / maxf(box.get_area(), 1.0)


## The mean over the pixels in `box` of the largest channel difference between `a` and `b`.
static func _box_difference(a: Image, b: Image, box: Rect2i) -> float:
	var sum := 0.0
	for y in range(box.position.y, box.end.y):
		for x in range(box.position.x, box.end.x):
			var p := a.get_pixel(x, y)
			var q := b.get_pixel(x, y)
			sum += maxf(absf(p.r - q.r), maxf(absf(p.g - q.g), absf(p.b - q.b)))
	return sum / maxf(box.get_area(), 1.0)


static func _blue_share(c: Color) -> float:
	return c.b / maxf(c.r + c.g + c.b, 1e-6)


## surface_absorption is the water's Beer-Lambert rate: the top of a still pool (about 0.15 m
## deep, seen through 0.2 m and more of water) under a white sun is the grey background and the
## sun's highlight at 0 per m (nothing absorbed, nothing scattered), and turns bluer (the still
## speed colour), its red (what that colour lacks) absorbed, as the rate grows from 0 to 3 and to
## the default 18 per m.
func test_absorption_colours_thick_water() -> void:
	var light := _add_light()
	var clear := func(pool: FluidSimulation3D) -> void: pool.surface_absorption = 0.0
	var faint := func(pool: FluidSimulation3D) -> void: pool.surface_absorption = 3.0
	var changes: Array[Callable] = [clear, faint]
	var pool := await _still_pool(1.0, changes)
	light.free()
	var none := _mean_colour(pool.later[0], pool.top)
	var weak := _mean_colour(pool.later[1], pool.top)
	var default := _mean_colour(pool.image, pool.top)
	print(
		(
			"  the top: %s at 0 per m, %s at 3, %s at 18 (blue shares %.2f, %.2f, %.2f)"
			% [
				none.to_html(false),
				weak.to_html(false),
				default.to_html(false),
				_blue_share(none),
				_blue_share(weak),
				_blue_share(default)
			]
		)
	)
	assert_gt(_blue_share(weak), _blue_share(none) + 0.05, "3 per m: bluer than clear water")
	assert_gt(_blue_share(default), _blue_share(weak) + 0.05, "18 per m: bluer still")
	assert_lt(weak.r, 0.9 * none.r, "3 per m: some red absorbed")
	assert_lt(default.r, 0.85 * weak.r, "18 per m: more red absorbed")


## surface_refraction bends the scene behind the water: the block seen from the front, nearly
## clear (1 per m of absorption), before a checkerboard of 5 cm squares. Over the block's
## pixels, the frame at refraction 4 differs from the one at 0 by more than 0.05 on average (the
## squares seen through the water move), while two frames at 0 are the same.
func test_refraction_bends_the_scene_behind_the_water() -> void:
	var checker := Image.create(256, 192, false, Image.FORMAT_RGB8)
	for y in checker.get_height():
		for x in checker.get_width():
			checker.set_pixel(x, y, Color.WHITE if (x / 8 + y / 8) % 2 == 0 else Color.BLACK)
	var material := StandardMaterial3D.new()
	material.shading_mode = BaseMaterial3D.SHADING_MODE_UNSHADED
	material.albedo_texture = ImageTexture.create_from_image(checker)
	material.texture_filter = BaseMaterial3D.TEXTURE_FILTER_NEAREST
	var wall := MeshInstance3D.new()
	var quad := QuadMesh.new()
	quad.size = Vector2(1.6, 1.2)
	wall.mesh = quad
	wall.material_override = material
	wall.position = Vector3(0.3, 0.25, -0.1)
	add_child(wall)
	_sim.surface_absorption = 1.0
	_sim.render_mode = FluidSimulation3D.SURFACE
	_sim.surface_refraction = 0.0
	var straight := await _frame()
	var again := await _frame()
	_sim.surface_refraction = 4.0
	var bent := await _frame()
	wall.free()
	_sim.surface_absorption = 18.0
	_sim.surface_refraction = 0.6
	var box := _water_box(_sim, _camera, 6.0)
	var moved := _box_difference(straight, bent, box)
	var same := _box_difference(straight, again, box)
	print(
		(
			"  over the block (%d px): %.3f mean change from refraction 0 to 4, %.4f between two at 0"
			% [box.get_area(), moved, same]
		)
	)
	assert_gt(box.get_area(), 5000, "pixels over the block")
	assert_gt(moved, 0.05, "refraction moves the scene behind")
	assert_lt(same, 0.002, "the same settings, the same pixels")


## A jet of water (a block thrown at 2.5 m/s, under a white sun) turns white where it is faster
## than twice surface_foam_threshold: at 1 m/s its pixels' weakest channel (what makes a colour
## white) rises by more than 0.2 over foam off (0), and at 3 m/s (above its speed) it stays the
## water of foam off.
func test_foam_whitens_a_fast_jet() -> void:
	_sim.hide()
	var light := _add_light()
	var sim := _block_sim(Vector3(2.5, 0.0, 0.0))
	add_child(sim)
	sim.step(0)
	sim.render_mode = FluidSimulation3D.SURFACE
	var frames: Array[Image] = []
	for threshold in [0.0, 1.0, 3.0]:
		sim.surface_foam_threshold = threshold
		frames.append(await _frame())
	var box := _water_box(sim, _camera, 6.0)
	var speed := _max_length(sim.get_velocities())
	sim.free()
	light.free()
	_sim.show()
	var off := _box_mean(frames[0], box)
	var foam := _box_mean(frames[1], box)
	var above := _box_mean(frames[2], box)
	var weakest := func(c: Color) -> float: return minf(c.r, minf(c.g, c.b))
	print(
		(
			"  the jet (%.2f m/s, %d px): %s with foam off, %s at 1 m/s, %s at 3 m/s"
			% [speed, box.get_area(), off.to_html(false), foam.to_html(false), above.to_html(false)]
		)
	)
	assert_almost_eq(speed, 2.5, 0.01, "the jet's speed")
	assert_gt(box.get_area(), 5000, "pixels over the jet")
	assert_gt(weakest.call(foam), weakest.call(off) + 0.2, "foam whitens the jet")
	assert_lt(
		_box_difference(frames[0], frames[2], box), 0.002, "slower than the threshold: no foam"
	)


## Droplets that have left a still pool (five particles 0.15 m apart, 0.3 m above its top, one
## step after they were added, under a white sun) read as spray: their instances carry the last
## step's density, a lone particle's own share of the rest density (under 0.3, under half of
## surface_spray_density's 0.6: full spray) where the pool's top layer keeps more than 0.6, and at
## 0.6 the droplets' pixels' weakest channel (what makes a colour white) rises by more than 0.2
## over spray off (0), while the pool's top keeps the pixels of spray off.
func test_spray_whitens_droplets_above_a_still_pool() -> void:
	var light := _add_light()
	var droplets := PackedVector3Array()
	for k in 5:
		droplets.append(Vector3(0.1 + 0.15 * k, 0.45, 0.15))
	var discs: Array[Vector3] = []
	var densities := {}
	var add := func(pool: FluidSimulation3D) -> void:
		var velocities := PackedVector3Array()
		velocities.resize(droplets.size())
		pool.add_particles(droplets, velocities)
		pool.step(1)
		# A lambda captures by value: fill the shared dictionary.
		densities.merge(_instance_densities(pool))
		var camera := get_viewport().get_camera_3d()
		for p in droplets:
			var centre := camera.unproject_position(pool.global_transform * p)
			var depth := -(camera.global_transform.affine_inverse() * (pool.global_transform * p)).z
			var focal := (
				0.5 * get_viewport().get_visible_rect().size.y / tan(deg_to_rad(camera.fov) * 0.5)
			)
			discs.append(Vector3(centre.x, centre.y, _sphere_radius(pool) * focal / depth))
	var spray := func(pool: FluidSimulation3D) -> void: pool.surface_spray_density = 0.6
	var changes: Array[Callable] = [add, spray]
	var pool := await _still_pool(1.0, changes, 8192)
	light.free()
	var off: Image = pool.later[0]
	var on: Image = pool.later[1]
	var weakest := func(c: Color) -> float: return minf(c.r, minf(c.g, c.b))
	var sums := Vector3.ZERO  # weakest channel with spray off, on; pixels
	for d in discs:
		var reach := 0.6 * d.z
		for y in range(int(d.y - reach), int(d.y + reach) + 1):
			for x in range(int(d.x - reach), int(d.x + reach) + 1):
				if Vector2(x + 0.5 - d.x, y + 0.5 - d.y).length() <= reach:
					sums += Vector3(
						weakest.call(off.get_pixel(x, y)), weakest.call(on.get_pixel(x, y)), 1.0
					)
	var top_change := _polygon_difference(off, on, pool.top)
	print(
		(
			(
				"  densities / rest: droplets at most %.3f, the top layer at least %.3f (median %.3f);"
				+ " the droplets (%d px): weakest channel %.3f with spray off, %.3f at 0.6;"
				+ " the top: %.4f mean change"
			)
			% [
				densities.droplets,
				densities.top_min,
				densities.top_median,
				sums.z,
				sums.x / maxf(sums.z, 1.0),
				sums.y / maxf(sums.z, 1.0),
				top_change
			]
		)
	)
	assert_lt(densities.droplets, 0.3, "the droplets' instances carry a low density")
	assert_gt(densities.droplets, 0.0, "the droplets' density was measured")
	assert_gt(densities.top_min, 0.6, "the pool's top layer is not spray")
	assert_gt(sums.z, 200.0, "pixels over the droplets")
	assert_gt(sums.y / sums.z, sums.x / sums.z + 0.2, "spray whitens the droplets")
	assert_lt(top_change, 0.002, "the pool's top is not spray")


## The instances carry each particle's last-step density over the rest density on both backends
## alike, each at its own particle's position (the GPU's slots in the last step's sorted order):
## a block of water with one droplet added 0.2 m above it, two steps later, has the droplet at its
## own share (0.2 to 0.35) and the block's median within 15% of 1, and the GPU and the CPU agree
## within 0.01 on the droplet and on the median of the block's top layer.
func test_instances_carry_the_density_on_both_backends() -> void:
	var found := {}
	for cpu in [false, true]:
		var sim := _block_sim()
		sim.force_cpu = cpu
		sim.max_particles = 4096
		add_child(sim)
		sim.step(0)
		var droplet := PackedVector3Array([Vector3(0.6, 0.52, 0.15)])
		sim.add_particles(droplet, PackedVector3Array([Vector3.ZERO]))
		sim.step(2)
		found[cpu] = _instance_densities(sim, 0.45)
		sim.free()
	print("  GPU %s, CPU %s" % [found[false], found[true]])
	for cpu in [false, true]:
		var name := "CPU" if cpu else "GPU"
		assert_between(found[cpu].droplets, 0.2, 0.35, name + ": the droplet's own share")
		assert_almost_eq(found[cpu].median, 1.0, 0.15, name + ": the water's")
	assert_almost_eq(found[false].droplets, found[true].droplets, 0.01, "the backends' droplet")
	assert_almost_eq(found[false].top_median, found[true].top_median, 0.01, "the backends' top")


## The density over the rest density that `sim`'s instances carry (the custom data's second
## float, read back from the GPU): the largest of the particles above `split` m (the droplets),
## the smallest and the median of the top layer below it (within a spacing of its highest
## particle), and the median of all below it.
func _instance_densities(sim: FluidSimulation3D, split := 0.3) -> Dictionary:
	var multimesh := sim.get_multimesh()
	var data := RenderingServer.multimesh_get_buffer(multimesh.get_rid())
	var stride := data.size() / multimesh.instance_count
	var water_top := 0.0
	for i in multimesh.instance_count:
		var y := data[i * stride + 7]
		if data[i * stride] != 0.0 and y < split:
			water_top = maxf(water_top, y)
	var droplets := 0.0
	var top: Array[float] = []
	var water: Array[float] = []
	for i in multimesh.instance_count:
		if data[i * stride] == 0.0:
			continue
		var y := data[i * stride + 7]
		var density := data[i * stride + 17]
		if y >= split:
			droplets = maxf(droplets, density)
			continue
		water.append(density)
		if y > water_top - SPACING:
			top.append(density)
	top.sort()
	water.sort()
	return {
		"droplets": droplets,
		"top_min": top[0],
		"top_median": top[top.size() / 2],
		"median": water[water.size() / 2],
	}


## The mean over the pixels inside `polygon` of the largest channel difference between `a` and
## `b`.
static func _polygon_difference(a: Image, b: Image, polygon: PackedVector2Array) -> float:
	var sum := 0.0
	var count := 0
	for y in a.get_height():
		for x in a.get_width():
			if Geometry2D.is_point_in_polygon(Vector2(x + 0.5, y + 0.5), polygon):
				var p := a.get_pixel(x, y)
				var q := b.get_pixel(x, y)
				sum += maxf(absf(p.r - q.r), maxf(absf(p.g - q.g), absf(p.b - q.b)))
				count += 1
	return sum / maxf(count, 1.0)


## With profile_passes on, get_surface_pass_times() gives the GPU milliseconds of the surface's
## six passes (the splat, four smoothing rounds, the resolve) in the order they ran, each
## positive, a few frames late; off, it is empty again.
func test_profiled_surface_times_each_pass() -> void:
	_sim.render_mode = FluidSimulation3D.SURFACE
	_sim.profile_passes = true
	await wait_frames(6)
	var times := _sim.get_surface_pass_times()
	_sim.profile_passes = false
	await wait_frames(2)
	var after := _sim.get_surface_pass_times()
	print("  " + str(times))
	var names := times.keys()
	assert_eq(names.size(), 6, "six passes")
	if names.size() == 6:
		assert_eq(names[0], "01 surface/10_splat.glsl", "the splat first")
		assert_eq(names[5], "06 surface/30_resolve.glsl", "the resolve last")
	for pass_name: String in times:
		assert_gt(times[pass_name], 0.0, pass_name)
	assert_eq(after.size(), 0, "profiling off: no times")


## Bad values warn, naming the property, and draw as a sane value would: NaN absorption draws
## as the default 18 per m, a negative refraction as 0 and a NaN foam threshold or spray density as
## 0 (none).
func test_bad_surface_values_warn_and_fall_back() -> void:
	_sim.render_mode = FluidSimulation3D.SURFACE
	_sim.surface_refraction = 0.0
	var sane := await _frame()
	var log := WarningLog.new()
	OS.add_logger(log)
	_sim.surface_absorption = NAN
	_sim.surface_refraction = -1.0
	_sim.surface_foam_threshold = NAN
	_sim.surface_spray_density = NAN
	var bad := await _frame()
	OS.remove_logger(log)
	_sim.surface_absorption = 18.0
	_sim.surface_refraction = 0.6
	_sim.surface_foam_threshold = 0.0
	_sim.surface_spray_density = 0.0
	var text := log.joined()
	print("  " + text.replace("\n", "\n  "))
	assert_has(text, "FluidSimulation3D.surface_absorption = NaN is not finite: using 18", "")
	assert_has(
		text,
		"FluidSimulation3D.surface_refraction = -1 is outside its range [0, 10]: clamped to 0",
		""
	)
	assert_has(text, "FluidSimulation3D.surface_foam_threshold = NaN is not finite: using 0", "")
	assert_has(text, "FluidSimulation3D.surface_spray_density = NaN is not finite: using 0", "")
	var box := _water_box(_sim, _camera, 6.0)
	assert_lt(_box_difference(sane, bad, box), 0.002, "drawn as the sane values")
	assert_eq(_sim.get_failure(), "")


## A second viewport on the same world (split screen) gets a surface of its own, for its own
## camera: there its water is where that camera sees the particles (as the main view's test
## judges it), the main view's water stays where the main camera sees them, and
## get_surface_texture() stays the main view's.
func test_a_second_view_of_the_world_draws_its_own_surface() -> void:
	var second := SubViewport.new()
	second.size = Vector2i(640, 360)
	second.world_3d = get_viewport().find_world_3d()
	second.render_target_update_mode = SubViewport.UPDATE_ALWAYS
	var camera := Camera3D.new()
	second.add_child(camera)
	add_child(second)
	camera.position = Vector3(0.8, 0.55, 0.9)
	camera.look_at(Vector3(0.22, 0.17, 0.15))
	camera.current = true
	_sim.render_mode = FluidSimulation3D.SURFACE
	var main := _measure(await _frame())
	var other := _measure(second.get_texture().get_image(), _sim, camera)
	for view in [["main", main], ["second", other]]:
		var shares: Dictionary = view[1]
		print(
			(
				(
					"  %s view: %.1f%% of the interior and %.1f%% inside the spheres water; %.1f%%"
					+ " just outside and %.1f%% far away background"
				)
				% [
					view[0],
					100 * shares.interior,
					100 * shares.inside,
					100 * shares.silhouette,
					100 * shares.far
				]
			)
		)
		assert_gt(shares.interior, 0.95, view[0] + ": the water's interior is drawn")
		assert_gt(shares.inside, 0.99, view[0] + ": inside the spheres is water")
		assert_gt(shares.silhouette, 0.99, view[0] + ": nothing past the spheres")
		assert_gt(shares.far, 0.97, view[0] + ": far from the particles the background stays")
	var texture: Texture2D = _sim.get_surface_texture()
	assert_eq(
		Vector2i(texture.get_width(), texture.get_height()),
		Vector2i(get_viewport().get_visible_rect().size),
		"get_surface_texture() is the node's own viewport's"
	)
	second.free()
