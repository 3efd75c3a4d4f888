#!/usr/bin/env python3
"""Makes the tiny random-weight Qwen2.5-VL checkpoint and the transformers
reference outputs that qwen/tests/golden.rs checks against.

Run once by a developer (not by CI), in the venv of
scripts/qwen-fixture-venv.sh:

    "$(scripts/qwen-fixture-venv.sh)/bin/python" scripts/make_qwen_fixture.py [OUT_DIR]

OUT_DIR defaults to qwen/tests/data/tiny. It gets an ordinary Hugging Face
checkpoint (config.json in transformers 5's nested layout, model.safetensors,
generation_config.json, preprocessor_config.json, a small byte-level BPE
tokenizer.json with Qwen's special tokens, trained here because the real one
cannot be downloaded), three PNG images whose sizes are multiples of 28 (so
no resizer is involved), and reference.json / reference.safetensors:

* per case (one image, two images of different sizes, text only): the
  prompt's token ids, the image grids, the pixel values from transformers'
  Qwen2VLImageProcessor, the vision features, the logits of the last
  positions, and the tokens of greedy generation (model.generate);
* smart_resize results of transformers for a table of sizes.

With --large OUT_DIR2 it also writes a random checkpoint of realistic width
(no references) for the benchmark.
"""

import argparse
import json
import math
import os

import numpy as np
import torch
from PIL import Image
from safetensors.torch import save_file
from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers
from transformers import Qwen2_5_VLConfig, Qwen2_5_VLForConditionalGeneration
from transformers.models.qwen2_vl.image_processing_qwen2_vl import (
    Qwen2VLImageProcessor,
    smart_resize,
)

SPECIAL = [
    "<|endoftext|>",
    "<|im_start|>",
    "<|im_end|>",
    "<|vision_start|>",
    "<|vision_end|>",
    "<|vision_pad|>",
    "<|image_pad|>",
    "<|video_pad|>",
]
SYSTEM = "You are a helpful assistant."
CORPUS = [
    "You are a helpful assistant. Describe the scene as a graph of objects.",
    "Compare the two views and list what changed between them.",
    "List three objects on the table: a cup, a bowl and a knife.",
    "The robot opens the drawer, picks up the mug and places it in the sink.",
    "nodes edges state open closed on in near left right above below",
    '{"nodes": [{"id": "cup_1", "state": "empty"}], "edges": []}',
]


def build_tokenizer(path):
    tok = Tokenizer(models.BPE())
    tok.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
    tok.decoder = decoders.ByteLevel()
    trainer = trainers.BpeTrainer(
        vocab_size=420,
        special_tokens=SPECIAL,
        initial_alphabet=pre_tokenizers.ByteLevel.alphabet(),
        show_progress=False,
    )
    tok.train_from_iterator(CORPUS * 4, trainer)
    tok.save(path)
    return tok


def chat_prompt(user, tokens_per_image):
    s = f"<|im_start|>system\n{SYSTEM}<|im_end|>\n<|im_start|>user\n"
    for n in tokens_per_image:
        s += "<|vision_start|>" + "<|image_pad|>" * n + "<|vision_end|>"
    return s + user + "<|im_end|>\n<|im_start|>assistant\n"


def make_image(path, height, width, seed):
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:height, 0:width]
    base = np.stack(
        [
            128 + 100 * np.sin(x / 9.0 + seed),
            128 + 100 * np.cos(y / 7.0 - seed),
            (x * 3 + y * 5 + 40 * seed) % 256,
        ],
        axis=-1,
    )
    noise = rng.integers(-30, 31, size=base.shape)
    arr = np.clip(base + noise, 0, 255).astype(np.uint8)
    Image.fromarray(arr, "RGB").save(path)
    return Image.open(path).convert("RGB")


