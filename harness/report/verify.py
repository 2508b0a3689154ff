"""``harness docs verify NAME``: re-fly a sample of a recorded campaign and
say how far its committed figures hold on this machine.

A recorded campaign (the CI baseline, the generalisation runs, a paper run
recorded with its rows) keeps each episode's outcome, verdict and key metrics.
Its figures reproduce bit for bit on the numeric platform that recorded them
(harness.numerics) and move on another: this module flies K of its episodes
again, from the same spec and seeds, and counts the rows that match exactly,
the outcomes that flip (with the exact paired test of the flips, McNemar's
binomial form from scipy.stats), and where the sample's success lies against
the recording's interval. ``other_numerics`` flies the sample under
harness.numerics.other_numerics_env: other machine code on this CPU, the
stand-in for a second CPU when none is at hand.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from harness.errors import HarnessError

#: The row columns compared, where the recording keeps them; a match is equality
#: of every one (floats bit for bit, NaN equal to NaN).
COMPARED = ("outcome", "success", "landing_error_m", "landing_error_north_m", "landing_error_east_m",
            "touchdown_speed_mps", "landing_time_s", "detection_accuracy", "detection_accuracy_paper",
            "false_detections")
#: The named stream the sample is drawn from (harness.seeding), so a sample of
#: K is the same episodes on every machine.
SAMPLE_STREAM = "verify"


@dataclasses.dataclass
class Recorded:
    """A recorded campaign: its name, spec file, the rows it keeps (one per
    episode, indexed by episode id), the campaign hash and numeric platform it
    was flown with, and where it is kept."""

    name: str
    spec_path: Path
    rows: pd.DataFrame
    campaign_hash: str
    numeric_platform: str | None
    cpu_model: str | None
    source: Path


def load_recorded(name: str, baselines: Path, folders: dict[str, str]) -> Recorded:
    """The recording of ``name`` under ``baselines``: ``folders`` maps each
    recorded campaign's name to its file (the CI baseline, ``ci.toml``) or
    folder (measured.json and episodes.csv; harness.docs.verify.recorded_folders).
    An unknown name, a recording without per-episode rows or a missing file
    is a HarnessError."""
    import json

    from harness import paths

    if name not in folders:
        raise HarnessError(f"docs verify {name!r}: not a recorded campaign (known: {', '.join(folders)})")
    if folders[name].endswith(".toml"):
        from harness.report.regress import load_baseline

        path = baselines / folders[name]
        if not path.is_file():
            raise HarnessError(f"{path}: missing")
        base = load_baseline(path)
        rows = pd.DataFrame.from_dict(base.episodes, orient="index")
        return Recorded(name, paths.campaign_file(base.identity.get("campaign", "ci")), rows,
                        str(base.identity.get("campaign_hash", "")), base.platform,
                        base.identity.get("cpu_model"), path)
    folder = baselines / folders[name]
    rows_path, meta_path = folder / "episodes.csv", folder / "measured.json"
    if not meta_path.is_file():
        raise HarnessError(f"{meta_path}: missing; record a run first (harness docs record NAME RUN_DIR)")
    if not rows_path.is_file():
        raise HarnessError(f"{name}: its recording ({folder}) keeps no per-episode rows, only its summary; "
                           "record a run again with this version to verify it")
    measured = json.loads(meta_path.read_text())
    rows = pd.read_csv(rows_path).set_index("episode_id")
    spec = Path(measured.get("spec") or name).stem  # scenes/campaigns/NAME.toml, found by name
    return Recorded(name, paths.campaign_file(spec), rows, str(measured.get("campaign_hash", "")), measured.get("numeric_platform"),
                    measured.get("cpu_model"), folder)


def sample_ids(ids: list[str], k: int, root_seed: int) -> list[str]:
    """``k`` of the recorded episode ids, drawn without replacement from the
    campaign root seed's SAMPLE_STREAM, in id order."""
    from harness.seeding import Streams

    ids = sorted(ids)
    if k >= len(ids):
        return ids
    rng = Streams.from_seed(root_seed).rng(SAMPLE_STREAM)
    return sorted(str(i) for i in rng.choice(ids, size=k, replace=False))


