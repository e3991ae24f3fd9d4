#!/usr/bin/env python3
"""Turns the raw numbers of bench/validate_2d.gd (benchmarks.json) into benchmarks.md and PNG
plots beside it. Every figure and table names the device, N and the date of the run.

    report.py DIR            read DIR/benchmarks.json, write DIR/benchmarks.md and DIR/*.png
    report.py --check DIR    verify those outputs are well formed; prints `bench: N passed, N failed`
"""
import json
import math
import os
import sys

MM_REF = (
    "J. C. Martin and W. J. Moyce (1952), An experimental study of the collapse of liquid "
    "columns on a rigid horizontal plane, Phil. Trans. R. Soc. Lond. A 244, 312-324, Fig. 3, "
    "n^2 = 2 (points as digitised in PySPH's dam-break validation data)"
)
PLOTS = ["speed.png", "dam_break.png", "hydrostatic.png", "trade.png"]
KEYS = ["device", "date", "frame", "speed", "features", "trade", "divergence", "experiment",
        "wall_s"]
SOLVERS = ["FORCES", "POSITION_BASED"]
FRAME_NUMBERS = ["fps", "fluid_per_wall", "step_ms", "substeps", "dispatches_per_substep"]


def device_line(d):
    dev = d["device"]
    return "GPU: %s; CPU: %s, %d threads; Godot %s; %s" % (
        dev["gpu"], dev["cpu"], dev["threads"], dev["godot"], d["date"])


def fit_slope(points):
    """Least squares slope of log(ms) on log(N)."""
    if len(points) < 2:
        return float("nan")
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(ms) for _, ms in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else float("nan")


def series(d):
    out = {}
    for r in d["speed"]:
        if r["ms_per_step"] > 0:
            out.setdefault("%s %s" % (r["backend"], r["search"]), []).append(
                (r["particles"], r["ms_per_step"]))
    return out


def fitted(points, min_n):
    """Slope over the range where it means something: N >= min_n (small N is dispatch
    overhead, not work), falling back to all points."""
    big = [p for p in points if p[0] >= min_n]
    return fit_slope(big if len(big) >= 2 else points), (big if len(big) >= 2 else points)


def fmt(x, digits=3):
    if isinstance(x, (int,)) or (isinstance(x, float) and x.is_integer() and abs(x) < 1e7):
        return str(int(x))
    return "%.*g" % (digits, x)


