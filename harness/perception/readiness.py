"""What a user should know about a detector before it flies, in words.

Read from a stage-2 checkpoint's own metadata (harness.perception.stages):
its accuracy on unseen conditions by illumination and occlusion band
(harness.perception.unseen), its false detections there, and the pad's
contrast against its ground in the detector's input
(harness.perception.contrast). ``assess`` gives the summary lines that
``harness train stage2`` prints at its end and the warnings that it,
``harness doctor`` and a campaign's preflight print for every checkpoint a
campaign will fly. A warning is advice, never a refusal: a weak detector is
what some users mean to test.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from harness.perception.contrast import LOW_CONTRAST_KS

#: The readiness bars: a band below this accuracy, or false detections on more
#: than this share of the unseen frames, is worth a warning
BAND_ACCURACY_MIN = 0.90
FALSE_SHARE_MAX = 0.05
#: chosen here: the confidence of the interval quoted beside a band's accuracy
#: (scipy.stats.binomtest, Clopper-Pearson)
INTERVAL_CONFIDENCE = 0.95


@dataclass
class Readiness:
    lines: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _pct(v: float) -> str:
    return f"{100 * v:.1f} %"


def _interval(row: dict) -> str:
    from scipy import stats

    n = int(row.get("frames_visible") or 0)
    k = round(float(row["accuracy"]) * n)
    ci = stats.binomtest(k, n).proportion_ci(INTERVAL_CONFIDENCE)
    return f"{k} of {n} frames with the pad, {int(100 * INTERVAL_CONFIDENCE)} % interval {_pct(ci.low)}-{_pct(ci.high)}"


def _bands(unseen: dict) -> list[tuple[str, dict]]:
    return ([(f"illumination {k}", v) for k, v in unseen.get("illumination", {}).items()]
            + [(f"occlusion {k}", v) for k, v in unseen.get("occlusion", {}).items()])


def assess(meta: dict) -> Readiness:
    """The summary and the warnings of a checkpoint's metadata (stage 2;
    a stage-1 checkpoint, a site's detector only after its fine-tune, gets a
    warning saying so)."""
    r = Readiness()
    if meta.get("stage") != "stage2":
        r.warnings.append("a stage-1 checkpoint: a generic detector, not fine-tuned on this site "
                          "(`harness train stage2 --site SITE`)")
        return r
    unseen = meta.get("unseen")
    if not unseen:
        r.warnings.append("never evaluated on unseen conditions (trained with --eval-frames 0): "
                          "nothing is known of it in other light or with the pad partly covered")
    else:
        o = unseen["overall"]
        bands = _bands(unseen)
        r.lines.append("unseen conditions: " + ", ".join(
            f"{name} {_pct(v['accuracy']) if v.get('accuracy') is not None else '-'}"
            for name, v in [("all", o), *bands]))
        for name, v in bands:
            if v.get("accuracy") is not None and v["accuracy"] < BAND_ACCURACY_MIN:
                r.warnings.append(f"{name}: accuracy {_pct(v['accuracy'])} ({_interval(v)}), below "
                                  f"{_pct(BAND_ACCURACY_MIN)}")
        frames = int(o.get("frames") or 0)
        false = int(o.get("false_detections") or 0)
        share = false / frames if frames else 0.0
        r.lines.append(f"false detections on unseen frames: {false} of {frames} ({_pct(share)})")
        if share > FALSE_SHARE_MAX:
            r.warnings.append(f"false detections on {false} of {frames} unseen frames ({_pct(share)}), above "
                              f"{_pct(FALSE_SHARE_MAX)}: the stack will chase what is not the pad")
    c = meta.get("contrast")
    if not c or c.get("ks") is None:
        r.warnings.append("the pad's contrast against its ground was not measured (a checkpoint from before contrast was recorded)")
    else:
        r.lines.append(f"pad contrast in {c['input']}: KS {c['ks']:.2f} (pad grey {c['pad_grey']:g}, "
                       f"ground grey {c['ground_grey']:g} of 255; low below {LOW_CONTRAST_KS:g})")
        if c["ks"] < LOW_CONTRAST_KS:
            r.warnings.append(f"low pad contrast in the detector's input: KS {c['ks']:.2f} < {LOW_CONTRAST_KS:g} "
                              f"(pad grey {c['pad_grey']:g}, ground {c['ground_grey']:g}): a pad whose colour "
                              "differs from the ground but whose grey level does not is nearly invisible to a "
                              "grayscale detector (a pad of another grey level than its ground is the fix)")
    return r


def checkpoint_warnings(path) -> list[str]:
    """``assess``'s warnings for the checkpoint file at ``path`` (raises
    HarnessError where it does not load): its meta from its load record where
    these bytes loaded before (harness.perception.runtime, no torch import),
    else from the file."""
    from harness.perception.runtime import checkpoint_record

    record = checkpoint_record(path)
    if record is not None:
        return assess(record["meta"]).warnings
    from harness.perception.checkpoint import read_checkpoint

    return assess(read_checkpoint(path)["meta"]).warnings
