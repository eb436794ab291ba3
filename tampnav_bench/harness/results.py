"""Run folders: ``config.json``, ``episodes.jsonl`` (appended live) and ``summary.json``.

A killed run resumes: finished episodes are read back and skipped, and a line cut short by
the kill is dropped (its episode simply runs again).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from tampnav_bench.errors import TampNavError
from tampnav_bench.harness.config import RunConfig, dumps

#: Record fields that measure time and so legitimately differ between identical runs.
TIMING_FIELDS = ("wall_time", "policy_latency")


class RunDirError(TampNavError):
    """The output folder holds a different run (config mismatch) or unreadable results."""


class RunDir:
    """One run's output folder."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.config_path = self.path / "config.json"
        self.episodes_path = self.path / "episodes.jsonl"
        self.summary_path = self.path / "summary.json"

    def prepare(self, cfg: RunConfig, resolved: dict[str, Any]) -> None:
        """Create the folder and write ``config.json``, or check it matches when resuming."""
        self.path.mkdir(parents=True, exist_ok=True)
        if self.config_path.exists():
            try:
                old = json.loads(self.config_path.read_text())
                old_cfg = RunConfig.from_json(old["config"])
            except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
                raise RunDirError(f"{self.config_path}: unreadable ({e})") from e
            old_split = old.get("benchmark", {}).get("split_sha256")
            new_split = resolved.get("benchmark", {}).get("split_sha256")
            if old_split != new_split:
                raise RunDirError(
                    f"{self.config_path}: --out holds results for another version of the "
                    f"episode file (split sha256 {old_split} vs {new_split}); use another --out"
                )
            if old_cfg.result_key() != cfg.result_key():
                diff = {k: (v, cfg.result_key()[k]) for k, v in old_cfg.result_key().items()
                        if cfg.result_key()[k] != v}
                raise RunDirError(
                    f"{self.config_path}: --out holds a different run (field: (old, new) = "
                    f"{diff}); use another --out"
                )
        body = {"config": cfg.to_json(), **resolved}
        tmp = self.config_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(body, sort_keys=True, indent=1) + "\n")
        tmp.replace(self.config_path)

    def finished(self) -> dict[str, dict[str, Any]]:
        """Records already written, by episode id; drops a trailing partial line."""
        if not self.episodes_path.exists():
            return {}
        raw = self.episodes_path.read_bytes()
        *complete, tail = raw.split(b"\n")
        done: dict[str, dict[str, Any]] = {}
        for i, line in enumerate(complete):
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError as e:
                raise RunDirError(f"{self.episodes_path}: line {i + 1} is not JSON ({e})") from e
            done[str(rec["episode_id"])] = rec
        if tail:
            # Only the last write can be cut short by a kill: drop it, its episode reruns.
            with open(self.episodes_path, "r+b") as f:
                f.truncate(len(raw) - len(tail))
        return done

    def append(self, record: dict[str, Any]) -> None:
        """Append one record durably (flush + fsync), so a kill loses at most this one."""
        with open(self.episodes_path, "a", encoding="utf-8") as f:
            f.write(dumps(record) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def write_summary(self, summary: dict[str, Any]) -> None:
        """Write ``summary.json`` atomically."""
        tmp = self.summary_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(summary, sort_keys=True, indent=1, allow_nan=True) + "\n")
        tmp.replace(self.summary_path)


def strip_timing(record: dict[str, Any]) -> dict[str, Any]:
    """A copy of a record without its timing fields (for determinism comparisons)."""
    out = {k: v for k, v in record.items() if k not in TIMING_FIELDS}
    if "decisions" in out:
        out["decisions"] = [
            {k: v for k, v in d.items() if k not in TIMING_FIELDS} for d in out["decisions"]
        ]
    return out