def randomize(model, seed):
    """Every parameter random (norm weights near 1, biases nonzero), so that a
    loader that skipped one would be seen."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for name, p in model.named_parameters():
            if "norm" in name or "ln_q" in name:
                p.copy_(1.0 + 0.1 * torch.randn(p.shape, generator=g))
            elif name.endswith("bias"):
                p.copy_(0.1 * torch.randn(p.shape, generator=g))
            elif "embed_tokens" in name:
                p.copy_(torch.randn(p.shape, generator=g))
            else:
                fan_in = p[0].numel() if p.dim() > 1 else p.numel()
                p.copy_(torch.randn(p.shape, generator=g) / math.sqrt(fan_in))


def tiny_config(vocab, ids):
    return Qwen2_5_VLConfig(
        text_config=dict(
            vocab_size=vocab,
            hidden_size=64,
            intermediate_size=128,
            num_hidden_layers=2,
            num_attention_heads=4,
            num_key_value_heads=2,
            rms_norm_eps=1e-6,
            max_position_embeddings=4096,
            rope_parameters={"rope_type": "default", "rope_theta": 10000.0, "mrope_section": [2, 3, 3]},
            bos_token_id=ids["<|endoftext|>"],
            eos_token_id=ids["<|im_end|>"],
            pad_token_id=ids["<|endoftext|>"],
        ),
        vision_config=dict(
            depth=2,
            hidden_size=32,
            intermediate_size=64,
            num_heads=2,
            in_channels=3,
            out_hidden_size=64,
            patch_size=14,
            spatial_merge_size=2,
            temporal_patch_size=2,
            window_size=56,
            fullatt_block_indexes=[1],
            tokens_per_second=2,
        ),
        image_token_id=ids["<|image_pad|>"],
        video_token_id=ids["<|video_pad|>"],
        vision_start_token_id=ids["<|vision_start|>"],
        vision_end_token_id=ids["<|vision_end|>"],
        eos_token_id=ids["<|im_end|>"],
        tie_word_embeddings=False,
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out", nargs="?", default="qwen/tests/data/tiny")
    ap.add_argument("--large", help="also write a random checkpoint of realistic width here")
    args = ap.parse_args()
    out = args.out
    os.makedirs(out, exist_ok=True)
    torch.manual_seed(0)

    tok = build_tokenizer(os.path.join(out, "tokenizer.json"))
    ids = {t: tok.token_to_id(t) for t in SPECIAL}
    vocab = tok.get_vocab_size()

    cfg = tiny_config(vocab, ids)
    model = Qwen2_5_VLForConditionalGeneration._from_config(
        cfg, attn_implementation="eager", dtype=torch.float32
    ).eval()
    randomize(model, 1)
    model.save_pretrained(out, safe_serialization=True)
    model.generation_config.eos_token_id = [ids["<|im_end|>"], ids["<|endoftext|>"]]
    model.generation_config.pad_token_id = ids["<|endoftext|>"]
    model.generation_config.do_sample = False
    model.generation_config.save_pretrained(out)

    processor = Qwen2VLImageProcessor(min_pixels=56 * 56, max_pixels=28 * 28 * 1280)
    processor.save_pretrained(out)

    images = {
        "scene.png": make_image(os.path.join(out, "scene.png"), 84, 112, 1),
        "small.png": make_image(os.path.join(out, "small.png"), 56, 56, 2),
        "tall.png": make_image(os.path.join(out, "tall.png"), 112, 84, 3),
    }
    cases = [
        ("one_image", ["scene.png"], "Describe the scene."),
        ("two_images", ["small.png", "tall.png"], "Compare the two views."),
        ("text_only", [], "List three objects."),
    ]
    last = 4
    max_new = 12
    tensors = {}
    ref = {"last_positions": last, "max_new_tokens": max_new, "cases": []}
    for name, files, user in cases:
        feats = None
        if files:
            proc = processor(images=[images[f] for f in files], return_tensors="pt")
            pixel_values = proc["pixel_values"].float()
            grids = proc["image_grid_thw"]
            counts = [int(g.prod()) // 4 for g in grids]
        else:
            pixel_values, grids, counts = None, None, []
        text = chat_prompt(user, counts)
        input_ids = torch.tensor([tok.encode(text).ids])
        mm = (input_ids == ids["<|image_pad|>"]).int()
        kwargs = dict(input_ids=input_ids, attention_mask=torch.ones_like(input_ids), mm_token_type_ids=mm)
        if files:
            kwargs.update(pixel_values=pixel_values, image_grid_thw=grids)
        with torch.no_grad():
            logits = model(**kwargs).logits[0, -last:, :].float()
            if files:
                feats = model.model.get_image_features(pixel_values, grids, return_dict=True).pooler_output
                feats = torch.cat(list(feats), 0) if isinstance(feats, (list, tuple)) else feats
            gen = model.generate(**kwargs, max_new_tokens=max_new, do_sample=False)
        new_tokens = gen[0, input_ids.shape[1]:].tolist()
        tensors[f"{name}.logits"] = logits.contiguous()
        if files:
            tensors[f"{name}.pixel_values"] = pixel_values.contiguous()
            tensors[f"{name}.image_features"] = feats.float().contiguous()
        ref["cases"].append(
            {
                "name": name,
                "images": files,
                "user": user,
                "system": SYSTEM,
                "input_ids": input_ids[0].tolist(),
                "grids": grids.tolist() if files else [],
                "generated": new_tokens,
            }
        )
    sizes = [
        (56, 56), (42, 70), (70, 42), (98, 14), (10, 1000), (1000, 10), (84, 112),
        (480, 640), (1080, 1920), (3000, 4000), (27, 29), (15, 15), (2000, 50),
    ]
    ref["smart_resize"] = [
        {"height": h, "width": w, "min_pixels": mn, "max_pixels": mx, "resized": list(smart_resize(h, w, 28, mn, mx))}
        for (h, w) in sizes
        for (mn, mx) in [(56 * 56, 28 * 28 * 1280), (256 * 28 * 28, 1024 * 28 * 28)]
    ]
    with open(os.path.join(out, "reference.json"), "w") as f:
        json.dump(ref, f, indent=1)
    save_file(tensors, os.path.join(out, "reference.safetensors"))
    print("wrote", out, "vocab", vocab, "special", ids)

    if args.large:
        os.makedirs(args.large, exist_ok=True)
        big = tiny_config(vocab, ids)
        t, v = big.text_config, big.vision_config
        # Width of the released 3B text model and the 7B's vision tower,
        # 2 layers each to fit a shared CPU.
        t.hidden_size, t.intermediate_size, t.num_hidden_layers = 2048, 11008, 2
        t.num_attention_heads, t.num_key_value_heads = 16, 2
        t.rope_parameters = {"rope_type": "default", "rope_theta": 1000000.0, "mrope_section": [16, 24, 24]}
        v.hidden_size, v.intermediate_size, v.num_heads, v.depth = 1280, 3420, 16, 2
        v.out_hidden_size, v.window_size, v.fullatt_block_indexes = 2048, 112, [1]
        m = Qwen2_5_VLForConditionalGeneration._from_config(big, dtype=torch.float32).eval()
        randomize(m, 2)
        m.save_pretrained(args.large, safe_serialization=True)
        tok.save(os.path.join(args.large, "tokenizer.json"))
        processor.save_pretrained(args.large)
        model.generation_config.save_pretrained(args.large)
        make_image(os.path.join(args.large, "view.png"), 224, 336, 4)
        print("wrote", args.large)


if __name__ == "__main__":
    main()
