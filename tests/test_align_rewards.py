"""Two-Level GRPO rewards, advantages and loss on hand-made cases."""

import json
import math

import numpy as np
import pytest

from tampnav_bench.align.advantages import (
    global_advantages,
    local_advantage,
    step_advantages,
    zscore,
)
from tampnav_bench.align.rewards import (
    REWARD_VERSION,
    CandidateMeasure,
    RewardConfig,
    global_from_metrics,
    global_reward,
    local_reward,
    r_app,
    r_coll,
    r_den,
    r_fmt,
    r_rea,
    r_stop,
    r_suc,
    score_candidates,
)


def test_r_app_is_a_signed_sigmoid_of_the_reduction():
    assert r_app(5.0, 5.0) == 0.0
    assert r_app(5.0, 4.0) == pytest.approx(2 / (1 + math.exp(-1)) - 1)
    assert r_app(4.0, 5.0) == pytest.approx(-r_app(5.0, 4.0))
    assert -1 < r_app(0.0, 10.0) < r_app(10.0, 0.0) < 1
    assert r_app(0.0, 1e4) == -1.0  # saturates, no overflow
    assert r_app(math.inf, 3.0) == 0.0


def test_r_coll_is_clamped():
    assert [r_coll(c) for c in (-0.1, 0.0, 0.35, 1.0, 7.0)] == [0.0, 0.0, 0.35, 1.0, 1.0]


@pytest.mark.parametrize("is_stop, d_t, delta, expected", [
    (True, 1.0, 0.0, 1.0),     # STOP near the goal
    (True, 1.49, -2.0, 1.0),
    (True, 3.5, 0.0, -1.0),    # STOP far away
    (True, 2.0, 0.0, 0.5),     # STOP in the approach band
    (False, 2.0, 0.3, 0.5),    # approaching in the band
    (False, 1.5, 0.0, 0.5),    # band is closed below
    (False, 2.0, -0.1, -0.5),  # moving away in the band
    (False, 2.5, -1.0, 0.0),   # band is open above: otherwise
    (True, 2.7, 0.0, 0.0),     # STOP between 2.5 and 3.0: otherwise
    (True, 3.0, 0.0, 0.0),     # d_t > 3.0 is strict
    (False, 1.0, -1.0, 0.0),   # near the goal without stopping: otherwise
    (False, 8.0, 1.0, 0.0),
])
def test_r_stop_five_cases(is_stop, d_t, delta, expected):
    assert r_stop(is_stop, d_t, delta) == expected


def test_r_rea_gated_by_the_cot_flag():
    apps = [0.4, 0.0, -0.2, 0.2]
    assert r_rea(True, 0.4, apps) == pytest.approx(0.3)
    assert r_rea(True, -0.2, apps) == pytest.approx(-0.3)
    assert r_rea(False, 0.4, apps) == 0.0


def test_r_fmt_valid_json_times_pixel_in_range():
    assert r_fmt(True, (0.0, 279.0), 280, 280) == 1.0
    assert r_fmt(True, (280.0, 10.0), 280, 280) == 0.0
    assert r_fmt(True, (-1.0, 10.0), 280, 280) == 0.0
    assert r_fmt(True, (float("nan"), 10.0), 280, 280) == 0.0
    assert r_fmt(False, (10.0, 10.0), 280, 280) == 0.0
    assert r_fmt(True, None, 280, 280) == 1.0


def test_local_weights_are_the_papers():
    r = local_reward(1.0, 1.0, 1.0, 1.0, 1.0)
    assert r.total == pytest.approx(0.5 + 0.2 + 0.8 + 0.5 + 0.2)
    r = local_reward(0.2, 0.5, -1.0, 0.1, 1.0)
    assert r.total == pytest.approx(0.5 * 0.2 + 0.2 * 0.5 - 0.8 + 0.5 * 0.1 + 0.2)


def test_score_candidates_uses_the_candidates_mean_for_r_rea():
    cands = [CandidateMeasure(5.0, 4.0, 0.5, False, True, True, (10.0, 10.0)),
             CandidateMeasure(5.0, 5.5, 0.1, False, False, True, (10.0, 10.0)),
             CandidateMeasure(2.0, 2.0, 0.8, True, False, True, None)]
    out = score_candidates(cands, 280, 280)
    apps = [r_app(5, 4), r_app(5, 5.5), 0.0]
    assert out[0].rea == pytest.approx(apps[0] - sum(apps) / 3)
    assert out[1].rea == 0.0
    assert out[2].stop == 0.5 and out[1].stop == 0.0


def test_r_suc_and_r_den_every_branch():
    assert (r_suc(True, True), r_suc(False, True), r_suc(False, False)) == (1.0, 0.5, 0.0)
    assert r_den(0.0) == 1.0
    assert r_den(0.25) == 0.75
    assert r_den(0.4) == pytest.approx(0.6)                  # first branch, inclusive
    assert r_den(0.5) == pytest.approx(0.6 - 3.0 * 0.1)      # second branch
    assert r_den(0.6) == pytest.approx(0.0, abs=1e-12)       # continuous at 0.6
    assert r_den(0.61) == 0.0 and r_den(1.0) == 0.0          # third branch
    with pytest.raises(ValueError, match="ratio"):
        r_den(1.5)


def test_global_weights_and_metrics():
    g = global_reward(True, True, 0.8, 0.25)
    assert (g.suc, g.spl, g.den) == (1.0, 0.8, 0.75)
    assert g.total == pytest.approx(3.0 + 0.8 + 0.75)
    g2 = global_from_metrics({"success": 0.0, "oracle_success": 1.0, "spl": 0.0},
                             [True, False, False, False, False])
    assert g2.total == pytest.approx(3 * 0.5 + 0 + 0.8)


