import base64
import io
import json
import socket
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
from PIL import Image

from tampnav_bench.agents.tampnav.backends import BackendUnavailable
from tampnav_bench.agents.tampnav.devserver import answer
from tampnav_bench.agents.tampnav.parsing import FormatError, parse_decision
from tampnav_bench.agents.tampnav.policy import TampNavPolicy
from tampnav_bench.envs.actions import PointAction, StopAction
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation

KEY = "sk-test-SECRET-4242"
W, H = 64, 48
sys.path.insert(0, str(Path(__file__).parent))
from _obs import NAMES, fake_observation  # noqa: E402

INSTRUCTION = "Walk past the red sofa, then stop next to the white bed."


class FakeServer:
    """A /v1/chat/completions server answering from a script of behaviours."""

    def __init__(self):
        self.requests: list[dict] = []
        self.script: list[tuple] = []
        self.default: tuple = ("text", '{"action": "stop"}')
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_POST(self):
                body = self.rfile.read(int(self.headers["Content-Length"]))
                server.requests.append({"path": self.path, "headers": dict(self.headers),
                                        "json": json.loads(body)})
                kind, *args = server.script.pop(0) if server.script else server.default
                if kind == "sleep":
                    time.sleep(args[0])
                    kind, args = "text", [args[1]]
                if kind == "status":
                    self._send(args[0], args[1] if len(args) > 1 else "server error")
                    return
                if kind == "envelope":
                    self._send(200, args[0])
                    return
                self._send(200, json.dumps({
                    "model": "fake", "choices": [{"index": 0, "finish_reason": "stop",
                                                  "message": {"role": "assistant",
                                                              "content": args[0]}}],
                    "usage": {"prompt_tokens": 10, "completion_tokens": 5}}))

            def _send(self, status, text):
                data = text.encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                try:
                    self.wfile.write(data)
                except OSError:
                    pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, args=(0.02,), daemon=True)
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def server(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", KEY)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
    s = FakeServer()
    yield s
    s.close()


def obs(step: int, x: float = 0.0) -> PolicyObservation:
    return fake_observation(step, W, H, x)


def make(server, **kw) -> TampNavPolicy:
    kw.setdefault("base_url", server.url)
    p = TampNavPolicy(backend="openai", model="fake", **kw)
    p.reset(EpisodeInfo("ep-1", "scene", INSTRUCTION), seed=7)
    return p


def png_size(url: str) -> tuple[int, int]:
    assert url.startswith("data:image/png;base64,")
    img = Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1])))
    assert img.format == "PNG"
    return img.size


def user_parts(request: dict) -> list[dict]:
    user = [m for m in request["json"]["messages"] if m["role"] == "user"][0]
    return user["content"]


def no_secret(out) -> None:
    assert KEY not in json.dumps(out.extra) and KEY not in repr(out)


def test_requests_carry_model_images_instruction_sti_and_bearer(server):
    server.script = [
        ("text", '{"action": "point", "view": "left", "u": 10, "v": 20, '
                 '"think": "The red sofa is on the left."}'),
        ("text", '{"action": "point", "view": "front", "u": 31, "v": 40}'),
        ("text", '{"action": "stop"}'),
    ]
    p = make(server)
    assert p.requires == frozenset({"rgb", "depth"})
    out0 = p.act(obs(0))
    assert out0.action == PointAction("left", 10.0, 20.0)
    assert out0.reasoned and out0.reasoning == "The red sofa is on the left."
    assert out0.extra["format_ok"] and out0.extra["retries"] == 0
    out1 = p.act(obs(1, x=1.5))
    out2 = p.act(obs(2, x=2.5))
    assert out1.action == PointAction("front", 31.0, 40.0) and not out1.reasoned
    assert isinstance(out2.action, StopAction)
    for o in (out0, out1, out2):
        no_secret(o)
    r0, r1, r2 = server.requests
    assert r0["path"] == "/v1/chat/completions"
    assert r0["headers"]["Authorization"] == f"Bearer {KEY}"
    assert r0["json"]["model"] == "fake" and r0["json"]["temperature"] == 0.0
    parts0 = user_parts(r0)
    images0 = [q["image_url"]["url"] for q in parts0 if q["type"] == "image_url"]
    assert len(images0) == 4 and all(png_size(u) == (W, H) for u in images0)
    text0 = "\n".join(q["text"] for q in parts0 if q["type"] == "text")
    assert INSTRUCTION in text0 and "<sti t=0 x=0.00 y=0.00 yaw=0>" in text0
    system = r0["json"]["messages"][0]
    assert system["role"] == "system" and all(n in system["content"] for n in NAMES)
    # Step 1: the anchor of step 0 (its 4 views and progress note) precedes the current views.
    parts1 = user_parts(r1)
    images1 = [q["image_url"]["url"] for q in parts1 if q["type"] == "image_url"]
    assert len(images1) == 8 and all(png_size(u) == (W, H) for u in images1)
    text1 = "\n".join(q["text"] for q in parts1 if q["type"] == "text")
    assert "Progress: The red sofa is on the left." in text1
    assert "<sti t=1 x=1.50 y=0.00 yaw=0>" in text1
    # Step 2: anchor (4 images) + working frame of step 1 (4 images) + current (4 images).
    assert sum(q["type"] == "image_url" for q in user_parts(r2)) == 12
    assert out2.extra["memory"]["anchors"] == [0] and out2.extra["memory"]["working"] == [1]
    assert out2.extra["prompt_tokens"] <= 4096


