# How much a law written in Python costs against the same law in C++: the
# default world's kinematic twin with its sensors at 1 kHz (a law update at every engine
# step), r2 on the C++ first-order law, on the same law in NumPy, and on a
# Python law that returns a constant (the crossing into Python alone).
# Best of three runs each.
#   python3 examples/python/law_speed.py
import os
import sys
import tempfile
import time

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "build", "python"))
import formation  # noqa: E402


class AdaptiveLPsi:  # paper eq. 17, Lyapunov adaptive law (as the world's C++ law)
    kind = "l-psi"
    adaptive_names = ["gamma_bar0", "gamma_bar1"]

    def __init__(self):
        self.gamma_bar = np.zeros(2)
        self.calls = 0

    def update(self, inp):
        self.calls += 1
        u = -inp.G_inv @ inp.error - self.gamma_bar
        self.gamma_bar = self.gamma_bar + inp.dt * (inp.G.T @ inp.error)
        return u[0], u[1], self.gamma_bar.tolist()


class Constant:
    def update(self, inp):
        return 0.0, 0.0


def best_of_three(run):
    times = []
    for _ in range(3):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


text = open(os.path.join(formation.data_dir(), "worlds", "default_kinematic.yaml")).read()
text = text.replace("rate: 30", "rate: 1000").replace("latency: 0.02", "latency: 0")
with tempfile.NamedTemporaryFile("w", suffix=".yaml") as f:
    f.write(text)
    f.flush()
    world = formation.load_world(f.name)
    law = AdaptiveLPsi()
    cpp = best_of_three(lambda: formation.run(world))
    numpy_law = best_of_three(lambda: formation.run(world, controllers={"r2": law}))
    constant = best_of_three(lambda: formation.run(world, controllers={"r2": Constant()}))
updates = law.calls // 3
print(f"{updates} updates of r2 in {world.duration:g} s simulated:")
print(f"  C++ laws              {cpp:.3f} s")
print(f"  r2 on NumPy eq. 17    {numpy_law:.3f} s  (+{(numpy_law - cpp) / updates * 1e6:.1f} us an update)")
print(f"  r2 on a constant      {constant:.3f} s  (+{(constant - cpp) / updates * 1e6:.1f} us an update)")
