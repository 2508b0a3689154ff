"""Recording a finished campaign run as a block's measurement: its table
copied under the baselines (the run's rows reduced to the columns its block
needs, or the paper's summary and tables) with ``measured.json`` beside it
(the run's own date, the command that made it, its commit, version, host and
machine), which is what every measured block states of itself.

A run of another campaign, an unfinished run or rows without a needed column
are refused before anything is written. RECORDERS is what ``harness docs
record NAME RUN_DIR`` offers, each with where it keeps the run.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import shutil
from collections.abc import Callable
from pathlib import Path

from harness.docs.external import EXTERNAL_RECORDED, EXTERNAL_RECORDED_COLUMNS, require_external_columns
from harness.docs.fmt import read_json
from harness.docs.generalisation import GEN_COLUMNS, GEN_RECORDED, require_gen_columns
from harness.docs.moving import MOVING_CAMPAIGN, MOVING_COLUMNS, require_moving_columns
from harness.docs.obstacles import OBSTACLES_CAMPAIGN, OBSTACLES_COLUMNS, require_obstacle_columns
from harness.docs.paper import PAPER_FILES, PAPER_RECORDED, require_paper_columns
from harness.docs.sources import REPO
from harness.errors import HarnessError


def _finished_run(run_dir: Path) -> dict:
    """The run's manifest, after checking that every episode is stored and the summary written."""
    manifest = read_json(run_dir / "manifest.json", "not a campaign run directory")
    n = manifest.get("n_episodes")
    stored = len(list((run_dir / "rows").glob("*.json"))) if (run_dir / "rows").is_dir() else 0
    if n is None or stored < n:
        raise HarnessError(f"{run_dir}: {stored} of {n} episodes stored; finish it with `harness campaign SPEC "
                           f"--out {run_dir} --resume`")
    if not (run_dir / "summary.csv").is_file():
        raise HarnessError(f"{run_dir}: no summary.csv; write it with `harness report {run_dir}`")
    return manifest


def _spec_path(source: str) -> str:
    """The manifest's spec source as a repository path (it stores only the file name of a loaded spec)."""
    candidate = Path("scenes") / "campaigns" / source
    return str(candidate) if "/" not in source and (REPO / candidate).is_file() else source


def _run_measured(manifest: dict, command: str | None) -> dict:
    """measured.json's content for a finished run: the run's own start date, the command that made it
    (``harness campaign SPEC`` unless given), its version, host, campaign and commit from its manifest."""
    from harness.bench_all import measurement_metadata

    source = _spec_path(manifest.get("campaign_source") or "SPEC")
    created = manifest.get("created_unix_s")
    date = datetime.datetime.fromtimestamp(created, datetime.UTC).date().isoformat() if created else None
    measured = measurement_metadata(command or f"harness campaign {source}", date=date)
    measured.update({
        "version": manifest.get("version", measured["version"]),
        "host": manifest.get("host", measured["host"]),
        "campaign": manifest.get("campaign"), "campaign_hash": manifest.get("campaign_hash"),
        "spec": source, "n_episodes": manifest.get("n_episodes"), "conditions": conditions_text(manifest),
        "numeric_platform": manifest.get("numeric_platform"),  # harness.numerics; None for runs before it
        "cpu_model": manifest.get("cpu_model"),  # None for runs before it
        "cpus": manifest.get("cpus", measured["cpus"]),
        "recorded": datetime.date.today().isoformat(),
    })
    if manifest.get("git_commit"):
        measured["git_commit"] = manifest["git_commit"]
        measured["git_dirty"] = manifest.get("git_dirty")
    return measured


def _write_measured(out_dir: Path, measured: dict) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / "measured.json"
    out.write_text(json.dumps(measured, indent=1) + "\n")
    return out


def conditions_text(manifest: dict) -> str:
    """What the stack knew in a run, in words, from its spec's fixed parameters:
    the navigation level and the detector's processing latency."""
    params = (manifest.get("campaign_spec") or {}).get("params") or {}

    def fixed(name):
        d = params.get(name)
        return d["values"][0] if isinstance(d, dict) and d.get("kind") == "fixed" and d.get("values") else None

    nav, device, latency = fixed("nav") or "ekf2", fixed("device"), fixed("latency_ms")
    if nav == "ekf2":  # the default: say which sensors it had
        gnss = fixed("gnss") or "m8n"
        nav = f"ekf2 ({'no GNSS' if gnss == 'none' else 'GNSS ' + gnss}{', optical flow' if fixed('optical_flow') else ''})"
    lat = f"the latency of device {device}" if device else (f"{latency:g} ms latency" if latency else "no latency")
    return f"navigation {nav}, {lat}"


def record_paper(run_dir: Path, paper_dir: Path, command: str | None = None) -> Path:
    """Copy a finished paper run's summary and tables into ``paper_dir`` and write measured.json
    (the run's date, the command that made it, the commit, the version); returns measured.json's path."""
    import pandas as pd

    run_dir = Path(run_dir)
    manifest = _finished_run(run_dir)
    require_paper_columns(pd.read_csv(run_dir / "summary.csv"), run_dir / "summary.csv")
    measured = _run_measured(manifest, command)
    paper_dir.mkdir(parents=True, exist_ok=True)
    for name in PAPER_FILES:
        if (run_dir / name).is_file():
            shutil.copyfile(run_dir / name, paper_dir / name)
    rows_path = run_dir / "episodes.csv"
    if rows_path.is_file():  # the rows `harness docs verify` compares a re-flown sample with
        from harness.report.verify import COMPARED

        rows = pd.read_csv(rows_path)
        rows[["episode_id", *(c for c in COMPARED if c in rows.columns)]].to_csv(paper_dir / "episodes.csv",
                                                                                 index=False)
    return _write_measured(paper_dir, measured)


