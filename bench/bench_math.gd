# Pure helpers of the benchmark suite (bench/validate_2d.gd): Martin & Moyce's points, a line
# fit, thinning for the report's plots, and statistics.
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


## The median, or -1 of no values.
static func median(values: Array[float]) -> float:
	if values.is_empty():
		return -1.0
	var sorted := values.duplicate()
	sorted.sort()
	return sorted[sorted.size() / 2]
