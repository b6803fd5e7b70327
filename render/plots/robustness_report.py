#!/usr/bin/env python3
"""The robustness report of the TurtleBot3-on-Bullet campaign (ROBUSTNESS.md).

Usage: robustness_report.py [--runs out/robustness] [--md ROBUSTNESS.md]
                            [--images docs/robustness] [--wall-seconds S]
                            [--format png,pdf,svg]

Reads RUNS/<sweep>/sweep.json and RUNS/<sweep>/results.csv of the sweeps in
worlds/sweeps/robustness_bullet/ (run by scripts/robustness.sh) and writes:
  MD                              the envelope of each law on each axis, the
                                  pass rates behind it, the failures
  IMAGES/curve_<axis>.png         pass rate against the axis, one line per law
  IMAGES/heatmap_<a>_<b>.png      pass rate over the two-axis grid, a panel per law
  IMAGES/curve_slip.png           pass rate against the followers' measured slip
A law's envelope on an axis is the harshest value up to which (from the mildest
value on) every value's pass rate is >= 80 %: "none" if the mildest value already
fails, "beyond range" if every value passes. Its slip envelope is the largest
follower slip (below) among all its runs of the campaign that held the formation.
A run's follower slip is the largest, over the followers' wheels, of the wheel's
mean |slip ratio| over the run (results.csv's F.wheelK.slip_ratio.mean_abs).
Each figure is written in every --format (PNG, which the report links; PDF
with its fonts embedded; SVG with text as paths), for papers; an axis's unit
comes from results.schema.json beside results.csv when it gives one.
Each file is written to NAME.tmp and renamed. Exit codes: 0 done, 2 bad input,
3 matplotlib missing.
"""
import argparse
import csv
import json
import os
import sys
from safe_write import open_for_writing  # beside this script

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as error:  # pragma: no cover - depends on the machine
    print("robustness_report.py: matplotlib is missing (%s): install the Debian package python3-matplotlib"
          % error, file=sys.stderr)
    sys.exit(3)

matplotlib.rcParams["pdf.fonttype"] = 42  # TrueType, embedded
matplotlib.rcParams["ps.fonttype"] = 42
matplotlib.rcParams["svg.fonttype"] = "path"
matplotlib.rcParams["svg.hashsalt"] = "formation"
FORMATS = ["png"]  # set from --format

THRESHOLD = 0.8
# The one-axis sweeps, in report order: (sweep, axis column, what, unit, harsher is).
CURVES = [
    ("friction", "friction", "ground friction (Coulomb, lateral)", "", "lower"),
    ("noise", "noise", "sensor noise (range, bearing sigma; heading 2x)", "m, rad", "higher"),
    ("latency", "latency", "sensor latency", "s", "higher"),
    ("dropout", "dropout", "sensor dropout", "probability", "higher"),
    ("payload", "payload", "payload per follower", "kg", "higher"),
    ("disturbance", "disturbance", "disturbance: a force against each follower's heading", "N", "higher"),
]
# Bins of follower slip (mean |slip ratio|), for the pass rate against slip.
SLIP_EDGES = [0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0]
HEATMAP = ("friction_latency", "friction", "latency")
LAWS = ["first_order/published", "first_order/lyapunov", "second_order/published", "second_order/mapped", "desai"]
# The renderer's palette (render/src/scene.cc).
PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00"]
MARKERS = ["o", "s", "^", "D", "v"]
STYLES = ["-", "--", ":", "-.", "-"]


def fail(message):
    print("robustness_report.py: " + message, file=sys.stderr)
    sys.exit(2)