def record_generalisation(run_dir: Path, out_dir: Path, command: str | None = None) -> Path:
    """Copy a finished generalisation run's rows, reduced to GEN_COLUMNS, into ``out_dir``/episodes.csv
    and write measured.json beside them; returns measured.json's path. A run of another campaign,
    an unfinished run or rows without a needed column are refused before anything is written."""
    return _record_rows(run_dir, out_dir, command, tuple(GEN_RECORDED),
                        "scenes/campaigns/generalisation.toml, generalisation_calm.toml", GEN_COLUMNS,
                        require_gen_columns)


def _record_rows(run_dir: Path, out_dir: Path, command: str | None, campaigns: tuple[str, ...], specs: str,
                 columns: tuple[str, ...], require) -> Path:
    """Copy a finished run of one of ``campaigns`` (their files: ``specs``), its episodes.csv reduced
    to ``columns`` (``require(rows, path)`` checks them), into ``out_dir`` with measured.json beside
    it; returns measured.json's path. Anything refused is refused before anything is written."""
    import pandas as pd

    run_dir = Path(run_dir)
    manifest = _finished_run(run_dir)
    if manifest.get("campaign") not in campaigns:
        raise HarnessError(f"{run_dir}: a run of campaign {manifest.get('campaign')!r}, not "
                           + " or ".join(repr(c) for c in campaigns) + f" ({specs})")
    path = run_dir / "episodes.csv"
    if not path.is_file():
        raise HarnessError(f"{path}: missing; write it with `harness report {run_dir}`")
    rows = pd.read_csv(path)
    require(rows, path)
    measured = _run_measured(manifest, command)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows[list(columns)].to_csv(out_dir / "episodes.csv", index=False)
    return _write_measured(out_dir, measured)


def record_moving(run_dir: Path, out_dir: Path, command: str | None = None) -> Path:
    """Copy a finished moving run's rows (MOVING_COLUMNS) into ``out_dir`` and write
    measured.json beside them; another campaign's run is refused before anything is written."""
    return _record_rows(run_dir, out_dir, command, (MOVING_CAMPAIGN,), "scenes/campaigns/moving.toml",
                        MOVING_COLUMNS, require_moving_columns)


def record_obstacles(run_dir: Path, out_dir: Path, command: str | None = None) -> Path:
    """Copy a finished obstacles run's rows (OBSTACLES_COLUMNS) into ``out_dir`` with measured.json beside them."""
    return _record_rows(run_dir, out_dir, command, (OBSTACLES_CAMPAIGN,), "scenes/campaigns/obstacles.toml",
                        OBSTACLES_COLUMNS, require_obstacle_columns)


def record_external(run_dir: Path, baselines: Path, command: str | None = None) -> Path:
    """Record a finished run of external.toml or external_baseline.toml under ``baselines``."""
    campaign = _finished_run(Path(run_dir)).get("campaign")
    out = baselines / EXTERNAL_RECORDED.get(campaign, "external/external")
    return _record_rows(run_dir, out, command, tuple(EXTERNAL_RECORDED),
                        "scenes/campaigns/external.toml, external_baseline.toml", EXTERNAL_RECORDED_COLUMNS,
                        require_external_columns)


# -- what `harness docs record NAME RUN_DIR` offers --------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Recorder:
    """One recording of ``harness docs record``: its help line, and ``record(run_dir, sources, command)``,
    which records the run where its block reads it and returns measured.json's path."""

    help: str
    record: Callable[[Path, object, str | None], Path]


def _into_paper(run_dir: Path, sources, command: str | None) -> Path:
    """The paper's run under BASELINES/paper/, the GNSS-denied one under BASELINES/paper_gnss_denied/."""
    campaign = _finished_run(run_dir).get("campaign")
    out = sources.baselines / PAPER_RECORDED[campaign] if campaign in PAPER_RECORDED else sources.paper_dir
    return record_paper(run_dir, out, command)


def _into_generalisation(run_dir: Path, sources, command: str | None) -> Path:
    campaign = _finished_run(run_dir).get("campaign")
    out = sources.recorded_dir(campaign) if campaign in GEN_RECORDED else sources.generalisation_dir
    return record_generalisation(run_dir, out, command)


#: NAME -> its Recorder: each a finished run of its campaign(s), kept where its block reads it.
RECORDERS = {
    "paper": Recorder("Record a finished paper campaign run under BASELINES/paper/.", _into_paper),
    "generalisation": Recorder(
        "Record a finished generalisation (or generalisation-calm) campaign run under "
        "BASELINES/generalisation/ (generalisation_calm/).", _into_generalisation),
    "moving": Recorder("Record a finished moving-platform campaign run under BASELINES/moving/.",
                       lambda run, s, command: record_moving(run, s.baselines / "moving", command)),
    "external": Recorder("Record a finished run of external.toml or external_baseline.toml under "
                         "BASELINES/external/.", lambda run, s, command: record_external(run, s.baselines, command)),
    "obstacles": Recorder("Record a finished obstacles campaign run under BASELINES/obstacles/.",
                          lambda run, s, command: record_obstacles(run, s.baselines / "obstacles", command)),
}
