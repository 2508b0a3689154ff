"""What a detector checkpoint is a function of, and whether two are the same.

A fine-tune's weights are determined by its inputs: the stage-1 weights it
starts from, the site it renders, the seed of its renders, augmentations and
batches, its recipe (TrainConfig, image counts, augmentation and view
ranges), and the numeric platform that computes it (harness.numerics: CPU
SIMD level and the versions of numpy, torch, Mesa and the rest). Stage 1's
are its dataset's files, its recipe and the platform. ``stage2_inputs`` and
``stage1_inputs`` collect them into one plain dict, which the checkpoint
keeps under ``meta["inputs"]`` with its hash ``meta["inputs_sha256"]``.

Two runs with equal ``inputs_sha256`` give bit-identical weights
(tests/perception/test_reproducible.py); ``weights_sha256`` names the weights
themselves, so a reader compares two checkpoints by one line. The harness's
own source (the renderer, the augmentations, the training loop) decides the
weights too; it is recorded as ``code_sha256`` beside the inputs rather than
in them, since any edit, a docstring's included, changes it: a difference
there is reported, not refused.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from harness import __version__
from harness.config import hashed_dict
from harness.errors import HarnessError

#: The harness sources that decide a checkpoint's training data and weights
#: (relative to the package): rendering, the camera sensor, the scenes, the
#: augmentations, the model and the training loop.
CODE_GLOBS = ("camera/*.py", "perception/augment.py", "perception/dataset.py", "perception/model.py",
              "perception/preprocess.py", "perception/train.py", "perception/stages.py", "seeding.py")


def _sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def file_sha256(path: str | Path) -> str:
    """sha256 (hex) of a file's bytes, read in blocks (the one file hash of the
    harness: checkpoints' identity, the ONNX cache's names, doctor's install check)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def canonical_sha256(doc) -> str:
    """sha256 of ``doc`` as canonical JSON (sorted keys, no spaces)."""
    return _sha256_bytes(json.dumps(doc, sort_keys=True, separators=(",", ":"), default=str).encode())


def weights_sha256(state_dict: dict) -> str:
    """sha256 of a state dict as stored (names, dtypes, shapes and bytes, in name order)."""
    import torch

    h = hashlib.sha256()
    for name in sorted(state_dict):
        t = state_dict[name].detach().to("cpu").contiguous()
        h.update(f"{name}|{t.dtype}|{tuple(t.shape)}|".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    return h.hexdigest()


def site_sha256(site) -> str:
    """sha256 of a site as parsed (its SiteSpec), so a comment or a key's
    order in the TOML is not another site, while every value is; a field
    added since (HASH_SINCE) counts only where a site sets it, so every site
    that does not keeps the hash its checkpoints and models were made with."""
    return canonical_sha256(hashed_dict(site))


def code_sha256() -> str:
    """sha256 of the harness sources of CODE_GLOBS, in path order."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for pattern in CODE_GLOBS:
        for p in sorted(root.glob(pattern)):
            h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def dataset_sha256(data_dir: str | Path) -> str:
    """sha256 of a stage-1 dataset: its annotations.json and every image it names."""
    d = Path(data_dir)
    ann = d / "annotations.json"
    h = hashlib.sha256(ann.read_bytes())
    doc = json.loads(ann.read_text())
    for im in sorted(doc.get("images", []), key=lambda r: r["file_name"]):
        h.update(im["file_name"].encode() + b"\0" + bytes.fromhex(file_sha256(d / im["file_name"])))
    return h.hexdigest()


def _platform() -> dict:
    from harness.numerics import numeric_platform

    return {"numeric_platform": numeric_platform(), "harness_version": __version__}


def stage2_inputs(site, stage1_path: str | Path, recipe: dict) -> dict:
    """The inputs of a stage-2 fine-tune: the stage-1 weights (by hash), the
    site (by name, which names its random streams, and by hash), the recipe
    (its ``seed`` seeds the renders, the augmentations and the batches) and
    the platform."""
    return {"stage": "stage2", "stage1_sha256": file_sha256(stage1_path),
            "site": {"name": site.name, "sha256": site_sha256(site)}, "recipe": recipe, **_platform()}


def stage1_inputs(data_dir: str | Path, recipe: dict) -> dict:
    """The inputs of a stage-1 training: the dataset's files (by hash), the recipe and the platform."""
    return {"stage": "stage1", "dataset_sha256": dataset_sha256(data_dir), "recipe": recipe, **_platform()}


def differences(a, b, prefix: str = "") -> list[str]:
    """The dotted keys at which two input dicts differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            out += differences(a.get(k), b.get(k), f"{prefix}.{k}" if prefix else str(k))
        return out
    return [] if a == b else [prefix or "<root>"]


def check_overwrite(out: str | Path, inputs: dict, force: bool) -> dict | None:
    """Before training into ``out``: the meta of the checkpoint there, if any
    (None if none); a HarnessError if it was built from other inputs and
    ``force`` is not set, naming what differs."""
    p = Path(out)
    if not p.exists():
        return None
    from harness.perception.checkpoint import read_checkpoint

    try:
        old = read_checkpoint(p)["meta"]
    except HarnessError:
        if force:
            return None
        raise HarnessError(f"{p}: exists and is no readable harness checkpoint; give --force to replace it") from None
    if old.get("inputs_sha256") == canonical_sha256(inputs) or force:
        return old
    if "inputs" not in old:
        why = "it records no inputs (built before checkpoints recorded them)"
    else:
        why = "it was built from other inputs: " + ", ".join(differences(old["inputs"], inputs)[:6])
    raise HarnessError(f"{p}: {why}; give --force to replace it, or another --out")