def read_sweep(folder):
    try:
        with open(os.path.join(folder, "sweep.json")) as f:
            sweep = json.load(f)
        with open(os.path.join(folder, "results.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as error:
        fail("%s: %s (run scripts/robustness.sh first)" % (error.filename, error.strerror))
    if len(rows) != sweep["runs"]:
        fail("%s: %d of %d runs in results.csv: finish the sweep (run it again to resume)"
             % (folder, len(rows), sweep["runs"]))
    labels = {axis["name"]: axis["labels"] for axis in sweep["axes"]}
    units = {}
    schema_path = os.path.join(folder, "results.schema.json")
    if os.path.isfile(schema_path):
        try:
            with open(schema_path) as f:
                units = {field["name"]: field.get("unit", "") for field in json.load(f)["fields"]}
        except (OSError, ValueError, KeyError, TypeError) as error:
            fail("%s: not a table schema (%s)" % (schema_path, error))
    return sweep, rows, labels, units


def tally(rows, keys):
    """{(key values...): [passed, total, {failure: count}]}"""
    out = {}
    for row in rows:
        entry = out.setdefault(tuple(row[k] for k in keys), [0, 0, {}])
        entry[1] += 1
        if row["pass"] == "true":
            entry[0] += 1
        else:
            entry[2][row["failure"]] = entry[2].get(row["failure"], 0) + 1
    return out


def follower_slip(row, where):
    """The run's follower slip: the largest mean |slip ratio| over the followers' wheels."""
    followers = {c.split(".")[0] for c in row if c.endswith(".settling_time") and c.count(".") == 1}
    values = [row[c] for c in row
              if c.endswith(".slip_ratio.mean_abs") and c.split(".")[0] in followers and row[c] != ""]
    if not followers or not values:
        fail("%s: run %s has no follower slip columns (F.wheelK.slip_ratio.mean_abs): run the sweep again with "
             "this build (runs recorded before slip reached results.csv lack them)" % (where, row["id"]))
    return max(float(v) for v in values)


def slip_bin(slip):
    for i in range(len(SLIP_EDGES) - 1):
        if slip < SLIP_EDGES[i + 1]:
            return i
    return len(SLIP_EDGES) - 2


def slip_plot(bins, path):
    """bins: {law: [[passed, total] per bin]}"""
    fig, ax = plt.subplots(figsize=(9, 4.2))
    n = len(LAWS)
    for k, law in enumerate(LAWS):
        shift = (k - (n - 1) / 2) * 0.06
        lift = (k - (n - 1) / 2) * 1.2
        xs = [i + shift for i, (p, t) in enumerate(bins[law]) if t]
        ys = [100.0 * p / t + lift for p, t in bins[law] if t]
        ax.plot(xs, ys, STYLES[k], marker=MARKERS[k], color=PALETTE[k], label=law, linewidth=1.6, markersize=6)
    ax.axhline(100 * THRESHOLD, color="#888888", linewidth=0.8, linestyle="--")
    ax.set_xticks(range(len(SLIP_EDGES) - 1))
    ax.set_xticklabels(["%g-%g" % (SLIP_EDGES[i], SLIP_EDGES[i + 1]) for i in range(len(SLIP_EDGES) - 1)],
                       fontsize=8)
    ax.set_xlim(-0.4, len(SLIP_EDGES) - 1.6)
    ax.set_ylim(-6, 106)
    ax.set_xlabel("follower slip: largest wheel mean |slip ratio| over the run  (more slip to the right)")
    ax.set_ylabel("pass rate [%]  (lines offset by ~1 for visibility)")
    ax.text(len(SLIP_EDGES) - 2 + 0.3, 100 * THRESHOLD + 1.5, "80 %", color="#666666", ha="right", fontsize=8)
    ax.set_title("Holding the formation on Bullet against measured wheel slip (all runs)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    save(fig, path)


def envelope(rates):
    """rates: pass rates from the mildest value to the harshest. Index of the envelope, or None / 'beyond'."""
    last = None
    for i, rate in enumerate(rates):
        if rate < THRESHOLD:
            break
        last = i
    else:
        return "beyond"
    return last


def save(fig, path):
    """PATH (a .png) and the same name in every other --format."""
    base = path[:-4] if path.endswith(".png") else path
    for fmt in FORMATS:
        out = base + "." + fmt
        tmp = out + ".tmp." + fmt
        metadata = {"png": {}, "pdf": {"CreationDate": None}, "svg": {"Date": None}}[fmt]
        with open_for_writing(tmp) as f:
            fig.savefig(f, dpi=100, format=fmt, metadata=metadata)
        os.replace(tmp, out)
        print("wrote " + out)
    plt.close(fig)


def curve_plot(axis, what, unit, values, table, path):
    fig, ax = plt.subplots(figsize=(9, 4.2))
    n = len(LAWS)
    for k, law in enumerate(LAWS):
        shift = (k - (n - 1) / 2) * 0.06  # a little apart, so equal curves stay visible
        lift = (k - (n - 1) / 2) * 1.2
        rates = [100.0 * table[(v, law)][0] / table[(v, law)][1] + lift for v in values]
        ax.plot([i + shift for i in range(len(values))], rates, STYLES[k], marker=MARKERS[k],
                color=PALETTE[k], label=law, linewidth=1.6, markersize=6)
    ax.axhline(100 * THRESHOLD, color="#888888", linewidth=0.8, linestyle="--")
    ax.text(len(values) - 1 + 0.3, 100 * THRESHOLD + 1.5, "80 %", color="#666666", ha="right", fontsize=8)
    ax.set_xticks(range(len(values)))
    ax.set_xticklabels(values)
    ax.set_xlim(-0.4, len(values) - 0.6)
    ax.set_ylim(-6, 106)
    ax.set_xlabel("%s%s  (harsher to the right)" % (what, " [%s]" % unit if unit else ""))
    ax.set_ylabel("pass rate [%]  (lines offset by ~1 for visibility)")
    ax.set_title("Holding the formation on Bullet: %s" % axis)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    save(fig, path)


def heatmap_plot(a, b, values_a, values_b, table, path):
    fig, axes = plt.subplots(1, len(LAWS), figsize=(3.0 * len(LAWS), 3.6), sharey=True)
    image = None
    for k, (law, ax) in enumerate(zip(LAWS, axes)):
        grid = [[100.0 * table[(va, vb, law)][0] / table[(va, vb, law)][1] for vb in values_b] for va in values_a]
        image = ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=100, origin="upper", aspect="auto")
        for i in range(len(values_a)):
            for j in range(len(values_b)):
                ax.text(j, i, "%.0f" % grid[i][j], ha="center", va="center", fontsize=9,
                        color="black")
        ax.set_xticks(range(len(values_b)))
        ax.set_xticklabels(values_b, fontsize=8)
        ax.set_xlabel("%s [s]" % b)
        ax.set_title(law, fontsize=9)
        if k == 0:
            ax.set_yticks(range(len(values_a)))
            ax.set_yticklabels(values_a, fontsize=8)
            ax.set_ylabel("ground %s" % a)
    fig.suptitle("Pass rate [%%] over %s x %s (TurtleBot3s on Bullet)" % (a, b), fontsize=10)
    fig.tight_layout(rect=(0, 0, 0.93, 1))
    cax = fig.add_axes((0.94, 0.18, 0.012, 0.62))
    fig.colorbar(image, cax=cax)
    save(fig, path)


def cell(entry):
    passed, total, failures = entry
    text = "%.0f %%" % (100.0 * passed / total)
    if failures:
        text += " (" + ", ".join("%s %d" % (kind, n) for kind, n in sorted(failures.items())) + ")"
    return text


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", default="out/robustness")
    parser.add_argument("--md", default="ROBUSTNESS.md")
    parser.add_argument("--images", default="docs/robustness")
    parser.add_argument("--wall-seconds", type=float, help="the campaign's wall time, for the report")
    parser.add_argument("--format", default="png", help="figure files: png, pdf and/or svg, comma-separated")
    args = parser.parse_args()
    formats = [f for f in args.format.split(",") if f]
    if not formats or any(f not in ("png", "pdf", "svg") for f in formats):
        fail("--format %s: expected png, pdf and/or svg, comma-separated" % args.format)
    FORMATS[:] = ["png"] + [f for f in formats if f != "png"]  # the report links the PNGs
    os.makedirs(args.images, exist_ok=True)
    md_dir = os.path.dirname(os.path.abspath(args.md))

    def link(path):
        return os.path.relpath(os.path.abspath(path), md_dir).replace(os.sep, "/")

    total_runs = 0
    sections, env_rows, criteria, base, reps = [], {law: [] for law in LAWS}, None, None, set()
    slips = []  # (law, follower slip, passed) of every run
    for sweep_name, axis, what, unit, harsher in CURVES:
        sweep, rows, labels, units = read_sweep(os.path.join(args.runs, sweep_name))
        unit = units.get(axis) or unit
        total_runs += len(rows)
        slips += [(row["law"], follower_slip(row, sweep_name), row["pass"] == "true") for row in rows]
        criteria, base = sweep["criteria"], sweep["base"]
        reps.add(sweep["repetitions"])
        values = labels[axis]
        if labels["law"] != LAWS:
            fail("%s: laws %s, expected %s" % (sweep_name, labels["law"], LAWS))
        table = tally(rows, [axis, "law"])
        png = os.path.join(args.images, "curve_%s.png" % axis)
        curve_plot(axis, what, unit, values, table, png)
        for law in LAWS:
            e = envelope([table[(v, law)][0] / table[(v, law)][1] for v in values])
            env_rows[law].append("beyond range (%s)" % values[-1] if e == "beyond"
                                 else "none (fails at %s)" % values[0] if e is None else values[e])
        lines = ["### %s" % what[0].upper() + what[1:], "",
                 "`worlds/sweeps/robustness_bullet/%s.yaml`; %s is harsher; values%s; %d runs per cell."
                 % (sweep_name, harsher, " in %s" % unit if unit else "", sweep["repetitions"]), "",
                 "![pass rate against %s](%s)" % (axis, link(png)), "",
                 "| %s | " % axis + " | ".join(LAWS) + " |",
                 "|---|" + "---|" * len(LAWS)]
        for v in values:
            lines.append("| %s | " % v + " | ".join(cell(table[(v, law)]) for law in LAWS) + " |")
        sections.append("\n".join(lines))

    sweep, rows, labels, _ = read_sweep(os.path.join(args.runs, HEATMAP[0]))
    total_runs += len(rows)
    slips += [(row["law"], follower_slip(row, HEATMAP[0]), row["pass"] == "true") for row in rows]
    _, a, b = HEATMAP
    table = tally(rows, [a, b, "law"])
    heat_png = os.path.join(args.images, "heatmap_%s_%s.png" % (a, b))
    heatmap_plot(a, b, labels[a], labels[b], table, heat_png)
    heat_lines = ["| %s \\ %s | " % (a, b) + " | ".join(labels[b]) + " |", "|---|" + "---|" * len(labels[b])]
    for law in LAWS:
        heat_lines.append("| **%s** |" % law + " |" * len(labels[b]))
        for va in labels[a]:
            heat_lines.append("| %s | " % va + " | ".join(
                "%.0f" % (100.0 * table[(va, vb, law)][0] / table[(va, vb, law)][1]) for vb in labels[b]) + " |")

    slip_env, slip_bins = {}, {law: [[0, 0] for _ in SLIP_EDGES[1:]] for law in LAWS}
    for law in LAWS:
        held = [slip for l, slip, passed in slips if l == law and passed]
        slip_env[law] = "%.2f" % max(held) if held else "none (never held)"
    for law, slip, passed in slips:
        entry = slip_bins[law][slip_bin(slip)]
        entry[0] += passed
        entry[1] += 1
    slip_png = os.path.join(args.images, "curve_slip.png")
    slip_plot(slip_bins, slip_png)
    slip_lines = ["| follower slip | " + " | ".join(LAWS) + " |", "|---|" + "---|" * len(LAWS)]
    for i in range(len(SLIP_EDGES) - 1):
        if not any(slip_bins[law][i][1] for law in LAWS):
            continue
        cells = []
        for law in LAWS:
            passed, total = slip_bins[law][i]
            cells.append("%.0f %% of %d" % (100.0 * passed / total, total) if total else "-")
        slip_lines.append("| %g to %g | " % (SLIP_EDGES[i], SLIP_EDGES[i + 1]) + " | ".join(cells) + " |")

    band = ", ".join("%s %g" % kv for kv in criteria["band"].items())
    build = sweep.get("build", {})  # the build that started the sweeps
    out = [
        "# Robustness of the laws on TurtleBot3s on Bullet",
        "",
        "Generated by `render/plots/robustness_report.py` from the campaign's sweeps; do not edit by hand.",
        "Measured with the build of commit `%s`%s (%s; the sweeps' `sweep.json`)." % (
            build.get("commit", "unknown")[:7], " (uncommitted changes)" if build.get("dirty") else "",
            build.get("build_type", "?")),
        "Reproduce everything (the sweeps into `out/robustness/`, then this file and `docs/robustness/*.png`):",
        "",
        "```sh",
        "scripts/robustness.sh",
        "```",
        "",
        "**Scenario** (`worlds/bullet/robustness_base.yaml`): three TurtleBot3 burgers from their URDF on Bullet",
        "(physics 1 kHz, control 100 Hz, 22 s). r1 leads on a 3 m circle at 0.1 m/s; r2 and r3 keep l-psi",
        "links to r1 at l = 0.5 m, psi = +-2 pi/3 (behind left and right), starting about 0.1 m and 0.2 rad off.",
        "The followers' sensor: 30 Hz, 20 ms latency, noise 5 mm / 5 mrad / 10 mrad, 2 % dropouts, rate",
        "estimates low-passed (tau 0.1 s). Each sweep changes one thing from there (the heat map two).",
        "",
        "**Laws**: first-order (17)-(18) `published` and `lyapunov` (Lambda = 1); second-order (22)-(28)",
        "`published` and `mapped` with the *same* gains, scaled to metres (k = [2, 2], lambda_r = [0.5, 0.5],",
        "gamma = 0.05, theta_hat0 = [0.005, 0.01, 0.01], sigma = 0.2); Desai et al. (Lambda = 1), which is",
        "given the leader's true speeds (oracle).",
        "",
        "**Holding the formation** (a run passes): from t = %g s on, every link's |true error| stays within"
        % criteria["after"],
        "%s (m, rad); no error above %g m (diverged); axle centres never closer than %g m (collision)."
        % (band, criteria["max_error"], criteria["min_separation"]),
        "",
        "**Envelope**: the harshest value up to which every value of the axis (from the mildest on) has a",
        "pass rate >= %.0f %%. *none*: the mildest value already fails; *beyond range*: every value passes."
        % (100 * THRESHOLD),
        "",
        "%d runs, %s repetitions per point (each with its own seed)%s." % (
            total_runs, "/".join(str(r) for r in sorted(reps | {sweep["repetitions"]})),
            ", %.0f s of wall time on two cores" % args.wall_seconds if args.wall_seconds else ""),
        "",
        "## Envelopes",
        "",
        "| law | " + " | ".join(["%s%s" % (c[1], " [%s]" % c[3] if c[3] else "") for c in CURVES[:1]] +
                               ["slip [mean \\|slip ratio\\|]"] +
                               ["%s%s" % (c[1], " [%s]" % c[3] if c[3] else "") for c in CURVES[1:]]) + " |",
        "|---|" + "---|" * (len(CURVES) + 1),
    ]
    for law in LAWS:
        out.append("| %s | " % law + " | ".join(env_rows[law][:1] + [slip_env[law]] + env_rows[law][1:]) + " |")
    out += [
        "",
        "For friction the envelope is the lowest friction still held (lower is harsher). **Slip** is measured,",
        "not set: a run's *follower slip* is the largest, over the followers' wheels, of the wheel's mean",
        "absolute slip ratio over the run (slip ratio: (commanded rim speed - ground-truth speed of the",
        "wheel centre) / the larger of the two; `F.wheelK.slip_ratio.mean_abs` in each sweep's `results.csv`).",
        "A law's slip envelope is the largest follower slip among *all* its runs of the campaign (every",
        "sweep below) that held the formation; the pass rate against slip is [below](#pass-rate-against-slip).",
        "Noise is the range and bearing sigma (the heading's is twice that). **Disturbance** is a constant",
        "force F against each follower's heading (a headwind) at its base's centre of mass, on friction 1.",
        "Driving straight, a 1.0 kg burger holds 0.2 m/s against up to 5.5 N, and standing its wheels",
        "slide from about 6 N (measured). A follower that must also turn hard against the force stalls",
        "sooner: its controller saturates w, one wheel spins in place (slip ratio 1) while the other",
        "stands, and the robot neither turns nor advances. The converged solver (50 iterations) gives the",
        "same stall, so it is the robot's, not the solver's.",
        "",
        "## Heat map: %s x %s" % (a, b),
        "",
        "`worlds/sweeps/robustness_bullet/%s.yaml`, %d runs per cell; pass rate in %%."
        % (HEATMAP[0], sweep["repetitions"]),
        "",
        "![pass rate over %s and %s](%s)" % (a, b, link(heat_png)),
        "",
    ] + heat_lines + [
        "",
        "## Pass rate against slip",
        "",
        "Every run of the campaign (%d), binned by its follower slip (above); each cell: the pass rate" % len(slips),
        "and the number of runs in the bin. Slip comes from every axis: low friction, but also the",
        "disturbance (wheels that spin or slide under the force), payload and the laws' own commands.",
        "",
        "![pass rate against follower slip](%s)" % link(slip_png),
        "",
    ] + slip_lines + [
        "",
        "## Pass rates per axis",
        "",
        "Each cell: pass rate, then the failures by kind (`band`, `diverged`, `collision`).",
        "",
    ]
    out.append("\n\n".join(sections))
    text = "\n".join(out) + "\n"
    tmp = args.md + ".tmp"
    with open_for_writing(tmp) as f:
        f.write(text.encode())
    os.replace(tmp, args.md)
    print("wrote " + args.md)


if __name__ == "__main__":
    main()
