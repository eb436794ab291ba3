import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

TINY = "house-gen-v1-tiny-s0000"


@pytest.fixture(scope="session")
def tiny_scene():
    from tampnav_bench.scenes.scene import get_scene

    return get_scene(TINY, build=False)


@pytest.fixture(scope="session")
def tiny_sim(tiny_scene):
    from tampnav_bench.sim.simulator import Simulator

    sim = Simulator(tiny_scene)
    yield sim
    sim.close()
