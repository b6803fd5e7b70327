# The Python module: loading worlds, runs in memory and to a folder, logs as
# NumPy arrays, summaries as dicts, sweeps, and laws written in Python.
import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import formation


def test_load_world_reads_the_file_and_its_overrides(default_world_path):
    w = formation.load_world(default_world_path)
    assert w.robots == ["r1", "r2", "r3"]
    assert w.followers == ["r2", "r3"]
    assert w.duration == 40 and w.seed == 7 and w.engine == "kinematic"
    w2 = formation.load_world(default_world_path, seed=11, duration=2.5)
    assert w2.seed == 11 and w2.duration == 2.5


def test_bad_world_names_file_line_and_key(tmp_path, default_world_path):
    text = open(default_world_path).read().replace("log_rate: 50", "log_rate: -3")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    line = text.splitlines().index("log_rate: -3") + 1
    with pytest.raises(formation.WorldError, match=rf"bad\.yaml:{line}:.*log_rate"):
        formation.load_world(str(bad))


def test_run_in_memory_gives_log_arrays_and_summary(default_world_path):
    w = formation.load_world(default_world_path, duration=4)
    r = formation.run(w)
    assert r["out"] is None
    log, summary = r["log"], r["summary"]
    t = log["t"]
    assert isinstance(t, np.ndarray) and t.dtype == np.float64
    assert len(t) == 4 * 50 + 1 and t[0] == 0.0 and math.isclose(t[-1], 4.0)
    assert np.all(np.diff(t) > 0)
    for column in ("r1.x", "r2.l", "r2.psi_err", "r3.l13", "r2.u0", "r2.gamma_bar0"):
        assert log[column].shape == t.shape
    assert log["r2.status"].dtype.kind == "U" and set(log["r2.status"]) <= {"ok", "hold", "hold_no_sample",
                                                                            "near_singular", "too_close"}
    # The leader drives a circle of radius 3 m about (0, 3).
    radius = np.hypot(log["r1.x"], log["r1.y"] - 3.0)
    assert np.allclose(radius, 3.0, atol=1e-6)
    assert [link["follower"] for link in summary["links"]] == ["r2", "r3"]
    assert summary["steps"] == 4000 and summary["seed"] == "7"  # a string: 64-bit seeds survive JSON readers


def test_run_to_folder_matches_memory_and_is_deterministic(tmp_path, default_world_path):
    w = formation.load_world(default_world_path, duration=3)
    a = formation.run(w, out=str(tmp_path / "a"))
    b = formation.run(w)
    for name in ("log.csv", "summary.json", "world.yaml"):
        assert (tmp_path / "a" / name).stat().st_size > 0
    assert json.loads((tmp_path / "a" / "summary.json").read_text()) == a["summary"]
    from_file = formation.read_log(str(tmp_path / "a" / "log.csv"))
    assert from_file.keys() == a["log"].keys() == b["log"].keys()
    for k, v in a["log"].items():
        same = dict(equal_nan=True) if v.dtype.kind == "f" else {}  # a blank cell (not yet measured) is NaN
        assert np.array_equal(v, b["log"][k], **same) and np.array_equal(v, from_file[k], **same), k
    w.seed = 8
    c = formation.run(w)
    assert not np.array_equal(c["log"]["r2.l"], a["log"]["r2.l"], equal_nan=True)  # another seed, other sensor noise


def test_sweep_runs_every_point_and_resumes(tmp_path, default_world_path):
    sweep = tmp_path / "laws.yaml"
    sweep.write_text(
        f"base: {default_world_path}\n"
        "seed: 3\n"
        "set:\n  duration: 3\n"
        "axes:\n"
        "  - name: law\n"
        "    path: formation[0].controller\n"
        "    values:\n"
        "      - {type: first_order, variant: lyapunov, lambda: [1, 1]}\n"
        "      - {type: first_order, variant: published, lambda: [2, 2]}\n")
    out = str(tmp_path / "out")
    r = formation.run_sweep(str(sweep), out, jobs=1)
    assert r["total"] == 2 and r["ran"] == 2 and len(r["runs"]) == 2
    assert os.path.getsize(r["results_csv"]) > 0
    assert r["runs"][0] != r["runs"][1]
    again = formation.run_sweep(str(sweep), out, jobs=1)
    assert again["ran"] == 0 and again["already_done"] == 2 and again["runs"] == r["runs"]


class AdaptiveLPsi:
    """The first-order law of the paper (eq. 17) with the Lyapunov adaptive
    law, gamma_bar' = G^T q~, written in NumPy: what the default world's r2
    runs in C++ (first_order, lyapunov, lambda [1, 1])."""

    kind = "l-psi"
    adaptive_names = ["gamma_bar0", "gamma_bar1", "calls"]

    def __init__(self, lam=1.0):
        self.lam = lam
        self.gamma_bar = np.zeros(2)
        self.calls = 0

    def update(self, inp):
        self.calls += 1
        u = -inp.G_inv @ (self.lam * inp.error) - self.gamma_bar
        self.gamma_bar = self.gamma_bar + inp.dt * (inp.G.T @ inp.error)
        return u[0], u[1], [self.gamma_bar[0], self.gamma_bar[1], self.calls]


