"""``harness pem``: fit a detector's perception error model, and check it against rendered flight."""

from __future__ import annotations

import json
from pathlib import Path

import click

from harness.errors import HarnessError

#: The fit's default root seed (chosen here; no campaign, test or development run uses it).
FIT_SEED = 81101
#: Fit episodes per controller by default (chosen here: about 18 000 detector runs at a
#: static site, some 7 minutes of this 2-core machine).
FIT_EPISODES = 30


def _provenance(site: str, ckpt: Path, table, meta: dict) -> dict:
    import hashlib

    import pandas as pd
    import sklearn

    from harness import __version__
    from harness.camera.site import load_site
    from harness.perception.provenance import file_sha256, site_sha256

    table_sha = hashlib.sha256(pd.util.hash_pandas_object(table, index=False).to_numpy().tobytes()).hexdigest()
    return {"site": site, "site_sha256": site_sha256(load_site(site)), "checkpoint": ckpt.name,
            "checkpoint_sha256": file_sha256(ckpt), "campaign": meta["campaign"],
            "episode_outcomes": meta["outcomes"], "frames": int(len(table)), "frames_sha256": table_sha,
            "scikit_learn": sklearn.__version__, "harness": __version__}


def _frames(site: str, ckpt: Path | None, episodes: int, seed: int, workers: int, frames: Path | None):
    """The fit's frame table and its metadata: read from ``frames`` where it
    exists, else flown (and written there, where given)."""
    from harness.perception.pem.collect import collect, fit_campaign, frames_table, load_frames, save_frames

    campaign = fit_campaign(site, str(ckpt) if ckpt is not None else "", episodes, seed)
    if frames is not None and frames.is_file():
        table, meta = load_frames(frames)
        flown = meta["campaign"]["campaign"]
        if flown.get("sites") != [site] or flown.get("detectors") != campaign["campaign"]["detectors"]:
            raise HarnessError(f"--frames {frames}: flown at {flown.get('sites')} with {flown.get('detectors')}, "
                               f"not at [{site!r}] with {campaign['campaign']['detectors']}")
        click.echo(f"frames: {len(table)} detector runs from {frames}")
        return table, meta
    n = 2 * episodes
    click.echo(f"flying {n} rendered episodes at {site} ({workers} workers) ...")
    rows, outcomes = collect(campaign, workers, lambda d, t: click.echo(f"  {d}/{t}") if d % 10 == 0 else None)
    table = frames_table(rows)
    meta = {"campaign": campaign, "outcomes": outcomes}
    if frames is not None:
        save_frames(frames, table, campaign, outcomes)
    return table, meta


@click.group("pem")
def pem_cmd():
    """Perception error models: the detector's behaviour fitted on rendered frames, flown without rendering."""


@pem_cmd.command("fit")
@click.option("--site", required=True, help="Site whose checkpoint to model.")
@click.option("--checkpoint", type=click.Path(path_type=Path), default=None,
              help="Checkpoint to model (default models/stage2/<site>.pt).")
@click.option("--episodes", type=click.IntRange(1, 10000), default=FIT_EPISODES, show_default=True,
              help="Rendered fit episodes per controller (paper, improved).")
@click.option("--seed", type=click.IntRange(0), default=FIT_SEED, show_default=True, help="The fit campaign's root seed.")
@click.option("--workers", type=click.IntRange(1, 256), default=2, show_default=True, help="Worker processes.")
@click.option("--frames", type=click.Path(path_type=Path), default=None,
              help="Frame table (Parquet): read where it exists (no flying), else written there.")
@click.option("--out", type=click.Path(path_type=Path), default=None,
              help="Model file (default beside the checkpoint, <stem>.pem.json).")
def pem_fit_cmd(site, checkpoint, episodes, seed, workers, frames, out):
    """Fly rendered episodes of the real detector at SITE over wide conditions,
    and fit its perception error model from every detector run."""
    from harness.camera.site import load_site
    from harness.perception.frcnn import default_checkpoint
    from harness.perception.pem.fit import fit_pem
    from harness.perception.pem.model import FORMAT, FORMAT_VERSION, pem_path

    load_site(site)  # an unknown site: one error line before anything flies
    ckpt = checkpoint or default_checkpoint(site)
    if not ckpt.is_file():
        raise HarnessError(f"checkpoint {ckpt}: no such file (train one with `harness train stage2 --site {site}`)")
    out = out or pem_path(ckpt)
    if not out.parent.is_dir():
        raise HarnessError(f"--out {out}: no such folder")
    table, meta = _frames(site, checkpoint, episodes, seed, workers, frames)
    doc = {"format": FORMAT, "format_version": FORMAT_VERSION,
           "provenance": _provenance(site, ckpt, table, meta), **fit_pem(table, seed)}
    out.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    counts = table["cls"].value_counts().to_dict()
    click.echo(f"wrote {out}: {len(table)} runs (none {counts.get(0, 0)}, hit {counts.get(1, 0)}, "
               f"false {counts.get(2, 0)})")