def test_reward_config_is_versioned_and_round_trips(tmp_path):
    cfg = RewardConfig()
    p = cfg.write(tmp_path)
    d = json.loads(p.read_text())
    assert d["version"] == REWARD_VERSION and d["lambdas"] == [0.5, 0.2, 0.8, 0.5, 0.2]
    assert d["omegas"] == [3.0, 1.0, 1.0] and d["density_thresholds"] == [0.4, 0.6]
    assert RewardConfig.from_json(d) == cfg
    with pytest.raises(ValueError, match="lambdas"):
        RewardConfig(lambdas=(1.0,))


# ------------------------------------------------------------------------- advantages


def test_zscore_and_constant_groups():
    z = zscore([1.0, 2.0, 3.0])
    np.testing.assert_allclose(z, [-math.sqrt(1.5), 0, math.sqrt(1.5)])
    assert z.mean() == pytest.approx(0) and z.std() == pytest.approx(1)
    for const in ([2.0] * 8, [0.0], []):
        out = zscore(const)
        assert not np.any(np.isnan(out)) and np.all(out == 0)
    with pytest.raises(ValueError, match="finite"):
        zscore([1.0, math.nan])


def test_two_level_advantages_superimpose():
    traj = [3.0, 1.0]
    cands = [[[1.0, 0.0, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5]], [[0.0, 1.0, 2.0, 3.0]]]
    chosen = [[0, 2], [3]]
    a = step_advantages(traj, cands, chosen)
    ag = global_advantages(traj)
    assert ag.tolist() == [1.0, -1.0]
    assert a[0][0] == pytest.approx(1.0 + local_advantage([1, 0, 0, 0], 0))
    assert a[0][1] == pytest.approx(1.0)  # constant candidates: A_local = 0
    assert a[1][0] == pytest.approx(-1.0 + 3 / math.sqrt(5) * 1.0 * (1.5 / 1.5))
    only = step_advantages(traj, cands, chosen, use_local=False)
    assert only == [[1.0, 1.0], [-1.0]]


# ------------------------------------------------------------------------------ loss


def test_grpo_loss_on_hand_made_tensors():
    torch = pytest.importorskip("torch")
    from tampnav_bench.align.grpo import grpo_loss

    adv = torch.tensor([1.0, -0.5, 2.0])
    lp = torch.log(torch.tensor([[0.5, 0.2], [0.3, 0.9], [0.6, 0.6]]))
    loss, st = grpo_loss(lp, lp.clone(), adv)
    assert float(loss) == pytest.approx(-float(adv.mean()))           # ratio 1
    assert st.clip_fraction == 0.0 and st.ratio_mean == pytest.approx(1.0)
    # Three steps of two trajectories: −(1/G) Σ_t A.
    loss_g, _ = grpo_loss(lp, lp.clone(), adv, n_trajectories=2)
    assert float(loss_g) == pytest.approx(-float(adv.sum()) / 2)
    # Clipping: ratio 2 with A > 0 is clipped at 1 + ε; with A < 0 min keeps the ratio.
    new = lp + math.log(2.0)
    loss_c, st_c = grpo_loss(new, lp, torch.tensor([1.0, 1.0, 1.0]), epsilon=0.2)
    assert float(loss_c) == pytest.approx(-1.2) and st_c.clip_fraction == 1.0
    loss_n, _ = grpo_loss(new, lp, torch.tensor([-1.0, -1.0, -1.0]), epsilon=0.2)
    assert float(loss_n) == pytest.approx(2.0)
    # Inside the trust region nothing is clipped.
    loss_in, st_in = grpo_loss(lp + math.log(1.1), lp, torch.ones(3), epsilon=0.2)
    assert float(loss_in) == pytest.approx(-1.1) and st_in.clip_fraction == 0.0
    # Masked tokens do not count: per-step mean over real tokens only.
    mask = torch.tensor([[1.0, 0.0], [1.0, 1.0], [1.0, 1.0]])
    lp2 = lp.clone()
    lp2[0, 1] += 5.0  # a masked token with a wild ratio
    loss_m, _ = grpo_loss(lp2, lp, adv, mask)
    assert float(loss_m) == pytest.approx(-float(adv.mean()))


def test_grpo_kl_term():
    torch = pytest.importorskip("torch")
    from tampnav_bench.align.grpo import grpo_loss

    lp = torch.log(torch.tensor([[0.5, 0.2], [0.3, 0.9]])).requires_grad_()
    adv = torch.tensor([1.0, -1.0])
    loss, st = grpo_loss(lp, lp.detach(), adv, beta=0.5, logp_ref=lp.detach())
    assert st.kl == 0.0 and float(loss.detach()) == pytest.approx(0.0)
    ref = lp.detach() + 0.3
    loss2, st2 = grpo_loss(lp, lp.detach(), adv, beta=0.5, logp_ref=ref)
    k = math.exp(0.3) - 0.3 - 1
    assert st2.kl == pytest.approx(k) and float(loss2.detach()) == pytest.approx(0.5 * k)
    loss2.backward()
    assert lp.grad is not None and torch.isfinite(lp.grad).all()
    with pytest.raises(ValueError, match="logp_ref"):
        grpo_loss(lp, lp.detach(), adv, beta=0.1)


def test_core_align_modules_do_not_import_torch():
    import subprocess
    import sys

    code = ("import sys; from tampnav_bench.cli.main import build_parser; build_parser(); "
            "import tampnav_bench.align.rollout, tampnav_bench.align.format; "
            "assert 'torch' not in sys.modules, 'torch imported eagerly'")
    subprocess.run([sys.executable, "-c", code], check=True)
