"""Where the generated documents and the measurements they are rendered from
live: the README, the user's guide (``docs/``), the committed baselines
(``reports/baselines/``) and the shipped models, the repository's by default.

Every block's renderer takes a Sources, so a test (or ``--readme``,
``--baselines``, ``--models``, ``--guide``) can point the whole of
``harness docs`` at a copy.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from harness import paths
from harness.docs.generalisation import GEN_CALM_CAMPAIGN, GEN_CAMPAIGN, GEN_RECORDED
from harness.docs.paper import PAPER_RECORDED

#: The source checkout (README.md, reports/baselines); the working folder for an installed wheel.
REPO = paths.CHECKOUT or Path.cwd()


@dataclasses.dataclass(frozen=True)
class Sources:
    """Where the generated documents and their measurements live (the repository's by default)."""

    readme: Path = REPO / "README.md"
    baselines: Path = REPO / "reports" / "baselines"
    models: Path = paths.SHIPPED_MODELS
    #: the user's guide (MkDocs, mkdocs.yml): its pages hold generated blocks too
    guide: Path = REPO / "docs"

    @property
    def documents(self) -> list[Path]:
        """The README and every page of the guide, the files whose generated blocks are kept."""
        pages = sorted(self.guide.glob("*.md")) + sorted(self.guide.glob("reference/*.md")) if self.guide.is_dir() else []
        return [self.readme, *pages]

    @property
    def bench_json(self) -> Path:
        return self.baselines / "bench.json"

    @property
    def paper_dir(self) -> Path:
        return self.baselines / "paper"

    @property
    def paper_gnss_denied_dir(self) -> Path:
        return self.baselines / PAPER_RECORDED["paper_gnss_denied"]

    @property
    def generalisation_dir(self) -> Path:
        return self.recorded_dir(GEN_CAMPAIGN)

    @property
    def generalisation_calm_dir(self) -> Path:
        return self.recorded_dir(GEN_CALM_CAMPAIGN)

    def recorded_dir(self, campaign: str) -> Path:
        """Where ``harness docs record generalisation`` keeps a run of ``campaign`` (GEN_RECORDED)."""
        return self.baselines / GEN_RECORDED[campaign]


