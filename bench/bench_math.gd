# The benchmark suites' arithmetic (bench/validate_2d.gd, bench/validate_3d.gd): the surge front,
# Martin & Moyce's points and the comparison of a front with them, a line fit, thinning for the
# report's plots, statistics and the kernels' sums over a lattice.
extends RefCounted


## Martin & Moyce (1952) Fig. 3, n^2 = 2, as digitised in PySPH's dam-break validation data:
## (T = t sqrt(2g/a), Z = z/a) of the surge front.
static func martin_moyce() -> Array:
	return [
		[0.832, 1.217],
		[1.219, 1.474],
		[1.997, 2.292],
		[2.547, 2.995],
		[3.345, 4.134],
		[4.034, 4.944],
		[4.418, 5.881],
		[5.091, 6.980],
		[5.685, 7.945],
		[6.306, 8.966],
		[6.822, 9.986],
		[7.439, 10.963],
		[8.031, 11.977],
		[8.633, 13.005],
		[9.237, 13.970],
	]


## The surge front of a 2D state (y down, the floor at `floor_y`): the largest x among particles
## within 3 spacings `s` of the floor (airborne droplets do not count), plus half a spacing (the
## particle's own extent, so the spawned column's front is its width).
static func front_2d(positions: PackedVector2Array, floor_y: float, s: float) -> float:
	var front := 0.0
	for p in positions:
		if p.y > floor_y - 3.0 * s and p.x > front:
			front = p.x
	return front + 0.5 * s


## The surge front of a 3D state (y up, the floor at 0), as front_2d.
static func front_3d(positions: PackedVector3Array, s: float) -> float:
	var front := 0.0
	for p in positions:
		if p.y < 3.0 * s and p.x > front:
			front = p.x
	return front + 0.5 * s


## The front (T, Z) against Martin & Moyce: the RMS of Z over the experiment's points that lie
## inside the simulated time and away from the far wall (Z < tank length / a - 0.5; `tank_z` is
## the tank length / a), with the points compared ([T, Z experiment, Z simulated]).
static func compare_front(
	curve_t: Array[float], curve_z: Array[float], tank_z: float
) -> Dictionary:
	var sum := 0.0
	var count := 0
	var errors := []
	for point in martin_moyce():
		var t: float = point[0]
		if t > curve_t[-1] or point[1] > tank_z - 0.5:
			continue
		var i := curve_t.bsearch(t)
		i = clampi(i, 1, curve_t.size() - 1)
		var f := (t - curve_t[i - 1]) / (curve_t[i] - curve_t[i - 1])
		var z := lerpf(curve_z[i - 1], curve_z[i], f)
		errors.append([t, point[1], z])
		sum += (z - point[1]) * (z - point[1])
		count += 1
	return {
		"rms_z": sqrt(sum / count) if count > 0 else -1.0,
		"compared": count,
		"points": errors,
		"z_limit": tank_z - 0.5,
	}


## Least-squares [slope, intercept] of ys against xs.
static func line_fit(xs: Array[float], ys: Array[float]) -> Array[float]:
	var n := xs.size()
	if n < 2:
		return [0.0, 0.0]
	var mx := 0.0
	var my := 0.0
	for i in n:
		mx += xs[i]
		my += ys[i]
	mx /= n
	my /= n
	var sxy := 0.0
	var sxx := 0.0
	for i in n:
		sxy += (xs[i] - mx) * (ys[i] - my)
		sxx += (xs[i] - mx) * (xs[i] - mx)
	var slope := sxy / sxx if sxx > 0.0 else 0.0
	return [slope, my - slope * mx]


## At most about 400 evenly spaced values, for the plots.
static func thin(values: Array[float]) -> Array[float]:
	var step := maxi(1, values.size() / 400)
	var out: Array[float] = []
	for i in range(0, values.size(), step):
		out.append(values[i])
	return out


## True when no position is NaN or infinite.
static func all_finite(positions: PackedVector2Array) -> bool:
	for p in positions:
		if not (is_finite(p.x) and is_finite(p.y)):
			return false
	return true


## True when no 3D position is NaN or infinite.
static func all_finite_3d(positions: PackedVector3Array) -> bool:
	for p in positions:
		if not (is_finite(p.x) and is_finite(p.y) and is_finite(p.z)):
			return false
	return true


## The sum of a kernel over a square lattice of `spacing` in a plane (the particle itself
## included), with support `h`, in `dim` dimensions (2 or 3: the kernels' normalisations of
## core/src/kernels.rs). `kernel`: "spiky2" (the density: with mass 1, the rest density of one
## layer of particles) or "poly6" (the viscosity's weight).
static func plane_lattice_sum(h: float, spacing: float, dim: int, kernel: String) -> float:
	var reach := ceili(h / spacing)
	var norm := 0.0
	if kernel == "spiky2":
		norm = (6.0 / PI / pow(h, 4)) if dim == 2 else (15.0 / (2.0 * PI) / pow(h, 5))
	else:
		norm = (4.0 / PI / pow(h, 8)) if dim == 2 else (315.0 / (64.0 * PI) / pow(h, 9))
	var sum := 0.0
	for i in range(-reach, reach + 1):
		for j in range(-reach, reach + 1):
			var d := spacing * sqrt(float(i * i + j * j))
			if d >= h:
				continue
			if kernel == "spiky2":
				sum += norm * (h - d) * (h - d)
			else:
				sum += norm * pow(h * h - d * d, 3)
	return sum


## The median, or -1 of no values.
static func median(values: Array[float]) -> float:
	if values.is_empty():
		return -1.0
	var sorted := values.duplicate()
	sorted.sort()
	return sorted[sorted.size() / 2]