def _same(a, b) -> bool:
    if isinstance(a, (float, np.floating)) or isinstance(b, (float, np.floating)):
        try:
            x, y = float(a), float(b)
        except (TypeError, ValueError):
            return False
        return (math.isnan(x) and math.isnan(y)) or x == y
    if pd.isna(a) and pd.isna(b):
        return True
    if isinstance(a, (bool, np.bool_)) or isinstance(b, (bool, np.bool_)):
        return _bool(a) == _bool(b)
    return a == b


def _bool(v) -> bool:
    return str(v).strip().lower() == "true" if isinstance(v, str) else bool(v)


def _num(v) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return math.nan
    return x


def verify(rec: Recorded, sample: int, workers: int = 2, other_numerics: bool = False) -> dict:
    """Fly ``sample`` episodes of ``rec`` again and compare them with its rows:
    the result as a JSON-ready dict (see format_verify)."""
    from harness.numerics import other_numerics_env

    env = other_numerics_env() if other_numerics else {}
    return compare_sample(rec, fly_sample(rec, sample, workers, env), env)


def fly_sample(rec: Recorded, sample: int, workers: int = 2, env: dict[str, str] | None = None) -> dict[str, dict]:
    """Episode id -> row: ``sample`` of ``rec``'s episodes (sample_ids) flown
    again from its campaign spec, which must be the recorded one."""
    from harness.campaign.executors import rows_in_env
    from harness.campaign.sampler import cells, episode_spec
    from harness.campaign.spec import load_campaign
    from harness.episode.result import episode_id

    spec = load_campaign(rec.spec_path)
    if spec.hash() != rec.campaign_hash:
        raise HarnessError(f"{rec.name}: {rec.spec_path} has changed since the recording (campaign hash "
                           f"{spec.hash()}, recorded {rec.campaign_hash}): its episodes cannot be flown again; "
                           "record the campaign again")
    table = cells(spec)
    by_id = {episode_id(episode_spec(spec, i, table)): i for i in range(spec.n_episodes)}
    missing = sorted(set(rec.rows.index) - set(by_id))
    if missing:
        raise HarnessError(f"{rec.name}: recorded episodes {', '.join(missing[:3])} are not in the campaign")
    ids = sample_ids(list(rec.rows.index), sample, spec.root_seed)
    specs = [episode_spec(spec, by_id[i], table) for i in ids]
    return {r["episode_id"]: r for r in rows_in_env(specs, workers, env)}


