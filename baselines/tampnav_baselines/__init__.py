"""Reference policies of tampnav-bench (oracles and simple baselines)."""
