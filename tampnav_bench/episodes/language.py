"""Language statistics of a set of instruction texts (pure functions, no I/O).

Used by ``tampnav-bench episodes stats`` to put generated benchmarks and real files (R2R-CE,
RxR-CE) side by side, and by the tests of ``instr-gen-v2``. Definitions (all on lower-cased
word tokens of :func:`tampnav_bench.episodes.instructions.tokenize`: letters, with inner
hyphens and apostrophes kept; digits and punctuation dropped):

* ``vocabulary``: number of distinct tokens over all texts;
* ``distinct_n``: distinct word n-grams / all word n-grams (n-grams never cross texts);
* ``top10_opening_share``: share of texts whose first three tokens are one of the ten most
  common three-token openings (ties broken by the opening itself, so the figure is exact);
* ``words``: percentiles of the whitespace word count per text.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

from tampnav_bench.episodes.instructions import tokenize

#: Percentiles of the per-text word count that the statistics report.
PERCENTILES = (5, 25, 50, 75, 95)


def ngrams(tokens: Sequence[str], n: int) -> list[tuple[str, ...]]:
    """The word n-grams of one token list, in order."""
    return [tuple(tokens[i : i + n]) for i in range(len(tokens) - n + 1)]


def distinct_share(token_lists: Sequence[Sequence[str]], n: int) -> float:
    """Distinct n-grams / all n-grams over the texts (NaN when there are none)."""
    seen: set[tuple[str, ...]] = set()
    total = 0
    for toks in token_lists:
        grams = ngrams(toks, n)
        total += len(grams)
        seen.update(grams)
    return len(seen) / total if total else float("nan")


def opening_share(token_lists: Sequence[Sequence[str]], k: int = 10, n: int = 3) -> float:
    """Share of texts opening with one of the ``k`` most common ``n``-token openings."""
    openings = Counter(tuple(t[:n]) for t in token_lists if len(t) >= n)
    if not token_lists:
        return float("nan")
    top = sorted(openings.items(), key=lambda kv: (-kv[1], kv[0]))[:k]
    return sum(c for _, c in top) / len(token_lists)


def language_stats(texts: Sequence[str]) -> dict[str, Any]:
    """Vocabulary, distinct 1/2/3-gram shares, top-10 opening share and length percentiles."""
    toks = [tokenize(t) for t in texts]
    words = np.array([len(t.split()) for t in texts], dtype=float)
    counts = Counter(w for t in toks for w in t)
    pct = {f"p{p}": float(np.percentile(words, p)) if len(words) else float("nan")
           for p in PERCENTILES}
    return {
        "texts": len(texts),
        "tokens": int(sum(counts.values())),
        "vocabulary": len(counts),
        "distinct_1": distinct_share(toks, 1),
        "distinct_2": distinct_share(toks, 2),
        "distinct_3": distinct_share(toks, 3),
        "top10_opening_share": opening_share(toks),
        "words_mean": float(words.mean()) if len(words) else float("nan"),
        "words": pct,
    }


#: Rows of :func:`format_language_table`: (label, key, format).
_ROWS = (
    ("instructions", "texts", "{:,.0f}"),
    ("word tokens", "tokens", "{:,.0f}"),
    ("vocabulary", "vocabulary", "{:,.0f}"),
    ("distinct 1-grams", "distinct_1", "{:.3f}"),
    ("distinct 2-grams", "distinct_2", "{:.3f}"),
    ("distinct 3-grams", "distinct_3", "{:.3f}"),
    ("top-10 openings", "top10_opening_share", "{:.3f}"),
    ("words mean", "words_mean", "{:.1f}"),
)


def format_language_table(columns: dict[str, dict[str, Any]]) -> str:
    """A Markdown table with one column per named :func:`language_stats` result."""
    names = list(columns)
    lines = ["| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for label, key, fmt in _ROWS:
        lines.append(f"| {label} | " + " | ".join(fmt.format(columns[n][key]) for n in names)
                     + " |")
    for p in PERCENTILES:
        lines.append(f"| words p{p} | "
                     + " | ".join(f"{columns[n]['words'][f'p{p}']:.0f}" for n in names) + " |")
    return "\n".join(lines)