@pem_cmd.command("validate")
@click.argument("spec")
@click.option("--workers", type=click.IntRange(1, 256), default=2, show_default=True, help="Worker processes.")
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Validation document (JSON) to write.")
def pem_validate_cmd(spec, workers, out):
    """Fly every Faster R-CNN episode of campaign SPEC rendered and on its PEM
    (the same seeds), and write where they agree: outcomes (McNemar's exact
    test), rates, landing errors and the per-frame calibration."""
    from harness import paths
    from harness.bench_all import measurement_metadata
    from harness.campaign.sampler import sample_episodes
    from harness.campaign.spec import load_campaign
    from harness.perception.pem.detector import PemDetector
    from harness.perception.pem.validate import validate

    camp = load_campaign(paths.campaign_file(spec))
    specs = [s for s in sample_episodes(camp) if s.detector == "frcnn"]
    if not specs:
        raise HarnessError(f"{spec}: no Faster R-CNN (frcnn) episodes to validate a PEM against")
    if not out.parent.is_dir():
        raise HarnessError(f"--out {out}: no such folder")
    for site in sorted({s.site for s in specs}):  # a missing or mismatched model: one error line, nothing flown
        PemDetector().model_for(site)
    click.echo(f"flying {len(specs)} episodes rendered and on the PEM ({workers} workers) ...")
    doc = validate(specs, workers, lambda d, t: click.echo(f"  {d}/{t}") if d % 10 == 0 else None)
    doc["campaign"] = {"name": camp.name, "root_seed": camp.root_seed, "hash": camp.hash()}
    doc["measured"] = measurement_metadata(f"harness pem validate {spec} --out {out}")
    out.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    a = doc["all"]
    click.echo(f"wrote {out}: {a['agree']}/{a['pairs']} pairs agree; rendered {a['rendered']['successes']}, "
               f"PEM {a['pem']['successes']}; McNemar p = {a['mcnemar_p']:.3f}")


@pem_cmd.command("estimate")
@click.argument("spec")
@click.option("--pairs", type=click.IntRange(2, 100000), default=60, show_default=True,
              help="Episodes flown both rendered and on the PEM (the first ones).")
@click.option("--pem-episodes", type=click.IntRange(2, 1000000), default=600, show_default=True,
              help="PEM episodes in all (the pairs' included).")
@click.option("--workers", type=click.IntRange(1, 256), default=2, show_default=True, help="Worker processes.")
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Also write the estimate as JSON here.")
def pem_estimate_cmd(spec, pairs, pem_episodes, workers, out):
    """The failure probability of campaign SPEC's one Faster R-CNN cell from
    --pem-episodes PEM episodes, the first --pairs also flown rendered: the
    control-variate estimate and the exact bound (docs/pem.md)."""
    from harness import paths
    from harness.campaign.spec import load_campaign
    from harness.perception.pem.detector import PemDetector
    from harness.perception.pem.multifidelity import cell_episodes, run_estimate

    if pem_episodes < pairs:
        raise HarnessError(f"--pem-episodes {pem_episodes} is fewer than --pairs {pairs}")
    if out is not None and not out.parent.is_dir():
        raise HarnessError(f"--out {out}: no such folder")
    camp = load_campaign(paths.campaign_file(spec))
    PemDetector().model_for(cell_episodes(camp, 2)[0].site)  # a missing or mismatched model: one line, nothing flown
    doc = run_estimate(camp, pairs, pem_episodes, workers, lambda d, t: click.echo(f"  {d}/{t}") if d % 20 == 0 else None)
    e = doc["estimate"]
    iv = e["cv_interval_95"]
    rho = "unknown (one side never failed in the pairs)" if e["rho"] != e["rho"] else f"{e['rho']:.3f}"
    click.echo(f"{doc['site']} {doc['controller']}: rendered {e['rendered_failures']}/{e['n_pairs']} failed, "
               f"PEM {e['pem_failures']}/{e['n_pem']}; rendered only failed in {e['rendered_only_failures']} pairs; "
               f"correlation {rho}")
    click.echo(f"  control variate: {100 * e['p_cv']:.2f} %" + (f" (95 %: {100 * iv[0]:.2f}-{100 * iv[1]:.2f} %)" if iv
               else " (too few rendered failures for its interval)"))
    click.echo(f"  95 % upper bound: exact {100 * e['exact_upper_95']:.2f} %, rendered alone {100 * e['rendered_upper_95']:.2f} %")
    best = (f"best PEM episodes per rendered: {doc['optimal_pem_per_rendered']:.1f}" if e["rho"] == e["rho"]
            else "no best split without a correlation")
    click.echo(f"  cost: {doc['cost_rendered_s']:.2f} s rendered, {doc['cost_pem_s']:.3f} s PEM an episode; {best}")
    if out is not None:
        out.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
