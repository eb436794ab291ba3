"""Navigation agents shipped with the benchmark (as opposed to the reference baselines).

``tampnav``: the TAMP-Nav agent (Point, Think, Memorize) with pluggable model backends.
"""