def test_python_law_is_called_by_the_tick_and_matches_the_cpp_law(default_world_path):
    w = formation.load_world(default_world_path, duration=30)
    law = AdaptiveLPsi()
    r = formation.run(w, controllers={"r2": law})
    log, link = r["log"], r["summary"]["links"][0]
    assert link["follower"] == "r2" and link["controller"] == "python" and link["variant"] == "AdaptiveLPsi"
    # Called once per fresh usable sample of the 30 Hz sensor (2 % dropouts).
    assert 0.9 * 30 * 30 < law.calls <= 30 * 30 + 1
    assert log["r2.calls"][-1] == law.calls
    # The same law in C++ gives the same run, to rounding.
    cpp = formation.run(w)["log"]
    for column in ("r2.x", "r2.y", "r2.theta", "r2.u0", "r2.u1", "r2.gamma_bar0", "r2.gamma_bar1", "r3.x"):
        assert np.max(np.abs(log[column] - cpp[column])) < 1e-9, column
    assert np.array_equal(log["r1.x"], cpp["r1.x"])
    # And it converges: from 0.2 m and 0.6 rad off to millimetres and milliradians.
    e_l, e_psi = log["r2.l_err_true"], log["r2.psi_err_true"]
    assert abs(e_l[0]) > 0.05 and abs(e_psi[0]) > 0.3
    late = log["t"] >= 20
    assert np.max(np.abs(e_l[late])) < 0.01 and np.max(np.abs(e_psi[late])) < 0.02


def test_python_proportional_law_converges_with_its_lag(default_world_path):
    """u = G^-1 (-k q~) without adaptation: the error settles, to a lag of
    about |leader term| / k on the turning leader, smaller for a larger gain."""

    class Proportional:
        def __init__(self, k):
            self.k = k

        def update(self, inp):
            u = inp.G_inv @ (-self.k * inp.error)
            return u[0], u[1]

    w = formation.load_world(default_world_path, duration=30)
    lags = []
    for k in (1.0, 4.0):
        log = formation.run(w, controllers={"r2": Proportional(k)})["log"]
        late = log["t"] >= 20
        e = log["r2.l_err_true"][late]
        assert np.ptp(e) < 0.01  # settled
        lags.append(np.max(np.abs(e)))
    assert lags[1] < lags[0] / 2 and lags[1] < 0.02


def test_python_law_errors_reach_the_caller(tmp_path, default_world_path):
    w = formation.load_world(default_world_path, duration=2)

    class Broken:
        def update(self, inp):
            if inp.t > 1.0:
                raise ZeroDivisionError("law failed")
            return 0.0, 0.0

    with pytest.raises(ZeroDivisionError, match="law failed"):
        formation.run(w, out=str(tmp_path / "broken"), controllers={"r2": Broken()})
    assert not (tmp_path / "broken" / "log.csv").exists()

    class WrongKind:
        kind = "l-psi"

        def update(self, inp):
            return 0.0, 0.0

    with pytest.raises(ValueError, match="another kind"):
        formation.run(w, controllers={"r3": WrongKind()})  # r3 keeps l-l
    with pytest.raises(formation.WorldError, match="not a follower"):
        formation.run(w, controllers={"r1": WrongKind()})
    with pytest.raises(ValueError, match="update"):
        formation.run(w, controllers={"r2": object()})


# Run in a child interpreter: a law's NaN once crashed the process (SIGSEGV).
NON_FINITE_SCRIPT = """
import sys
import formation
w = formation.load_world(sys.argv[1], duration=2)
class NonFiniteLaw:
    def update(self, inp):
        return 0.1, %s
try:
    formation.run(w, controllers={"r2": NonFiniteLaw()})
    print("no error")
except ValueError as e:
    print("ValueError:", e)
formation.run(w)  # the interpreter goes on
print("survived")
"""


@pytest.mark.parametrize("value", ['float("nan")', 'float("inf")', '-float("inf")'])
def test_a_non_finite_command_is_a_value_error_naming_the_law(value, default_world_path):
    env = dict(os.environ)
    if os.environ.get("FORMATION_PYTHON_DIR"):
        env["PYTHONPATH"] = os.environ["FORMATION_PYTHON_DIR"]
    r = subprocess.run([sys.executable, "-c", NON_FINITE_SCRIPT % value, default_world_path], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    assert "ValueError: NonFiniteLaw.update returned a non-finite command (0.1, " in r.stdout, r.stdout
    assert "survived" in r.stdout


@pytest.mark.parametrize("names, message", [
    (["a,b"], "'a,b' is not a valid name"),
    (["a\nb"], r"'a\nb' is not a valid name"),
    ([""], "'' is not a valid name"),
    (["x" * 65], "'" + "x" * 65 + "' is not a valid name: use 1 to 64 letters, digits or '_'"),
    (["gain", "gain"], "'gain' is given twice"),
])
def test_bad_adaptive_names_are_value_errors_naming_the_law(names, message, default_world_path):
    w = formation.load_world(default_world_path, duration=1)

    class BadNames:
        adaptive_names = names

        def update(self, inp):
            return 0.0, 0.0, [0.0] * len(names)

    with pytest.raises(ValueError, match="BadNames.adaptive_names: " + re.escape(message)):
        formation.run(w, controllers={"r2": BadNames()})
    BadNames.adaptive_names = ["gain_1", "Gain2"]  # letters, digits and '_' are names
    BadNames.update = lambda self, inp: (0.0, 0.0, [0.0, 0.0])
    assert "r2.gain_1" in formation.run(w, controllers={"r2": BadNames()})["log"]