def test_malformed_answers_retry_once_then_fall_back(server):
    server.script = [("text", "I would go left."), ("text", '{"action": "jump"}')]
    p = make(server)
    out = p.act(obs(0))
    e = out.extra
    assert not e["format_ok"] and e["error_kind"] == "format" and e["retries"] == 1
    assert "invalid JSON" in e["format_error"] and "'action' must be" in e["format_error"]
    assert e["raw"] == '{"action": "jump"}' and e["fallback"] == "front-floor"
    assert out.action == PointAction("front", float((W - 1) // 2), float(H - 1 - H // 10))
    assert not out.reasoned
    retry = server.requests[1]["json"]["messages"]
    assert retry[-2] == {"role": "assistant", "content": "I would go left."}
    assert "not valid (invalid JSON" in retry[-1]["content"]
    no_secret(out)


def test_a_malformed_answer_then_a_good_one(server):
    server.script = [("text", '{"action": "point", "view": "front", "u": 999, "v": 1}'),
                     ("text", '{"action": "point", "view": "front", "u": 9, "v": 1}')]
    out = make(server).act(obs(0))
    assert out.extra["format_ok"] and out.extra["retries"] == 1
    assert "u=999 outside [0, 63]" in out.extra["format_error"]
    assert out.action == PointAction("front", 9.0, 1.0) and out.extra["fallback"] is None


def test_slow_answers_time_out_and_retry(server):
    server.default = ("sleep", 1.0, '{"action": "stop"}')
    p = make(server, timeout=0.3, retries=1, backoff=0.01)
    t0 = time.perf_counter()
    out = p.act(obs(0))
    elapsed = time.perf_counter() - t0
    e = out.extra
    assert e["error_kind"] == "transport" and "timeout" in e["format_error"]
    assert "0.3 s" in e["format_error"] and e["fallback"] == "front-floor"
    assert e["retries"] == 1 and len(server.requests) == 2
    assert 0.6 <= e["latency_s"] < 1.0 and elapsed < 1.2
    assert isinstance(out.action, PointAction)


def test_server_errors_are_retried_with_backoff(server):
    server.default = ("status", 500, "boom")
    p = make(server, retries=2, backoff=0.05)
    t0 = time.perf_counter()
    out = p.act(obs(0))
    assert time.perf_counter() - t0 >= 0.05 + 0.1
    assert len(server.requests) == 3 and out.extra["retries"] == 2
    assert "HTTP 500: boom (after 3 attempts)" in out.extra["format_error"]


def test_client_errors_are_not_retried_and_the_key_is_redacted(server):
    server.default = ("status", 401, f'{{"error": "Incorrect API key provided: {KEY}"}}')
    out = make(server, retries=2, backoff=0.01).act(obs(0))
    assert len(server.requests) == 1 and out.extra["error_kind"] == "transport"
    assert "HTTP 401" in out.extra["format_error"] and "***" in out.extra["format_error"]
    no_secret(out)


def test_malformed_envelope_is_a_protocol_failure(server):
    server.default = ("envelope", '{"choices": []}')
    out = make(server).act(obs(0))
    assert "protocol" in out.extra["format_error"] and out.extra["fallback"] == "front-floor"


def test_connection_refused_then_the_episode_fails(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", KEY)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    p = TampNavPolicy(backend="openai", model="fake", base_url=f"http://127.0.0.1:{port}/v1",
                      retries=1, backoff=0.01, max_consecutive_failures=2)
    p.reset(EpisodeInfo("ep-1", "scene", INSTRUCTION), seed=0)
    out = p.act(obs(0))
    assert "transport connection" in out.extra["format_error"]
    assert "Connection refused" in out.extra["format_error"]
    with pytest.raises(BackendUnavailable, match="2 consecutive backend failures"):
        p.act(obs(1))


def test_base_url_from_environment_and_config_without_secrets(server, monkeypatch):
    monkeypatch.setenv("OPENAI_BASE_URL", server.url)
    p = TampNavPolicy(backend="openai", model="fake")
    p.reset(EpisodeInfo("ep-1", "scene", INSTRUCTION), seed=0)
    assert isinstance(p.act(obs(0)).action, StopAction)
    assert len(server.requests) == 1
    cfg = TampNavPolicy.describe_config(backend="openai", model="fake",
                                        base_url="http://user:pw@127.0.0.1:1/v1?x=1")
    blob = json.dumps(cfg)
    assert KEY not in blob and "pw" not in blob
    assert cfg["backend_config"]["api_key_set"] is True
    assert cfg["backend_config"]["base_url"] == "http://127.0.0.1:1/v1"
    assert cfg["prompt"]["version"] == "tampnav-prompt-v1" and cfg["version"] == "tampnav-v1"
    assert cfg["base_url"] == "http://127.0.0.1:1/v1"
    with pytest.raises(ValueError, match="model"):
        TampNavPolicy(backend="openai")


def test_config_refuses_a_key_as_policy_argument():
    with pytest.raises(ValueError, match="OPENAI_API_KEY"):
        TampNavPolicy(backend="openai", model="fake", backend_options={"api_key": KEY})


def test_devserver_script():
    def body(step):
        return {"messages": [{"role": "user", "content": [
            {"type": "text", "text": f"Current observation <sti t={step} x=0.00 y=0.00 yaw=0>, "
                                     "views: front, left, back, right:"}]}]}

    first = parse_decision(answer(body(0), garbage_every=4, stop_at=6), NAMES, 280, 280)
    assert first.action == "point" and first.think
    with pytest.raises(FormatError):
        parse_decision(answer(body(3), garbage_every=4, stop_at=6), NAMES, 280, 280)
    last = parse_decision(answer(body(6), garbage_every=4, stop_at=6), NAMES, 280, 280)
    assert last.action == "stop"
