# %% [markdown]
# # The formation testbed from Python
#
# A notebook-style tour (cells marked `# %%`; run it whole with
# `python3 examples/python/tour.py`, or cell by cell in an editor that knows
# the marks). The module is built into `build/python/` (see docs/python.md);
# after `cmake --install` it is in the prefix's `lib/python3/dist-packages`.

# %%
import os
import sys
import time

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "build", "python"))  # the build tree's module
import formation  # noqa: E402

# %% [markdown]
# ## Load a world and run it in memory
# The shipped worlds are in `formation.data_dir()`; any world file works.

# %%
world = formation.load_world(os.path.join(formation.data_dir(), "worlds", "default.yaml"), duration=20)
print(world, "followers:", world.followers)
run = formation.run(world)  # out="some/folder" writes log.csv, summary.json, world.yaml as `formation run`
log, summary = run["log"], run["summary"]
print(f"{len(log['t'])} log rows, {len(log)} columns, {run['wall_seconds']:.2f} s")

# %% [markdown]
# ## The log is a dict of NumPy arrays; the summary a dict

# %%
for link in summary["links"]:
    e = link["errors"]
    print(f"{link['follower']} ({link['model']}, {link['controller']}/{link['variant']}): "
          f"settled at {link['settling_time']:.2f} s, final errors "
          + ", ".join(f"{k} {v['final']:+.4f}" for k, v in e.items()))
late = log["t"] > 10
print("r2 distance error after 10 s: rms", np.sqrt(np.mean(log["r2.l_err_true"][late] ** 2)))

# %% [markdown]
# ## A law written in Python
# `update(inp)` gets the measured formation state `inp.q`, its error
# `inp.error`, the model matrix `inp.G` and its inverse `inp.G_inv`, the
# follower's odometry `inp.v, inp.w`, the sensor's rates and raw targets, and
# returns the command (v, w), optionally with its adaptive parameters, which
# are logged under `adaptive_names`. Here: the first-order law of the paper
# (eq. 17) with the Lyapunov adaptive law, written out in NumPy.

# %%
class AdaptiveLPsi:
    kind = "l-psi"
    adaptive_names = ["gamma_bar0", "gamma_bar1"]

    def __init__(self, lam=1.0):
        self.lam = lam
        self.gamma_bar = np.zeros(2)

    def update(self, inp):
        u = -inp.G_inv @ (self.lam * inp.error) - self.gamma_bar
        self.gamma_bar += inp.dt * (inp.G.T @ inp.error)
        return u[0], u[1], self.gamma_bar.tolist()


start = time.perf_counter()
cpp = formation.run(world)
cpp_s = time.perf_counter() - start
law = AdaptiveLPsi()
start = time.perf_counter()
py = formation.run(world, controllers={"r2": law})
py_s = time.perf_counter() - start
print(f"C++ laws: {cpp_s:.3f} s; with r2 on the Python law: {py_s:.3f} s")
diff = np.max(np.abs(py["log"]["r2.l_err_true"] - cpp["log"]["r2.l_err_true"]))
print(f"largest difference from the C++ law's r2 distance error: {diff:.2e} m")

# %% [markdown]
# ## A sweep
# Sweep files are as for `formation sweep`; the result holds every run's record.

# %%
import tempfile  # noqa: E402

with tempfile.TemporaryDirectory() as tmp:
    sweep = os.path.join(tmp, "gains.yaml")
    with open(sweep, "w") as f:
        f.write(f"base: {world.source}\nseed: 1\nset:\n  duration: 15\naxes:\n"
                "  - name: lambda\n    path: formation[0].controller.lambda\n"
                "    values: [[0.5, 0.5], [1, 1], [2, 2]]\n")
    result = formation.run_sweep(sweep, os.path.join(tmp, "out"))
    print(f"{result['ran']} runs; records: {list(result['runs'][0].keys())}")
