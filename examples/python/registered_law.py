# A law written in Python and registered by name: world files then name it
# as `controller: {type: my_proportional, k_l: 2}`, its keys are read (and
# checked, with file:line errors) like a shipped law's, and runs and sweeps
# from Python use it. Runs in a few seconds:
#   python3 examples/python/registered_law.py
import os
import sys
import tempfile

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "build", "python"))  # the build tree's module
import formation  # noqa: E402


class MyProportional:
    """u = G^-1 (-K q~), K = diag(k_l, k_psi), on an l-psi link."""

    kind = "l-psi"
    # The world file's keys and their defaults; the default's type says how
    # a key is read (a float: a number, an int: a whole number, a bool, a
    # str, [a, b]: one number or two).
    parameters = {"k_l": 1.0, "k_psi": 2.0}
    ranges = {"k_l": (1e-6, 1e6), "k_psi": (1e-6, 1e6)}  # each [lo, hi]; None: open
    adaptive_names = ["error_integral"]  # logged as FOLLOWER.error_integral

    def __init__(self, k_l, k_psi):  # one object per link, given the read values
        self.k = np.array([k_l, k_psi])
        self.integral = 0.0

    def update(self, inp):
        self.integral += inp.dt * np.linalg.norm(inp.error)
        u = inp.G_inv @ (-self.k * inp.error)
        return u[0], u[1], [self.integral]


formation.register_law("my_proportional", MyProportional)

# The default world's kinematic twin with r2 on the registered law.
text = open(os.path.join(formation.data_dir(), "worlds", "default_kinematic.yaml")).read()
text = text.replace("controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}",
                    "controller: {type: my_proportional, k_l: 2}", 1)
with tempfile.TemporaryDirectory() as tmp:
    world_path = os.path.join(tmp, "world.yaml")
    with open(world_path, "w") as f:
        f.write(text)

    run = formation.run(formation.load_world(world_path, duration=20))
    r2 = run["summary"]["links"][0]
    late = run["log"]["t"] >= 10
    print(f"r2 on {r2['controller']}: |l error| after 10 s at most "
          f"{np.max(np.abs(run['log']['r2.l_err_true'][late])):.4f} m; "
          f"error integral {run['log']['r2.error_integral'][-1]:.3f}")

    # A bad value names the file, line and key.
    with open(os.path.join(tmp, "bad.yaml"), "w") as f:
        f.write(text.replace("k_l: 2", "k_l: -2"))
    try:
        formation.load_world(os.path.join(tmp, "bad.yaml"))
    except formation.WorldError as e:
        print("a bad gain:", e)

    # A sweep over its gain: the lag behind the turning leader shrinks as 1 / k_l.
    sweep = os.path.join(tmp, "gains.yaml")
    with open(sweep, "w") as f:
        f.write(f"base: {world_path}\nseed: 1\nset:\n  duration: 20\naxes:\n"
                "  - name: k_l\n    path: formation[0].controller.k_l\n    values: [0.5, 1, 4]\n")
    result = formation.run_sweep(sweep, os.path.join(tmp, "out"))
    for record in sorted(result["runs"], key=lambda r: float(r["values"]["k_l"])):
        print(f"  {record['controllers']}, k_l = {record['values']['k_l']}: "
              f"final distance error {record['final_distance_error']:.4f} m")
