"""A tiny randomly initialised VLM folder for testing ``--backend transformers`` offline.

``python -m tampnav_bench.agents.tampnav.backends.tiny_vlm OUT_DIR [--seed N]`` writes a
LLaVA-architecture model (CLIP vision tower, 1 layer, 56-px input → 16 image tokens per
view; Llama text model, 2 layers, hidden size 32; ~65k parameters) with a byte-level
tokenizer (256 byte tokens + chat specials) and a ChatML chat template, built from configs:
no download. Its answers are noise; it exists to test the plumbing (images in, text out,
log-probabilities). LLaVA rather than Qwen2.5-VL because the Qwen2.5-VL processor of
transformers 5.x needs torchvision (its video processor), which the CPU test install lacks;
the backend itself is architecture-agnostic (Auto classes + the processor's chat template).
"""

from __future__ import annotations

import argparse
from pathlib import Path

CHAT_TEMPLATE = (
    "{% for m in messages %}<|im_start|>{{ m['role'] }}\n"
    "{% if m['content'] is string %}{{ m['content'] }}{% else %}"
    "{% for c in m['content'] %}{% if c['type'] == 'image' %}<image>{% else %}{{ c['text'] }}"
    "{% endif %}{% endfor %}{% endif %}<|im_end|>\n{% endfor %}"
    "{% if add_generation_prompt %}<|im_start|>assistant\n{% endif %}"
)
SPECIALS = ("<|endoftext|>", "<|im_start|>", "<|im_end|>", "<image>")


def build_tiny_vlm(out: Path | str, *, seed: int = 0, image_size: int = 56) -> Path:
    """Write the tiny model folder (see the module docstring) and return its path."""
    import torch
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers
    from transformers import (
        CLIPImageProcessorPil,
        CLIPVisionConfig,
        LlamaConfig,
        LlavaConfig,
        LlavaForConditionalGeneration,
        LlavaProcessor,
        PreTrainedTokenizerFast,
    )

    vocab = {c: i for i, c in enumerate(sorted(pre_tokenizers.ByteLevel.alphabet()))}
    tok = Tokenizer(models.BPE(vocab=vocab, merges=[]))
    tok.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
    tok.decoder = decoders.ByteLevel()
    tok.add_special_tokens(list(SPECIALS))
    tokenizer = PreTrainedTokenizerFast(tokenizer_object=tok, eos_token="<|im_end|>",
                                        pad_token="<|endoftext|>")
    pad, bos, eos, image = tokenizer.convert_tokens_to_ids(list(SPECIALS))
    processor = LlavaProcessor(
        image_processor=CLIPImageProcessorPil(size={"shortest_edge": image_size},
                                              crop_size={"height": image_size,
                                                         "width": image_size}),
        tokenizer=tokenizer, patch_size=14, vision_feature_select_strategy="default",
        chat_template=CHAT_TEMPLATE, image_token="<image>", num_additional_image_tokens=1)
    config = LlavaConfig(
        vision_config=CLIPVisionConfig(hidden_size=32, intermediate_size=64,
                                       num_hidden_layers=1, num_attention_heads=2,
                                       image_size=image_size, patch_size=14,
                                       projection_dim=32),
        text_config=LlamaConfig(vocab_size=len(tokenizer), hidden_size=32,
                                intermediate_size=64, num_hidden_layers=2,
                                num_attention_heads=2, num_key_value_heads=1,
                                max_position_embeddings=16384, eos_token_id=eos,
                                pad_token_id=pad, bos_token_id=bos),
        image_token_id=image, vision_feature_select_strategy="default",
        vision_feature_layer=-1)
    torch.manual_seed(seed)
    model = LlavaForConditionalGeneration(config).eval()
    model.generation_config.eos_token_id = eos
    model.generation_config.pad_token_id = pad
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model.save_pretrained(out)
    processor.save_pretrained(out)
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: build the folder."""
    p = argparse.ArgumentParser(description="write a tiny random VLM folder (no download)")
    p.add_argument("out", type=Path)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    print(build_tiny_vlm(args.out, seed=args.seed))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
