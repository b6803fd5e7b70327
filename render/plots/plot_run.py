#!/usr/bin/env python3
"""Plots of one formation run, like the paper's figures 6-12.

Usage: plot_run.py DIR [--title TITLE] [--log LOG]

Reads DIR/log.csv (or LOG) (columns in docs/world-files.md: t; per robot R.x, R.y,
R.theta, R.v, R.w; per link, named by its follower F, F.<q>, F.<q>_err,
F.<q>_err_true, F.u0, F.u1, the adaptive parameters, F.status) and writes
DIR/plots/:
  trajectories.png        paths in the plane, start and end marked (figs. 6, 9, 12)
  formation_errors.png    each link's errors, ground truth and measured (figs. 7, 10)
  formation_state.png     each link's measured q against the desired q
  adaptive_parameters.png gamma_bar / adaptive parameters over time (figs. 8, 11)
  commands.png            each follower's commands u0, u1
  speeds.png              every robot's v and w
Each file is written to NAME.tmp and renamed, so no half-written plot is left.
Prints "wrote PATH" per file. Exit codes: 0 done, 2 bad input, 3 matplotlib missing.
"""
import argparse
import csv
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as error:  # pragma: no cover - depends on the machine
    print("plot_run.py: matplotlib is missing (%s): install the Debian package python3-matplotlib" % error,
          file=sys.stderr)
    sys.exit(3)

# The renderer's palette (render/src/scene.cc), so robots keep their colours.
PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#8C5933", "#666666"]
ROBOT_FIELDS = ("x", "y", "theta", "v", "w")
ANGLE_NAMES = ("psi", "theta", "phi")
TEXT_COLUMNS = ("status", "mode")  # F.status, F.mode; every other column is a number


def fail(message):
    print("plot_run.py: " + message, file=sys.stderr)
    sys.exit(2)


def read_log(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as error:
        fail("%s: cannot read the log (%s)" % (path, error.strerror))
    if not rows or not rows[0] or rows[0][0] != "t":
        fail("%s: expected a header row starting with t" % path)
    header = rows[0]
    data = {name: [] for name in header}
    for number, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            fail("%s:%d: expected %d values, found %d" % (path, number, len(header), len(row)))
        for name, cell in zip(header, row):
            if name in TEXT_COLUMNS or any(name.endswith("." + c) for c in TEXT_COLUMNS):
                data[name].append(cell)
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
    """Robots (in header order) and links {follower: {q, adaptive}}."""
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
        q = [c for c in own if c + "_err" in own and c + "_err_true" in own]
        taken = set(q) | {c + "_err" for c in q} | {c + "_err_true" for c in q} | {c + "_rate" for c in q} | {
            "u0", "u1", "status", "mode"}
        adaptive = [c for c in own if c not in taken]
        links.append({"follower": f, "q": q, "adaptive": adaptive, "mode": "mode" in own})
    return robots, links


def unit(q):
    return "rad" if any(q.startswith(a) for a in ANGLE_NAMES) else "m"


def save(fig, out_dir, name, written):
    path = os.path.join(out_dir, name)
    tmp = path + ".tmp"
    fig.savefig(tmp, format="png", dpi=120)
    plt.close(fig)
    os.replace(tmp, path)
    written.append(path)


def colour_of(robots, name):
    return PALETTE[robots.index(name) % len(PALETTE)] if name in robots else "k"


def suptitle(fig, title, what):
    fig.suptitle("%s: %s" % (title, what) if title else what, fontsize=13)


def plot_trajectories(data, robots, title, out_dir, written):
    fig, ax = plt.subplots(figsize=(8, 7))
    for r in robots:
        x, y, th = data[r + ".x"], data[r + ".y"], data[r + ".theta"]
        c = colour_of(robots, r)
        ax.plot(x, y, color=c, lw=1.8, label=r)
        ax.plot(x[0], y[0], "o", color=c, mfc="white", ms=7)
        ax.plot(x[-1], y[-1], marker=(3, 0, math.degrees(th[-1]) - 90), color=c, ms=11, ls="none")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", title="o start, triangle end")
    suptitle(fig, title, "trajectories")
    fig.tight_layout()
    save(fig, out_dir, "trajectories.png", written)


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


def grid_of(n_rows, n_cols, height):
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(6 * n_cols + 2, height * n_rows + 1), squeeze=False,
                             sharex=True)
    return fig, axes


