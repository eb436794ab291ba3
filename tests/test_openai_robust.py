"""The OpenAI-compatible client under hostile servers (issue 12, cases 4 and 7).

Real HTTP on 127.0.0.1: a server that echoes the key, trickles bytes or rate-limits.
"""

import json
import os
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np

from tampnav_bench.agents.tampnav.policy import TampNavPolicy
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation

TESTS = Path(__file__).parent
sys.path.insert(0, str(TESTS))
from _tinybench import make_bench  # noqa: E402

KEY = "sk-live-0123456789abcdefSECRETxyz"
POINT = '{"action": "point", "view": "front", "u": 140, "v": 230}'
STOP = '{"action": "stop"}'


class Server:
    """Answers POSTs with ``handler(n, body) -> (status, headers, chunks, gap_s)``."""

    def __init__(self, handler):
        self.times: list[float] = []
        server = self

        class H(BaseHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                server.times.append(time.monotonic())
                status, headers, chunks, gap = handler(len(server.times), body)
                self.send_response(status)
                for k, v in headers.items():
                    self.send_header(k, v)
                self.send_header("Content-Length", str(sum(map(len, chunks))))
                self.end_headers()
                try:
                    for c in chunks:
                        self.wfile.write(c)
                        self.wfile.flush()
                        time.sleep(gap)
                except OSError:
                    pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), H)
        self.httpd.daemon_threads = True
        self.port = self.httpd.server_address[1]
        threading.Thread(target=self.httpd.serve_forever, args=(0.02,), daemon=True).start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def envelope(content, reasoning=None, finish="stop"):
    msg = {"role": "assistant", "content": content}
    if reasoning is not None:
        msg["reasoning_content"] = reasoning
    return json.dumps({"choices": [{"index": 0, "finish_reason": finish,
                                    "message": msg}]}).encode()


def obs(step):
    k = np.array([[32, 0, 31.5], [0, 24, 23.5], [0, 0, 1.0]])
    return PolicyObservation(
        step=step, odometry=np.zeros(3), elapsed=0.0, view_names=("front", "left", "back",
                                                                    "right"),
        intrinsics=k, cam_to_odom=np.tile(np.eye(4), (4, 1, 1)),
        rgb=np.zeros((4, 48, 64, 3), np.uint8), depth=np.full((4, 48, 64), 2.0, np.float32))


def policy(port, **kw):
    p = TampNavPolicy(backend="openai", model="fake", base_url=f"http://127.0.0.1:{port}/v1",
                      **kw)
    p.reset(EpisodeInfo("e", "s", "Walk."), seed=0)
    return p


# ---------------------------------------------------------------- case 7: trickle, 429

def test_a_trickling_server_cannot_stretch_the_deadline(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", KEY)
    body = envelope(STOP)
    srv = Server(lambda n, b: (200, {}, [body[i:i + 1] for i in range(len(body))], 0.1))
    try:
        out = policy(srv.port, timeout=1.0, retries=0).act(obs(0))
    finally:
        srv.close()
    e = out.extra
    assert e["error_kind"] == "transport" and "no complete answer within 1 s" in e["format_error"]
    # The whole body would take len(body) × 0.1 s ≈ 10 s; the attempt ended at its deadline.
    assert len(body) * 0.1 > 8 and e["latency_s"] < 3.0


def test_retry_after_on_429_is_honoured(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", KEY)

    def answer(n, b):
        if n == 1:
            return 429, {"Retry-After": "1"}, [b'{"error": "rate limited"}'], 0
        return 200, {}, [envelope(STOP)], 0

    srv = Server(answer)
    try:
        out = policy(srv.port, retries=2, backoff=0.01).act(obs(0))
    finally:
        srv.close()
    assert out.extra["format_ok"] and out.extra["retries"] == 1
    assert srv.times[1] - srv.times[0] >= 0.95  # not the 0.01 s backoff


def test_backoff_is_jittered_and_seeded(monkeypatch):
    from tampnav_bench.agents.tampnav.backends.openai_backend import OpenAIBackend

    monkeypatch.setenv("OPENAI_API_KEY", KEY)
    srv = Server(lambda n, b: (500, {}, [b"down"], 0))
    gaps = []
    try:
        for _ in range(2):
            srv.times.clear()
            p = policy(srv.port, retries=3, backoff=0.1)
            p.act(obs(0))
            gaps.append(np.diff(srv.times))
    finally:
        srv.close()
    for g in gaps:  # base 0.1, 0.2, 0.4 s, each stretched by a seeded factor in [1, 1.5)
        assert np.all(g >= np.array([0.1, 0.2, 0.4]) - 0.01)
        assert np.all(g < np.array([0.15, 0.3, 0.6]) + 0.1)
    assert OpenAIBackend(model="m").describe()["transport"] == "httpx"


# ---------------------------------------------------------------- case 4: the key never leaks

def test_the_key_never_reaches_any_output_file(tmp_path):
    def answer(n, b):
        if n == 1:
            return 200, {}, [envelope(POINT, reasoning=f"I was given {KEY}",
                                      finish=f"stop {KEY}")], 0
        if n == 2:  # an error text that a 300-character cut would split mid-key
            return 400, {}, [("x" * 290 + KEY + " is not valid").encode()], 0
        return 200, {}, [envelope(STOP)], 0

    bench = make_bench(tmp_path / "key-leak-v1", n=2)
    srv = Server(answer)
    out, rep = tmp_path / "run", tmp_path / "report"
    env = {**os.environ, "OPENAI_API_KEY": KEY, "MUJOCO_GL": "egl"}
    url = f"http://user:{KEY}@127.0.0.1:{srv.port}/v1?key={KEY}"
    try:
        cli = [sys.executable, "-m", "tampnav_bench.cli.main"]
        r = subprocess.run([*cli, "run", "--policy", "tampnav", "--backend", "openai",
                            "--model", "fake", "--base-url", url, "--benchmark", str(bench),
                            "--split", "val_unseen", "--max-decisions", "4", "--out", str(out),
                            "--no-progress"], capture_output=True, text=True, env=env)
        assert r.returncode == 0, r.stderr[-2000:]
        r2 = subprocess.run([*cli, "report", str(out), "--out", str(rep), "--resamples", "50",
                             "--title", f"leak check {url}"], capture_output=True, text=True,
                            env=env)
        assert r2.returncode == 0, r2.stderr[-2000:]
    finally:
        srv.close()
    assert len(srv.times) >= 3  # the echoing answers were really served
    files = [p for d in (out, rep) for p in d.rglob("*") if p.is_file()]
    names = {p.name for p in files}
    assert {"config.json", "episodes.jsonl", "summary.json", "report.md"} <= names
    for p in files:
        data = p.read_bytes()
        for frag in (KEY, KEY[:12], KEY[-12:]):
            assert frag.encode() not in data, f"{frag!r} leaked into {p}"
    for stream in (r.stdout, r.stderr, r2.stdout, r2.stderr):
        assert KEY[:12] not in stream
    recs = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    decisions = [d for rec in recs for d in rec["decisions"]]
    assert any("***" in json.dumps(d) for d in decisions)  # the echo was there, redacted
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["config"]["policy_kwargs"]["base_url"].startswith("http://***@127.0.0.1:")
