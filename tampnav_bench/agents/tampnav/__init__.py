"""The TAMP-Nav agent: pointing actions, selective reasoning, Anchor-Trajectory Memory.

Layout (one concern per module):

* :mod:`.policy` — the decision loop (``--policy tampnav``), fallback on bad answers;
* :mod:`.memory` — Anchor-Trajectory Memory and the paper's memory ablations;
* :mod:`.sti` — Space-Time Indicator serialisation (one place);
* :mod:`.tokens` — the token cost model behind the context budget (one place);
* :mod:`.prompts` — versioned prompt templates;
* :mod:`.parsing` — the strict answer schema (the paper's r_fmt);
* :mod:`.backends` — who answers: ``reference`` (built in) or ``openai`` (any server).
"""

from tampnav_bench.agents.tampnav.policy import TampNavConfig, TampNavPolicy

__all__ = ["TampNavConfig", "TampNavPolicy"]
