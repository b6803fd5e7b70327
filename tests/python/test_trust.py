# A world file from someone else, read from Python: its plugins are loaded
# only with allow_plugins=True (or from FORMATION_PLUGIN_PATH), and it reads
# outside its folder only what allow_folders names.
import os
import shutil
import subprocess
import sys

import pytest

import formation

PLUGIN = os.environ.get("FORMATION_TEST_PLUGIN", "")

WORLD = """plugins: [lib/marks_file.so]
duration: 1
robots:
  - {name: a, pose: [0, 0, 0], trajectory: {type: constant, v: 0.1}}
  - {name: b, pose: [-0.5, 0, 0], d: 0.05, sensor: {rate: 50}}
formation:
  - {follower: b, leader: a, desired: {l: 0.5, psi: pi}, controller: {type: plugin_mark}}
"""


def _world_with_plugin(tmp_path):
    (tmp_path / "lib").mkdir()
    shutil.copy(PLUGIN, tmp_path / "lib" / "marks_file.so")
    world = tmp_path / "world.yaml"
    world.write_text(WORLD)
    return world


def _load_in_child(world, mark, allow_plugins):
    # A fresh interpreter: a library once loaded stays in the process.
    env = dict(os.environ, FORMATION_TEST_PLUGIN_MARK=str(mark))
    env.pop("FORMATION_PLUGIN_PATH", None)
    code = ("import sys, formation\n"
            "try:\n"
            f"    formation.load_world({str(world)!r}, allow_plugins={allow_plugins})\n"
            "except formation.WorldError as e:\n"
            "    print(e); sys.exit(1)\n")
    path = os.environ.get("FORMATION_PYTHON_DIR")
    if path:
        env["PYTHONPATH"] = path + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)


@pytest.mark.skipif(not PLUGIN, reason="needs the test plugin (FORMATION_TEST_PLUGIN, set by CTest)")
def test_load_world_never_loads_a_plugin_without_allow_plugins(tmp_path):
    world = _world_with_plugin(tmp_path)
    mark = tmp_path / "plugin_was_loaded"
    refused = _load_in_child(world, mark, False)
    assert refused.returncode == 1, refused.stdout + refused.stderr
    assert "plugins: would load plugin" in refused.stdout and "--allow-plugins" in refused.stdout
    assert not mark.exists()
    loaded = _load_in_child(world, mark, True)
    assert loaded.returncode == 0, loaded.stdout + loaded.stderr
    assert "formation: loading plugin " + str((tmp_path / "lib" / "marks_file.so").resolve()) in loaded.stderr
    assert mark.exists()


def test_allowed_folders_outside_the_world_need_allow_folders(tmp_path):
    text = ("engine: bullet\nduration: 0.1\nallowed_folders: [/]\n"
            "robots:\n  - {name: r1, urdf: turtlebot3_burger, pose: [0, 0, 0]}\n")
    world = tmp_path / "world.yaml"
    world.write_text(text)
    with pytest.raises(formation.WorldError, match=r"world\.yaml:3: allowed_folders: '/' names /, outside.*--allow-folder /"):
        formation.load_world(str(world))
    assert formation.load_world(str(world), allow_folders=["/"]).robots == ["r1"]


def test_run_holds_the_output_budget_unless_allow_large(tmp_path):
    # 1,000 robots logged at 1 kHz for 10,000 s: 10,000,000 steps, not a large
    # run by its steps, but more than a terabyte of log.csv.
    robots = "".join(f"  - {{name: r{i}, pose: [{i}, 0, 0]}}\n" for i in range(1000))
    path = tmp_path / "thousand.yaml"
    path.write_text("time_step: 0.001\nduration: 10000\nlog_rate: 1000\nrobots:\n" + robots)
    world = formation.load_world(str(path))
    out = tmp_path / "out"
    for target in (str(out), None):
        with pytest.raises(formation.WorldError, match=r"thousand\.yaml: a large output: an estimated 1\.14 TiB .*--allow-large"):
            formation.run(world, out=target)
    assert not out.exists()
    assert not (tmp_path / ".out.lock").exists()
