"""Detector checkpoints: weights (fp16) saved with the config that built them.

A checkpoint is one ``torch.save`` file holding only tensors and plain values,
so it loads with ``torch.load(..., weights_only=True)``::

    {"format": "harness-frcnn", "format_version": 1,
     "model_config": {...ModelConfig...}, "state_dict": {name: fp16 tensor},
     "meta": {stage, epochs, losses, train_s, dataset seed, command, ...}}

Every failure to load (missing, truncated, not a harness checkpoint, weights
that do not fit the stored architecture) is one HarnessError naming the file.
Loaded models are cached per (resolved path, mtime, size): a campaign worker
loads each checkpoint once.
"""

from __future__ import annotations

import json
import os
import pickle
import zipfile
from pathlib import Path

import torch

from harness.config import ConfigError, from_dict, to_dict
from harness.errors import HarnessError
from harness.perception.model import ModelConfig, build_model, fuse_batchnorm

FORMAT = "harness-frcnn"
FORMAT_VERSION = 3  # 2: ModelConfig.dilations; 3: ModelConfig.fine_level (stride-8 level)

_cache: dict[tuple[str, int, int], tuple[torch.nn.Module, dict]] = {}


def _plain(v):
    if hasattr(v, "item"):
        return v.item()
    return str(v)


def round_to_stored_precision(model: torch.nn.Module) -> torch.nn.Module:
    """Round ``model``'s floating weights and buffers to fp16 and back, in
    place, so that evaluating it measures exactly the checkpoint's model."""
    with torch.no_grad():
        for v in model.state_dict().values():
            if v.is_floating_point():
                v.copy_(v.half().to(v.dtype))
    return model


def save_checkpoint(path: str | Path, model: torch.nn.Module, cfg: ModelConfig, meta: dict) -> Path:
    """Write ``model``'s weights in fp16 with ``cfg`` and ``meta``; atomic rename."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    state = {}
    for k, v in model.state_dict().items():
        state[k] = v.detach().to("cpu").half() if v.is_floating_point() else v.detach().to("cpu").clone()
    blob = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "model_config": to_dict(cfg),
        "state_dict": state,
        # plain JSON values only, so weights_only loading accepts the file
        "meta": json.loads(json.dumps(meta, default=_plain)),
    }
    tmp = p.with_suffix(p.suffix + ".tmp")
    torch.save(blob, tmp)
    os.replace(tmp, p)
    return p


def rewrite_meta(path: str | Path, change) -> dict:
    """Replace a checkpoint's meta by ``change(meta)``, its weights and the
    rest of the file's content as they were (atomic rename); returns the new meta."""
    p = Path(path)
    blob = read_checkpoint(p)
    blob["meta"] = json.loads(json.dumps(change(blob["meta"]), default=_plain))
    tmp = p.with_suffix(p.suffix + ".tmp")
    torch.save(blob, tmp)
    os.replace(tmp, p)
    return blob["meta"]


def read_checkpoint(path: str | Path) -> dict:
    """The raw checkpoint dict, validated; HarnessError on any problem."""
    p = Path(path)
    if not p.is_file():
        raise HarnessError(f"checkpoint {p}: no such file (train one with `harness train stage1|stage2`)")
    try:
        blob = torch.load(p, map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, pickle.UnpicklingError, zipfile.BadZipFile, ValueError, OSError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise HarnessError(f"checkpoint {p}: truncated or not a torch checkpoint ({msg})") from None
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise HarnessError(f"checkpoint {p}: not a harness detector checkpoint (format != {FORMAT!r})")
    if blob.get("format_version") != FORMAT_VERSION:
        raise HarnessError(
            f"checkpoint {p}: format version {blob.get('format_version')!r}, this harness reads {FORMAT_VERSION}"
        )
    for key in ("model_config", "state_dict", "meta"):
        if not isinstance(blob.get(key), dict):
            raise HarnessError(f"checkpoint {p}: missing {key!r}")
    return blob


def model_config_of(blob: dict, path: str | Path) -> ModelConfig:
    try:
        return from_dict(ModelConfig, blob["model_config"], source=str(path), path="model_config")
    except ConfigError as e:
        raise HarnessError(f"checkpoint {path}: architecture mismatch: {e.message} at {e.path}") from None


def load_checkpoint(path: str | Path, dtype: torch.dtype = torch.float32) -> tuple[torch.nn.Module, ModelConfig, dict]:
    """(model in eval mode, its ModelConfig, meta) from a checkpoint file."""
    blob = read_checkpoint(path)
    cfg = model_config_of(blob, path)
    model = build_model(cfg)
    state = {k: (v.to(dtype) if v.is_floating_point() else v) for k, v in blob["state_dict"].items()}
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as e:
        first = str(e).splitlines()[0]
        raise HarnessError(f"checkpoint {path}: weights do not match the model it declares ({first})") from None
    model.eval()
    return model, cfg, blob["meta"]


def cached_model(path: str | Path) -> tuple[torch.nn.Module, ModelConfig, dict]:
    """load_checkpoint once per process and file version, BatchNorm folded
    into the convolutions (inference only; to fine-tune, use load_checkpoint)."""
    p = Path(path).resolve()
    if not p.is_file():
        raise HarnessError(f"checkpoint {path}: no such file (train one with `harness train stage1|stage2`)")
    st = p.stat()
    key = (str(p), st.st_mtime_ns, st.st_size)
    hit = _cache.get(key)
    if hit is None:
        model, cfg, meta = load_checkpoint(p)
        hit = _cache[key] = (fuse_batchnorm(model), {"cfg": cfg, "meta": meta})
    model, extra = hit
    return model, extra["cfg"], extra["meta"]
