"""Every generated block's name and its renderer: the blocks of each block
family's module (its ``BLOCKS``, name -> a function of a Sources giving the
block's body) and the reference pages' blocks of harness.guide.

Adding a block is adding its family's module (its columns, targets, loader,
renderer and ``BLOCKS``) and one entry in FAMILIES; the block engine
(harness.docs.engine) knows blocks only through RENDERERS.
"""

from __future__ import annotations

from harness import guide
from harness.docs import (
    bench,
    calm,
    constants,
    detector,
    external,
    generalisation,
    modules,
    moving,
    obstacles,
    paper,
    pem,
    verify,
)

#: The block families, in the order their blocks are listed (in an unknown block's error, for one).
FAMILIES = (constants, bench, paper, generalisation, calm, detector, verify, moving, external, obstacles, pem,
            modules)


def _renderers() -> dict:
    """name -> renderer over FAMILIES and the guide's reference blocks; a name given twice is an error."""
    out: dict = {}
    for blocks in [f.BLOCKS for f in FAMILIES] + [guide.RENDERERS]:
        for name, render in blocks.items():
            if name in out:
                raise RuntimeError(f"generated block {name!r} is rendered by two modules")
            out[name] = render
    return out


#: name -> renderer of a Sources, every block the documents may hold.
RENDERERS = _renderers()
