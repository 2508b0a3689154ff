"""The block engine: finding the generated blocks of the README and of the
guide's pages, rendering each from its measurement, and checking or
rewriting them in place.

A generated block is::

    <!-- generated: NAME -->
    ...
    <!-- /generated -->

and only its body between the markers is ever rewritten, so the text around
it stays the author's. A block may stand in two documents (the README's
headline figures are also in the guide's page of measurements): its body
comes from its name alone, rendered once. The model card
(``models/MODEL_CARD.md``) is checked and written with the blocks.
"""

from __future__ import annotations

import re
from pathlib import Path

from harness.docs.registry import RENDERERS
from harness.docs.sources import Sources
from harness.errors import HarnessError

BLOCK_RE = re.compile(r"<!-- generated: ([A-Za-z0-9_-]+) -->\n(.*?)<!-- /generated -->", re.DOTALL)


def readme_blocks(text: str) -> dict[str, str]:
    """The generated blocks of a README or a guide page, name -> body; an unknown or repeated name is an error."""
    blocks: dict[str, str] = {}
    for m in BLOCK_RE.finditer(text):
        name = m.group(1)
        if name not in RENDERERS:
            raise HarnessError(f"README block {name!r}: unknown (known: {', '.join(RENDERERS)})")
        if name in blocks:
            raise HarnessError(f"README block {name!r}: appears twice")
        blocks[name] = m.group(2)
    return blocks


def render_blocks(sources: Sources, names) -> dict[str, str]:
    """The body each named block should have, from the measurement files."""
    return {name: RENDERERS[name](sources) for name in names}


def replace_blocks(text: str, bodies: dict[str, str]) -> str:
    """``text`` with each named block's body replaced (markers kept)."""
    def sub(m: re.Match) -> str:
        name = m.group(1)
        body = bodies.get(name, m.group(2))
        return f"<!-- generated: {name} -->\n{body}<!-- /generated -->"

    return BLOCK_RE.sub(sub, text)


def document_blocks(sources: Sources) -> dict[Path, dict[str, str]]:
    """Each document's generated blocks (the README must have some). A block
    may stand in two documents (the README's headline figures are also in
    the guide's page of measurements): its body comes from its name alone."""
    readme_text(sources)
    return {doc: readme_blocks(doc.read_text()) for doc in sources.documents}


def _label(sources: Sources, doc: Path) -> str:
    return doc.name if doc == sources.readme else f"{sources.guide.name}/{doc.relative_to(sources.guide)}"


def _wanted(blocks: dict[Path, dict[str, str]], sources: Sources) -> dict[str, str]:
    """Each block name's body, rendered once however many documents hold it."""
    return render_blocks(sources, {name for current in blocks.values() for name in current})


def stale_documents(sources: Sources, blocks: dict[Path, dict[str, str]] | None = None,
                    wanted: dict[str, str] | None = None) -> list[str]:
    """What differs from its measurements: 'README.md block NAME' (or a guide
    page's) per block, and the model card."""
    from harness.perception.card import render_card

    blocks = document_blocks(sources) if blocks is None else blocks
    wanted = _wanted(blocks, sources) if wanted is None else wanted
    stale = [f"{_label(sources, doc)} block {name!r}" for doc, current in blocks.items()
             for name in current if current[name] != wanted[name]]
    card = sources.models / "MODEL_CARD.md"
    if not card.is_file() or card.read_text() != render_card(sources.models):
        stale.append(str(card.relative_to(sources.models.parent)) if card.is_relative_to(sources.models.parent)
                     else str(card))
    return stale


def write_documents(sources: Sources) -> list[str]:
    """Regenerate every document's blocks and the model card in place; returns what changed."""
    from harness.perception.card import write_card

    blocks = document_blocks(sources)
    wanted = _wanted(blocks, sources)
    stale = stale_documents(sources, blocks, wanted)
    for doc in blocks:
        text = doc.read_text()
        new = replace_blocks(text, wanted)
        if new != text:
            doc.write_text(new)
    write_card(sources.models)
    return stale


def readme_text(sources: Sources) -> str:
    """The README's text; a missing README, or one without a generated block, is an error."""
    if not sources.readme.is_file():
        raise HarnessError(f"{sources.readme}: missing")
    text = sources.readme.read_text()
    if not readme_blocks(text):
        raise HarnessError(f"{sources.readme}: no <!-- generated: NAME --> blocks")
    return text

