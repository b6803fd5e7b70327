# The module under test: the build's (FORMATION_PYTHON_DIR, set by CTest) or
# an installed one on sys.path; the shipped worlds come with it (data_dir()).
import os
import sys

import pytest

if os.environ.get("FORMATION_PYTHON_DIR"):
    sys.path.insert(0, os.environ["FORMATION_PYTHON_DIR"])

import formation  # noqa: E402


@pytest.fixture(scope="session")
def default_world_path():
    return os.path.join(formation.data_dir(), "worlds", "default_kinematic.yaml")
