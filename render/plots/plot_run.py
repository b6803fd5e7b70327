#!/usr/bin/env python3
"""Plots of one formation run, like the paper's figures 6-12.

Usage: plot_run.py DIR [--title TITLE] [--log LOG] [--format png,pdf,svg]
                   [--size screen|one-column|two-column]
                   [--patches JSON] [--ground-friction MU] [--svg-text]

Reads DIR/log.csv (or LOG) (columns in docs/world-files.md: t; per robot R.x, R.y,
R.theta, R.v, R.w; per link, named by its follower F, F.<q>, F.<q>_err,
F.<q>_err_true, F.u0, F.u1, the adaptive parameters, F.status; on Bullet
R.wheelK.slip_ratio and R.wheelK.lateral_slip) and, when it lies beside the
log, its table schema (log.schema.json: each column's type, unit and meaning),
whose units label the axes. A blank cell is a value not yet measured and is
left out of the lines. Writes DIR/plots/, each figure in every format asked
for (PNG; PDF with its fonts embedded, TrueType; SVG with text as paths):
  trajectories            paths in the plane, start and end marked (figs. 6, 9, 12)
  formation_errors        each link's errors, ground truth and measured (figs. 7, 10)
  formation_state         each link's measured q against the desired q
  adaptive_parameters     gamma_bar / adaptive parameters over time (figs. 8, 11)
  commands                each follower's commands u0, u1
  speeds                  every robot's v and w
  wheel_slip              (Bullet logs) each wheel's slip ratio and lateral slip,
                          shaded while the robot is on a friction patch (--patches)
--size one-column and two-column make figures 3.5 in and 7.16 in wide, with
8 pt text and no title above them (a paper's caption says what they are).
--svg-text keeps the SVG's text as text (to edit it; viewing then needs the font).
Each file is written to NAME.tmp and renamed, so no half-written plot is left.
Prints "wrote PATH" per file. Exit codes: 0 done, 2 bad input, 3 matplotlib missing.
"""
import argparse
import csv
import json
import math
import os
import sys
from safe_write import open_for_writing  # beside this script

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle
except ImportError as error:  # pragma: no cover - depends on the machine
    print("plot_run.py: matplotlib is missing (%s): install the Debian package python3-matplotlib" % error,
          file=sys.stderr)
    sys.exit(3)

# The renderer's palette (render/src/scene.cc), so robots keep their colours.
PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#8C5933", "#666666"]
ROBOT_FIELDS = ("x", "y", "theta", "v", "w")
ANGLE_NAMES = ("psi", "theta", "phi")
TEXT_COLUMNS = ("status", "mode", "mode_reason")  # F.status, F.mode, F.mode_reason; every other column is a number
# A link's leader-obstacle switching columns (F.mode_reason, F.avoid.*_margin): neither q nor adaptive.
SWITCHING_COLUMNS = ("mode_reason", "avoid.feasibility_margin", "avoid.singularity_margin")
FORMATS = ("png", "pdf", "svg")
# Figure widths (inches) of a paper's one and two columns (IEEE: 3.5 and 7.16).
WIDTHS = {"one-column": 3.5, "two-column": 7.16}
# The ground's colour and the renderer's tints for patches (render/src/log_replay.cc).
GROUND = (0.94, 0.94, 0.92)
ICE, GRIP = (0.50, 0.70, 0.92), (0.78, 0.62, 0.42)


def fail(message):
    print("plot_run.py: " + message, file=sys.stderr)
    sys.exit(2)


class Style:
    """Sizes for the screen or for a paper's column."""

    def __init__(self, size, formats, svg_text=False):
        self.size = size
        self.formats = formats
        self.print = size in WIDTHS
        self.width = WIDTHS.get(size)
        self.lw = 0.6 if self.print else 1.0  # line width factor
        self.dpi = 300 if self.print else 120
        matplotlib.rcParams["pdf.fonttype"] = 42  # TrueType, embedded
        matplotlib.rcParams["ps.fonttype"] = 42
        matplotlib.rcParams["svg.fonttype"] = "none" if svg_text else "path"  # path: no font needed to view
        matplotlib.rcParams["svg.hashsalt"] = "formation"  # the same SVG from the same log
        if self.print:
            matplotlib.rcParams.update({
                "font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 6.5,
                "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.markersize": 4,
                "axes.linewidth": 0.6, "grid.linewidth": 0.4, "xtick.major.width": 0.6,
                "ytick.major.width": 0.6,
            })

    def figsize(self, screen_w, screen_h, rows=1, cols=1):
        """The screen size, or the column's width with panels in proportion."""
        if not self.print:
            return (screen_w, screen_h)
        panel_w = self.width / cols
        panel_h = min(max(0.62 * panel_w, 1.05), 2.3)
        return (self.width, panel_h * rows + 0.35)


