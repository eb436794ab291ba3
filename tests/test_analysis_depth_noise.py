import json

import pytest

from tampnav_bench.analysis.depth_noise import (
    SweepError,
    noise_table,
    sigma_dirname,
    sweep_sigmas,
    write_outputs,
)
from tampnav_bench.analysis.runs import load_runs
from tampnav_bench.analysis.synthetic import make_record, write_benchmark, write_run
from tampnav_bench.harness.config import RunConfig


def _sweep(tmp_path, n=40):
    folders = []
    for sigma, lost in ((0.0, set()), (0.1, {3}), (0.2, {3, 7, 11, 15})):
        recs = [make_record(str(i), success=(i % 2 == 1 and i not in lost), ndtw=0.5 + i / 100)
                for i in range(n)]
        folders.append(write_run(tmp_path / sigma_dirname(sigma), recs,
                                 RunConfig(policy="oracle", depth_noise_sigma=sigma)))
    return folders


def test_sigmas_and_folders():
    assert sweep_sigmas([0.2, 0.05, 0.2]) == [0.0, 0.05, 0.2]
    assert sigma_dirname(0.0) == "sigma_0" and sigma_dirname(0.05) == "sigma_0.05"
    with pytest.raises(SweepError):
        sweep_sigmas([-0.1])


def test_noise_table_on_synthetic_runs(tmp_path):
    runs = load_runs(_sweep(tmp_path))
    assert [r.label for r in runs] == ["oracle", "oracle σ=0.1", "oracle σ=0.2"]
    t = noise_table(runs, n_resamples=2000)
    rows = {r["sigma"]: r for r in t["rows"]}
    assert t["n_episodes"] == 40
    assert rows[0.0]["SR"] == pytest.approx(50.0)
    assert (rows[0.0]["dSR"], rows[0.0]["dSR_lo"], rows[0.0]["dSR_hi"]) == (0.0, 0.0, 0.0)
    assert rows[0.2]["dSR"] == pytest.approx(-10.0)
    assert rows[0.2]["dSR_lo"] < -10.0 < rows[0.2]["dSR_hi"] <= 0.0
    paths = write_outputs(t, tmp_path / "out", command="tampnav-bench depth-noise --sigma 0.1 0.2")
    assert [p.name for p in paths] == ["depth_noise.md", "depth_noise.csv", "depth_noise.json",
                                       "depth_noise.png"]
    md = paths[0].read_text()
    assert "| Δ SR | – | -2.5 | -10.0 |" in md and "paired" in md
    assert json.loads(paths[2].read_text())["rows"][2]["dSR"] == pytest.approx(-10.0)
    assert paths[1].read_text().splitlines()[0].startswith("sigma,")


def test_noise_table_rejects_non_sweeps(tmp_path):
    a = write_run(tmp_path / "a", [make_record("1")], RunConfig(policy="oracle"))
    b = write_run(tmp_path / "b", [make_record("1")],
                  RunConfig(policy="random", depth_noise_sigma=0.1))
    with pytest.raises(SweepError, match="policy"):
        noise_table(load_runs([a, b]))
    c = write_run(tmp_path / "c", [make_record("1")], RunConfig(depth_noise_sigma=0.1))
    with pytest.raises(SweepError, match="σ = 0"):
        noise_table(load_runs([c]))


def test_depth_noise_command_runs_and_resumes(tmp_path, tiny_scene):
    from tampnav_bench.cli.main import main

    bench = write_benchmark(tmp_path / "bench", tiny_scene.scene_id,
                            [((1.0, 1.0), (4.6, 3.0)), ((4.8, 1.0), (1.0, 3.3)),
                             ((1.2, 2.0), (3.5, 2.0))])
    out = tmp_path / "dn"
    argv = ["depth-noise", "--benchmark", str(bench), "--sigma", "0.3", "--policy", "oracle",
            "--out", str(out), "--resamples", "500", "--no-progress"]
    assert main(argv) == 0
    for s in ("sigma_0", "sigma_0.3"):
        lines = (out / s / "episodes.jsonl").read_text().splitlines()
        assert len(lines) == 3
        cfg = json.loads((out / s / "config.json").read_text())["config"]
        assert cfg["depth_noise_sigma"] == float(s.split("_")[1])
    table = json.loads((out / "depth_noise.json").read_text())
    assert table["n_episodes"] == 3 and [r["sigma"] for r in table["rows"]] == [0.0, 0.3]
    noisy = [json.loads(x) for x in (out / "sigma_0.3" / "episodes.jsonl").read_text().splitlines()]
    clean = [json.loads(x) for x in (out / "sigma_0" / "episodes.jsonl").read_text().splitlines()]
    lifted = lambda rs: [d.get("lifted") for r in rs for d in r["decisions"]]  # noqa: E731
    assert lifted(noisy) != lifted(clean), "σ = 0.3 must perturb the lifted targets"
    before = (out / "sigma_0.3" / "episodes.jsonl").stat().st_mtime_ns
    assert main(argv + ["--table-only"]) == 0
    assert main(argv) == 0  # resumes: nothing left to run
    assert (out / "sigma_0.3" / "episodes.jsonl").stat().st_mtime_ns == before
