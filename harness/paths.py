"""Where the harness finds its data: the shipped sites, campaigns, aircraft and
checkpoints, and the user's own. Every lookup by name goes through here.

Shipped data (``SHIPPED_ROOT``): in the source checkout (and an editable
install of it) the top-level folders ``scenes/``, ``aircraft/`` and
``models/`` beside ``harness/``; in an installed wheel the same folders inside
the package (``harness/scenes``, ``harness/aircraft``, ``harness/models``),
where setup.py's ``package_dir`` maps them. So README paths such as
``scenes/campaigns/quick.toml`` keep working in the checkout, and an
installed harness knows its sites from any folder.

The user's own data: ``HARNESS_PATH``, folders separated by ``os.pathsep``
(``:``), each laid out like the shipped root::

    scenes/<site>.toml              a landing site (``harness run <site>``)
    scenes/campaigns/<name>.toml    a campaign (``harness campaign <name>``)
    models/stage2/<site>.pt         the site's fine-tuned detector
    aircraft/<name>/<name>.xml      a JSBSim aircraft

Any of them may be missing. The folders are searched in order and before the
shipped data, so a user's site of a shipped name shadows the shipped one.
An entry that is not a folder is an error: a typo would otherwise hide every
site in it without a word. ``harness doctor`` prints what was found where.
"""

from __future__ import annotations

import os
from pathlib import Path

from harness.errors import HarnessError

#: The environment variable naming the user's data folders.
ENV_VAR = "HARNESS_PATH"

_PACKAGE_DIR = Path(__file__).resolve().parent


def _shipped_root() -> Path:
    """The folder holding the shipped scenes/, aircraft/ and models/: the
    package itself when installed from a wheel, else the checkout above it."""
    if (_PACKAGE_DIR / "scenes").is_dir():
        return _PACKAGE_DIR
    return _PACKAGE_DIR.parent


def _checkout() -> Path | None:
    """The source checkout this package runs from, or None when installed."""
    root = _PACKAGE_DIR.parent
    return root if (root / "pyproject.toml").is_file() and (root / "scenes").is_dir() else None


SHIPPED_ROOT = _shipped_root()
#: The source checkout (README.md, reports/baselines, the tests), or None for an installed wheel.
CHECKOUT = _checkout()
SHIPPED_SCENES = SHIPPED_ROOT / "scenes"
SHIPPED_AIRCRAFT = SHIPPED_ROOT / "aircraft"
SHIPPED_MODELS = SHIPPED_ROOT / "models"


def user_roots() -> list[Path]:
    """The folders of ``HARNESS_PATH`` in order (empty entries skipped)."""
    raw = os.environ.get(ENV_VAR, "")
    roots = []
    for entry in raw.split(os.pathsep):
        if not entry.strip():
            continue
        p = Path(entry).expanduser()
        if not p.is_dir():
            raise HarnessError(f"{ENV_VAR} entry {entry!r} is not a folder (it should hold scenes/, models/ "
                               "or aircraft/)")
        roots.append(p.resolve())
    return roots


def search_roots() -> list[Path]:
    """Where data is looked up, first match wins: ``HARNESS_PATH``, then the shipped root."""
    return [*user_roots(), SHIPPED_ROOT]


def writable_root() -> Path:
    """Where a command writes new data by default (``harness train``): the first
    ``HARNESS_PATH`` folder, else the shipped root (the checkout's own folders)."""
    users = user_roots()
    return users[0] if users else SHIPPED_ROOT


# -- sites and campaigns -------------------------------------------------------------------------------------


def site_dirs() -> list[Path]:
    """Every existing ``scenes/`` folder, in search order."""
    return [d for d in (r / "scenes" for r in search_roots()) if d.is_dir()]


def site_names() -> list[str]:
    """The names of every site found (file stems), sorted, each once."""
    return sorted({p.stem for d in site_dirs() for p in d.glob("*.toml")})


def site_file(name: str) -> Path | None:
    """The file of the site ``name`` (first in search order), or None."""
    for d in site_dirs():
        p = d / f"{name}.toml"
        if p.is_file():
            return p
    return None


def campaign_names() -> list[str]:
    """The names of every campaign found under ``scenes/campaigns/``, sorted, each once."""
    return sorted({p.stem for d in site_dirs() for p in (d / "campaigns").glob("*.toml")})


def campaign_file(name_or_path: str) -> Path:
    """A campaign spec by path (an existing file, or anything with a ``/`` or
    ``.toml``) or by name (``quick`` -> ``scenes/campaigns/quick.toml`` on the
    search path). An unknown name is a HarnessError listing the known ones."""
    s = str(name_or_path)
    p = Path(s)
    if p.is_file():
        return p
    if "/" in s or s.endswith(".toml"):
        if p.suffix == ".toml" and p.stem in campaign_names():  # a checkout's path, typed outside the checkout
            raise HarnessError(f"{s}: no such file here; {p.stem!r} is a shipped campaign: give its name "
                               f"(harness campaign {p.stem})")
        return p
    for d in site_dirs():
        c = d / "campaigns" / f"{s}.toml"
        if c.is_file():
            return c
    raise HarnessError(f"unknown campaign {s!r} (not a file, and no scenes/campaigns/{s}.toml on the search path); "
                       f"known campaigns: {', '.join(campaign_names())}")


# -- aircraft ------------------------------------------------------------------------------------------------


def aircraft_dirs() -> list[Path]:
    """Every existing ``aircraft/`` folder, in search order."""
    return [d for d in (r / "aircraft" for r in search_roots()) if d.is_dir()]


def aircraft_names() -> list[str]:
    """Aircraft found (``aircraft/<name>/<name>.xml``), sorted, each once."""
    return sorted({p.name for d in aircraft_dirs() for p in d.iterdir() if (p / f"{p.name}.xml").is_file()})


def aircraft_root(name: str) -> Path | None:
    """The ``aircraft/`` folder holding ``<name>/<name>.xml`` (first in search order), or None."""
    for d in aircraft_dirs():
        if (d / name / f"{name}.xml").is_file():
            return d
    return None


# -- checkpoints ---------------------------------------------------------------------------------------------


def checkpoint(relative: str) -> Path:
    """The checkpoint ``models/<relative>`` (e.g. ``stage2/L3.pt``), first in
    search order; where none exists, the shipped path (so the error that
    follows names where it was expected)."""
    for r in search_roots():
        p = r / "models" / relative
        if p.is_file():
            return p
    return SHIPPED_MODELS / relative
