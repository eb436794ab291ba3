"""``--backend transformers``: a local Hugging Face VLM in-process, with answer log-probabilities.

``--model PATH`` is a local folder (a Qwen2.5-VL checkpoint, or any image-text-to-text model
whose processor has a chat template); nothing is downloaded (``local_files_only``). Each
decision renders the agent's own messages (:mod:`..prompts`) into the processor's chat
format — text parts as ``{"type": "text"}``, images as ``{"type": "image"}`` with the arrays
passed to the processor in the same order — generates the answer and returns its text for the
policy's strict parser, exactly like the OpenAI backend.

The reply's ``info`` (kept per decision in the episode record under ``extra["backend"]``)
carries the answer's tokens and their log-probabilities under the model (``log_softmax`` of
the raw logits, before any sampling transform), which the GRPO loss needs:
``token_ids``, ``logprobs`` (one per generated token), ``logprob_sum``, ``input_tokens``,
``finish_reason`` (``stop`` or ``length``). :meth:`TransformersBackend.answer_logprobs`
re-scores a given answer under teacher forcing (with gradients when asked), which is what a
training step uses.

Decoding: greedy at ``temperature`` 0 (the default), else sampling with ``top_p``, seeded per
decision from the episode seed (``torch.manual_seed``; one backend per process, as the
harness runs it). On CPU the backend uses ``threads`` torch threads (default 1: the harness
runs one backend per worker process, and more threads than cores oversubscribe — 35× slower
here with 2 threads on 2 busy cores); pass ``--policy-arg threads=N`` to change it, ``None``
for torch's default. Qwen2.5-VL processors in transformers 5.x also build a video processor,
which needs torchvision; install it where you run such a checkpoint.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from tampnav_bench.agents.tampnav.backends.base import (
    BackendError,
    BackendReply,
    DecisionRequest,
)
from tampnav_bench.agents.tampnav.prompts import ImagePart, Message, TextPart
from tampnav_bench.policies.base import EpisodeInfo

DTYPES = ("float32", "bfloat16", "float16")


def chat_messages(messages: tuple[Message, ...] | list[Message]) -> tuple[list[dict], list]:
    """The agent's messages as HF chat messages and the images (PIL) in placeholder order."""
    from PIL import Image

    chat: list[dict[str, Any]] = []
    images: list[Any] = []
    for m in messages:
        content: list[dict[str, str]] = []
        for p in m.parts:
            if isinstance(p, TextPart):
                content.append({"type": "text", "text": p.text + "\n"})
            elif isinstance(p, ImagePart):
                content.append({"type": "image"})
                images.append(Image.fromarray(np.ascontiguousarray(p.image, dtype=np.uint8)))
        chat.append({"role": m.role, "content": content})
    return chat, images


