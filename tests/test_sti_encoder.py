import math

import pytest

torch = pytest.importorskip("torch")

from tampnav_bench.agents.tampnav.memory import AnchorTrajectoryMemory  # noqa: E402
from tampnav_bench.nn.sti import EmbeddingSTI, STIConfig, STIEncoder  # noqa: E402


def test_shape_and_fixed_output_size():
    enc = STIEncoder(STIConfig(out_dim=48, hidden=32))
    out = enc(torch.arange(5.0), torch.zeros(5), torch.ones(5), torch.zeros(5))
    assert out.shape == (5, 48)
    assert enc.encode_poses([0, 1, 2], [(0, 0, 0), (1, 2, 3), (4, 5, 6)]).shape == (3, 48)
    assert enc.features(torch.zeros(2), torch.zeros(2), torch.zeros(2),
                        torch.zeros(2)).shape == (2, enc.config.feature_dim)


def test_default_size_and_parameter_count_match_readme():
    enc = STIEncoder()
    d = enc.describe()
    assert enc.out_dim == 256 and enc.config.feature_dim == 128
    assert d["parameters"] == 128 * 256 + 256 + 256 * 256 + 256 == 98_816


def test_continuity_across_yaw_pi():
    enc = STIEncoder()
    eps = 1e-4
    a = enc(torch.tensor(3.0), torch.tensor(1.0), torch.tensor(2.0), torch.tensor(math.pi - eps))
    b = enc(torch.tensor(3.0), torch.tensor(1.0), torch.tensor(2.0), torch.tensor(-math.pi + eps))
    far = enc(torch.tensor(3.0), torch.tensor(1.0), torch.tensor(2.0), torch.tensor(0.0))
    assert torch.linalg.norm(a - b) < 1e-2 * torch.linalg.norm(a - far)
    # yaw and yaw + 2π are the same heading
    t, x, y = torch.tensor(3.0), torch.tensor(1.0), torch.tensor(2.0)
    c = enc(t, x, y, torch.tensor(0.3 + 2 * math.pi))
    d = enc(t, x, y, torch.tensor(0.3))
    assert torch.allclose(c, d, atol=1e-4)


def test_distinct_poses_give_distinct_tokens():
    enc = STIEncoder()
    steps = [0, 0, 0, 0, 1, 10]
    poses = [(0, 0, 0), (0.25, 0, 0), (0, 0.25, 0), (0, 0, math.radians(15)), (0, 0, 0),
             (0, 0, 0)]
    out = enc.encode_poses(steps, poses)
    dist = torch.cdist(out, out)
    off = dist[~torch.eye(len(steps), dtype=torch.bool)]
    assert off.min() > 1e-3


def test_same_seed_same_bytes_other_seed_differs():
    a, b, c = STIEncoder(STIConfig(seed=7)), STIEncoder(STIConfig(seed=7)), STIEncoder(
        STIConfig(seed=8))
    args = (torch.tensor([1.0, 5.0]), torch.tensor([0.5, -3.0]), torch.tensor([2.0, 1.0]),
            torch.tensor([0.1, -2.0]))
    assert a(*args).detach().numpy().tobytes() == b(*args).detach().numpy().tobytes()
    for k, v in a.state_dict().items():
        assert v.numpy().tobytes() == b.state_dict()[k].numpy().tobytes()
    assert a(*args).detach().numpy().tobytes() != c(*args).detach().numpy().tobytes()


def test_config_validation():
    with pytest.raises(ValueError, match="out_dim"):
        STIConfig(out_dim=0)
    with pytest.raises(ValueError, match="xy_wavelengths"):
        STIConfig(xy_wavelengths=(5.0, 1.0))


def test_embedding_adapter_in_agent_memory_costs_one_token_per_sti():
    mem = AnchorTrajectoryMemory("at-mem", encoder=EmbeddingSTI(STIEncoder()))
    for step in range(4):
        mem.add(step, (0.5 * step, 0.0, 0.0), None, ())
    ctx = mem.context(4, 10_000)
    stis = [i for i in ctx.items if i.kind == "sti"]
    assert len(stis) == 4
    assert all(isinstance(i.sti, torch.Tensor) and i.sti.shape == (256,) for i in stis)
