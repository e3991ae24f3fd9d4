#!/usr/bin/env python3
"""Turns the raw numbers of bench/validate_2d.gd (benchmarks.json) and bench/validate_3d.gd
(benchmarks_3d.json, its "3D" section: bench/report_3d.py) into benchmarks.md and PNG plots
beside it. Every figure and table names the device, N and the date of the run.

    report.py DIR            read DIR/benchmarks.json (and DIR/benchmarks_3d.json where there is
                             one), write DIR/benchmarks.md and DIR/*.png
    report.py --check DIR    verify those outputs are well formed (the 3D ones included); prints
                             `bench: N passed, N failed`
"""
import json
import math
import os
import sys

import report_3d
from report_common import (FRAME_COLUMNS, check_json, check_plots, check_sections, device_line,
                           fitted, frame_cells, load, pass_table, save, series, slope_min_n,
                           solver_name)

MM_REF = (
    "J. C. Martin and W. J. Moyce (1952), An experimental study of the collapse of liquid "
    "columns on a rigid horizontal plane, Phil. Trans. R. Soc. Lond. A 244, 312-324, Fig. 3, "
    "n^2 = 2 (points as digitised in PySPH's dam-break validation data)"
)
PLOTS = ["speed.png", "dam_break.png", "hydrostatic.png", "trade.png"]
KEYS = ["device", "date", "frame", "speed", "features", "trade", "divergence", "experiment",
        "wall_s"]
# Required when the run is not a smoke run (the smoke run has it too, at the coarsest resolution).
FULL_KEYS = ["convergence"]
CONVERGENCE_ACROSS = [10, 20, 40, 80]
CONVERGENCE_NUMBERS = ["across", "particles", "spacing_m", "rms_z", "rms_rel", "compressibility",
                       "ms_per_sim_s", "wall_s_per_sim_s"]
