"""The ``detector`` block: the fine-tuned detectors' held-out accuracy at the
paper's sites beside the paper's Table II, from the evaluation that
``harness train stage2`` stores in each ``models/stage2/SITE.pt``.

Nothing here is recorded by ``harness docs``: the checkpoints carry their own
measurement (accuracy, frames, date, the recipe's command and the machine),
and where they carry it, the same detectors on conditions their fine-tune
never saw.
"""

from __future__ import annotations

import re
from pathlib import Path

from harness.docs.fmt import span
from harness.docs.paper import PAPER_SITES
from harness.errors import HarnessError
from harness.measured import machine_text


def load_heldout(models_dir: Path, sites=PAPER_SITES) -> list[dict]:
    """Per paper site: the stage-2 checkpoint's held-out accuracy, frames, date and command."""
    from harness.perception.card import recipe_command
    from harness.perception.checkpoint import read_checkpoint

    out = []
    for site in sites:
        path = models_dir / "stage2" / f"{site}.pt"
        if not path.is_file():
            raise HarnessError(f"{path}: missing (train it with `harness train stage2 --site {site}`)")
        meta = read_checkpoint(path)["meta"]
        ev = meta.get("heldout", {}).get("oriented", {})
        if ev.get("accuracy") is None:
            raise HarnessError(f"{path}: no held-out evaluation in its metadata (retrain with eval frames)")
        unseen = meta.get("unseen", {}).get("overall", {})
        out.append({"site": site, "accuracy": ev["accuracy"], "frames": ev.get("frames"),
                    "date": str(meta.get("created_utc", "?"))[:10], "command": recipe_command(meta),
                    "unseen_accuracy": unseen.get("accuracy"), "unseen_frames": unseen.get("frames"),
                    "machine": machine_text({"cpu_model": meta.get("cpu_model"), "cpus": meta.get("cpus"),
                                             "numeric_platform": meta.get("inputs", {}).get("numeric_platform")
                                             or meta.get("host_cpu")})})
    return out


def render_detector(heldout: list[dict]) -> str:
    """The detector block: the fine-tuned detectors' held-out accuracy beside the paper's Table II."""
    from harness.report.paper import PAPER_TABLE_II

    acc = [round(100 * h["accuracy"], 1) for h in heldout]
    paper = [PAPER_TABLE_II[h["site"]][0] for h in heldout if h["site"] in PAPER_TABLE_II]
    commands = sorted({re.sub(r"--site \S+", "--site SITE", h["command"]) for h in heldout})
    return (
        f"Held-out detection accuracy of the fine-tuned detectors is {span(acc)} % at the paper's "
        f"{len(heldout)} sites (the paper: {span(paper)} %), on {span([h['frames'] for h in heldout])} held-out "
        f"renders per site, measured at training time on {span(sorted({h['date'] for h in heldout}), 's')}, "
        "trained with the recipe " + ", ".join(f"`{c}`" for c in commands)
        + f" (machine: {'; '.join(sorted({h['machine'] for h in heldout}))})."
        + _unseen_sentence(heldout)
        + " Per-site figures are in the run's report and in `models/MODEL_CARD.md`.\n")


def _unseen_sentence(heldout: list[dict]) -> str:
    """The same detectors on conditions their fine-tune never saw
    (harness.perception.unseen), where the checkpoints carry it."""
    have = [h for h in heldout if h.get("unseen_accuracy") is not None]
    if not have:
        return ""
    acc = [round(100 * h["unseen_accuracy"], 1) for h in have]
    return (f" On {span([h['unseen_frames'] for h in have])} renders per site in conditions the fine-tune never "
            f"saw (illumination 1-10, an occluder hiding up to half the pad, a seed no training choice was made on) it "
            f"is {span(acc)} %: " + ", ".join(f"{h['site']} {a:g}" for h, a in zip(have, acc)) + ".")


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"detector": lambda s: render_detector(load_heldout(s.models))}
