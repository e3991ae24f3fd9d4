"""The 3D section of benchmarks.md (bench/report.py): tables and plots of bench/validate_3d.gd's
raw numbers (benchmarks_3d.json), and their checks for `report.py --check`."""
import os

from report_common import (FRAME_COLUMNS, check_json, check_plots, check_sections, device_line,
                           fitted, frame_cells, pass_table, save, series, slope_min_n, solver_name)

JSON = "benchmarks_3d.json"
PLOTS = ["speed_3d.png", "column_3d.png"]
KEYS = ["device", "date", "frame", "speed", "divergence", "column", "column_planar", "experiment",
        "wall_s"]
SECTIONS = ["## 3D: frame rate and real time", "## 3D: speed",
            "## 3D: GPU (f32) against the f64 CPU", "## 3D: one column deep against the 2D node"]
FRAME_NUMBERS = ["fps", "fluid_per_wall", "fps_paused", "sim_share", "step_ms", "substeps"]
SERIES = ["gpu hash", "cpu hash", "gpu brute"]


def plots(d3, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stamp = device_line(d3)
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for name, pts in series(d3).items():
        slope, used = fitted(pts, slope_min_n(d3))
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-",
                  label="%s (slope %.2f over N %d-%d)" % (name, slope, used[0][0], used[-1][0]))
    save(plt, fig, ax, os.path.join(out_dir, "speed_3d.png"), "N (particles)", "ms per substep",
         "Speed in 3D, water preset cube\n" + stamp, grid_which="both")

    c, flat = d3["column"], d3.get("column_planar")
    fig, ax = plt.subplots(figsize=(8, 5.5))
    ax.plot(c["t"], c["front_2d_m"], "k--", label="2D node (N=%d)" % c["particles_2d"])
    ax.plot(c["t"], c["front_3d_m"], label="3D node, one spacing deep (N=%d)" % c["particles_3d"])
    if flat:
        ax.plot(flat["t"], flat["front_3d_m"], ":",
                label="3D node, %g spacings deep (held in the plane)" % flat["depth_spacings"])
    save(plt, fig, ax, os.path.join(out_dir, "column_3d.png"), "t (s)", "surge front (m)",
         "Dam break, spacing %g m, one column deep in 3D against 2D\n%s" % (c["spacing_m"], stamp))


def markdown(d3):
    L = ["# 3D\n"]
    L.append("Measured in one run by bench/validate_3d.gd (after validate_2d.gd in `make bench`). "
             "%s. Suite wall clock %.0f s.%s Units: metres, seconds; spacing %g m (the 3D "
             "presets').\n" % (device_line(d3), d3["wall_s"],
                               " SMOKE RUN: tiny N, not real numbers." if d3["smoke"] else "",
                               d3["spacing_m"]))
    L.extend(frame_section(d3))
    L.extend(speed_section(d3))
    L.extend(divergence_section(d3))
    L.extend(column_section(d3))
    return "\n".join(L)


