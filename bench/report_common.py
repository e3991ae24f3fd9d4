"""What the 2D and the 3D report (bench/report.py, bench/report_3d.py) both use: the device line,
the speed series and their log-log slopes, the frame series' columns and pass table, the finish of a one-axes
plot, and the checks that any suite's outputs get."""
import json
import math
import os

SOLVERS = ["FORCES", "POSITION_BASED"]


def device_line(d):
    dev = d["device"]
    return "GPU: %s; CPU: %s, %d threads; Godot %s; %s" % (
        dev["gpu"], dev["cpu"], dev["threads"], dev["godot"], d["date"])


def solver_name(solver):
    return SOLVERS[solver] if 0 <= solver < len(SOLVERS) else str(solver)


def slope_min_n(d):
    """Slopes from this N up (smaller N is dispatch overhead, not work)."""
    return 2048 if d["smoke"] else 8192


def series(d):
    """The measured speed rows as {"backend search": [(particles, ms per substep), ...]}."""
    out = {}
    for r in d["speed"]:
        if r["ms_per_step"] > 0:
            out.setdefault("%s %s" % (r["backend"], r["search"]), []).append(
                (r["particles"], r["ms_per_step"]))
    return out


def fit_slope(points):
    """Least squares slope of log(ms) on log(N)."""
    if len(points) < 2:
        return float("nan")
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(ms) for _, ms in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else float("nan")


def fitted(points, min_n):
    """Slope over the range where it means something: N >= min_n (small N is dispatch
    overhead, not work), falling back to all points."""
    big = [p for p in points if p[0] >= min_n]
    return fit_slope(big if len(big) >= 2 else points), (big if len(big) >= 2 else points)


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


# The frame tables' measured columns, the same in 2D and 3D.
FRAME_COLUMNS = ("FPS | fluid s per wall s | drawing-only FPS | simulation share | ms per substep | "
                 "substeps per frame")


def frame_cells(r):
    """Frame series row r's cells under FRAME_COLUMNS."""
    return "%.1f | %.3f | %.1f | %.0f%% | %s | %d" % (
        r["fps"], r["fluid_per_wall"], r["fps_paused"], 100.0 * r["sim_share"],
        "%.2f" % r["step_ms"] if r["step_ms"] > 0 else "n/a", r["substeps"])


def pass_table(rows):
    """GPU ms of each pass of one step, per preset, at the frame series' 16384 particles (or the
    largest N that has them, as in the smoke run); for the 2D and the 3D frame series alike."""
    timed = [r for r in rows if r.get("pass_ms")]
    if not timed:
        return []
    sizes = {r["particles"] for r in timed}
    n = 16384 if 16384 in sizes else max(sizes)
    L = ["GPU ms of each pass of one step at N = %d (`profile_passes`: a timestamp after every "
         "pass, the median over running frames after the windows above; the pass's number and "
         "shader, in the order they run):\n" % n]
    for r in [r for r in timed if r["particles"] == n]:
        passes = r["pass_ms"]
        L.append("| %s (%s) | ms |" % (r["preset"], SOLVERS[r["solver"]]))
        L.append("|---|---:|")
        for name in sorted(passes):
            L.append("| %s | %.3f |" % (name, passes[name]))
        L.append("| sum | %.3f |" % sum(passes.values()))
        L.append("")
    return L


def load(out_dir, name):
    """The numbers of out_dir/name, or None where there is no such file."""
    path = os.path.join(out_dir, name)
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        return json.load(f)


def finite(x):
    """True when every number in a parsed JSON value is finite."""
    if isinstance(x, bool):
        return True
    if isinstance(x, (int, float)):
        return math.isfinite(x)
    if isinstance(x, dict):
        return all(finite(v) for v in x.values())
    if isinstance(x, list):
        return all(finite(v) for v in x)
    return True


def check_json(out_dir, name, keys, ok):
    """Checks that out_dir/name parses, has `keys` and only finite numbers (`ok(name, condition)`
    counts each); returns its numbers, or None."""
    d = None
    try:
        d = load(out_dir, name)
        ok("%s exists and parses" % name, d is not None)
    except Exception as e:  # noqa: BLE001
        ok("%s parses (%s)" % (name, e), False)
    if d is not None:
        ok("%s has %s" % (name, ", ".join(keys)), all(k in d for k in keys))
        ok("%s numbers are finite" % name, finite(d))
    return d


def check_plots(out_dir, plots, ok):
    for p in plots:
        path = os.path.join(out_dir, p)
        ok("%s exists and is non-empty" % p, os.path.isfile(path) and os.path.getsize(path) > 0)


def check_sections(md, sections, ok):
    """Each of `sections` (its heading) is in the Markdown `md`, with a table after it."""
    for section in sections:
        ok("benchmarks.md has '%s' with a table" % section,
           section in md and "|---" in md.split(section, 1)[1])