FRAME_NUMBERS = ["fps", "fluid_per_wall", "step_ms", "substeps", "dispatches_per_substep"]
HYDRO_NUMBERS = ["density_offset", "compressibility", "density_residual_rms", "column_depth_m"]
PRESSURE_NUMBERS = ["pressure_slope", "predicted_slope", "slope_ratio", "pressure_accel_over_g"]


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
    widths = sorted({round(r["dam_break"].get("a_m", 1.0), 3) for r in d["trade"]})
    save(plt, fig, ax, os.path.join(out_dir, "dam_break.png"), "T = t sqrt(2g/a)",
         "Z = z/a (surge front)", "Dam break, a = spawned column width (%s m), tank 8 m\n"
         % ", ".join("%g" % w for w in widths) + stamp, legend_size=7)

    base = d["trade"][0]["hydrostatic"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    ax = axes[0]
    top = max(base["depth"]) if base["depth"] else 1.0
    if base.get("pressure_applicable") and base["pressure"]:
        ax.plot(base["depth"], base["pressure"], ".", ms=3,
                label="measured P + Pn, N=%d" % base["particles"])
        ax.plot([0, top], [base["pressure_intercept"],
                           base["pressure_intercept"] + top * base["pressure_slope"]], "b-",
                label="fit (slope %.3g)" % base["pressure_slope"])
        ax.plot([0, top], [base["pressure_intercept"],
                           base["pressure_intercept"] + top * base["predicted_slope"]], "r--",
                label="model's balance (slope %.3g)" % base["predicted_slope"])
    ax.set_xlabel("depth below the free surface (m)")
    ax.set_ylabel("P + Pn = k (rho - rho0) + kn rho_near (model units)")
    ax.set_title("baseline, interior particles", fontsize=8)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax = axes[1]
    for row in d["trade"]:
        hy, label = row["hydrostatic"], row["setting"]["label"]
        if label != "baseline" and row["setting"].get("solver", 0) == 0 and \
                not label.startswith("k "):
            continue
        if not hy.get("density_rel"):
            continue
        pts = ax.plot(hy["depth"], hy["density_rel"], ".", ms=2)
        ax.plot([0, hy["column_depth_m"]], [hy["density_top_rel"], hy["density_bottom_rel"]], "-",
                color=pts[0].get_color(),
                label="%s: offset %+.4f, top to bottom %.4f" % (
                    label, hy["density_offset"], hy["compressibility"]))
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("depth below the free surface (m)")
    ax.set_ylabel("rho / rho0 - 1")
    ax.set_title("interior density against depth, with the line fitted", fontsize=8)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    fig.suptitle("Hydrostatic tank\n" + stamp, fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "hydrostatic.png"), dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for row in d["trade"]:
        db, hy = row["dam_break"], row["hydrostatic"]
        cost = db["ms_per_sim_s"] / 1000.0
        axes[0].plot(cost, db["rms_z"], "o")
        axes[0].annotate(row["setting"]["label"], (cost, db["rms_z"]), fontsize=7)
        axes[1].plot(cost, hy["compressibility"], "o")
        axes[1].annotate(row["setting"]["label"], (cost, hy["compressibility"]), fontsize=7)
    for ax, label in zip(axes, ["dam-break front RMS (Z)",
                                "hydrostatic compressibility (rho_bottom - rho_top) / rho0"]):
        ax.set_xscale("log")
        ax.set_xlabel("cost: GPU s per simulated s (dam break)")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Error against cost\n" + stamp, fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "trade.png"), dpi=110)
    plt.close(fig)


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
        L.append("| N | preset (solver) | %s | dispatches per substep | backend |" % FRAME_COLUMNS)
        L.append("|---:|---|---:|---:|---:|---:|---:|---:|---:|---|")
        for r in rows:
            L.append("| %d | %s (%s) | %s | %.1f | %s |" % (
                r["particles"], r["preset"], solver_name(r["solver"]), frame_cells(r),
                r["dispatches_per_substep"], r["backend"]))
        L.append("")
    L.extend(pass_table(rows))
    for r in demo:
        L.append("The demo scene (res://demo/dam_break_2d.tscn, %d particles, %s solver, %s "
                 "backend), measured the same way: %.1f FPS, %.3f fluid s per wall s.\n" % (
                     r["particles"], solver_name(r["solver"]), r["backend"], r["fps"],
                     r["fluid_per_wall"]))
    L.append("The quality floor, from the dam break and hydrostatic tank below (SI water, one "
             "frame = 1/60 s). Density offset: the signed mean of (rho - rho0) / rho0 in the "
             "settled tank's interior; compressibility: (rho_bottom - rho_top) / rho0 of the "
             "1 m column, from a line fitted to density against depth.\n")
    L.append("| setting | solver | time step (s) | substeps per frame | iterations | front RMS "
             "(Z) | hydrostatic density offset | compressibility (top to bottom) | rejected "
             "steps |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for row in d["trade"]:
        st, db, hy = row["setting"], row["dam_break"], row["hydrostatic"]
        solver = st.get("solver", 0)
        if st["label"] != "baseline" and solver == 0:
            continue
        L.append("| %s | %s | 1/%.0f | %d | %s | %.3f | %+.4f | %.4f | %d |" % (
            st["label"], solver_name(solver), 1.0 / db["time_step"], db["substeps"],
            st.get("iterations", "") if solver == 1 else "", db["rms_z"],
            hy["density_offset"], hy["compressibility"], db["rejected"] + hy["rejected"]))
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
    L.append("Water spawned on a grid in a region 1 m wide and 2 m high against the left wall of "
             "a tank 8 m long (g = 9.81 m/s^2; lengths are given to the node in cm, which is the "
             "px water preset exactly, because the node clamps smoothing_radius >= 1 and "
             "target_density <= 10). The grid fits whole spacings, so the column's width a is "
             "measured from the spawned particles: max x - min x plus one spacing (the width the "
             "particles represent; at the 0.064 m spacing 15 columns, 0.96 m, plus the spawn jitter), and both Z = z/a and "
             "T = t sqrt(2g/a) use it. Front: the largest x among particles within 3 spacings "
             "of the floor (airborne droplets excluded), plus half a spacing; at T = 0 the "
             "spawned column's edge. Compared with %s, at the experiment's points with Z < "
             "(tank length)/a - 0.5 inside the simulated time, by linear interpolation of the "
             "per-frame front.\n" % MM_REF)
    L.append("| setting | N | a (m) | column height (m) | RMS of Z | points | max Z | rejected "
             "steps |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|")
    for row in d["trade"]:
        db = row["dam_break"]
        L.append("| %s | %d | %.3f | %.3f | %.3f | %d | %.2f | %d |" % (
            row["setting"]["label"], db["particles"], db["a_m"], db["column_height_m"],
            db["rms_z"], db["compared"], max(db["Z"]), db["rejected"]))
    L.append("\n![dam break](dam_break.png)\n")

    L.extend(hydrostatic_section(d))
    L.extend(convergence_section(d))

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
             "density offset | compressibility (top to bottom) |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|")
    for row in d["trade"]:
        db, hy = row["dam_break"], row["hydrostatic"]
        L.append("| %s | %d | %d | %.2f | %.2f | %.3f | %+.4f | %.4f |" % (
            row["setting"]["label"], db["particles"], db["substeps"], db["ms_per_step"],
            db["ms_per_sim_s"] / 1000.0, db["rms_z"], hy["density_offset"],
            hy["compressibility"]))
    L.append("\n![trade](trade.png)\n")
    L.append("What the numbers say:\n")
    L.extend("- " + s for s in sentences(d, slopes, ratios))
    L.append("")
    return "\n".join(L)


def set_name(name):
    """'forces', 'pbd:IT:HZ' or 'accurate' as words, with any ':NAME=VALUE' overrides."""
    overrides = [p for p in name.split(":") if "=" in p]
    parts = [p for p in name.split(":") if "=" not in p]
    words = set_words(parts)
    return "%s, %s" % (words, ", ".join(overrides)) if overrides else words


def set_words(parts):
    """The row set without its overrides as words."""
    if parts[0] == "accurate":
        return "accurate preset (its step scaled with the spacing from 0.064 m)"
    if parts[0] == "forces":
        if len(parts) == 1:
            return "water preset (Forces, 1/1200 s steps)"
        if parts[1] == "cfl":
            return "water preset (Forces, 1/1200 s at 0.064 m, scaled with the spacing)"
        return "water preset (Forces, 1/%s s steps)" % parts[1]
    it = parts[1] if len(parts) > 1 else "2"
    hz = parts[2] if len(parts) > 2 else "120"
    what = "realtime preset" if (it, hz) == ("2", "120") else "position-based"
    return "%s (PositionBased, %s iterations, 1/%s s steps)" % (what, it, hz)


def convergence_section(d):
    """The convergence table: the dam-break front and the hydrostatic compressibility against
    particles across the column, per row set, with the cost per simulated second."""
    conv = d.get("convergence")
    if not conv:
        return []
    L = ["## Convergence\n"]
    caps = ", ".join("%s up to %d across" % (set_name(k), v) for k, v in
                     conv.get("caps", {}).items() if v < 1000) or "none"
    L.append("The dam break above (the column 1 m wide and 2 m high, a = the spawned column's "
             "width) at n particles across the column, spacing = 1 m / n (N = 2 n^2), against "
             "Martin & Moyce (1952), n^2 = 2. Relative RMS: the RMS of Z over the mean Z of the "
             "experiment points compared (the accurate preset's target is under 5%% at 40 "
             "across). Compressibility: the hydrostatic tank above at the same setting (target "
             "under 1%%). Cost: GPU ms per simulated second of the dam break from timestamps, and "
             "wall s per simulated s of the whole dam break (with a position readback every "
             "frame). Caps: %s.\n" % caps)
    L.append("| row set | across | N | spacing (m) | RMS of Z | RMS / mean Z | points | "
             "compressibility | density offset | GPU s per simulated s | wall s per simulated s "
             "| rejected steps |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in conv["rows"]:
        L.append("| %s | %d | %d | %.4f | %.3f | %.1f%% | %d | %.2f%% | %+.2f%% | %s | %.2f | %d |"
                 % (set_name(r["set"]), r["across"], r["particles"], r["spacing_m"], r["rms_z"],
                    100.0 * r["rms_rel"], r["compared"], 100.0 * r["compressibility"],
                    100.0 * r["density_offset"],
                    "%.3f" % (r["ms_per_sim_s"] / 1000.0) if r["ms_per_sim_s"] > 0 else "n/a",
                    r["wall_s_per_sim_s"], r["rejected"]))
    L.append("")
    meets = [r for r in conv["rows"] if 0 <= r["rms_rel"] < 0.05
             and abs(r["compressibility"]) < 0.01]
    if meets:
        L.append("Rows within 5%% RMS of the mean Z and under 1%% compressibility: %s.\n" % "; ".join(
            "%s at %d across" % (set_name(r["set"]), r["across"]) for r in meets))
    else:
        L.append("No row is both within 5% RMS of the mean Z and under 1% compressibility.\n")
    found = convergence_sentences(conv["rows"])
    if found:
        L.append("What the numbers say:\n")
        L.extend("- " + x for x in found)
        L.append("")
    return L


def convergence_sentences(rows):
    out = []
    sets = []
    for r in rows:
        if r["set"] not in sets:
            sets.append(r["set"])
    for name in sets:
        mine = sorted((r for r in rows if r["set"] == name), key=lambda r: r["across"])
        if len(mine) < 2:
            continue
        out.append("%s: from %s across, the relative front RMS goes %s and the compressibility "
                   "%s; the GPU cost per simulated second %s s." % (
                       set_name(name), ", ".join(str(r["across"]) for r in mine),
                       ", ".join("%.1f%%" % (100.0 * r["rms_rel"]) for r in mine),
                       ", ".join("%.2f%%" % (100.0 * r["compressibility"]) for r in mine),
                       ", ".join("%.3f" % (r["ms_per_sim_s"] / 1000.0) for r in mine)))
        blown = [r for r in mine if abs(r["density_offset"]) > 0.05 and r["solver"] == 0]
        if blown:
            out.append("At %s across its density offset is %s (against %+.2f%% at %d across) and "
                       "the front far ahead of the experiment: the fixed time step is too long "
                       "for the finer spacing (the Courant number grows as 1 / spacing), not a "
                       "converged result." % (
                           ", ".join(str(r["across"]) for r in blown),
                           ", ".join("%+.1f%%" % (100.0 * r["density_offset"]) for r in blown),
                           100.0 * mine[0]["density_offset"], mine[0]["across"]))
    return out


def hydrostatic_section(d):
    """The hydrostatic tank: density offset, compressibility and residual per setting, then the
    force solver's pressure gradient against the model's own balance."""
    L = ["## Hydrostatic tank\n"]
    trade = d["trade"]
    hy0 = trade[0]["hydrostatic"]
    L.append("A 1 m deep column filling a 2 m wide tank, started at rest and settled for %.1f s "
             "simulated. Interior: particles at least one smoothing radius from the walls, the "
             "floor and the free surface (the topmost particle). The density is split in three: "
             "**offset**, the signed mean of (rho - rho0) / rho0 over the interior (a shift that "
             "is the same at every depth); **compressibility**, (rho_bottom - rho_top) / rho0, a "
             "straight line fitted to rho against depth over the interior and evaluated at the "
             "free surface and at the floor (what the column's own weight compresses); and the "
             "**residual**, the RMS of rho about that line / rho0 (particle noise). For the force "
             "solver, -mean(Pn) / (k rho0) is the offset at which the mean pressure P = k (rho - "
             "rho0) cancels the mean near pressure Pn = kn rho_near.\n" % hy0["settle_s"])
    L.append("| setting | solver | N | interior | column depth (m) | offset | -mean(Pn) / (k rho0) "
             "| compressibility | residual | mean speed (m/s) | max speed (m/s) |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for row in trade:
        hy = row["hydrostatic"]
        near = hy.get("offset_from_near")
        L.append("| %s | %s | %d | %d | %.3f | %+.4f | %s | %.4f | %.4f | %.3f | %.3f |" % (
            row["setting"]["label"], solver_name(row["setting"].get("solver", 0)),
            hy["particles"], hy["interior"], hy["column_depth_m"], hy["density_offset"],
            "%+.4f" % near if near is not None else "n/a", hy["compressibility"],
            hy["density_residual_rms"], hy["mean_speed"] / 100.0, hy["max_speed"] / 100.0))
    L.append("")
    L.append("The pressure gradient against the model's own hydrostatic balance. Here the force "
             "on particle i is F_i = -sum_j (Q_i + Q_j) / 2 grad W_ij with Q = P + Pn (spiky^2 "
             "for P, spiky^3 for Pn), with no m_j / rho_j factor, and a_i = F_i / rho_i. In the "
             "continuum limit, with the number density n = rho / m, sum_j Q_j grad W_ij -> "
             "grad(n Q) and sum_j grad W_ij -> grad n, so a = -(grad Q / 2 + Q grad rho / rho) / "
             "m, and at rest dQ/d(depth) = 2 m g - 2 Q (drho/d(depth)) / rho. The first term is "
             "the column's weight per area, rho g per unit depth, in the model's pressure units "
             "(in a uniform column the force per area n F balances rho g when (n / 2) dQ/d(depth) "
             "= rho g, i.e. dQ/d(depth) = 2 (rho / n) g = 2 m g); the second, from the Q_i grad n "
             "part, is evaluated with the measured mean Q, density slope and mean density. "
             "Measured: the slope of a line fitted to P + Pn against depth over the interior. "
             "Slopes per metre of depth, in model units (lengths in cm, m = 1). Last column: "
             "the particle-level balance that the continuum step stands for, the mean downward "
             "pressure acceleration of the interior particles from the model's own force sum "
             "over the read-back state, over g (1 = the particles carry their weight). The "
             "position-based solver has no equation of state (its near density is 0): no "
             "comparison there.\n")
    L.append("| setting | measured d(P+Pn)/d(depth) | predicted | of which 2 m g | of which -2 Q "
             "rho'/rho | measured / predicted | pressure acceleration / g |")
    L.append("|---|---:|---:|---:|---:|---:|---:|")
    for row in trade:
        hy = row["hydrostatic"]
        if not hy.get("pressure_applicable") or hy.get("slope_ratio") is None:
            L.append("| %s | n/a | n/a | n/a | n/a | n/a | n/a |" % row["setting"]["label"])
            continue
        L.append("| %s | %.4g | %.4g | %.4g | %.3g | %.3f | %.3f |" % (
            row["setting"]["label"], hy["pressure_slope"], hy["predicted_slope"],
            hy["predicted_slope_uniform"], hy["gradient_term"], hy["slope_ratio"],
            hy["pressure_accel_over_g"]))
    L.append("")
    found = hydrostatic_sentences(d)
    if found:
        L.append("What the numbers say:\n")
        L.extend("- " + x for x in found)
        L.append("")
    L.append("![hydrostatic](hydrostatic.png)\n")
    return L


def hydrostatic_sentences(d):
    out = []
    rows = {r["setting"]["label"]: r["hydrostatic"] for r in d["trade"]}
    base = rows.get("baseline")
    if base is None:
        return out
    off, near = base["density_offset"], base.get("offset_from_near")
    line = ("Baseline: the interior sits %.2f%% %s rho0 on average, while the weight of the "
            "column changes its density by %.2f%% from top to bottom (residual noise %.2f%%)" % (
                100.0 * abs(off), "below" if off < 0 else "above",
                100.0 * base["compressibility"], 100.0 * base["density_residual_rms"]))
    if near is not None:
        line += ("; the offset at which P cancels the near pressure on average is %+.4f, against "
                 "the measured %+.4f" % (near, off))
    out.append(line + ".")
    for label, factor in [("k 0.25x", 0.25), ("k 4x", 4.0)]:
        r = rows.get(label)
        if r is None or not base["compressibility"] or not off:
            continue
        out.append("%s (k x %g): the offset goes from %+.4f to %+.4f (x %.2f; 1/k would give x "
                   "%.2f), the compressibility from %.4f to %.4f (x %.2f)." % (
                       label, factor, off, r["density_offset"], r["density_offset"] / off,
                       1.0 / factor, base["compressibility"], r["compressibility"],
                       r["compressibility"] / base["compressibility"]))
    spacing = [(lab, r) for lab, r in rows.items() if lab.startswith("spacing ")]
    if spacing:
        out.append("Finer particles (same h / spacing): the offset is %s and the compressibility "
                   "%s (baseline %+.4f, %.4f)." % (
                       ", ".join("%+.4f at %s" % (r["density_offset"], lab[8:])
                                 for lab, r in spacing),
                       ", ".join("%.4f at %s" % (r["compressibility"], lab[8:])
                                 for lab, r in spacing),
                       off, base["compressibility"]))
    ratios = [(lab, r["slope_ratio"], r["pressure_accel_over_g"]) for lab, r in rows.items()
              if r.get("slope_ratio") is not None]
    if ratios:
        out.append("Measured over predicted pressure gradient: %s." % ", ".join(
            "%.2f (%s)" % (x, lab) for lab, x, _ in ratios))
        worst = max(abs(a - 1.0) for _, _, a in ratios)
        off_ratio = max(abs(x - 1.0) for _, x, _ in ratios)
        if worst < 0.05 and off_ratio > 0.1:
            out.append("The particles do carry their weight (the interior's mean pressure "
                       "acceleration is within %.1f%% of g in every row), so the mismatch is not "
                       "unsettled fluid but the continuum step: at h = 2.5 spacings the force "
                       "sum over the particles is not (grad Q / 2 + Q grad rho / rho) / m of the "
                       "fitted P + Pn profile." % (100.0 * worst))
        elif worst >= 0.05:
            out.append("The interior's mean pressure acceleration is up to %.1f%% away from g: "
                       "the fluid is not at rest, which also shifts the fitted gradient."
                       % (100.0 * worst))
    q0, pn = base.get("pressure_intercept"), base.get("near_pressure_mean")
    if q0 is not None and pn:
        line = ("Baseline P + Pn extrapolates to %.3g at the free surface, against a mean near "
                "pressure of %.3g" % (q0, pn))
        if abs(q0) < 0.2 * abs(pn):
            line += (": P + Pn is about 0 at the surface, so there the near pressure is balanced "
                     "by a negative P = k (rho - rho0), i.e. by the density offset")
        out.append(line + ".")
    pbf = [(lab, r) for lab, r in rows.items() if not r.get("pressure_applicable", True)]
    for lab, r in pbf:
        out.append("%s (position-based): offset %+.4f, compressibility %.4f." % (
            lab, r["density_offset"], r["compressibility"]))
    return out


def sentences(d, slopes, ratios):
    out = []
    rows = {r["setting"]["label"]: r for r in d["trade"]}
    base = rows.get("baseline")
    if base is None:
        return out
    b_db, b_hy = base["dam_break"], base["hydrostatic"]

    def cost(r):
        return r["dam_break"]["ms_per_sim_s"] / b_db["ms_per_sim_s"]

    def cmp(label, what):
        r = rows.get(label)
        if r is None:
            return
        db, hy = r["dam_break"], r["hydrostatic"]
        out.append("%s multiplies the cost per simulated second by %.2f and changes the front "
                   "RMS from %.3f to %.3f, the hydrostatic compressibility from %.4f to %.4f and "
                   "the density offset from %+.4f to %+.4f." % (
                       what, cost(r), b_db["rms_z"], db["rms_z"], b_hy["compressibility"],
                       hy["compressibility"], b_hy["density_offset"], hy["density_offset"]))

    cmp("dt 1/2400", "Halving the time step (1/1200 to 1/2400 s)")
    cmp("dt 1/600", "Doubling the time step (1/1200 to 1/600 s)")
    cmp("spacing 0.045 m", "Finer particles (spacing 0.064 to 0.045 m, about 2x N)")
    cmp("spacing 0.032 m", "Finer particles (spacing 0.064 to 0.032 m, about 4x N)")
    cmp("k 0.25x", "A softer fluid (k / 4)")
    cmp("k 4x", "A stiffer fluid (4 k)")
    cmp("accurate", "The accurate preset (water with a tenth of the near pressure)")
    cmp("realtime it 3", "The position-based solver (1/120 s steps, 2 per frame, 3 iterations)")
    cmp("realtime it 2", "The position-based solver with 2 iterations")
    cmp("realtime it 6", "The position-based solver with 6 iterations")
    cmp("realtime spacing 0.032 m", "The position-based solver at spacing 0.032 m")
    out.extend(trade_conclusions(rows, cost))
    for name in ["gpu hash", "gpu brute", "cpu hash", "cpu brute"]:
        if name in slopes and math.isfinite(slopes[name]):
            out.append("%s scales as N^%.2f." % (name, slopes[name]))
    for key, label in [(("gpu", "viscosity off"), "Turning viscosity off"),
                       (("gpu", "near pressure off"), "Turning near pressure off")]:
        if key in ratios:
            out.append("%s changes the GPU cost per substep by a factor %.2f." % (label, ratios[key]))
    return out


def trade_conclusions(rows, cost):
    """What the force-solver rows show, from the numbers: which setting gives the best front, the
    least compression and the smallest offset, and at what cost."""
    out = []
    force = {lab: r for lab, r in rows.items() if r["setting"].get("solver", 0) == 0}
    if len(force) < 2:
        return out

    def best(key):
        return min(force, key=key)

    front = best(lambda lab: force[lab]["dam_break"]["rms_z"])
    comp = best(lambda lab: abs(force[lab]["hydrostatic"]["compressibility"]))
    offset = best(lambda lab: abs(force[lab]["hydrostatic"]["density_offset"]))
    f_db, c_hy, o_hy = (force[front]["dam_break"], force[comp]["hydrostatic"],
                        force[offset]["hydrostatic"])
    out.append("Of the force-solver settings, the closest surge is %s (front RMS %.3f, cost x "
               "%.2f of the baseline), the least compression %s (%.4f top to bottom, cost x %.2f) "
               "and the smallest density offset %s (%+.4f, cost x %.2f)." % (
                   front, f_db["rms_z"], cost(force[front]), comp, c_hy["compressibility"],
                   cost(force[comp]), offset, o_hy["density_offset"], cost(force[offset])))
    soft, stiff = force.get("k 0.25x"), force.get("k 4x")
    base = force.get("baseline")
    if soft and stiff and base:
        trio = [soft, base, stiff]
        comp = [r["hydrostatic"]["compressibility"] for r in trio]
        offs = [abs(r["hydrostatic"]["density_offset"]) for r in trio]
        rms = [r["dam_break"]["rms_z"] for r in trio]
        line = ("From k / 4 to k to 4 k (cost x %.2f, 1, x %.2f) the compressibility goes %.4f, "
                "%.4f, %.4f, the density offset %+.4f, %+.4f, %+.4f and the front RMS %.3f, "
                "%.3f, %.3f" % (
                    cost(soft), cost(stiff), comp[0], comp[1], comp[2],
                    soft["hydrostatic"]["density_offset"], base["hydrostatic"]["density_offset"],
                    stiff["hydrostatic"]["density_offset"], rms[0], rms[1], rms[2]))
        less = comp[0] > comp[1] > comp[2] and offs[0] > offs[1] > offs[2]
        if less and rms[0] < rms[1] < rms[2]:
            line += (": stiffness buys less compression and a smaller offset, and costs the surge "
                     "its speed (the softer fluid is the closer to the experiment)")
        elif less:
            line += (": stiffness buys less compression and a smaller offset; the surge does not "
                     "get monotonically better or worse with it")
        else:
            line += ": no monotone trade with stiffness in these numbers"
        out.append(line + ".")
    return out


def check(out_dir):
    results = []

    def ok(name, cond):
        results.append(bool(cond))
        print("bench check %s: %s" % ("ok  " if cond else "FAIL", name))

    d = check_json(out_dir, "benchmarks.json", KEYS, ok)
    if d is not None:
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
        trade = d.get("trade") or []
        ok("dam break rows report the spawned column width a (0 < a <= 1 m)",
           trade and all(isinstance(r["dam_break"].get("a_m"), (int, float))
                         and 0.0 < r["dam_break"]["a_m"] <= 1.0 for r in trade))
        ok("hydrostatic rows report the density offset, compressibility and residual",
           trade and all(all(isinstance(r["hydrostatic"].get(k), (int, float))
                             for k in HYDRO_NUMBERS) and r["hydrostatic"]["interior"] > 0
                         for r in trade))
        ok("hydrostatic pressure gradient: measured, predicted and ratio for the force solver, "
           "not applicable (null) for the position-based one",
           trade and all(
               all(isinstance(r["hydrostatic"].get(k), (int, float)) for k in PRESSURE_NUMBERS)
               and r["hydrostatic"]["predicted_slope"] > 0
               if r["setting"].get("solver", 0) == 0 else
               r["hydrostatic"].get("pressure_applicable") is False
               and all(r["hydrostatic"].get(k, 0) is None for k in PRESSURE_NUMBERS)
               for r in trade))
    check_plots(out_dir, PLOTS, ok)
    md = ""
    try:
        with open(os.path.join(out_dir, "benchmarks.md")) as f:
            md = f.read()
    except OSError:
        pass
    if d is not None:
        conv = d.get("convergence") or {}
        rows = conv.get("rows") or []
        if not d.get("smoke"):
            ok("benchmarks.json has %s (not a smoke run)" % ", ".join(FULL_KEYS),
               all(k in d for k in FULL_KEYS))
            ok("convergence table has every row set at %s across (the force solver up to its cap)"
               % ", ".join(map(str, CONVERGENCE_ACROSS)),
               rows and all(
                   {r["across"] for r in rows if r["set"] == name} >=
                   {n for n in CONVERGENCE_ACROSS
                    if n <= conv.get("caps", {}).get(name, n)}
                   for name in conv.get("sets", [])))
            ok("the trade table and the convergence table have the accurate preset's rows",
               any(r["setting"]["label"] == "accurate" for r in d.get("trade", []))
               and any(r["set"] == "accurate" for r in rows))
        if rows or not d.get("smoke"):
            ok("convergence rows report RMS, RMS / mean Z, compressibility and cost",
               rows and all(all(isinstance(r.get(k), (int, float)) for k in CONVERGENCE_NUMBERS)
                            and r["compared"] > 0 and r["rms_rel"] >= 0 for r in rows))
    sections = ["## Frame rate and real time", "## Speed", "## Feature costs", "## Dam break",
                "## Hydrostatic tank", "## GPU (f32)", "## Cost against error"]
    if d is not None and (not d.get("smoke") or d.get("convergence")):
        sections.append("## Convergence")
    check_sections(md, sections, ok)
    report_3d.check(out_dir, md, ok)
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
    min_n = slope_min_n(d)
    plots(d, out_dir, min_n)
    md = markdown(d, min_n)
    written = list(PLOTS)
    # The 3D rows (bench/validate_3d.gd), where they were measured: a section of their own.
    d3 = load(out_dir, report_3d.JSON)
    if d3 is not None:
        report_3d.plots(d3, out_dir)
        md += "\n" + report_3d.markdown(d3)
        written += report_3d.PLOTS
    with open(os.path.join(out_dir, "benchmarks.md"), "w") as f:
        f.write(md)
    print("wrote %s/benchmarks.md and %s" % (out_dir, ", ".join(written)))


if __name__ == "__main__":
    main()