def save(plt, fig, ax, path, xlabel, ylabel, title, legend_size=8, grid_which="major"):
    """Labels, legend and grid of a one-axes figure, then writes it to `path`."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=legend_size)
    ax.grid(True, which=grid_which, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plots(d, out_dir, min_n):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stamp = device_line(d)
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for name, pts in series(d).items():
        slope, used = fitted(pts, min_n)
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-",
                  label="%s (slope %.2f over N %d-%d)" % (name, slope, used[0][0], used[-1][0]))
    save(plt, fig, ax, os.path.join(out_dir, "speed.png"), "N (particles)", "ms per substep",
         "Speed, water preset block\n" + stamp, grid_which="both")

    fig, ax = plt.subplots(figsize=(8, 5.5))
    for row in d["trade"]:
        db = row["dam_break"]
        ax.plot(db["T"], db["Z"], label="%s (N=%d, RMS %.3f)" % (
            row["setting"]["label"], db["particles"], db["rms_z"]))
    exp = d["experiment"]
    ax.plot([p[0] for p in exp], [p[1] for p in exp], "ks", label="Martin & Moyce 1952, n^2 = 2")
    ax.set_xlim(0, max(max(r["dam_break"]["T"]) for r in d["trade"]) * 1.05)
    ax.set_ylim(0, 8.5)
    save(plt, fig, ax, os.path.join(out_dir, "dam_break.png"), "T = t sqrt(2g/a)",
         "Z = z/a (surge front)", "Dam break, a = 1 m, tank 8a\n" + stamp, legend_size=7)

    base = d["trade"][0]["hydrostatic"]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    ax.plot(base["depth"], base["pressure"], ".", ms=3,
            label="measured k (rho - rho0), N=%d (slope %.3g)" % (base["particles"],
                                                                 base["pressure_slope"]))
    top = max(base["depth"]) if base["depth"] else 1.0
    ax.plot([0, top], [0, top * base["predicted_slope_m_g"]], "g-",
            label="m g depth (slope %.3g)" % base["predicted_slope_m_g"])
    ax.plot([0, top], [0, top * base["predicted_slope_rho_g"]], "r--",
            label="rho0 g depth (slope %.3g)" % base["predicted_slope_rho_g"])
    lo, hi = min(base["pressure"] + [0]), max(base["pressure"] + [top * base["predicted_slope_m_g"]])
    ax.set_ylim(lo - 0.2 * (hi - lo + 1e-9), hi + 0.5 * (hi - lo + 1e-9))
    save(plt, fig, ax, os.path.join(out_dir, "hydrostatic.png"), "depth below the free surface (m)",
         "pressure (model units)", "Hydrostatic tank, baseline, interior particles\n" + stamp)

    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for row in d["trade"]:
        db, hy = row["dam_break"], row["hydrostatic"]
        cost = db["ms_per_sim_s"] / 1000.0
        axes[0].plot(cost, db["rms_z"], "o")
        axes[0].annotate(row["setting"]["label"], (cost, db["rms_z"]), fontsize=7)
        axes[1].plot(cost, hy["density_error_mean"], "o")
        axes[1].annotate(row["setting"]["label"], (cost, hy["density_error_mean"]), fontsize=7)
    for ax, label in zip(axes, ["dam-break front RMS (Z)", "hydrostatic mean |rho-rho0|/rho0"]):
        ax.set_xscale("log")
        ax.set_xlabel("cost: GPU s per simulated s (dam break)")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Error against cost\n" + stamp, fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "trade.png"), dpi=110)
    plt.close(fig)


def solver_name(solver):
    return SOLVERS[solver] if 0 <= solver < len(SOLVERS) else str(solver)


def frame_section(d):
    """The frame series (what a user sees), the demo row and the quality floor per solver."""
    L = []
    rows = [r for r in d.get("frame", []) if r["preset"] != "demo"]
    demo = [r for r in d.get("frame", []) if r["preset"] == "demo"]
    L.append("## Frame rate and real time\n")
    if rows:
        r0 = rows[0]
        L.append("What a user sees: a dam break (a block of N particles at the left of the tank, "
                 "0.8 of its height; the tank is 1800 x 900 px at N = 16384, scaled by "
                 "sqrt(N / 16384)) drawn in the %dx%d window, in the real main loop: vsync off, no "
                 "frame cap, %d physics ticks per second, the node's default frame budget (at "
                 "most %d ticks and %g ms of simulation per rendered frame; ticks past it are "
                 "skipped, so the fluid runs slower than real time when the simulation does not "
                 "fit). About %.0f s of wall time after a warm-up: FPS = rendered frames / wall "
                 "s; fluid s per wall s = simulated time / wall time (1 = real time); "
                 "drawing-only FPS = the same scene paused; simulation share = 1 - FPS / "
                 "drawing-only FPS. ms per substep from GPU timestamps.\n" % (
                     r0["window"][0], r0["window"][1], r0["tick_hz"], r0["max_ticks_per_frame"],
                     r0["frame_budget_ms"], r0["wall_s"]))
        L.append("| N | preset (solver) | FPS | fluid s per wall s | drawing-only FPS | "
                 "simulation share | ms per substep | substeps per frame | dispatches per "
                 "substep | backend |")
        L.append("|---:|---|---:|---:|---:|---:|---:|---:|---:|---|")
        for r in rows:
            L.append("| %d | %s (%s) | %.1f | %.3f | %.1f | %.0f%% | %s | %d | %.1f | %s |" % (
                r["particles"], r["preset"], solver_name(r["solver"]), r["fps"],
                r["fluid_per_wall"], r["fps_paused"], 100.0 * r["sim_share"],
                "%.2f" % r["step_ms"] if r["step_ms"] > 0 else "n/a", r["substeps"],
                r["dispatches_per_substep"], r["backend"]))
        L.append("")
    for r in demo:
        L.append("The demo scene (res://demo/dam_break_2d.tscn, %d particles, %s solver, %s "
                 "backend), measured the same way: %.1f FPS, %.3f fluid s per wall s.\n" % (
                     r["particles"], solver_name(r["solver"]), r["backend"], r["fps"],
                     r["fluid_per_wall"]))
    L.append("The quality floor, from the dam break and hydrostatic tank below (SI water, one "
             "frame = 1/60 s):\n")
    L.append("| setting | solver | time step (s) | substeps per frame | iterations | front RMS "
             "(Z) | hydrostatic mean density deviation | max | rejected steps |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for row in d["trade"]:
        st, db, hy = row["setting"], row["dam_break"], row["hydrostatic"]
        solver = st.get("solver", 0)
        if st["label"] != "baseline" and solver == 0:
            continue
        L.append("| %s | %s | 1/%.0f | %d | %s | %.3f | %.4f | %.4f | %d |" % (
            st["label"], solver_name(solver), 1.0 / db["time_step"], db["substeps"],
            st.get("iterations", "") if solver == 1 else "", db["rms_z"],
            hy["density_error_mean"], hy["density_error_max"], db["rejected"] + hy["rejected"]))
    L.append("")
    L.extend("- " + s for s in frame_sentences(d))
    L.append("")
    return L


def frame_sentences(d):
    out = []
    by = {(r["n"], r["preset"]): r for r in d.get("frame", [])}
    for n in sorted({r["n"] for r in d.get("frame", []) if r["preset"] != "demo"}):
        w, rt = by.get((n, "water")), by.get((n, "realtime"))
        if w and rt:
            out.append("At N = %d the realtime preset runs %.3f fluid s per wall s at %.1f FPS, "
                       "the water preset %.3f at %.1f FPS (the simulation takes %.0f%% and %.0f%% "
                       "of the frame)." % (
                           rt["particles"], rt["fluid_per_wall"], rt["fps"], w["fluid_per_wall"],
                           w["fps"], 100.0 * rt["sim_share"], 100.0 * w["sim_share"]))
    return out


def markdown(d, min_n):
    L = []
    stamp = device_line(d)
    L.append("# Benchmarks and validation (2D)\n")
    L.append("Measured in one run by `make bench` (bench/validate_2d.gd, bench/report.py). %s. "
             "Suite wall clock %.0f s.%s\n" % (stamp, d["wall_s"],
                                             " SMOKE RUN: tiny N, not real numbers." if d["smoke"] else ""))
    L.extend(frame_section(d))
    L.append("GPU times are device timestamps, CPU times the wall clock (the CPU solver uses every "
             "core); each is the median of a few frames of one substep.\n")

    L.append("## Speed\n")
    L.append("ms per substep (particle-steps per second), water preset, a square block of N "
             "particles. Every series is measured up to N = 65536; past that it stops when its next "
             "size would pass 2 s per substep, the sweep budget is spent or the backend's particle "
             "limit is reached.\n")
    sers = series(d)
    names = list(sers)
    ns = sorted({r["particles"] for r in d["speed"]})
    L.append("| N | " + " | ".join(names) + " |")
    L.append("|---:|" + "---:|" * len(names))
    for n in ns:
        cells = []
        for name in names:
            ms = dict(sers[name]).get(n)
            cells.append("%.2f (%.3g/s)" % (ms, n * 1000.0 / ms) if ms else "")
        L.append("| %d | %s |" % (n, " | ".join(cells)))
    L.append("")
    L.append("Fitted log-log slope of ms per substep against N (least squares over N >= %d, "
             "where the work rather than the dispatch overhead dominates; 1 = linear, 2 = "
             "quadratic):\n" % min_n)
    L.append("| series | slope | N range |")
    L.append("|---|---:|---|")
    slopes = {}
    for name, pts in sers.items():
        s, used = fitted(pts, min_n)
        slopes[name] = s
        L.append("| %s | %.2f | %d-%d |" % (name, s, used[0][0], used[-1][0]))
    L.append("\n![speed](speed.png)\n")

    L.append("## Feature costs\n")
    feats = d["features"]
    n_feat = feats[0]["particles"] if feats else 0
    L.append("At N = %d, hash search, ratios to the water preset measured in the same run.\n" % n_feat)
    L.append("| backend | case | ms per substep | ratio | ms per frame |")
    L.append("|---|---|---:|---:|---:|")
    ratios = {}
    for backend in ["gpu", "cpu"]:
        rows = [r for r in feats if r["backend"] == backend]
        if not rows:
            continue
        base = rows[0]["ms_per_step"]
        for r in rows:
            ratio = r["ms_per_step"] / base if base > 0 else float("nan")
            ratios[(backend, r["case"])] = ratio
            L.append("| %s | %s | %.2f | %.2f | %.2f |" % (
                backend, r["case"], r["ms_per_step"], ratio, r["ms_per_frame"]))
    L.append("")

    L.append("## Dam break against Martin & Moyce (1952)\n")
    L.append("Water column a = 1 m wide, 2a high, against the left wall of a tank 8a long "
             "(g = 9.81 m/s^2; lengths are given to the node in cm, which is the px water preset "
             "exactly, because the node clamps smoothing_radius >= 1 and target_density <= 10). "
             "Front: the largest x among particles within 3 spacings of the floor (airborne "
             "droplets excluded), plus half a spacing. Compared with %s, at the experiment's "
             "points with Z < 7.5 inside the simulated time, by linear interpolation of the "
             "per-frame front.\n" % MM_REF)
    L.append("| setting | N | RMS of Z | points | max Z | rejected steps |")
    L.append("|---|---:|---:|---:|---:|---:|")
    for row in d["trade"]:
        db = row["dam_break"]
        L.append("| %s | %d | %.3f | %d | %.2f | %d |" % (
            row["setting"]["label"], db["particles"], db["rms_z"], db["compared"], max(db["Z"]),
            db["rejected"]))
    L.append("\n![dam break](dam_break.png)\n")

    L.append("## Hydrostatic tank\n")
    hy0 = d["trade"][0]["hydrostatic"]
    L.append("A 1 m deep column filling a 2 m wide tank, started at rest and settled for %.1f s "
             "simulated. Interior: particles at least one smoothing radius from the walls, the "
             "floor and the free surface (the topmost particle). Pressure P = k (rho - rho0).\n"
             % hy0["settle_s"])
    L.append("| setting | N | interior | max error | mean error | dP/d(depth) / (m g) | "
             "dP/d(depth) / (rho0 g) | mean speed (m/s) | max speed (m/s) |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for row in d["trade"]:
        hy = row["hydrostatic"]
        L.append("| %s | %d | %d | %.4f | %.4f | %.3f | %.5f | %.3f | %.3f |" % (
            row["setting"]["label"], hy["particles"], hy["interior"], hy["density_error_max"],
            hy["density_error_mean"], hy["slope_over_m_g"], hy["slope_over_rho0_g"],
            hy["mean_speed"] / 100.0, hy["max_speed"] / 100.0))
    L.append("")
    L.append("The seed's pressure force, sum_j (P_i + P_j)/2 grad W_ij divided by rho_i, has no "
             "m_j/rho_j factor: in the continuum limit it is n grad P / (2 rho) = grad P / (2 m) "
             "(n the number density), so gravity is balanced at dP/d(depth) = 2 m g per particle "
             "(m g if one ignores the symmetric average), not the continuum rho0 g. The two "
             "predictions differ by the factor rho0, which depends on the length unit (here cm, "
             "rho0 = 0.026 per cm^2), so only the ratio measured/prediction means something. "
             "The near pressure k_near rho_near also carries part of the weight and is not in "
             "P. Baseline measured slope of k (rho - rho0): %.2f x m g, %.1f x rho0 g (residual "
             "motion: mean speed %.3f m/s after %.1f s); neither prediction holds closely, the "
             "per-particle form (m g) is the nearer.\n" % (
                 hy0["slope_over_m_g"], hy0["slope_over_rho0_g"], hy0["mean_speed"] / 100.0,
                 hy0["settle_s"]))
    L.append("![hydrostatic](hydrostatic.png)\n")

    L.append("## GPU (f32) against the f64 CPU reference\n")
    dv = d["divergence"]
    L.append("Twin dam breaks (N = %d, spacing %.3f m, one substep per step) from the same spawn; "
             "after K substeps:\n" % (dv["particles"], dv["spacing_m"]))
    L.append("| K | max position difference (m) | mean position difference (m) | "
             "mean abs density difference / rho0 |")
    L.append("|---:|---:|---:|---:|")
    for r in dv["rows"]:
        L.append("| %d | %.3g | %.3g | %.3g |" % (
            r["K"], r["max_position_m"], r["mean_position_m"], r["mean_density_rel"]))
    L.append("")

    L.append("## Cost against error\n")
    L.append("One frame is 1/60 s: substeps = (1/60) / time step. Cost from the dam break "
             "(GPU timestamps).\n")
    L.append("| setting | N | substeps | ms per substep | GPU s per simulated s | front RMS | "
             "density error mean | density error max |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|")
    for row in d["trade"]:
        db, hy = row["dam_break"], row["hydrostatic"]
        L.append("| %s | %d | %d | %.2f | %.2f | %.3f | %.4f | %.4f |" % (
            row["setting"]["label"], db["particles"], db["substeps"], db["ms_per_step"],
            db["ms_per_sim_s"] / 1000.0, db["rms_z"], hy["density_error_mean"],
            hy["density_error_max"]))
    L.append("\n![trade](trade.png)\n")
    L.append("What the numbers say:\n")
    L.extend("- " + s for s in sentences(d, slopes, ratios))
    L.append("")
    return "\n".join(L)


def sentences(d, slopes, ratios):
    out = []
    rows = {r["setting"]["label"]: r for r in d["trade"]}
    base = rows.get("baseline")
    if base is None:
        return out

    def cmp(label, what):
        r = rows.get(label)
        if r is None:
            return
        c = r["dam_break"]["ms_per_sim_s"] / base["dam_break"]["ms_per_sim_s"]
        out.append("%s multiplies the cost per simulated second by %.2f and changes the front "
                   "RMS from %.3f to %.3f and the hydrostatic mean density error from %.4f to "
                   "%.4f." % (what, c, base["dam_break"]["rms_z"], r["dam_break"]["rms_z"],
                              base["hydrostatic"]["density_error_mean"],
                              r["hydrostatic"]["density_error_mean"]))

    cmp("dt 1/2400", "Halving the time step (1/1200 to 1/2400 s)")
    cmp("dt 1/600", "Doubling the time step (1/1200 to 1/600 s)")
    cmp("spacing 0.045 m", "Finer particles (spacing 0.064 to 0.045 m, about 2x N)")
    cmp("spacing 0.032 m", "Finer particles (spacing 0.064 to 0.032 m, about 4x N)")
    cmp("k 0.25x", "A softer fluid (k / 4)")
    cmp("k 4x", "A stiffer fluid (4 k)")
    cmp("realtime it 3", "The position-based solver (1/120 s steps, 2 per frame, 3 iterations)")
    cmp("realtime it 6", "The position-based solver with 6 iterations")
    for name in ["gpu hash", "gpu brute", "cpu hash", "cpu brute"]:
        if name in slopes and math.isfinite(slopes[name]):
            out.append("%s scales as N^%.2f." % (name, slopes[name]))
    for key, label in [(("gpu", "viscosity off"), "Turning viscosity off"),
                       (("gpu", "near pressure off"), "Turning near pressure off")]:
        if key in ratios:
            out.append("%s changes the GPU cost per substep by a factor %.2f." % (label, ratios[key]))
    return out


def finite_numbers(x):
    if isinstance(x, bool):
        return True
    if isinstance(x, (int, float)):
        return math.isfinite(x)
    if isinstance(x, dict):
        return all(finite_numbers(v) for v in x.values())
    if isinstance(x, list):
        return all(finite_numbers(v) for v in x)
    return True


def check(out_dir):
    results = []

    def ok(name, cond):
        results.append(bool(cond))
        print("bench check %s: %s" % ("ok  " if cond else "FAIL", name))

    d = None
    try:
        with open(os.path.join(out_dir, "benchmarks.json")) as f:
            d = json.load(f)
        ok("benchmarks.json parses", True)
    except Exception as e:  # noqa: BLE001
        ok("benchmarks.json parses (%s)" % e, False)
    if d is not None:
        ok("benchmarks.json has %s" % ", ".join(KEYS), all(k in d for k in KEYS))
        ok("benchmarks.json numbers are finite", finite_numbers(d))
        ok("speed rows measured (ms > 0)",
           d.get("speed") and all(r["ms_per_step"] > 0 for r in d["speed"]))
        ok("dam break compared with the experiment",
           d.get("trade") and all(r["dam_break"]["compared"] > 0 for r in d["trade"]))
        frame = d.get("frame") or []
        ok("frame series has the water, realtime and demo rows",
           {"water", "realtime", "demo"} <= {r.get("preset") for r in frame})
        ok("frame series numbers are finite, frames and fluid time measured",
           frame and all(
               all(isinstance(r.get(k), (int, float)) and math.isfinite(r[k])
                   for k in FRAME_NUMBERS) and r["fps"] > 0 and r["fluid_per_wall"] > 0
               and (r["preset"] == "demo" or (math.isfinite(r.get("fps_paused", float("nan")))
                                              and r["fps_paused"] > 0))
               for r in frame))
        ok("trade table has a position-based row",
           any(r["setting"].get("solver", 0) == 1 for r in d.get("trade", [])))
    for p in PLOTS:
        path = os.path.join(out_dir, p)
        ok("%s exists and is non-empty" % p, os.path.isfile(path) and os.path.getsize(path) > 0)
    md = ""
    try:
        with open(os.path.join(out_dir, "benchmarks.md")) as f:
            md = f.read()
    except OSError:
        pass
    for section in ["## Frame rate and real time", "## Speed", "## Feature costs", "## Dam break",
                    "## Hydrostatic tank", "## GPU (f32)", "## Cost against error"]:
        ok("benchmarks.md has '%s' with a table" % section,
           section in md and "|---" in md.split(section, 1)[1])
    passed = sum(results)
    failed = len(results) - passed
    print("bench: %d passed, %d failed" % (passed, failed))
    return passed, failed


def main():
    args = sys.argv[1:]
    if args and args[0] == "--check":
        passed, failed = check(args[1])
        results = os.environ.get("SPH_RESULTS_FILE")
        if results:
            with open(results, "a") as f:
                f.write("bench %d %d\n" % (passed, failed))
        sys.exit(1 if failed else 0)
    out_dir = args[0]
    with open(os.path.join(out_dir, "benchmarks.json")) as f:
        d = json.load(f)
    min_n = 2048 if d["smoke"] else 8192
    plots(d, out_dir, min_n)
    with open(os.path.join(out_dir, "benchmarks.md"), "w") as f:
        f.write(markdown(d, min_n))
    print("wrote %s/benchmarks.md and %s" % (out_dir, ", ".join(PLOTS)))


if __name__ == "__main__":
    main()
