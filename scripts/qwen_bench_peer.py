#!/usr/bin/env python3
"""The transformers side of qwen/benches/forward.rs (run by the benchmark,
in the venv of scripts/qwen-fixture-venv.sh).

    qwen_bench_peer.py params CONFIG_DIR
        parameters of Qwen2.5-VL built from CONFIG_DIR/config.json on the
        meta device (no memory), as JSON {"params": N}
    qwen_bench_peer.py time CKPT_DIR SPEC.json
        SPEC: {"input_ids": [...], "images": [paths], "new_tokens": N,
        "repeats": R, "threads": T}; prints JSON {"prefill_s", "decode_s"}:
        the best of R prefill passes and of R greedy decodes of exactly N
        tokens after it (prefill time subtracted), and of R passes of the
        vision tower alone ("vision_s", 0 without images), f32, eager
        attention, torch.set_num_threads(T).
"""

import json
import sys
import time

import torch
from PIL import Image
from transformers import Qwen2_5_VLConfig, Qwen2_5_VLForConditionalGeneration
from transformers.models.qwen2_vl.image_processing_qwen2_vl import Qwen2VLImageProcessor


def params(config_dir):
    cfg = Qwen2_5_VLConfig.from_pretrained(config_dir)
    with torch.device("meta"):
        model = Qwen2_5_VLForConditionalGeneration(cfg)
    print(json.dumps({"params": sum(p.numel() for p in model.parameters())}))


def timing(ckpt, spec_path):
    spec = json.load(open(spec_path))
    torch.set_num_threads(spec["threads"])
    model = Qwen2_5_VLForConditionalGeneration.from_pretrained(
        ckpt, dtype=torch.float32, attn_implementation="eager"
    ).eval()
    ids = torch.tensor([spec["input_ids"]])
    kwargs = dict(input_ids=ids, attention_mask=torch.ones_like(ids))
    kwargs["mm_token_type_ids"] = (ids == model.config.image_token_id).int()
    if spec["images"]:
        proc = Qwen2VLImageProcessor.from_pretrained(ckpt)
        out = proc(images=[Image.open(p).convert("RGB") for p in spec["images"]], return_tensors="pt")
        kwargs.update(pixel_values=out["pixel_values"], image_grid_thw=out["image_grid_thw"])
    n = spec["new_tokens"]
    prefill, total, vision = [], [], []
    with torch.no_grad():
        for _ in range(spec["repeats"]):
            if spec["images"]:
                t = time.perf_counter()
                model.model.visual(kwargs["pixel_values"], grid_thw=kwargs["image_grid_thw"])
                vision.append(time.perf_counter() - t)
            t = time.perf_counter()
            model(**kwargs)
            prefill.append(time.perf_counter() - t)
            t = time.perf_counter()
            model.generate(**kwargs, max_new_tokens=n, min_new_tokens=n, do_sample=False)
            total.append(time.perf_counter() - t)
    p = min(prefill)
    print(json.dumps({
        "prefill_s": p,
        "decode_s": max(min(total) - p, 1e-9),
        "vision_s": min(vision) if vision else 0.0,
        "torch_threads": torch.get_num_threads(),
    }))


if __name__ == "__main__":
    if sys.argv[1] == "params":
        params(sys.argv[2])
    else:
        timing(sys.argv[2], sys.argv[3])
