r"""A deterministic stand-in for an OpenAI-compatible server, to smoke-test ``--backend openai``.

Usage::

    python -m tampnav_bench.agents.tampnav.devserver --port 8011 --garbage-every 4 \
        --hang-after 40 &
    tampnav-bench run --policy tampnav --backend openai --model fake \
        --base-url http://127.0.0.1:8011/v1 --limit 5

It answers ``/v1/chat/completions`` from the step in the prompt's current STI (or
"step N" header): a point at the lower centre of a view (cycling front, left, right) with a
``think`` every third step, ``{"action": "stop"}`` from step ``--stop-at``; every
``--garbage-every``-th step it answers prose (a format failure, retried once by the agent);
after ``--hang-after`` requests it stops answering (the agent times out). With
``temperature`` > 0 the point is jittered (±100 px across, ±40 px down) by a generator seeded
from the request's ``seed``, so candidates sampled on distinct seeds differ (as a served
model's temperature sampling) and equal seeds answer alike. No model involved.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

_STEP = re.compile(r"Current observation (?:\(step (\d+)\)|<sti t=(\d+) )")


def answer(body: dict[str, Any], *, garbage_every: int, stop_at: int) -> str:
    """The scripted answer text for a request body."""
    text = ""
    for m in body.get("messages", []):
        content = m.get("content")
        if isinstance(content, list):
            text += "".join(p.get("text", "") for p in content if p.get("type") == "text")
        elif isinstance(content, str):
            text += content
    found = _STEP.findall(text)
    step = int(next(g for g in found[-1] if g)) if found else 0
    if garbage_every > 0 and step % garbage_every == garbage_every - 1:
        return "I think the best move is to go left towards the sofa."
    if step >= stop_at:
        return json.dumps({"action": "stop", "think": f"Step {step}: I believe I arrived."})
    u, v = 140, 230
    if float(body.get("temperature") or 0.0) > 0:
        rng = random.Random(int(body.get("seed", 0)))
        u = min(279, max(0, u + rng.randint(-100, 100)))
        v = min(279, max(0, v + rng.randint(-40, 40)))
    out: dict[str, Any] = {"action": "point", "view": ("front", "left", "right")[step % 3],
                           "u": u, "v": v}
    if step % 3 == 0:
        out["think"] = f"Step {step}: the floor ahead looks open."
    return json.dumps(out)


def serve(port: int, *, garbage_every: int, stop_at: int, hang_after: int | None) -> None:
    """Serve until interrupted."""
    count = {"n": 0}

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args: Any) -> None:
            pass

        def do_POST(self) -> None:
            body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
            count["n"] += 1
            if hang_after is not None and count["n"] > hang_after:
                time.sleep(3600)
                return
            text = answer(body, garbage_every=garbage_every, stop_at=stop_at)
            data = json.dumps({"model": body.get("model"), "choices": [
                {"index": 0, "finish_reason": "stop",
                 "message": {"role": "assistant", "content": text}}]}).encode()
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)

    httpd = ThreadingHTTPServer(("127.0.0.1", port), Handler)
    httpd.daemon_threads = True
    print(f"listening on http://127.0.0.1:{httpd.server_address[1]}/v1", flush=True)
    httpd.serve_forever()


def main() -> None:
    """Command-line entry point."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--port", type=int, default=8011)
    p.add_argument("--garbage-every", type=int, default=4)
    p.add_argument("--stop-at", type=int, default=6)
    p.add_argument("--hang-after", type=int, default=None)
    a = p.parse_args()
    serve(a.port, garbage_every=a.garbage_every, stop_at=a.stop_at, hang_after=a.hang_after)


if __name__ == "__main__":
    main()
