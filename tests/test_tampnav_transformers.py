import sys
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("transformers")

from tampnav_bench.agents.tampnav.backends import backend_class  # noqa: E402
from tampnav_bench.agents.tampnav.backends.tiny_vlm import build_tiny_vlm  # noqa: E402
from tampnav_bench.agents.tampnav.backends.transformers_backend import (  # noqa: E402
    TransformersBackend,
    chat_messages,
)
from tampnav_bench.agents.tampnav.policy import TampNavPolicy  # noqa: E402
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation  # noqa: E402

W = H = 64
sys.path.insert(0, str(Path(__file__).parent))
from _obs import fake_observation  # noqa: E402


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return build_tiny_vlm(tmp_path_factory.mktemp("tiny-vlm"), seed=0)


def obs(step: int, x: float = 0.0) -> PolicyObservation:
    return fake_observation(step, W, H, x)


def agent(tiny, **kw) -> TampNavPolicy:
    p = TampNavPolicy(backend="transformers", model=str(tiny), max_tokens=12, **kw)
    p.reset(EpisodeInfo("ep-1", "scene", "Walk past the sofa and stop at the lamp."), seed=3)
    return p


def test_registered_and_refuses_a_missing_folder(tmp_path):
    assert backend_class("transformers") is TransformersBackend
    with pytest.raises(ValueError, match="not a local Hugging Face model folder"):
        TransformersBackend(str(tmp_path))
    with pytest.raises(ValueError, match="needs a local model folder"):
        TransformersBackend(None)


def test_images_in_text_out_logprobs_per_generated_token(tiny):
    p = agent(tiny)
    request = p.build_request(obs(0))
    chat, images = chat_messages(request.messages)
    assert len(images) == 4 and sum(c["type"] == "image" for c in chat[1]["content"]) == 4
    reply = p.backend.decide(request)
    info = reply.info
    n = len(info["token_ids"])
    assert 1 <= n <= 12 and len(info["logprobs"]) == n
    assert all(v <= 0 for v in info["logprobs"])
    assert info["logprob_sum"] == pytest.approx(sum(info["logprobs"]), abs=1e-4)
    assert isinstance(reply.raw_text, str)
    # 4 views × 16 image tokens are in the model's input
    assert info["input_tokens"] > 64


def test_teacher_forced_logprobs_match_generation_and_carry_gradients(tiny):
    p = agent(tiny)
    request = p.build_request(obs(0))
    info = p.backend.decide(request).info
    lp = p.backend.answer_logprobs(request.messages, info["token_ids"], grad=True)
    assert lp.shape == (len(info["token_ids"]),)
    assert np.allclose(lp.detach().numpy(), info["logprobs"], atol=1e-4)
    lp.sum().backward()
    assert any(q.grad is not None and q.grad.abs().sum() > 0
               for q in p.backend.model.parameters())


def test_greedy_is_deterministic_and_the_policy_records_logprobs_per_decision(tiny):
    a, b = agent(tiny), agent(tiny)
    outs = []
    for p in (a, b):
        outs.append([p.act(obs(s, 0.5 * s)).extra for s in range(2)])
    for ea, eb in zip(*outs):
        assert ea["raw"] == eb["raw"]
        assert ea["backend"]["logprobs"] == eb["backend"]["logprobs"]
        assert len(ea["backend"]["logprobs"]) == len(ea["backend"]["token_ids"]) >= 1
    # a random model emits garbage: the format-failure fallback handles it
    assert all(e["fallback"] == "front-floor" for e in outs[0] if not e["format_ok"])


def test_sampling_is_seeded(tiny):
    texts = []
    for _ in range(2):
        p = agent(tiny, temperature=1.0)
        texts.append(p.backend.decide(p.build_request(obs(0))).info["token_ids"])
    assert texts[0] == texts[1]


@pytest.mark.slow
def test_run_command_records_logprobs_per_decision(tiny, tmp_path):
    import json

    from tampnav_bench.cli.main import main

    out = tmp_path / "run"
    assert main(["run", "--policy", "tampnav", "--backend", "transformers", "--model",
                 str(tiny), "--limit", "1", "--max-decisions", "2", "--policy-arg",
                 "max_tokens=8", "--out", str(out), "--no-progress"]) == 0
    rec = json.loads((out / "episodes.jsonl").read_text().splitlines()[0])
    assert rec["error"] is None and len(rec["decisions"]) == 2
    for d in rec["decisions"]:
        b = d["extra"]["backend"]
        assert len(b["logprobs"]) == len(b["token_ids"]) == 8
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["policy"]["config"]["backend_config"]["model_class"] == \
        "LlavaForConditionalGeneration"
