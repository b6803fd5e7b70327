# Laws written in Python and registered by name: world files name them as
# `controller: {type: NAME, ...}`, their keys are read by the strict reader,
# and runs, sweeps, summaries and logs carry the name like a shipped law's.
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import formation


class PyFirstOrder:
    """The first-order law (eq. 17) with the Lyapunov adaptive law, in NumPy."""

    parameters = {"lam": [1.0, 1.0], "adaptation_rate": 1.0}
    ranges = {"lam": (1e-6, 1e6), "adaptation_rate": (1e-6, 1e6)}
    adaptive_names = ["gamma_bar0", "gamma_bar1"]

    def __init__(self, lam, adaptation_rate):
        self.lam = lam  # a NumPy array: a pair is one number or [a, b] in the file
        self.rate = adaptation_rate
        self.gamma_bar = np.zeros(2)

    def update(self, inp):
        u = -inp.G_inv @ (self.lam * inp.error) - self.gamma_bar
        self.gamma_bar = self.gamma_bar + self.rate * inp.dt * (inp.G.T @ inp.error)
        return u[0], u[1], self.gamma_bar.tolist()


class PyProportional:
    """u = G^-1 (-K q~), K = diag(k_l, k_psi): no adaptation, so it lags a turning leader."""

    kind = "l-psi"
    parameters = {"k_l": 1.0, "k_psi": 2.0, "window": 3, "verbose": False, "label": "plain"}
    ranges = {"k_l": (1e-6, 1e6), "k_psi": (1e-6, None), "window": (1, 100)}
    adaptive_names = ["calls"]

    def __init__(self, k_l, k_psi, window, verbose, label):
        assert isinstance(window, int) and isinstance(verbose, bool) and isinstance(label, str)
        if label == "refused":
            raise ValueError("label 'refused' is refused")
        self.k = np.array([k_l, k_psi])
        self.calls = 0

    def update(self, inp):
        self.calls += 1
        u = inp.G_inv @ (-self.k * inp.error)
        return u[0], u[1], [self.calls]


formation.register_law("py_first_order", PyFirstOrder)
formation.register_law("py_proportional", PyProportional, description="a proportional law in Python")


def world_text(default_world_path, r2_controller, r3_controller=None):
    text = open(default_world_path).read()
    shipped = "controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}"
    assert text.count(shipped) == 2
    text = text.replace(shipped, "controller: " + r2_controller, 1)
    if r3_controller:
        text = text.replace(shipped, "controller: " + r3_controller, 1)
    return text


