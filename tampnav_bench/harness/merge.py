"""Merge shard folders of one run into a single run folder, reporting coverage.

Shards are run folders whose configs agree on everything that determines results (the same
``config_sha``: policy, arguments, benchmark, split file, seed, limits), typically made with
``--shard K/N`` on different machines, or ``--episodes``/``--sample`` subsets. Records are
validated, deduplicated by episode id (the same episode in two shards must agree, timing
aside; a failed copy gives way to a successful one) and written sorted by id.
Coverage is measured against the union of the shards' selections (what they were asked to
run, a ``--shard K/N`` shard standing for all N) and against the whole split; missing ids
are listed in ``coverage.json``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from tampnav_bench.harness.config import RunConfig
from tampnav_bench.harness.lock import RunLock
from tampnav_bench.harness.results import RunDir, RunDirError, check_out_folder, strip_timing
from tampnav_bench.harness.schema import config_for_write, read_config


def _load(shard: Path) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    cfg_path = shard / "config.json"
    if not cfg_path.is_file():
        raise RunDirError(f"{cfg_path}: missing; {shard} is not a run folder")
    body = json.loads(cfg_path.read_text())
    read_config(body, str(cfg_path))
    if not body.get("config_sha"):
        raise RunDirError(f"{cfg_path}: written before records carried a config_sha; rerun it")
    rd = RunDir(shard)
    rd.sha = body["config_sha"]
    return body, rd.finished()


def merge(shards: list[Path], out: Path) -> dict[str, Any]:
    """Write the merged folder ``out``; returns the coverage report."""
    from tampnav_bench.harness.run import select_jobs
    from tampnav_bench.harness.summary import summarize

    if not shards:
        raise RunDirError("merge: name at least one shard folder")
    loaded = [(Path(s), *_load(Path(s))) for s in shards]
    first_path, first, _ = loaded[0]
    for path, body, _ in loaded[1:]:
        if body["config_sha"] != first["config_sha"]:
            a, b = RunConfig.from_json(first["config"]), RunConfig.from_json(body["config"])
            diff = {k: (v, b.result_key().get(k)) for k, v in a.result_key().items()
                    if b.result_key().get(k) != v}
            raise RunDirError(f"merge: {path} is another run than {first_path} (field: "
                              f"(first, this) = {diff or 'episode file'})")
    merged: dict[str, dict[str, Any]] = {}
    source: dict[str, Path] = {}
    replaced = 0
    for path, _, records in loaded:
        for eid, rec in records.items():
            old = merged.get(eid)
            if old is None:
                merged[eid], source[eid] = rec, path
            elif old.get("error") and not rec.get("error"):
                merged[eid], source[eid] = rec, path
                replaced += 1
            elif not old.get("error") and not rec.get("error") and \
                    strip_timing(old) != strip_timing(rec):
                raise RunDirError(f"merge: episode {eid} differs between {source[eid]} and "
                                  f"{path} (a nondeterministic policy?); refusing to pick one")
    wanted: set[str] = set()
    cfg0 = RunConfig.from_json(first["config"])
    for _, body, _ in loaded:
        # A shard stands for its whole sharded run: what --shard split up must all be there.
        jobs, _ = select_jobs(RunConfig.from_json({**body["config"], "shard": None}))
        wanted |= {j.episode.episode_id for j in jobs}
    full, _ = select_jobs(RunConfig.from_json({**first["config"], "limit": None, "episodes": [],
                                               "sample": None, "shard": None}))
    split_ids = {j.episode.episode_id for j in full}
    coverage = {
        "shards": [str(p) for p, _, _ in loaded],
        "episodes": len(merged), "failed": sum(bool(r.get("error")) for r in merged.values()),
        "duplicates_dropped": sum(len(r) for _, _, r in loaded) - len(merged),
        "failed_copies_replaced": replaced,
        "selected": len(wanted), "missing_selected": sorted(wanted - set(merged), key=_order),
        "split": len(split_ids), "missing_split": sorted(split_ids - set(merged), key=_order),
    }
    check_out_folder(out)
    with RunLock(out):
        rd = RunDir(out)
        if rd.episodes_path.exists() or rd.config_path.exists():
            raise RunDirError(f"merge: {out} already holds a run; merge into a new folder")
        body = config_for_write({**{k: v for k, v in first.items() if k != "schema_version"},
                                 "merged_from": coverage["shards"]})
        rd.config_path.write_text(json.dumps(body, sort_keys=True, indent=1) + "\n")
        rd.sha = first["config_sha"]
        lines = (out / "episodes.jsonl").open("w", encoding="utf-8")
        with lines:
            for eid in sorted(merged, key=_order):
                lines.write(_raw_line(source[eid], eid) + "\n")
        records = list(rd.finished().values())
        summary = summarize(records, cfg0)
        summary["episodes_expected"] = len(wanted)
        summary["coverage"] = {k: v for k, v in coverage.items() if not k.startswith("missing")}
        rd.write_summary(summary)
        (out / "coverage.json").write_text(json.dumps(coverage, indent=1) + "\n")
    return coverage


def _order(eid: str) -> tuple[int, int | str]:
    return (0, int(eid)) if eid.isdigit() else (1, eid)


def _raw_line(shard: Path, eid: str) -> str:
    """The record's line as its shard wrote it (null stays null; nothing re-encoded)."""
    for line in (shard / "episodes.jsonl").read_text().splitlines():
        if line.strip() and str(json.loads(line)["episode_id"]) == eid:
            return line
    raise RunDirError(f"{shard}: episode {eid} vanished while merging")