def read_schema(log_path):
    """{column: unit} from the table schema beside the log, or {} without one."""
    base = log_path[:-4] if log_path.endswith(".csv") else log_path
    path = base + ".schema.json"
    if not os.path.isfile(path):
        return {}, [""]
    try:
        with open(path) as f:
            schema = json.load(f)
        fields = schema["fields"]
        units = {field["name"]: field.get("unit", "") for field in fields}
        missing = schema.get("missingValues", [""])
        types = {field["name"]: field.get("type", "") for field in fields}
    except (OSError, ValueError, KeyError, TypeError) as error:
        fail("%s: not a table schema (%s)" % (path, error))
    return {"units": units, "types": types}, missing


def read_log(path, schema, missing):
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as error:
        fail("%s: cannot read the log (%s)" % (path, error.strerror))
    if not rows or not rows[0] or rows[0][0] != "t":
        fail("%s: expected a header row starting with t" % path)
    header = rows[0]
    types = schema.get("types", {}) if schema else {}

    def is_text(name):
        if types.get(name):
            return types[name] == "string"
        return name in TEXT_COLUMNS or any(name.endswith("." + c) for c in TEXT_COLUMNS)

    text = [is_text(name) for name in header]
    data = {name: [] for name in header}
    for number, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            fail("%s:%d: expected %d values, found %d" % (path, number, len(header), len(row)))
        for k, (name, cell) in enumerate(zip(header, row)):
            if text[k]:
                data[name].append(cell)
            elif k > 0 and cell in missing:
                data[name].append(math.nan)  # not measured yet
            else:
                try:
                    # An empty cell has no value (a measured column before the first sample).
                    data[name].append(float(cell) if cell != "" else math.nan)
                except ValueError:
                    fail("%s:%d: %s: expected a number, found '%s'" % (path, number, name, cell))
    if not data["t"]:
        fail("%s: the log has no rows" % path)
    return header, data


def structure(header):
    """Robots (in header order), links [{follower, q, adaptive, mode}], and wheels {robot: [K...]}."""
    robots = []
    for name in header:
        if name.endswith(".x"):
            r = name[:-2]
            if all(r + "." + f in header for f in ROBOT_FIELDS):
                robots.append(r)
    links = []
    for name in header:
        if not name.endswith(".status"):
            continue
        f = name[: -len(".status")]
        own = [c[len(f) + 1:] for c in header if c.startswith(f + ".") and c[len(f) + 1:] not in ROBOT_FIELDS]
        own = [c for c in own if not c.startswith("wheel") and not c.startswith("disturbance.")]
        q = [c for c in own if c + "_err" in own and c + "_err_true" in own]
        taken = set(q) | {c + "_err" for c in q} | {c + "_err_true" for c in q} | {c + "_rate" for c in q} | {
            "u0", "u1", "status", "mode"} | set(SWITCHING_COLUMNS)
        adaptive = [c for c in own if c not in taken]
        links.append({"follower": f, "q": q, "adaptive": adaptive, "mode": "mode" in own,
                      "margins": "avoid.feasibility_margin" in own and "avoid.singularity_margin" in own})
    wheels = {}
    for r in robots:
        ks = sorted({int(c[len(r) + 6:].split(".")[0]) for c in header
                     if c.startswith(r + ".wheel") and c.endswith(".slip_ratio")
                     and c[len(r) + 6:].split(".")[0].isdigit()})
        if ks:
            wheels[r] = ks
    return robots, links, wheels


