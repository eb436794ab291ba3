"""Align: Two-Level GRPO support (paper §3.3).

* :mod:`.rewards` — local and global rewards (pure functions, versioned config);
* :mod:`.advantages` — A_global, A_local and A_S = A_global + A_local;
* :mod:`.grpo` — the token-level clipped GRPO objective with its KL term (torch);
* :mod:`.rollout` — multi-branch rollouts from exact env/policy snapshots, guided sampling;
* :mod:`.format` — the rollout-group files external trainers read, and their loader;
* :mod:`.pointer` and :mod:`.train` — a small torch pointer policy trained on CPU.

torch is imported only by :mod:`.grpo`, :mod:`.pointer` and :mod:`.train` (extra ``[align]``).
"""
