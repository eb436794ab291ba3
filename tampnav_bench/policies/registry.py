"""Policies by name: built-in baselines, ``package.module:Class`` specs, and plug-ins.

Third-party packages register policies through the ``tampnav_bench.policies`` entry-point
group (``name = "mypkg.module:MyPolicy"``), so ``--policy name`` finds them once installed;
``--policy mypkg.module:MyPolicy`` works without any registration.
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Any

from tampnav_bench.errors import RegistryError
from tampnav_bench.policies.base import REQUIREMENTS
from tampnav_bench.registry import Registry, load_entry_point

POLICIES: Registry[type] = Registry("policy")
POLICIES.register("oracle", "tampnav_baselines.oracle:OraclePolicy")
POLICIES.register("oracle-atomic", "tampnav_baselines.oracle_atomic:OracleAtomicPolicy")
POLICIES.register("random", "tampnav_baselines.random_policy:RandomPolicy")
POLICIES.register("forward", "tampnav_baselines.forward:ForwardPolicy")
POLICIES.register("blind", "tampnav_baselines.blind:BlindPolicy")
POLICIES.register("tampnav", "tampnav_bench.agents.tampnav.policy:TampNavPolicy")

_plugins_loaded = False


def _load_plugins() -> None:
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for ep in entry_points(group="tampnav_bench.policies"):
        POLICIES.register(ep.name, ep.value)


def policy_class(name: str) -> type:
    """The policy class for a registered name or a ``package.module:Class`` spec."""
    _load_plugins()
    cls = load_entry_point(name) if ":" in name else POLICIES.get(name)
    requires = getattr(cls, "requires", None)
    if not isinstance(requires, frozenset) or not requires <= REQUIREMENTS:
        raise RegistryError(
            f"policy {name!r}: class attribute 'requires' must be a frozenset of "
            f"{sorted(REQUIREMENTS)}, got {requires!r}"
        )
    for method in ("reset", "act"):
        if not callable(getattr(cls, method, None)):
            raise RegistryError(f"policy {name!r}: missing method {method}()")
    return cls


def policy_requires(policy: Any) -> frozenset[str]:
    """What an instance needs: its own ``requires`` may narrow the class's (per backend)."""
    return frozenset(getattr(policy, "requires", frozenset()))


def make_policy(name: str, **kwargs: Any):
    """Instantiate a policy by name with keyword arguments."""
    return policy_class(name)(**kwargs)
