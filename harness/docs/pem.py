"""The ``pem`` block: the perception error models' checks against paired
rendered episodes (harness.perception.pem.report), from
``models/stage2/*.pem-check.json``.

The rendering is the PEM package's own (the model card prints the same
section); this module only names it as a block.
"""

from __future__ import annotations

from pathlib import Path


def render_pem(models: Path) -> str:
    """The perception error models' checks (harness.perception.pem.report), from ``models/stage2/*.pem-check.json``."""
    from harness.perception.pem.report import render_checks

    return render_checks(models)


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"pem": lambda s: render_pem(s.models)}