def compare_sample(rec: Recorded, flown: dict[str, dict], env: dict[str, str] | None = None) -> dict:
    """The comparison of rows ``flown`` again (under ``env``) with ``rec``'s
    recorded ones, as a JSON-ready dict (format_verify prints it)."""

    from harness.numerics import cpu_model, numeric_platform
    from harness.report.metrics import mcnemar_exact_p, wilson_interval
    from harness.types import Outcome

    env = env or {}
    ids = sorted(flown)
    cols = [c for c in COMPARED if c in rec.rows.columns]
    episodes, moved = [], {}
    for eid in ids:
        then, now = rec.rows.loc[eid], flown[eid]
        if now["outcome"] == Outcome.HARNESS_ERROR:
            raise HarnessError(f"{rec.name}: episode {eid} flown again ended in a harness error: "
                               f"{str(now.get('reason', ''))[:200]}")
        diff = [c for c in cols if not _same(then[c], now[c])]
        for c in diff:
            if c not in ("outcome", "success"):
                d = abs(_num(now[c]) - _num(then[c]))
                if math.isfinite(d):
                    moved[c] = max(moved.get(c, 0.0), d)
        episodes.append({"episode_id": eid, "identical": not diff, "changed": diff,
                         "outcome_then": str(then["outcome"]), "outcome_now": str(now["outcome"]),
                         "success_then": _bool(then["success"]), "success_now": bool(now["success"])})
    lost = sum(e["success_then"] and not e["success_now"] for e in episodes)
    won = sum(e["success_now"] and not e["success_then"] for e in episodes)
    flips = lost + won
    mcnemar_p = mcnemar_exact_p(min(lost, won), flips)
    total_n = len(rec.rows)
    total_s = int(sum(_bool(v) for v in rec.rows["success"]))
    k_now = sum(e["success_now"] for e in episodes)
    lo, hi = wilson_interval(k_now, len(episodes))
    rec_rate = total_s / total_n if total_n else math.nan
    return {
        "campaign": rec.name, "spec": str(rec.spec_path.name), "campaign_hash": rec.campaign_hash,
        "recorded_platform": rec.numeric_platform, "recorded_cpu_model": rec.cpu_model,
        "platform": numeric_platform(), "cpu_model": cpu_model(), "cpus": os.cpu_count(),
        "other_numerics": env, "same_platform": (not env) and rec.numeric_platform == numeric_platform(),
        "compared": cols, "sample": len(episodes), "recorded_episodes": total_n,
        "identical": sum(e["identical"] for e in episodes),
        "outcome_flips": sum(e["outcome_then"] != e["outcome_now"] for e in episodes),
        "success_flips": flips, "successes_lost": lost, "successes_gained": won, "mcnemar_p": mcnemar_p,
        "largest_moves": moved,
        "sample_successes_then": sum(e["success_then"] for e in episodes), "sample_successes_now": k_now,
        "sample_success_interval95": [lo, hi], "recorded_successes": total_s,
        "recorded_rate_in_interval": bool(lo <= rec_rate <= hi), "episodes": episodes,
    }


def format_verify(r: dict) -> str:
    """The result as the lines ``harness docs verify`` prints."""
    where = "under other numerics on this CPU (" + " ".join(f"{k}={v}" for k, v in r["other_numerics"].items()) \
        + ")" if r["other_numerics"] else ("on the recording's numeric platform" if r["same_platform"]
                                           else "on another numeric platform than the recording's")
    lo, hi = r["sample_success_interval95"]
    lines = [f"{r['campaign']}: {r['sample']} of {r['recorded_episodes']} recorded episodes flown again {where}",
             f"  this machine:  {r['cpu_model']}, {r['cpus']} CPUs; {r['platform']}",
             f"  recorded on:   {r['recorded_cpu_model'] or 'CPU model not recorded'}; {r['recorded_platform']}",
             f"  identical rows ({', '.join(r['compared'])}): {r['identical']}/{r['sample']}",
             f"  outcomes flipped: {r['outcome_flips']}/{r['sample']}; verdicts flipped: {r['success_flips']} "
             f"({r['successes_lost']} successes lost, {r['successes_gained']} gained; exact paired test "
             f"p = {r['mcnemar_p']:.3g})",
             f"  success in the sample: recorded {r['sample_successes_then']}/{r['sample']}, now "
             f"{r['sample_successes_now']}/{r['sample']} (Wilson 95 % {100 * lo:.0f}-{100 * hi:.0f} %); the "
             f"recording's {r['recorded_successes']}/{r['recorded_episodes']} "
             + ("lies inside it" if r["recorded_rate_in_interval"] else "lies OUTSIDE it")]
    if r["largest_moves"]:
        lines.append("  largest change of a metric: " + ", ".join(f"{c} {v:.3g}" for c, v in
                                                                   sorted(r["largest_moves"].items())))
    for e in r["episodes"]:
        if not e["identical"]:
            lines.append(f"    {e['episode_id']}: {', '.join(e['changed'])}"
                         + (f" ({e['outcome_then']} -> {e['outcome_now']})" if e["outcome_then"] != e["outcome_now"]
                            else ""))
    return "\n".join(lines)