class Units:
    """Axis units: the schema's, else the log's conventions (angles in rad, lengths in m)."""

    def __init__(self, schema):
        self.units = schema.get("units", {}) if schema else {}

    def of(self, column, fallback):
        unit = self.units.get(column, "")
        return unit if unit else fallback

    def q(self, column, q):
        return self.of(column, "rad" if any(q.startswith(a) for a in ANGLE_NAMES) else "m")

    @staticmethod
    def label(what, unit):
        return "%s (%s)" % (what, unit) if unit else what


def save(fig, out_dir, name, style, written):
    for fmt in style.formats:
        path = os.path.join(out_dir, name + "." + fmt)
        tmp = path + ".tmp"
        # No dates: the same log gives the same files.
        metadata = {"png": {}, "pdf": {"CreationDate": None}, "svg": {"Date": None}}[fmt]
        with open_for_writing(tmp) as f:
            fig.savefig(f, format=fmt, dpi=style.dpi, metadata=metadata)
        os.replace(tmp, path)
        written.append(path)
    plt.close(fig)


def colour_of(robots, name):
    return PALETTE[robots.index(name) % len(PALETTE)] if name in robots else "k"


def suptitle(fig, style, title, what):
    if not style.print:
        fig.suptitle("%s: %s" % (title, what) if title else what, fontsize=13)


def patch_colour(friction, ground_friction):
    ratio = friction / ground_friction if ground_friction > 0 else 1.0
    tint = ICE if ratio < 1.0 else GRIP
    k = min(max(1.0 - ratio if ratio < 1.0 else ratio - 1.0, 0.25), 0.9)
    return tuple(g + (c - g) * k for g, c in zip(GROUND, tint))


def plot_trajectories(data, robots, patches, ground_friction, units, title, out_dir, style, written):
    fig, ax = plt.subplots(figsize=style.figsize(8, 7, 1, 1) if not style.print else (style.width, style.width * 0.8))
    for p in patches:
        ax.add_patch(Rectangle((p["x_min"], p["y_min"]), p["x_max"] - p["x_min"], p["y_max"] - p["y_min"],
                               color=patch_colour(p["friction"], ground_friction), zorder=0, lw=0,
                               label="%s: friction %.3g" % (p["name"] or "patch", p["friction"])))
    for r in robots:
        x, y, th = data[r + ".x"], data[r + ".y"], data[r + ".theta"]
        c = colour_of(robots, r)
        ax.plot(x, y, color=c, lw=1.8 * style.lw, label=r)
        ax.plot(x[0], y[0], "o", color=c, mfc="white", ms=7 * style.lw ** 0.5)
        ax.plot(x[-1], y[-1], marker=(3, 0, math.degrees(th[-1]) - 90), color=c, ms=11 * style.lw ** 0.5, ls="none")
    length = units.of(robots[0] + ".x", "m")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(Units.label("x", length))
    ax.set_ylabel(Units.label("y", length))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", title="o start, triangle end")
    suptitle(fig, style, title, "trajectories")
    fig.tight_layout()
    save(fig, out_dir, "trajectories", style, written)


def groups_of(link):
    """[(prefix, q names, adaptive names)]: the primary law first, then e.g. 'avoid.'."""
    def prefix(name):
        return name.rsplit(".", 1)[0] + "." if "." in name else ""
    out = []
    for p in sorted({prefix(c) for c in link["q"]}, key=len):
        out.append((p, [c for c in link["q"] if prefix(c) == p], [c for c in link["adaptive"] if prefix(c) == p]))
    return out


def shade_modes(ax, data, link, first):
    """Grey spans where the link avoided an obstacle (F.mode leader_obstacle)."""
    if not link["mode"]:
        return
    t, modes = data["t"], data[link["follower"] + ".mode"]
    start = None
    for k, m in enumerate(modes + ["end"]):
        avoiding = m == "leader_obstacle"
        if avoiding and start is None:
            start = t[k]
        elif not avoiding and start is not None:
            ax.axvspan(start, t[min(k, len(t) - 1)], color="0.88", zorder=0,
                       label="avoiding the obstacle" if first else None)
            first = False
            start = None


def grid_of(style, n_rows, n_cols, height):
    fig, axes = plt.subplots(n_rows, n_cols, figsize=style.figsize(6 * n_cols + 2, height * n_rows + 1, n_rows, n_cols),
                             squeeze=False, sharex=True)
    return fig, axes


