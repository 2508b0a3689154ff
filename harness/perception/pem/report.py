"""The PEM checks' figures in words and tables (docs/pem.md's generated block
``pem`` and the model card's section), from the documents ``harness pem
validate`` writes beside the models (``models/stage2/<campaign>.pem-check.json``,
one per checking campaign, each with the sites it flew).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

#: The target of the check (chosen with the issue that asked for it): PEM and rendered verdicts agree on at
#: least this share of the pairs, with McNemar's exact p at or above MCNEMAR_ALPHA.
AGREEMENT_TARGET, MCNEMAR_ALPHA = 0.90, 0.05


def checks(models_dir: Path) -> dict[str, dict]:
    """Every committed PEM check, file name -> its document."""
    return {p.name: json.loads(p.read_text()) for p in sorted((models_dir / "stage2").glob("*.pem-check.json"))}


def _f(v, fmt: str = ".2f") -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def _rate(r: dict) -> str:
    lo, hi = r["wilson_95"]
    return f"{r['successes']}/{r['n']} ({_f(100 * lo, '.0f')}-{_f(100 * hi, '.0f')} %)"


def _row(label: str, c: dict) -> str:
    med = c["landing_error_median_m"]
    return (f"| {label} | {c['pairs']} | {c['agree']} ({_f(100 * c['agreement'], '.1f')} %) | {_rate(c['rendered'])} "
            f"| {_rate(c['pem'])} | {c['rendered_only']} / {c['pem_only']} | {_f(c['mcnemar_p'], '.3f')} "
            f"| {_f(med[0], '.3f')} / {_f(med[1], '.3f')} | {_f(c['landing_error_ks_p'], '.3f')} |")


def verdict(c: dict) -> str:
    met = c["agreement"] >= AGREEMENT_TARGET and c["mcnemar_p"] >= MCNEMAR_ALPHA
    return (f"target (agreement >= {AGREEMENT_TARGET:.0%}, McNemar p >= {MCNEMAR_ALPHA}): "
            f"**{'met' if met else 'NOT met'}**")


#: A PEM figure this many times the rendered one (or its inverse) is called out in words (chosen here).
CALL_OUT_RATIO = 2.0


def _where_wrong(rendered: dict, pem: dict, cal: dict, by_controller: dict) -> list[str]:
    """Sentences on where the PEM departs from the rendered runs, from the figures above."""
    out = []
    for c, v in by_controller.items():
        if v["landing_error_ks_p"] < MCNEMAR_ALPHA:
            a, b = v["landing_error_median_m"]
            out.append(f"With the {c} controller the landing errors differ (KS p {v['landing_error_ks_p']:.3f}): "
                       f"median {a:.3f} m rendered, {b:.3f} m on the PEM.")
    r, p = rendered["false_per_run_mean"], pem["false_per_run_mean"]
    if r > 0 and p > 0 and not (1 / CALL_OUT_RATIO <= p / r <= CALL_OUT_RATIO):
        out.append(f"The PEM gives {p / r:.1f} times the rendered detector's false detections per run here: "
                   f"{'pessimistic' if p > r else 'optimistic'} on them.")
    if cal["brier"] > cal["brier_base_rate"]:
        out.append("Its per-frame hit probability scores worse than a constant at the observed rate (Brier): "
                   "over these conditions it does not tell hard frames from easy ones.")
    return ["", " ".join(out)] if out else []


def render_doc(name: str, doc: dict) -> list[str]:
    """One check (a campaign's): its provenance, all its pairs, then each site."""
    from harness.measured import provenance_sentence

    camp, a = doc["campaign"], doc["all"]
    lines = [f"Campaign `{camp['name']}` (root seed {camp['root_seed']}; `models/stage2/{name}`): "
             f"{provenance_sentence(doc['measured'], name)}. Each episode flown rendered with the real detector "
             f"and on the PEM with the same seeds: {a['agree']} of {a['pairs']} pairs give the same verdict; "
             f"{verdict(a)}.", ""]
    for site in doc["sites"]:
        lines += render_site(site, doc) + [""]
    return lines


def render_site(site: str, doc: dict) -> list[str]:
    """One site's part of a check as markdown lines."""
    s = doc["sites"][site]
    lines = [f"**{site}**: {verdict(s)}.", "",
             "| stack | pairs | same verdict | rendered successes (95 %) | PEM successes (95 %) | discordant "
             "(rendered only / PEM only) | McNemar exact p | landing error median, m (rendered / PEM) | KS p |",
             "|---|---|---|---|---|---|---|---|---|", _row("all", s)]
    lines += [_row(c, v) for c, v in s["by_controller"].items()]
    cal, sh, re_, pe = s["calibration"], s["rendered_run_shares"], s["rendered_episodes"], s["pem_episodes"]
    lines += ["", f"Per frame, on the rendered episodes' {cal['runs_in_view']} detector runs with the pad in view: "
              f"Brier score of the PEM's hit probability {_f(cal['brier'], '.4f')} (a constant at the observed rate: "
              f"{_f(cal['brier_base_rate'], '.4f')}). Rendered runs: {_f(100 * sh['hit'], '.1f')} % hits, "
              f"{_f(100 * sh['none'], '.1f')} % nothing, {_f(100 * sh['false'], '.1f')} % false. Detection accuracy "
              f"per episode, mean: rendered {_f(100 * re_['detection_accuracy_mean'], '.1f')} %, PEM "
              f"{_f(100 * pe['detection_accuracy_mean'], '.1f')} %; false detections per run: rendered "
              f"{_f(re_['false_per_run_mean'], '.4f')}, PEM {_f(pe['false_per_run_mean'], '.4f')}.", "",
              "| predicted hit probability | runs | mean predicted | observed |", "|---|---|---|---|"]
    lines += [f"| {b['lo']:.1f}-{b['hi']:.1f} | {b['n']} | {_f(b['predicted'], '.3f')} | {_f(b['observed'], '.3f')} |"
              for b in cal["bins"] if b["n"]]
    lines += _where_wrong(re_, pe, cal, s["by_controller"])
    wrong = [p for p in doc["pairs"] if p["site"] == site and p["rendered"] != p["pem"]]
    if wrong:
        lines += ["", "Where the PEM is wrong (the discordant pairs): " + "; ".join(
            f"episode {p['episode']} ({p['controller']}): rendered {p['rendered_outcome']}, PEM {p['pem_outcome']}"
            for p in wrong) + "."]
    return lines


def render_checks(models_dir: Path) -> str:
    """Every site's check, or a line saying there is none."""
    docs = checks(models_dir)
    if not docs:
        return "No PEM check is recorded (`harness pem validate SPEC --out models/stage2/<name>.pem-check.json`).\n"
    lines: list[str] = []
    for name, doc in docs.items():
        lines += render_doc(name, doc)
    return "\n".join(lines).rstrip() + "\n"
