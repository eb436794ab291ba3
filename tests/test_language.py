"""Language statistics: exact figures on hand-made texts, and the real R2R-CE file if present."""

import gzip
import json
from pathlib import Path

import pytest

from tampnav_bench.episodes.language import (
    distinct_share,
    format_language_table,
    language_stats,
    ngrams,
    opening_share,
)

REAL = (Path(__file__).resolve().parents[1].parent / "shared" / "data" / "vlnce"
        / "R2R_VLNCE_v1-3_preprocessed" / "val_unseen" / "val_unseen.json.gz")


def test_ngrams_and_distinct_shares():
    toks = [["walk", "to", "the", "door"], ["walk", "to", "the", "sofa"]]
    assert ngrams(toks[0], 3) == [("walk", "to", "the"), ("to", "the", "door")]
    assert distinct_share(toks, 1) == pytest.approx(5 / 8)
    assert distinct_share(toks, 3) == pytest.approx(3 / 4)
    assert distinct_share([["a"]], 3) != distinct_share([["a"]], 3)  # NaN: no 3-grams


def test_opening_share_counts_top_openings_only():
    toks = [["a", "b", "c", "x"]] * 3 + [[str(i), "q", "r"] for i in range(12)]
    # top-10 openings: "a b c" (3 texts) and nine singletons -> 12 of 15 texts
    assert opening_share(toks) == pytest.approx(12 / 15)
    assert opening_share(toks, k=1) == pytest.approx(3 / 15)


def test_language_stats_fields():
    st = language_stats(["Walk to the door.", "Walk to the red sofa, then stop!"])
    assert st["texts"] == 2 and st["vocabulary"] == 8 and st["tokens"] == 11
    assert st["words"]["p50"] == pytest.approx(5.5)
    table = format_language_table({"a": st, "b": st})
    assert "| vocabulary | 8 | 8 |" in table


@pytest.mark.skipif(not REAL.is_file(), reason="real R2R-CE file not present")
def test_real_r2r_ce_val_unseen_figures():
    """The real file's figures (statistics only; its sentences are never copied)."""
    data = json.loads(gzip.open(REAL).read())
    st = language_stats([e["instruction"]["instruction_text"] for e in data["episodes"]])
    assert st["texts"] == 1839
    assert 1000 < st["vocabulary"] < 1200
    assert 0.3 < st["distinct_3"] < 0.4
    assert 0.25 < st["top10_opening_share"] < 0.4


def test_cli_language_and_layout_stats(capsys, tmp_path):
    """``episodes stats --language-stats --layout-stats --compare`` on v1 and a small file."""
    import gzip as gz

    from tampnav_bench.cli.main import main

    f = tmp_path / "mini.json.gz"
    f.write_bytes(gz.compress(json.dumps({"episodes": [
        {"instruction": {"instruction_text": "Walk to the door and stop."}}]}).encode()))
    assert main(["episodes", "stats", "--benchmark", "r2r-proc-v1", "--split", "val_unseen",
                 "--language-stats", "--layout-stats", "--compare", str(f), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["language"]["r2r-proc-v1 val_unseen"]["vocabulary"] == 121
    assert out["language"]["mini.json.gz"]["vocabulary"] == 6
    assert out["layout"]["r2r-proc-v1 val_unseen"]["footprints"] == {"rectangle": 11}