def plot_links(data, robots, links, units, title, out_dir, style, written):
    t = data["t"]
    n = len(links)
    if n == 0:
        return
    rows = max(len(link["q"]) for link in links)
    legend = 8 if not style.print else None
    # Errors: ground truth (the metrics use it) and what the sensor made of it.
    fig, axes = grid_of(style, rows, n, 3.0)
    for j, link in enumerate(links):
        f = link["follower"]
        for i, q in enumerate(link["q"]):
            ax = axes[i][j]
            shade_modes(ax, data, link, True)
            ax.axhline(0.0, color="0.6", lw=0.8 * style.lw)
            ax.plot(t, data[f + "." + q + "_err"], color="0.55", lw=0.8 * style.lw, label="measured")
            ax.plot(t, data[f + "." + q + "_err_true"], color=colour_of(robots, f), lw=1.8 * style.lw,
                    label="ground truth")
            ax.set_ylabel(Units.label("%s error" % q, units.q(f + "." + q + "_err_true", q.rsplit(".", 1)[-1])))
            ax.set_title("%s: %s - %s_d" % (f, q, q))
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=legend)
        for i in range(len(link["q"]), rows):
            axes[i][j].set_visible(False)
        axes[len(link["q"]) - 1][j].set_xlabel("t (s)")
    suptitle(fig, style, title, "formation errors")
    fig.tight_layout()
    save(fig, out_dir, "formation_errors", style, written)

    # State against the desired value (q_d = q - error, both measured).
    fig, axes = grid_of(style, rows, n, 3.0)
    for j, link in enumerate(links):
        f = link["follower"]
        for i, q in enumerate(link["q"]):
            ax = axes[i][j]
            shade_modes(ax, data, link, True)
            measured = data[f + "." + q]
            desired = [a - b for a, b in zip(measured, data[f + "." + q + "_err"])]
            ax.plot(t, desired, "--", color="0.3", lw=1.2 * style.lw, label=q + "_d")
            ax.plot(t, measured, color=colour_of(robots, f), lw=1.8 * style.lw, label=q + " (measured)")
            ax.set_ylabel(Units.label(q, units.q(f + "." + q, q.rsplit(".", 1)[-1])))
            ax.set_title("%s: %s" % (f, q))
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=legend)
        for i in range(len(link["q"]), rows):
            axes[i][j].set_visible(False)
        axes[len(link["q"]) - 1][j].set_xlabel("t (s)")
    suptitle(fig, style, title, "formation state")
    fig.tight_layout()
    save(fig, out_dir, "formation_state", style, written)

    # Adaptive parameters (gamma_bar for the first-order law, theta_hat, eps,
    # rho_hat for the second-order one), one panel per law of the link.
    groups = [[g for g in groups_of(link) if g[2]] for link in links]
    arows = max(len(g) for g in groups)
    if arows > 0:
        fig, axes = grid_of(style, arows, n, 3.5)
        for j, link in enumerate(links):
            f = link["follower"]
            for i, (prefix, _, adaptive) in enumerate(groups[j]):
                ax = axes[i][j]
                shade_modes(ax, data, link, True)
                for k, a in enumerate(adaptive):
                    unit = units.of(f + "." + a, "")
                    ax.plot(t, data[f + "." + a], lw=1.6 * style.lw, label=a + (" (%s)" % unit if unit else ""),
                            color=PALETTE[(k + 4) % len(PALETTE)])
                ax.set_title("%s: adaptive parameters%s" % (f, " (" + prefix[:-1] + " law)" if prefix else ""))
                ax.grid(True, alpha=0.3)
                ax.legend(loc="best", fontsize=legend)
            for i in range(len(groups[j]), arows):
                axes[i][j].set_visible(False)
            axes[max(len(groups[j]), 1) - 1][j].set_xlabel("t (s)")
        suptitle(fig, style, title, "estimated bounds / adaptive parameters")
        fig.tight_layout()
        save(fig, out_dir, "adaptive_parameters", style, written)

    # Commands.
    fig, axes = grid_of(style, 2, n, 2.6)
    for j, link in enumerate(links):
        f = link["follower"]
        for i, (u, label) in enumerate((("u0", "u0 (v or v')"), ("u1", "u1 (w or w')"))):
            ax = axes[i][j]
            shade_modes(ax, data, link, i == 0)
            ax.plot(t, data[f + "." + u], color=colour_of(robots, f), lw=1.4 * style.lw)
            unit = units.of(f + "." + u, "")
            ax.set_ylabel(label if not unit else "%s (%s)" % (u, unit))
            ax.set_title("%s: command %s" % (f, u))
            ax.grid(True, alpha=0.3)
        axes[-1][j].set_xlabel("t (s)")
    suptitle(fig, style, title, "commands")
    fig.tight_layout()
    save(fig, out_dir, "commands", style, written)


