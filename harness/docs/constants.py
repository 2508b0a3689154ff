"""The ``constants`` block: every constant of the built-in stack's filter and
controllers, with its default and where it comes from (the paper's, or chosen
here and why), from the ``Options`` dataclasses' own field docs.

It reads the code, not a measurement, so it cannot drift from what the stack
flies with.
"""

from __future__ import annotations


def render_constants(_sources=None) -> str:
    """The built-in stacks' constants, each with its default and where it comes
    from (the paper's, or chosen here and why), from the Options' own docs."""
    import dataclasses

    from harness.guidance.controller import ImprovedController, PaperController
    from harness.guidance.kalman import KalmanEstimator
    from harness.guidance.pad_track import PadTracker

    lines = ["Every constant of the built-in stack's filter and controllers, from their `Options` "
             "(`harness/guidance/`); a campaign overrides any of them in the stack's `options` table.", ""]
    for cls in (KalmanEstimator, PaperController, ImprovedController, PadTracker):
        lines += [f"`{cls.__name__}`:", "", "| option | default | meaning and origin |", "|---|---|---|"]
        for f in dataclasses.fields(cls.Options):
            doc = f.metadata.get("doc") or "chosen here (no reason recorded)"
            lines.append(f"| `{f.name}` | {f.default!r} | {doc} |")
        lines.append("")
    return "\n".join(lines)


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"constants": render_constants}