def plot_links(data, robots, links, title, out_dir, written):
    t = data["t"]
    n = len(links)
    if n == 0:
        return
    rows = max(len(link["q"]) for link in links)
    # Errors: ground truth (the metrics use it) and what the sensor made of it.
    fig, axes = grid_of(rows, n, 3.0)
    for j, link in enumerate(links):
        f = link["follower"]
        for i, q in enumerate(link["q"]):
            ax = axes[i][j]
            shade_modes(ax, data, link, True)
            ax.axhline(0.0, color="0.6", lw=0.8)
            ax.plot(t, data[f + "." + q + "_err"], color="0.55", lw=0.8, label="measured")
            ax.plot(t, data[f + "." + q + "_err_true"], color=colour_of(robots, f), lw=1.8, label="ground truth")
            ax.set_ylabel("%s error (%s)" % (q, unit(q.rsplit(".", 1)[-1])))
            ax.set_title("%s: %s - %s_d" % (f, q, q))
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        for i in range(len(link["q"]), rows):
            axes[i][j].set_visible(False)
        axes[len(link["q"]) - 1][j].set_xlabel("t (s)")
    suptitle(fig, title, "formation errors")
    fig.tight_layout()
    save(fig, out_dir, "formation_errors.png", written)

    # State against the desired value (q_d = q - error, both measured).
    fig, axes = grid_of(rows, n, 3.0)
    for j, link in enumerate(links):
        f = link["follower"]
        for i, q in enumerate(link["q"]):
            ax = axes[i][j]
            shade_modes(ax, data, link, True)
            measured = data[f + "." + q]
            desired = [a - b for a, b in zip(measured, data[f + "." + q + "_err"])]
            ax.plot(t, desired, "--", color="0.3", lw=1.2, label=q + "_d")
            ax.plot(t, measured, color=colour_of(robots, f), lw=1.8, label=q + " (measured)")
            ax.set_ylabel("%s (%s)" % (q, unit(q.rsplit(".", 1)[-1])))
            ax.set_title("%s: %s" % (f, q))
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        for i in range(len(link["q"]), rows):
            axes[i][j].set_visible(False)
        axes[len(link["q"]) - 1][j].set_xlabel("t (s)")
    suptitle(fig, title, "formation state")
    fig.tight_layout()
    save(fig, out_dir, "formation_state.png", written)

    # Adaptive parameters (gamma_bar for the first-order law, theta_hat, eps,
    # rho_hat for the second-order one), one panel per law of the link.
    groups = [[g for g in groups_of(link) if g[2]] for link in links]
    arows = max(len(g) for g in groups)
    if arows > 0:
        fig, axes = grid_of(arows, n, 3.5)
        for j, link in enumerate(links):
            f = link["follower"]
            for i, (prefix, _, adaptive) in enumerate(groups[j]):
                ax = axes[i][j]
                shade_modes(ax, data, link, True)
                for k, a in enumerate(adaptive):
                    ax.plot(t, data[f + "." + a], lw=1.6, label=a, color=PALETTE[(k + 4) % len(PALETTE)])
                ax.set_title("%s: adaptive parameters%s" % (f, " (" + prefix[:-1] + " law)" if prefix else ""))
                ax.grid(True, alpha=0.3)
                ax.legend(loc="best", fontsize=8)
            for i in range(len(groups[j]), arows):
                axes[i][j].set_visible(False)
            axes[max(len(groups[j]), 1) - 1][j].set_xlabel("t (s)")
        suptitle(fig, title, "estimated bounds / adaptive parameters")
        fig.tight_layout()
        save(fig, out_dir, "adaptive_parameters.png", written)

    # Commands.
    fig, axes = grid_of(2, n, 2.6)
    for j, link in enumerate(links):
        f = link["follower"]
        for i, (u, label) in enumerate((("u0", "u0 (v or v')"), ("u1", "u1 (w or w')"))):
            ax = axes[i][j]
            shade_modes(ax, data, link, i == 0)
            ax.plot(t, data[f + "." + u], color=colour_of(robots, f), lw=1.4)
            ax.set_ylabel(label)
            ax.set_title("%s: command %s" % (f, u))
            ax.grid(True, alpha=0.3)
        axes[-1][j].set_xlabel("t (s)")
    suptitle(fig, title, "commands")
    fig.tight_layout()
    save(fig, out_dir, "commands.png", written)


def plot_speeds(data, robots, title, out_dir, written):
    t = data["t"]
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for r in robots:
        axes[0].plot(t, data[r + ".v"], color=colour_of(robots, r), lw=1.4, label=r)
        axes[1].plot(t, data[r + ".w"], color=colour_of(robots, r), lw=1.4, label=r)
    axes[0].set_ylabel("v (m/s)")
    axes[1].set_ylabel("w (rad/s)")
    axes[1].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    suptitle(fig, title, "speeds (ground truth)")
    fig.tight_layout()
    save(fig, out_dir, "speeds.png", written)


def main():
    parser = argparse.ArgumentParser(description="Plot a formation run's log.csv into DIR/plots/.")
    parser.add_argument("dir", help="run folder holding log.csv")
    parser.add_argument("--title", default="", help="shown above each figure")
    parser.add_argument("--log", default="", help="the log to read (default DIR/log.csv)")
    args = parser.parse_args()
    log_path = args.log or os.path.join(args.dir, "log.csv")
    header, data = read_log(log_path)
    robots, links = structure(header)
    if not robots:
        fail("%s: no robot columns (R.x, R.y, R.theta, R.v, R.w)" % log_path)
    out_dir = os.path.join(args.dir, "plots")
    os.makedirs(out_dir, exist_ok=True)
    title = args.title or os.path.basename(os.path.normpath(args.dir))
    written = []
    plot_trajectories(data, robots, title, out_dir, written)
    plot_links(data, robots, links, title, out_dir, written)
    plot_speeds(data, robots, title, out_dir, written)
    for path in written:
        print("wrote " + os.path.abspath(path))


if __name__ == "__main__":
    main()