def plot_margins(data, robots, links, units, title, out_dir, style, written):
    """Links that avoid obstacles: the margins to an infeasible target and to the singularity of G."""
    links = [link for link in links if link["margins"]]
    if not links:
        return
    t = data["t"]
    fig, axes = grid_of(style, 2, len(links), 2.8)
    for j, link in enumerate(links):
        f = link["follower"]
        for i, (column, what) in enumerate((("avoid.feasibility_margin", "margin to an infeasible target"),
                                            ("avoid.singularity_margin", "|sin(g2 - g1)| of the l-l law"))):
            ax = axes[i][j]
            shade_modes(ax, data, link, i == 0)
            ax.axhline(0.0, color="0.6", lw=0.8 * style.lw)
            ax.plot(t, data[f + "." + column], color=colour_of(robots, f), lw=1.4 * style.lw)
            ax.set_ylabel(Units.label(column.split(".")[-1], units.of(f + "." + column, "")))
            ax.set_title("%s: %s" % (f, what))
            ax.grid(True, alpha=0.3)
            if ax.get_legend_handles_labels()[1] and not style.print:
                ax.legend(loc="best", fontsize=8)
        axes[-1][j].set_xlabel("t (s)")
    suptitle(fig, style, title, "leader-obstacle margins")
    fig.tight_layout()
    save(fig, out_dir, "avoidance_margins", style, written)


def plot_speeds(data, robots, units, title, out_dir, style, written):
    t = data["t"]
    fig, axes = plt.subplots(2, 1, figsize=style.figsize(9, 6, 2, 1), sharex=True)
    for r in robots:
        axes[0].plot(t, data[r + ".v"], color=colour_of(robots, r), lw=1.4 * style.lw, label=r)
        axes[1].plot(t, data[r + ".w"], color=colour_of(robots, r), lw=1.4 * style.lw, label=r)
    axes[0].set_ylabel(Units.label("v", units.of(robots[0] + ".v", "m/s")))
    axes[1].set_ylabel(Units.label("w", units.of(robots[0] + ".w", "rad/s")))
    axes[1].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8 if not style.print else None)
    suptitle(fig, style, title, "speeds (ground truth)")
    fig.tight_layout()
    save(fig, out_dir, "speeds", style, written)


def on_patch(data, robot, patches):
    """Per row, the index of the patch under the robot's axle centre (the last listed wins), or -1."""
    out = []
    for x, y in zip(data[robot + ".x"], data[robot + ".y"]):
        k = -1
        for i, p in enumerate(patches):
            if p["x_min"] <= x <= p["x_max"] and p["y_min"] <= y <= p["y_max"]:
                k = i
        out.append(k)
    return out


def shade_patches(ax, t, where, patches, ground_friction, labelled):
    """Spans of the time the robot is on each patch; each patch labelled once per figure."""
    start = None
    for k in range(len(where) + 1):
        current = where[k] if k < len(where) else -2
        if start is not None and current != where[start]:
            p = patches[where[start]]
            label = None
            if where[start] not in labelled:
                label = "on %s (friction %.3g)" % (p["name"] or "a patch", p["friction"])
                labelled.add(where[start])
            ax.axvspan(t[start], t[min(k, len(t) - 1)], color=patch_colour(p["friction"], ground_friction),
                       zorder=0, lw=0, label=label)
            start = None
        if start is None and current >= 0:
            start = k