class TransformersBackend:
    """A local VLM answering decision requests (see the module docstring)."""

    name: ClassVar[str] = "transformers"

    def __init__(
        self,
        model: str | None = None,
        *,
        device: str = "cpu",
        dtype: str = "float32",
        max_tokens: int = 512,
        temperature: float = 0.0,
        top_p: float = 1.0,
        threads: int | None = 1,
        trust_remote_code: bool = False,
    ) -> None:
        if not model:
            raise ValueError("backend 'transformers' needs a local model folder (--model PATH)")
        path = Path(model).expanduser()
        if not (path / "config.json").is_file():
            raise ValueError(f"--model {model!r}: not a local Hugging Face model folder (no "
                             f"config.json there); this backend never downloads")
        if dtype not in DTYPES:
            raise ValueError(f"dtype {dtype!r} not in {DTYPES}")
        if max_tokens < 1 or temperature < 0 or not 0 < top_p <= 1:
            raise ValueError("need max_tokens >= 1, temperature >= 0, 0 < top_p <= 1")
        os.environ.setdefault("HF_HUB_OFFLINE", "1")
        try:
            import torch
            from transformers import AutoModelForImageTextToText, AutoProcessor
        except ModuleNotFoundError as e:
            raise ValueError("backend 'transformers' needs torch and transformers: "
                             "pip install 'tampnav-bench[hf]'") from e
        if threads is not None and device == "cpu":
            torch.set_num_threads(int(threads))
        self._torch = torch
        self.threads = threads
        self.model_path = str(path)
        self.device, self.dtype = device, dtype
        self.max_tokens, self.temperature, self.top_p = int(max_tokens), float(temperature), \
            float(top_p)
        self.processor = AutoProcessor.from_pretrained(
            path, local_files_only=True, trust_remote_code=trust_remote_code)
        self.model = AutoModelForImageTextToText.from_pretrained(
            path, local_files_only=True, trust_remote_code=trust_remote_code,
            dtype=getattr(torch, dtype)).to(device).eval()
        self.requires = frozenset({"rgb", "depth"})
        self._seed = 0

    def __repr__(self) -> str:
        return f"TransformersBackend(model={self.model_path!r}, device={self.device!r})"

    def describe(self) -> dict[str, Any]:
        """Settings and the model's identity (class, parameter count)."""
        return {"name": self.name, "model": self.model_path,
                "model_class": type(self.model).__name__,
                "parameters": sum(p.numel() for p in self.model.parameters()),
                "device": self.device, "dtype": self.dtype, "threads": self.threads,
                "max_tokens": self.max_tokens,
                "temperature": self.temperature, "top_p": self.top_p}

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """New episode: new seed."""
        self._seed = int(seed)

    def close(self) -> None:
        """Nothing to release explicitly (the model goes with the object)."""

    # ----------------------------------------------------------------------- inputs

    def inputs(self, messages, *, generation_prompt: bool = True, answer: str | None = None):
        """Processor tensors of a conversation (plus an assistant ``answer`` when given)."""
        chat, images = chat_messages(messages)
        if answer is not None:
            chat.append({"role": "assistant", "content": [{"type": "text", "text": answer}]})
        text = self.processor.apply_chat_template(chat, tokenize=False,
                                                  add_generation_prompt=generation_prompt)
        enc = self.processor(text=[text], images=images or None, return_tensors="pt")
        return enc.to(self.device)

    # ------------------------------------------------------------------------ decide

    def decide(self, request: DecisionRequest) -> BackendReply:
        """Generate the answer; its token log-probabilities go into ``info``."""
        torch = self._torch
        t0 = time.perf_counter()
        try:
            enc = self.inputs(request.messages)
            n_in = int(enc["input_ids"].shape[1])
            kwargs: dict[str, Any] = {"max_new_tokens": self.max_tokens,
                                      "return_dict_in_generate": True, "output_logits": True}
            if self.temperature > 0:
                torch.manual_seed((self._seed + 1009 * request.step + request.attempt)
                                  % (1 << 31))
                kwargs.update(do_sample=True, temperature=self.temperature, top_p=self.top_p)
            else:
                kwargs.update(do_sample=False)
            with torch.no_grad():
                out = self.model.generate(**enc, **kwargs)
        except (RuntimeError, ValueError) as e:
            raise BackendError(f"{type(e).__name__}: {e}", kind="protocol", attempts=1,
                               latency_s=time.perf_counter() - t0) from None
        tokens = out.sequences[0, n_in:]
        logits = torch.stack(list(out.logits), dim=1)[0].float()  # (n_new, vocab)
        lp = torch.log_softmax(logits, dim=-1).gather(1, tokens[:, None])[:, 0]
        eos = self._eos_ids()
        finish = "stop" if len(tokens) and int(tokens[-1]) in eos else "length"
        text = self.processor.tokenizer.decode(tokens, skip_special_tokens=True)
        info = {"token_ids": [int(t) for t in tokens],
                "logprobs": [round(float(v), 6) for v in lp],
                "logprob_sum": round(float(lp.sum()), 6), "input_tokens": n_in,
                "finish_reason": finish}
        return BackendReply(raw_text=text, latency_s=time.perf_counter() - t0, info=info)

    def _eos_ids(self) -> set[int]:
        eos = self.model.generation_config.eos_token_id
        if eos is None:
            eos = self.processor.tokenizer.eos_token_id
        return set(eos if isinstance(eos, list) else [eos]) - {None}

    # ---------------------------------------------------------------------- scoring

    def answer_logprobs(self, messages, answer_ids, *, grad: bool = False):
        """Per-token log-probabilities (1-D tensor) of ``answer_ids`` after ``messages``.

        Teacher forcing on the prompt (with the generation prompt) followed by the answer's
        token ids, e.g. ``info["token_ids"]`` of a decision; with ``grad`` the result keeps the
        graph (a GRPO step's π_θ term).
        """
        torch = self._torch
        enc = self.inputs(messages)
        ans = torch.as_tensor(list(answer_ids), dtype=enc["input_ids"].dtype,
                              device=self.device)[None]
        enc["input_ids"] = torch.cat([enc["input_ids"], ans], dim=1)
        enc["attention_mask"] = torch.ones_like(enc["input_ids"])
        with torch.set_grad_enabled(grad):
            logits = self.model(**enc).logits[0].float()
        n = ans.shape[1]
        pred = logits[-n - 1:-1]
        return torch.log_softmax(pred, dim=-1).gather(1, ans[0][:, None])[:, 0]
