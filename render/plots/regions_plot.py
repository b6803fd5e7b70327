#!/usr/bin/env python3
"""The region-of-attraction figures of REPRODUCTION.md.

Usage: regions_plot.py REGIONS_JSON IMAGES_DIR

Reads the maps `formation reproduce` writes (OUT/regions/regions.json: per
simulation and law, the verdict of each start at each step, [step][dpsi][dl])
and writes IMAGES_DIR/regions_<simulation>.png: a panel per law (columns) and
step (rows), each cell coloured by its verdict. Each file is written to
NAME.tmp.png and renamed. Prints "wrote PATH" per file. Exit codes: 0 done,
2 bad input, 3 matplotlib missing.
"""
import json
import os
import sys
from safe_write import open_for_writing  # beside this script

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
except ImportError as error:  # pragma: no cover - depends on the machine
    print("regions_plot.py: matplotlib is missing (%s): install the Debian package python3-matplotlib" % error,
          file=sys.stderr)
    sys.exit(3)

# Verdict -> (index, colour, legend text).
VERDICTS = {
    "converges": (0, "#2e7d32", "converges"),
    "not_settled": (1, "#f9a825", "not settled"),
    "still_avoiding": (2, "#6a8fd0", "still avoiding"),
    "diverges": (3, "#c62828", "diverges"),
}
COLOURS = ListedColormap([c for _, c, _ in sorted(VERDICTS.values())])


def fail(message):
    print("regions_plot.py: " + message, file=sys.stderr)
    sys.exit(2)


def figure(sim, maps, path):
    steps = maps[0]["steps"]
    fig, axes = plt.subplots(len(steps), len(maps), figsize=(2.9 * len(maps) + 0.6, 2.6 * len(steps) + 0.6),
                             squeeze=False, sharex=True, sharey=True)
    for col, m in enumerate(maps):
        for row, step in enumerate(m["steps"]):
            ax = axes[row][col]
            grid = m["verdict"][row]
            try:
                values = [[VERDICTS[v][0] for v in cells] for cells in grid]
            except KeyError as error:
                fail("%s: unknown verdict %s" % (sim, error))
            ax.imshow(values, cmap=COLOURS, vmin=-0.5, vmax=len(VERDICTS) - 0.5, origin="lower", aspect="auto")
            ax.set_xticks(range(len(m["dl"])))
            ax.set_xticklabels(m["dl"], fontsize=7)
            ax.set_yticks(range(len(m["dpsi"])))
            ax.set_yticklabels(m["dpsi"], fontsize=7)
            ax.set_title("%s, dt %s s" % (m["law"], step), fontsize=9)
            zero_l, zero_psi = m["dl"].index("0"), m["dpsi"].index("0")
            ax.plot([zero_l], [zero_psi], marker="+", color="white", markersize=8)
            if row == len(steps) - 1:
                ax.set_xlabel("dl (initial l - l_d)", fontsize=8)
            if col == 0:
                ax.set_ylabel("dpsi [rad]", fontsize=8)
    handles = [Patch(color=c, label=t) for _, c, t in sorted(VERDICTS.values())]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle("Simulation %s: region of attraction (+: the desired formation)" % sim[3:], fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    tmp = path[:-len(".png")] + ".tmp.png"
    with open_for_writing(tmp) as f:
        fig.savefig(f, dpi=110, format="png")
    plt.close(fig)
    os.replace(tmp, path)
    print("wrote " + os.path.abspath(path))


def main():
    if len(sys.argv) != 3:
        fail("usage: regions_plot.py REGIONS_JSON IMAGES_DIR")
    try:
        with open(sys.argv[1]) as f:
            maps = json.load(f)
    except (OSError, ValueError) as error:
        fail("%s: %s" % (sys.argv[1], error))
    if not isinstance(maps, list) or not maps:
        fail("%s: expected a list of maps" % sys.argv[1])
    os.makedirs(sys.argv[2], exist_ok=True)
    by_sim = {}
    for m in maps:
        by_sim.setdefault(m["sweep"], []).append(m)
    for sim, group in by_sim.items():
        figure(sim, group, os.path.join(sys.argv[2], "regions_%s.png" % sim))


if __name__ == "__main__":
    main()