def plot_slip(data, robots, wheels, patches, ground_friction, units, title, out_dir, style, written):
    """Each wheel's slip ratio and lateral slip against time, per robot (Bullet logs)."""
    if not wheels:
        return
    t = data["t"]
    names = [r for r in robots if r in wheels]
    fig, axes = plt.subplots(len(names), 2, figsize=style.figsize(13, 2.8 * len(names) + 1, len(names), 2),
                             squeeze=False, sharex=True)
    styles = ["-", "--", ":", "-."]
    for i, r in enumerate(names):
        where = on_patch(data, r, patches) if patches else []
        for j, (field, what, fallback) in enumerate((("slip_ratio", "slip ratio", ""),
                                                     ("lateral_slip", "lateral slip", "m/s"))):
            ax = axes[i][j]
            labelled = set()
            if patches:
                shade_patches(ax, t, where, patches, ground_friction, labelled)
            ax.axhline(0.0, color="0.6", lw=0.8 * style.lw)
            for n, k in enumerate(wheels[r]):
                column = "%s.wheel%d.%s" % (r, k, field)
                ax.plot(t, data[column], styles[n % len(styles)], color=colour_of(robots, r),
                        lw=1.3 * style.lw, label="wheel %d" % k)
            ax.set_ylabel(Units.label(what, units.of("%s.wheel%d.%s" % (r, wheels[r][0], field), fallback)))
            ax.set_title("%s: %s" % (r, what))
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8 if not style.print else None)
        axes[-1][0].set_xlabel("t (s)")
        axes[-1][1].set_xlabel("t (s)")
    suptitle(fig, style, title, "wheel slip (shaded: on a friction patch)")
    fig.tight_layout()
    save(fig, out_dir, "wheel_slip", style, written)


def main():
    parser = argparse.ArgumentParser(description="Plot a formation run's log.csv into DIR/plots/.")
    parser.add_argument("dir", help="run folder holding log.csv")
    parser.add_argument("--title", default="", help="shown above each figure (screen size only)")
    parser.add_argument("--log", default="", help="the log to read (default DIR/log.csv)")
    parser.add_argument("--format", default="png", help="comma-separated: png, pdf, svg")
    parser.add_argument("--size", default="screen", choices=["screen", "one-column", "two-column"])
    parser.add_argument("--patches", default="[]",
                        help='the ground\'s friction patches, JSON: [{"name", "x_min", "y_min", "x_max", "y_max", '
                             '"friction"}]')
    parser.add_argument("--ground-friction", type=float, default=1.0)
    parser.add_argument("--svg-text", action="store_true", help="SVG text as text, not outlines")
    args = parser.parse_args()
    formats = [f for f in args.format.split(",") if f]
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        fail("--format %s: expected png, pdf and/or svg, comma-separated" % args.format)
    try:
        patches = json.loads(args.patches)
        for p in patches:
            for key in ("x_min", "y_min", "x_max", "y_max", "friction"):
                p[key] = float(p[key])
            p["name"] = str(p.get("name", ""))
    except (ValueError, KeyError, TypeError) as error:
        fail("--patches: expected a JSON list of {name, x_min, y_min, x_max, y_max, friction} (%s)" % error)
    style = Style(args.size, formats, args.svg_text)
    log_path = args.log or os.path.join(args.dir, "log.csv")
    schema, missing = read_schema(log_path)
    header, data = read_log(log_path, schema, missing)
    units = Units(schema)
    robots, links, wheels = structure(header)
    if not robots:
        fail("%s: no robot columns (R.x, R.y, R.theta, R.v, R.w)" % log_path)
    out_dir = os.path.join(args.dir, "plots")
    os.makedirs(out_dir, exist_ok=True)
    title = args.title or os.path.basename(os.path.normpath(args.dir))
    written = []
    plot_trajectories(data, robots, patches, args.ground_friction, units, title, out_dir, style, written)
    plot_links(data, robots, links, units, title, out_dir, style, written)
    plot_margins(data, robots, links, units, title, out_dir, style, written)
    plot_speeds(data, robots, units, title, out_dir, style, written)
    plot_slip(data, robots, wheels, patches, args.ground_friction, units, title, out_dir, style, written)
    for path in written:
        print("wrote " + os.path.abspath(path))


if __name__ == "__main__":
    main()