def write_world(tmp_path, text, name="w.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_registered_law_runs_from_a_world_file_and_equals_the_cpp_law(tmp_path, default_world_path):
    text = world_text(default_world_path, "{type: py_first_order, lam: [1, 1]}", "{type: py_first_order, lam: 1}")
    w = formation.load_world(write_world(tmp_path, text), duration=30)
    r = formation.run(w, out=str(tmp_path / "run"))
    log, links = r["log"], r["summary"]["links"]
    for link in links:  # named as a shipped law is: by its type
        assert link["controller"] == "py_first_order" and link["variant"] == ""
    # The same law in C++ on both links (l-psi and l-l) gives the same run, to rounding.
    cpp = formation.run(formation.load_world(default_world_path, duration=30))["log"]
    for column in ("r2.x", "r2.y", "r2.theta", "r2.u0", "r2.u1", "r2.gamma_bar0", "r2.gamma_bar1",
                   "r3.x", "r3.y", "r3.u0", "r3.gamma_bar1"):
        assert np.max(np.abs(log[column] - cpp[column])) < 1e-9, column
    # It converges: r2 from 0.2 m and 0.6 rad off to below 1 cm and 0.02 rad, r3 below 1 cm.
    assert abs(log["r2.l_err_true"][0]) > 0.05 and abs(log["r2.psi_err_true"][0]) > 0.3
    late = log["t"] >= 20
    assert np.max(np.abs(log["r2.l_err_true"][late])) < 0.01
    assert np.max(np.abs(log["r2.psi_err_true"][late])) < 0.02
    assert np.max(np.abs(log["r3.l13_err_true"][late])) < 0.01
    assert np.max(np.abs(log["r3.l23_err_true"][late])) < 0.01
    # The run folder's world names the law as the file did.
    assert "type: py_first_order" in (tmp_path / "run" / "world.yaml").read_text()


@pytest.mark.skipif(not os.environ.get("FORMATION_CLI"), reason="FORMATION_CLI (set by CTest) names the program")
def test_a_registered_laws_run_folder_renders(tmp_path, default_world_path):
    """`formation render` reads the run's world.yaml without the Python law
    (a law it does not know is kept by name) and draws the run."""
    w = formation.load_world(write_world(tmp_path, world_text(default_world_path, "{type: py_proportional}")),
                             duration=2)
    out = tmp_path / "run"
    formation.run(w, out=str(out))
    done = subprocess.run([os.environ["FORMATION_CLI"], "render", str(out), "--no-video", "--no-plots", "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (out / "snapshot_final.png").stat().st_size > 0


def test_registered_law_reads_its_keys_and_defaults(tmp_path, default_world_path):
    w = formation.load_world(write_world(tmp_path, world_text(default_world_path, "{type: py_proportional}")),
                             duration=2)
    log = formation.run(w)["log"]
    assert log["r2.calls"][-1] > 0.9 * 2 * 30  # one object for r2, called once per usable 30 Hz sample
    assert "r3.calls" not in log  # r3 keeps the shipped law

    seen = []

    class Recording(PyProportional):
        def __init__(self, **values):
            seen.append(values)
            super().__init__(**values)

    formation.register_law("py_recording", Recording)
    text = world_text(default_world_path, "{type: py_recording, k_l: 2, window: 7, verbose: true, label: x}")
    formation.run(formation.load_world(write_world(tmp_path, text), duration=0.1))
    assert seen[-1] == {"k_l": 2.0, "k_psi": 2.0, "window": 7, "verbose": True, "label": "x"}
    assert isinstance(seen[-1]["k_l"], float) and isinstance(seen[-1]["window"], int)


def test_sweep_over_a_registered_laws_gain_gives_results_per_point(tmp_path, default_world_path):
    base = write_world(tmp_path, world_text(default_world_path, "{type: py_proportional, k_l: 1}"), "base.yaml")
    sweep = tmp_path / "gains.yaml"
    sweep.write_text(f"base: {base}\nseed: 3\nset:\n  duration: 30\naxes:\n"
                     "  - name: k\n    path: formation[0].controller.k_l\n    values: [0.5, 4]\n")
    out = tmp_path / "out"
    r = formation.run_sweep(str(sweep), str(out), jobs=2, keep_logs=True)  # two threads, each calling Python
    assert r["total"] == 2 and r["ran"] == 2 and r["failed"] == 0
    runs = sorted(r["runs"], key=lambda record: float(record["values"]["k"]))
    assert [record["values"]["k"] for record in runs] == ["0.5", "4"]
    lags = []
    for record in runs:
        assert record["controllers"].startswith("py_proportional")
        assert record["links"][0]["controller"] == "py_proportional"
        log = formation.read_log(str(out / "logs" / str(record["id"]) / "log.csv"))
        e = log["r2.l_err_true"][log["t"] >= 20]
        assert np.ptp(e) < 0.01  # settled, to a lag of about |leader term| / k_l
        lags.append(np.max(np.abs(e)))
    assert lags[1] < lags[0] / 4 and lags[1] < 0.02
    rows = open(r["results_csv"]).read().splitlines()
    assert len(rows) == 3 and all("py_proportional" in row for row in rows[1:])


def test_a_registered_laws_failure_in_a_sweep_thread_reaches_the_caller(tmp_path, default_world_path):
    class FailsLate(PyProportional):
        def update(self, inp):
            if inp.t > 0.5:
                raise ZeroDivisionError("law failed in a sweep")
            return super().update(inp)

    formation.register_law("py_fails_late", FailsLate)
    base = write_world(tmp_path, world_text(default_world_path, "{type: py_fails_late}"), "base.yaml")
    sweep = tmp_path / "fails.yaml"
    sweep.write_text(f"base: {base}\nseed: 3\nset:\n  duration: 1\naxes:\n"
                     "  - name: k\n    path: formation[0].controller.k_l\n    values: [1, 2]\n")
    with pytest.raises(RuntimeError, match="law failed in a sweep"):
        formation.run_sweep(str(sweep), str(tmp_path / "out"), jobs=2)


@pytest.mark.parametrize("value, message", [
    ("k_x: 2", r"formation\[0\]\.controller\.k_x: unknown key"),
    ("k_l: -1", r"formation\[0\]\.controller\.k_l: expected a value in \[1e-06, 1000000\], got -1"),
    ("k_psi: 0", r"formation\[0\]\.controller\.k_psi: expected a value in"),
    ("k_l: fast", r"formation\[0\]\.controller\.k_l: expected a number, got 'fast'"),
    ("k_l: [1, 2]", r"formation\[0\]\.controller\.k_l: expected a number"),
    ("window: 2.5", r"formation\[0\]\.controller\.window: expected a whole number, got 2\.5"),
    ("window: 0", r"formation\[0\]\.controller\.window: expected a value in \[1, 100\]"),
    ("verbose: 3", r"formation\[0\]\.controller\.verbose:"),
    ("label: refused", r"formation\[0\]\.controller: PyProportional\(.*label='refused'\): ValueError: label 'refused'"),
])
def test_bad_keys_of_a_registered_law_name_file_line_and_key(tmp_path, default_world_path, value, message):
    text = world_text(default_world_path, "{type: py_proportional, " + value + "}")
    line = next(n for n, row in enumerate(text.splitlines(), 1) if "type: py_proportional" in row)
    path = write_world(tmp_path, text, "bad.yaml")
    with pytest.raises(formation.WorldError, match=rf"bad\.yaml:{line}: {message}") as error:
        formation.load_world(path)
    assert "\n" not in str(error.value)


def test_a_registered_law_refuses_links_it_cannot_keep(tmp_path, default_world_path):
    text = world_text(default_world_path, "{type: first_order}", "{type: py_proportional}")  # r3 is l-l
    line = next(n for n, row in enumerate(text.splitlines(), 1) if "type: py_proportional" in row)
    with pytest.raises(formation.WorldError, match=rf"w\.yaml:{line}: .*PyProportional\.kind is 'l-psi', "
                                                    "this link is l-l"):
        formation.load_world(write_world(tmp_path, text))
    graph = os.path.join(formation.data_dir(), "worlds", "formations", "distance_square4.yaml")
    text = re.sub(r"type: distance_gradient[^}]*", "type: py_first_order", open(graph).read())
    with pytest.raises(formation.WorldError, match=r"not a graph link"):
        formation.load_world(write_world(tmp_path, text, "graph.yaml"))


def test_registration_errors_are_clear(tmp_path, default_world_path):
    with pytest.raises(ValueError, match="law 'py_proportional' is registered twice"):
        formation.register_law("py_proportional", PyProportional)
    with pytest.raises(ValueError, match="law 'first_order' is registered twice"):
        formation.register_law("first_order", PyProportional)

    class NoUpdate:
        parameters = {"k": 1.0}

    with pytest.raises(ValueError, match=r"NoUpdate: a Python law needs a method update\(inp\)"):
        formation.register_law("py_no_update", NoUpdate)
    with pytest.raises(TypeError, match="expected a class"):
        formation.register_law("py_instance", PyProportional(1.0, 2.0, 3, False, "plain"))

    def law(**attributes):
        return type("Bad", (), {"update": lambda self, inp: (0.0, 0.0), **attributes})

    for attributes, message in [
        ({"parameters": [1.0]}, r"Bad\.parameters: expected a dict"),
        ({"parameters": {"k": {"a": 1}}}, r"Bad\.parameters\['k'\]: the default \{'a': 1\} is not a number"),
        ({"parameters": {"k": ["a", 1]}}, r"Bad\.parameters\['k'\]: a list default holds numbers only"),
        ({"parameters": {"k": float("nan")}}, r"Bad\.parameters\['k'\]: the default is not finite"),
        ({"parameters": {"type": 1.0}}, r"'type' names the law itself"),
        ({"parameters": {"not a name": 1.0}}, r"Bad\.parameters: the key 'not a name' is not a name"),
        ({"parameters": {"k": 1.0}, "ranges": {"j": (0, 1)}}, r"Bad\.ranges\['j'\]: not a key of Bad\.parameters"),
        ({"parameters": {"k": 5.0}, "ranges": {"k": (0, 1)}}, r"Bad\.ranges\['k'\]: the default is outside"),
        ({"parameters": {"k": 1.0}, "ranges": {"k": (2, 1)}}, r"Bad\.ranges\['k'\]: expected lo <= hi"),
        ({"parameters": {"s": "x"}, "ranges": {"s": (0, 1)}}, r"Bad\.ranges\['s'\]: a range applies to numbers"),
        ({"kind": "lpsi"}, r"Bad\.kind: 'lpsi'"),
        ({"command_mode": "torque"}, r"Bad\.command_mode: 'torque'"),
        ({"adaptive_names": [f"a{i}" for i in range(9)]}, r"Bad\.adaptive_names: at most 8"),
        ({"adaptive_names": ["a,b"]}, r"Bad\.adaptive_names: 'a,b' is not a valid name"),
        ({"adaptive_names": ["a\nb"]}, r"Bad\.adaptive_names: 'a\\nb' is not a valid name"),
        ({"adaptive_names": ["a", "a"]}, r"Bad\.adaptive_names: 'a' is given twice"),
        ({"adaptive_names": [""]}, r"Bad\.adaptive_names: '' is not a valid name"),
    ]:
        with pytest.raises(ValueError, match=message):
            formation.register_law("py_bad", law(**attributes))
    # None of them was registered.
    path = write_world(tmp_path, world_text(default_world_path, "{type: py_bad}"))
    with pytest.raises(formation.WorldError, match=r"unknown controller 'py_bad' \(known: .*py_first_order"):
        formation.load_world(path)


def test_the_registered_law_example_runs(tmp_path):
    example = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python", "registered_law.py")
    env = dict(os.environ, PYTHONPATH=os.environ.get("FORMATION_PYTHON_DIR", ""), TMPDIR=str(tmp_path))
    done = subprocess.run([sys.executable, example], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "my_proportional" in done.stdout and "k_l = 4" in done.stdout
