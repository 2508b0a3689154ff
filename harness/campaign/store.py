"""Results store of one campaign run: append-only, atomic, resumable.

Layout of a run directory::

    RUN_DIR/manifest.json              campaign spec, its hash, version, root seed, episode ids
    RUN_DIR/rows/<episode_id>.json     one finished episode's row (harness.episode.result.COLUMNS),
                                       its spec_json the EpisodeSpec it was flown from (``stored_episode``)
    RUN_DIR/telemetry/<episode_id>.parquet   its 20 Hz telemetry (when it produced any)
    RUN_DIR/stack/<episode_id>/stack.log, mavlink.tlog   an external stack's output (its last MiB)
                                       and the MAVLink traffic both ways (harness.external)
    RUN_DIR/episodes.parquet, episodes.csv   all rows merged, in index order

Every file is written to a temporary name in the same folder and then
``os.replace``d, so a killed process leaves either the whole file or none: a
row file that exists is a finished episode, and ``--resume`` runs exactly the
episodes without one. Telemetry and kept files are written before the row,
so a row never points at a missing one. Floats are stored as JSON ``repr``s, which
round-trip bit-exactly.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from harness.episode.result import COLUMNS
from harness.episode.spec import EpisodeSpec
from harness.errors import HarnessError

MANIFEST = "manifest.json"


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"not a row scalar: {type(v).__name__} {v!r}")


def atomic_write_bytes(path: Path, data: bytes, fsync: bool = True) -> None:
    """Write ``data`` to ``path`` so that readers see the old file, or the whole new one."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "wb") as fh:
        fh.write(data)
        if fsync:
            fh.flush()
            os.fsync(fh.fileno())
    os.replace(tmp, path)


class RunStore:
    """The files of one campaign run under ``run_dir``."""

    def __init__(self, run_dir: str | Path):
        self.dir = Path(run_dir)
        self.rows_dir = self.dir / "rows"
        self.telemetry_dir = self.dir / "telemetry"

    # -- manifest -----------------------------------------------------------------
    def exists(self) -> bool:
        return (self.dir / MANIFEST).is_file()

    def create(self, manifest: dict) -> None:
        self.rows_dir.mkdir(parents=True, exist_ok=True)
        self.telemetry_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(self.dir / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True).encode())

    def manifest(self) -> dict:
        p = self.dir / MANIFEST
        if not p.is_file():
            raise HarnessError(f"{self.dir}: not a campaign run (no {MANIFEST})")
        try:
            return json.loads(p.read_text())
        except json.JSONDecodeError as e:
            raise HarnessError(f"{p}: corrupt manifest: {e}") from None

    # -- rows -----------------------------------------------------------------------
    def row_path(self, episode_id: str) -> Path:
        return self.rows_dir / f"{episode_id}.json"

    def telemetry_path(self, episode_id: str) -> Path:
        return self.telemetry_dir / f"{episode_id}.parquet"

    def files_dir(self, episode_id: str) -> Path:
        return self.dir / "stack" / episode_id

    def put(self, row: dict, telemetry: pd.DataFrame | None = None, files: dict | None = None) -> None:
        """Store one finished episode (telemetry and its files first, then the row that marks it done)."""
        eid = row["episode_id"]
        if telemetry is not None and len(telemetry):
            atomic_write_bytes(self.telemetry_path(eid), telemetry.to_parquet(index=False), fsync=False)
        for name, data in (files or {}).items():
            self.files_dir(eid).mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(self.files_dir(eid) / name, data, fsync=False)
        atomic_write_bytes(self.row_path(eid), json.dumps(row, default=_plain, sort_keys=True).encode())

    def done_ids(self) -> set[str]:
        if not self.rows_dir.is_dir():
            return set()
        return {p.stem for p in self.rows_dir.glob("*.json") if not p.name.startswith(".")}

    def rows(self) -> list[dict]:
        """All stored rows, in episode-index order."""
        out = [_read_row(self.row_path(eid)) for eid in self.done_ids()]
        out.sort(key=lambda r: (r["root_seed"], r["index"]))
        return out

    def row(self, episode_id: str) -> dict:
        """The stored row of one episode; a clear error where the run or the episode is not there."""
        self.manifest()  # a clear error where run_dir is no campaign run
        p = self.row_path(str(episode_id))
        if not p.is_file():
            some = ", ".join(sorted(self.done_ids())[:5]) or "none stored"
            raise HarnessError(f"{self.dir}: no episode {str(episode_id)!r} (stored: {some})")
        return _read_row(p)

    def row_spec(self, row: dict) -> EpisodeSpec:
        """The EpisodeSpec a stored row was flown from (its ``spec_json``), to replay or re-render it."""
        return EpisodeSpec.from_json(row["spec_json"], source=f"{self.dir}:{row.get('episode_id')}")

    def stored_episode(self, episode_id: str) -> tuple[EpisodeSpec, dict]:
        """(spec, row) of one stored episode: what ``harness run --from RUN_DIR --episode ID`` replays."""
        row = self.row(episode_id)
        return self.row_spec(row), row

    def telemetry(self, episode_id: str) -> pd.DataFrame | None:
        p = self.telemetry_path(episode_id)
        return pd.read_parquet(p) if p.is_file() else None

    def merge(self) -> pd.DataFrame:
        """Write episodes.parquet and episodes.csv from the stored rows; return the table."""
        df = rows_frame(self.rows())
        atomic_write_bytes(self.dir / "episodes.parquet", df.to_parquet(index=False), fsync=False)
        atomic_write_bytes(self.dir / "episodes.csv", df.to_csv(index=False).encode(), fsync=False)
        return df


def _read_row(p: Path) -> dict:
    """One stored row; a corrupt file (which atomic writes cannot leave) is a clear error saying so."""
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise HarnessError(f"{p}: corrupt row: {e}") from None


def rows_frame(rows: list[dict]) -> pd.DataFrame:
    """Rows as a DataFrame with the schema's columns first (None -> NaN for numbers)."""
    extra = sorted({k for r in rows for k in r} - set(COLUMNS))
    df = pd.DataFrame.from_records(rows, columns=list(COLUMNS) + extra)
    for c in ("traceback", "reason", "spec_json"):
        df[c] = df[c].astype("object")
    return df


def differing_columns(a: dict, b: dict) -> list[str]:
    """The columns two rows differ in, sorted: those only one has, and those whose values differ
    (NaN equals NaN; floats compared bit-exactly)."""
    out = []
    for k in sorted(a.keys() | b.keys()):
        if k not in a or k not in b:
            out.append(k)
            continue
        x, y = a[k], b[k]
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y:
            out.append(k)
    return out


def rows_equal(a: dict, b: dict) -> bool:
    """Equality of two rows where NaN equals NaN (floats compared bit-exactly)."""
    return not differing_columns(a, b)