def frame_section(d3):
    L = ["## 3D: frame rate and real time\n"]
    rows = d3["frame"]
    if rows:
        r0 = rows[0]
        L.append("A rendered 3D dam break (realtime preset: position-based, %d iterations, %d "
                 "steps of 1/120 s per frame): a block of N particles at the left of the tank, "
                 "0.8 of its height and its full depth; the tank is 1.6 x 1.0 x 0.6 m at N = "
                 "16384, scaled by cbrt(N / 16384); the node's spheres (%g m radius, casting "
                 "shadows where a light makes them), a Camera3D in front of the tank and a "
                 "directional light %s, in the %dx%d window; vsync off, no frame cap, %d physics "
                 "ticks per second, the node's default frame budget (at most %d ticks and %g ms "
                 "of simulation per rendered frame; ticks past it are skipped). Measured as in "
                 "the 2D frame series (bench/frame.gd): about %.0f s of wall time after a "
                 "warm-up, and at least %d frames; drawing-only FPS = the same scene paused; "
                 "simulation share = 1 - FPS / drawing-only FPS.\n" % (
                     r0["iterations"], r0["substeps"], r0["particle_size_m"],
                     "with shadows" if r0.get("shadows") else "without shadows (its default)",
                     r0["window"][0], r0["window"][1], r0["tick_hz"], r0["max_ticks_per_frame"],
                     r0["frame_budget_ms"], r0["wall_s"], r0.get("min_frames", 0)))
    L.append("| N | tank (m) | %s | skipped ticks | backend |" % FRAME_COLUMNS)
    L.append("|---:|---|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in rows:
        L.append("| %d | %s | %s | %d | %s |" % (
            r["particles"], " x ".join("%.2f" % x for x in r["tank_m"]), frame_cells(r),
            r["skipped_ticks"], r["backend"]))
    L.append("")
    L.extend(pass_table(rows))
    for r in rows:
        line = ("At N = %d the fluid runs %.3f s per wall s at %.1f FPS; drawing alone runs at "
                "%.1f FPS" % (r["particles"], r["fluid_per_wall"], r["fps"], r["fps_paused"]))
        if 0 <= r["sim_share"] < 0.5:
            line += (", so drawing the particles, not simulating them, takes most of the frame "
                     "(the simulation %.0f%%)" % (100.0 * r["sim_share"]))
        elif r["sim_share"] >= 0.5:
            line += ", so the simulation takes %.0f%% of the frame" % (100.0 * r["sim_share"])
        L.append("- " + line + ".")
    if rows:
        L.append("")
    return L


def speed_section(d3):
    L = ["## 3D: speed\n"]
    L.append("ms per substep (particle-steps per second), water preset (force solver), a cube of "
             "N particles; GPU times from device timestamps, CPU times the wall clock (the f64 "
             "solver on every core), the median of a few frames of one substep. N doubles from "
             "1024 until the next size would pass 1 s per substep or the series' largest N; "
             "slopes of log(ms) on log(N) from N = %d up.\n" % slope_min_n(d3))
    by = series(d3)
    names = [n for n in SERIES if n in by] + [n for n in by if n not in SERIES]
    sizes = sorted({n for pts in by.values() for n, _ in pts})
    L.append("| N | " + " | ".join(names) + " |")
    L.append("|---:|" + "---:|" * len(names))
    cells = {(name, n): ms for name in names for n, ms in by[name]}
    for n in sizes:
        row = []
        for name in names:
            ms = cells.get((name, n))
            row.append("%.2f (%.3g)" % (ms, n * 1000.0 / ms) if ms else "")
        L.append("| %d | %s |" % (n, " | ".join(row)))
    L.append("")
    L.append("| series | slope | over N |")
    L.append("|---|---:|---|")
    for name in names:
        slope, used = fitted(by[name], slope_min_n(d3))
        L.append("| %s | %.2f | %d-%d |" % (name, slope, used[0][0], used[-1][0]))
    L.append("\n![speed 3D](speed_3d.png)\n")
    return L


def divergence_section(d3):
    L = ["## 3D: GPU (f32) against the f64 CPU\n"]
    L.append("Twin 3D dam breaks (a 10 x 10 x 10 column at %g m, one substep per step) from the "
             "same spawn on the GPU and on the f64 CPU reference; after K substeps: the "
             "position difference per particle, and the relative differences of the mean "
             "density, the kinetic energy and the front (largest x within 3 spacings of the "
             "floor), and the distance between the centres of mass.\n" % d3["spacing_m"])
    L.append("| preset (solver) | N | K | simulated s | max position diff (m) | mean position diff "
             "(m) | mean density | centre of mass (m) | kinetic energy | front |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for s in d3["divergence"]["solvers"]:
        for r in s["rows"]:
            L.append("| %s (%s) | %d | %d | %.4g | %.3g | %.3g | %.2e | %.3g | %.2e | %.2e |" % (
                s["preset"], solver_name(s["solver"]), s["particles"], r["K"], r["simulated_s"],
                r["max_position_m"], r["mean_position_m"], r["density_rel"], r["com_m"],
                r["kinetic_rel"], r["front_rel"]))
    L.append("")
    return L


def column_section(d3):
    c, flat = d3["column"], d3.get("column_planar")
    L = ["## 3D: one column deep against the 2D node\n"]
    L.append("The dam break of the 2D section (a column 1 m wide and 2 m high, tank 8 m long) at "
             "spacing %g m with the realtime settings (position-based, %d iterations, %d steps "
             "of 1/%.0f s per frame, h = %g m, g = 9.8 m/s^2, spawn jitter %g m): in the 3D node "
             "in a tank one spacing deep (%d layer of particles, N = %d), and in the 2D node in "
             "cm (N = %d). Each node's rest density is its own kernel's sum over the spawn's "
             "square lattice (the 3D kernel over one plane), so each starts at rest, and the "
             "position-based density constraint is then the same function of the positions in "
             "both while the particles stay in one plane; the viscosity is set from each "
             "kernel's lattice sum to relax relative velocities at the same %.1f/s. The tank's "
             "walls count as empty space in both (wall_fill 0: as water at rest, the 3D tank's "
             "front and back walls would stand for more layers). A second 3D "
             "run holds the layer in its plane (the tank %g spacings deep): the same flow in "
             "the 3D pipeline. Reported, not asserted.\n" % (
                 c["spacing_m"], c["iterations"], c["substeps"], 1.0 / c["time_step"],
                 c["smoothing_radius_m"], c["jitter_m"], c["layers_3d"], c["particles_3d"],
                 c["particles_2d"], c["viscous_rate"],
                 flat["depth_spacings"] if flat else float("nan")))
    head = "| t (s) | 2D front (m) | 3D, one spacing deep (m) | 3D - 2D (m) |"
    rule = "|---:|---:|---:|---:|"
    if flat:
        head += " 3D, held in the plane (m) | held - 2D (m) |"
        rule += "---:|---:|"
    L.extend([head, rule])
    t = c["t"]
    step = max(1, len(t) // 12)
    picks = list(range(0, len(t), step))
    if picks[-1] != len(t) - 1:
        picks.append(len(t) - 1)
    for i in picks:
        z2, z3 = c["front_2d_m"][i], c["front_3d_m"][i]
        line = "| %.3f | %.3f | %.3f | %+.3f |" % (t[i], z2, z3, z3 - z2)
        if flat:
            zf = flat["front_3d_m"][i]
            line += " %.3f | %+.3f |" % (zf, zf - flat["front_2d_m"][i])
        L.append(line)
    L.append("")
    L.append("| 3D tank depth (spacings) | front max diff (m) | RMS diff (m) | diff at t = %.2f s "
             "(m) | of the 2D front's travel | front RMS of Z, 3D | front RMS of Z, 2D | "
             "particles off the plane (> s/4) | off-plane RMS (m) | rejected steps 3D, 2D |"
             % t[-1])
    L.append("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in [c] + ([flat] if flat else []):
        L.append("| %g | %.3f | %.3f | %+.3f | %+.1f%% | %.3f | %.3f | %.0f%% | %.4f | %d, %d |" % (
            r["depth_spacings"], r["max_diff_m"], r["rms_diff_m"], r["final_diff_m"],
            100.0 * r["final_diff_rel"], r["rms_z_3d"], r["rms_z_2d"],
            100.0 * r["off_plane_fraction"], r["off_plane_rms_m"], r["rejected"][0],
            r["rejected"][1]))
    L.append("")
    L.append("Front RMS of Z: against Martin & Moyce (1952) in T = t sqrt(2g/a), Z = z/a (a = "
             "%.3f m in 3D, %.3f m in 2D; %d and %d points).\n" % (
                 c["a_m"][0], c["a_m"][1], c["compared_3d"], c["compared_2d"]))
    L.extend("- " + x for x in column_sentences(c, flat))
    L.append("")
    L.append("![one column](column_3d.png)\n")
    return L


def column_sentences(c, flat):
    out = []
    t = c["t"][-1]
    out.append("One spacing deep, the 3D front is %+.3f m from the 2D one at t = %.2f s (%+.1f%% "
               "of the 2D front's travel; max %.3f m), and %.0f%% of the particles end more than "
               "a quarter spacing off the layer's plane (RMS %.4f m, the walls are %.4f m from "
               "it)." % (c["final_diff_m"], t, 100.0 * c["final_diff_rel"], c["max_diff_m"],
                         100.0 * c["off_plane_fraction"], c["off_plane_rms_m"],
                         0.5 * c["spacing_m"] * c["depth_spacings"]))
    if flat:
        out.append("Held in the plane (%g spacings deep), the 3D front is %+.3f m from the 2D one "
                   "(%+.1f%%; max %.3f m)." % (
                       flat["depth_spacings"], flat["final_diff_m"],
                       100.0 * flat["final_diff_rel"], flat["max_diff_m"]))
        if abs(flat["final_diff_rel"]) < 0.02 < abs(c["final_diff_rel"]) \
                and c["off_plane_fraction"] > 0.5 > flat["off_plane_fraction"]:
            out.append("So the 3D pipeline gives the 2D flow, and the difference one spacing deep "
                       "is the third dimension itself, not the kernels: the layer leaves its "
                       "plane (the particles spread in z towards the two walls, a spacing apart, "
                       "and the density constraint measures their distances in 3D), so it packs "
                       "closer in x and y and the surge is slower.")
    return out


def check(out_dir, md, ok):
    """The checks of the 3D outputs in out_dir (`ok(name, condition)` counts each)."""
    d3 = check_json(out_dir, JSON, KEYS, ok)
    if d3 is not None:
        frame = d3.get("frame") or []
        ok("3D frame series measured (fps, fluid time, drawing-only fps > 0)",
           frame and all(all(isinstance(r.get(k), (int, float)) for k in FRAME_NUMBERS)
                         and r["fps"] > 0 and r["fluid_per_wall"] > 0 and r["fps_paused"] > 0
                         for r in frame))
        by = series(d3) if d3.get("speed") else {}
        ok("3D speed: every row measured (ms > 0) and each of %s has 2+ sizes" % ", ".join(SERIES),
           d3.get("speed") and all(r["ms_per_step"] > 0 for r in d3["speed"])
           and all(len(by.get(s, [])) >= 2 for s in SERIES))
        div = (d3.get("divergence") or {}).get("solvers") or []
        ok("3D GPU vs CPU: both solvers, rows of both backends",
           len(div) == 2 and all(s["rows"] and s["backends"][1] == "cpu" for s in div))
        for key in ["column", "column_planar"]:
            c = d3.get(key) or {}
            ok("3D %s: one layer, fronts of both nodes on the same frames" % key,
               c.get("layers_3d") == 1 and len(c.get("t", [])) > 1
               and len(c["t"]) == len(c.get("front_3d_m", [])) == len(c.get("front_2d_m", [])))
    check_plots(out_dir, PLOTS, ok)
    check_sections(md, SECTIONS, ok)
