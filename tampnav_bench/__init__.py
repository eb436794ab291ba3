"""tampnav-bench: a MuJoCo benchmark and evaluation harness for pointing VLN agents.

Importing the package registers the Gymnasium environment ``TampNav-v0``.
"""

import gymnasium as _gym

__version__ = "0.1.0"

if "TampNav-v0" not in _gym.registry:
    _gym.register(id="TampNav-v0", entry_point="tampnav_bench.envs.tampnav_env:TampNavEnv")
