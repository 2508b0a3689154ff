"""``harness docs``: the figures of the README and of the user's guide
(``docs/``), generated from committed measurements and from the code.

No figure in them is typed by hand. The README and the guide's pages (its
"What it measures here" page above all, and the reference pages of
harness.guide) hold generated blocks::

    <!-- generated: NAME -->
    ...
    <!-- /generated -->

and each block is rendered from files that a command wrote from a real run:

- ``bench``: ``reports/baselines/bench.json``, written by
  ``harness bench all --json --out reports/baselines/bench.json``;
- ``paper``: ``reports/baselines/paper/summary.csv`` and ``measured.json``,
  copied from a finished run of ``scenes/campaigns/paper.toml`` by
  ``harness docs --record-paper RUN_DIR``; ``paper-gnss-denied`` likewise from
  ``reports/baselines/paper_gnss_denied/`` (a run of paper_gnss_denied.toml);
- ``generalisation``: ``reports/baselines/generalisation/episodes.csv`` (the
  run's rows, reduced to the columns the block needs) and ``measured.json``,
  copied from a finished run of ``scenes/campaigns/generalisation.toml`` by
  ``harness docs --record-generalisation RUN_DIR``; its targets are
  judged from those rows when the block is rendered;
- ``detector``: the held-out evaluation stored in ``models/stage2/*.pt`` by
  ``harness train stage2``.

Each block states the date and command of its measurement from the file's
own metadata. ``harness docs --write`` regenerates the blocks (and
``models/MODEL_CARD.md``) in place; ``harness docs --check`` exits 1 naming
each block that differs from what the files give.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import re
import shutil
from pathlib import Path

import click

from harness import guide, paths
from harness.errors import HarnessError
from harness.measured import commit_text as _commit
from harness.measured import machine_text
from harness.measured import provenance_sentence as _provenance

#: The source checkout (README.md, reports/baselines); the working folder for an installed wheel.
REPO = paths.CHECKOUT or Path.cwd()
BLOCK_RE = re.compile(r"<!-- generated: ([A-Za-z0-9_-]+) -->\n(.*?)<!-- /generated -->", re.DOTALL)
PAPER_FILES = ("summary.csv", "table_ii.csv", "table_iii.csv")
#: Columns the paper block needs from summary.csv (``successes`` and
#: ``failure_rate_upper95`` came with the verdict: success = on the pad within the criteria).
PAPER_COLUMNS = ("detector", "flown", "landed", "errors", "successes", "failure_rate_upper95",
                 "landing_error_mean_m", "descent_speed_mean_mps", "landing_time_mean_s", "detection_accuracy_pct")
#: Each per-group mean of summary.csv and the count of the episodes it is a mean over.
MEAN_WEIGHTS = {
    "landing_error_mean_m": "landed",
    "descent_speed_mean_mps": "landed",
    "landing_time_mean_s": "landed",
    "detection_accuracy_pct": "flown",
}
PAPER_SITES = ("L1", "L2", "L3", "L4", "L5")
#: The paper campaigns ``--record-paper`` records, and the folder under the baselines of each: the paper's
#: (scenes/campaigns/paper.toml) and the same without GNSS (paper_gnss_denied.toml).
PAPER_RECORDED = {"paper": "paper", "paper_gnss_denied": "paper_gnss_denied"}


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
        """Where ``--record-generalisation`` keeps a run of ``campaign`` (GEN_RECORDED)."""
        return self.baselines / GEN_RECORDED[campaign]


# -- small formatting helpers --------------------------------------------------------------------------------


def _num(v, fmt: str) -> str:
    """``v`` formatted, or '-' for a missing or NaN value."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return format(v, fmt)


def _bound_pct(v) -> str:
    """An upper bound in %, rounded up (never below the bound) to 0.1."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{math.ceil(1000.0 * v - 1e-9) / 10.0:.1f} %"


def _pct(v, digits: int = 1) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.{digits}f} %"


def _read_json(path: Path, what: str) -> dict:
    if not path.is_file():
        raise HarnessError(f"{path}: missing ({what})")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise HarnessError(f"{path}: not JSON: {e}") from None


# -- the bench block -----------------------------------------------------------------------------------------

BENCH_KEYS = {
    "dynamics": ("real_time_factor", "steps_per_s", "physics_hz", "baseline_real_time_factor"),
    "render": ("ms_per_frame", "width_px", "height_px", "configs"),
    "detector": ("ms_per_frame", "threads", "baseline_ms_per_frame"),
    "episode": ("oracle_real_time_factor", "full_real_time_factor", "perception_slowdown"),
    "campaign": ("episodes_per_min_1_worker", "episodes_per_min_2_workers", "speedup_2_workers"),
}


def load_bench(path: Path) -> dict:
    """bench.json, checked to hold every bench with the keys the README uses."""
    doc = _read_json(path, "write it with `harness bench all --json --out reports/baselines/bench.json`")
    benches = doc.get("benches", {})
    for name, keys in BENCH_KEYS.items():
        if name not in benches:
            raise HarnessError(f"{path}: no {name!r} bench; rerun `harness bench all --json --out {path}`")
        missing = [k for k in keys if k not in benches[name]]
        if missing:
            raise HarnessError(f"{path}: bench {name!r} has no {', '.join(missing)}")
    return doc


def _pbr_ms(render: dict):
    """pyrender's PBR shader's ms per frame in the render bench, or None if it did not run."""
    return next((c["ms_per_frame"] for c in render["configs"] if c.get("shader") == "pbr" and "error" not in c), None)


def bench_rows(b: dict) -> list[tuple[str, str, str]]:
    """(bench, figure, baseline in the same run) per bench, from the benches' own keys."""
    d, r, det, ep, c = (b[k] for k in ("dynamics", "render", "detector", "episode", "campaign"))
    pbr = _pbr_ms(r)
    return [
        ("`bench dynamics`",
         f"{d['real_time_factor']:.0f}x real time ({d['steps_per_s']:,.0f} steps/s, {d['physics_hz']} Hz, "
         "autopilot in the JSBSim FCS)",
         f"JSBSim's own F450, no autopilot: {d['baseline_real_time_factor']:.0f}x"),
        ("`bench render`",
         f"{r['ms_per_frame']:.1f} ms per {r['width_px']}x{r['height_px']} frame with ground truth (OSMesa, Lambert shader)"
         + (f"; of it, ms: {_stages_text(r['stages_ms'])}" if "stages_ms" in r else ""),
         (f"the ground texture's cv2.warpPerspective: {r['warp_ms']:.2f} ms; " if "warp_ms" in r else "")
         + (f"pyrender's PBR shader: {pbr:.1f} ms" if pbr is not None else "pyrender's PBR shader: not run")),
        _detector_row(det),
        ("`bench episode`",
         f"oracle loop {ep['oracle_real_time_factor']:.0f}x real time, full perception {ep['full_real_time_factor']:.2f}x",
         f"perception costs {ep['perception_slowdown']:.0f}x"
         + (f"; bare JSBSim's F450 in the same process: {ep['jsbsim_f450_real_time_factor']:.0f}x"
            if "jsbsim_f450_real_time_factor" in ep else "")),
        ("`bench campaign`",
         f"{c['episodes_per_min_2_workers']:.0f} oracle episodes/min on 2 workers",
         f"1 worker: {c['episodes_per_min_1_worker']:.0f}/min (speed-up {c['speedup_2_workers']:.2f})"),
    ]


def _stages_text(stages: dict) -> str:
    """``bench render``'s split of a frame (ms per stage), as one phrase."""
    return ", ".join(f"{k.replace('_', ' ')} {v:.1f}" for k, v in stages.items())


def _detector_row(det: dict) -> tuple[str, str, str]:
    """The detector's row. A bench of both runtimes (``torch_ms_per_frame`` and
    ``onnx_ms_per_frame``, harness/perception/bench.py) names the runtime of
    its figure and puts the other beside the reference; an older bench.json
    without them renders as it always did."""
    threads = det["threads"]
    th = f"{threads} thread{'s' if threads != 1 else ''}"
    ref = f"torchvision mobilenet-v3-320 Faster R-CNN: {_num(det.get('baseline_ms_per_frame'), '.1f')} ms"
    if "torch_ms_per_frame" not in det or "onnx_ms_per_frame" not in det:
        return "`bench detector`", f"{det['ms_per_frame']:.1f} ms per frame (CLAHE + Faster R-CNN, {th})", ref
    runtime = det.get("runtime", "onnx")
    other = "torch" if runtime == "onnx" else "onnx"
    figure = f"{det['ms_per_frame']:.1f} ms per frame (CLAHE + Faster R-CNN on the {runtime} runtime, {th})"
    if "export_s" in det:
        figure += f"; ONNX export at load {det['export_s']:.1f} s"
    return ("`bench detector`", figure,
            f"the {other} runtime: {det[f'{other}_ms_per_frame']:.1f} ms "
            f"(onnx {det['onnx_speedup_vs_torch']:.2f}x faster, the same boxes on {det['runtime_accepted_agree']} "
            f"frames); {ref}")


def render_bench(doc: dict) -> str:
    """The bench block: provenance, then the table of figures beside their baselines."""
    m = doc["measured"]
    lines = [
        f"{_provenance(m, 'bench.json')}, each bench in a fresh process "
        "on one core (`bench campaign`: one and two worker processes):",
        "",
        "| bench | figure | baseline in the same run |",
        "|---|---|---|",
    ]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in bench_rows(doc["benches"])]
    lines += ["", "Speed targets (one core; each a ratio to a baseline measured in the same run, or a time): " + "; ".join(
        f"{what} {value} ({'met' if ok else 'NOT met'}, target {target})"
        for what, value, target, ok in speed_targets(doc["benches"])) + "."]
    lines += stage_table(doc["benches"]["episode"])
    return "\n".join(lines) + "\n"


#: The speed targets: (bench, key, "min" or "max", the target, its name in the README). Machines of one kind
#: differ in speed more than the physics does, so each target but the detector's is a ratio to a baseline
#: timed in the same run: a frame against OpenCV's warp of the site's ground texture, the oracle loop against
#: bare JSBSim's F450 and against the fast navigation, two workers against one.
SPEED_TARGETS = (
    ("render", "ratio_to_warp", "max", 2.0, "render against the ground texture's warpPerspective"),
    ("detector", "ms_per_frame", "max", 6.0, "detector"),
    ("episode", "full_real_time_factor", "min", 4.0, "full perception"),
    ("episode", "oracle_to_jsbsim_rtf_ratio", "min", 0.5, "oracle loop on EKF2 against bare JSBSim's F450"),
    ("episode", "ekf2_to_typical_rtf_ratio", "min", 0.7, "oracle on EKF2 against typical"),
    ("campaign", "speedup_2_workers", "min", 1.9, "two workers against one"),
)


def speed_targets(b: dict) -> list[tuple[str, str, str, bool]]:
    """(name, measured value, target, met) of each of SPEED_TARGETS, from bench.json's benches."""
    out = []
    for bench, key, kind, target, name in SPEED_TARGETS:
        if key not in b.get(bench, {}):  # a bench.json measured before the bench reported it
            continue
        v = float(b[bench][key])
        unit = "x real time" if key.endswith("real_time_factor") else " ms per frame" if key.endswith("ms_per_frame") \
            else "x"
        fmt = ".0f" if target >= 100 else ".2f" if unit.startswith("x") else ".1f"
        ok = v >= target if kind == "min" else v <= target
        sign = ">=" if kind == "min" else "<="
        out.append((name, f"{v:{fmt}}{unit}", f"{sign} {target:g}{unit}", ok))
    return out


def stage_table(ep: dict) -> list[str]:
    """Lines of the per-stage table of ``bench episode`` (wall ms per control step of each stage of the
    loop, oracle and full perception side by side), or none for a bench.json measured before the
    bench reported its stages."""
    oracle, full = ep.get("oracle_stage_ms_per_step"), ep.get("full_stage_ms_per_step")
    if not oracle or not full:
        return []
    lines = ["", "`bench episode`, wall time per control step of each stage of the loop (ms):", "",
             "| stage | oracle | full perception |", "|---|---|---|"]
    for name in full:
        lines.append(f"| {name} | {_num(oracle.get(name), '.3f')} | {_num(full.get(name), '.3f')} |")
    if ep.get("full_real_time_factor_at_detect_10ms") is not None:
        lines += ["", f"Full perception without the detector: {ep['full_real_time_factor_without_detector']:.2f}x "
                  f"real time; with a {ep.get('projected_detect_ms', 10.0):g} ms detector: "
                  f"{ep['full_real_time_factor_at_detect_10ms']:.2f}x (projected)."]
    return lines


# -- the paper block -----------------------------------------------------------------------------------------


def _load_recorded(folder: Path, table: str, hint: str, require) -> tuple:
    """(table DataFrame, measured dict) of a run recorded into ``folder`` by a
    ``harness docs --record-*`` command; ``require(df, path)`` checks its columns."""
    import pandas as pd

    measured = _read_json(folder / "measured.json", hint)
    path = folder / table
    if not path.is_file():
        raise HarnessError(f"{path}: missing ({hint})")
    df = pd.read_csv(path)
    require(df, path)
    return df, measured


def load_paper(paper_dir: Path):
    """(summary DataFrame, measured dict) of the recorded paper campaign, checked for the columns needed."""
    return _load_recorded(paper_dir, "summary.csv", "record a finished paper run with `harness docs --record-paper RUN_DIR`",
                          require_paper_columns)


def require_paper_columns(summary, path) -> None:
    """A clear error for a summary.csv from before the verdict (no ``successes``/``failure_rate_upper95``)."""
    missing = [c for c in PAPER_COLUMNS if c not in summary.columns]
    if missing:
        raise HarnessError(
            f"{path}: no column {', '.join(repr(c) for c in missing)}: it was written by an older harness "
            "(before success meant landed on the pad within the criteria); rerun the paper campaign and "
            "`harness docs --record-paper RUN_DIR`")


def failure_upper95(failures: int, n: int) -> float:
    """Exact (Clopper-Pearson) one-sided 95 % upper bound of the failure probability; nan for n = 0."""
    from harness.report.metrics import failure_upper_bound

    return failure_upper_bound(failures, n)


def weighted_mean(values, weights) -> float:
    """Mean of per-group means weighted by each group's count, skipping groups without a value."""
    total = wsum = 0.0
    for v, w in zip(values, weights):
        if w and w > 0 and v is not None and not math.isnan(float(v)):
            total += float(v) * float(w)
            wsum += float(w)
    return total / wsum if wsum else math.nan


def aggregate_detector(groups) -> dict:
    """One detector's figures over all its summary rows (sites): rates recomputed from the counts,
    means weighted by the episodes each is a mean over."""
    flown = int(groups["flown"].sum())
    successes = int(groups["successes"].sum())
    out = {
        "flown": flown,
        "successes": successes,
        "landed": int(groups["landed"].sum()),
        "errors": int(groups["errors"].sum()),
        "sites": sorted(str(s) for s in groups["site"].unique()) if "site" in groups else [],
        "success_rate": successes / flown if flown else math.nan,
        "failure_rate_upper95": failure_upper95(flown - successes, flown),
    }
    for col, weight in MEAN_WEIGHTS.items():
        out[col] = weighted_mean(groups[col].tolist(), groups[weight].tolist())
    return out


def paper_detectors(summary) -> list[str]:
    """The paper's methods first (frcnn, gps, aruco), then any other detector of the run."""
    from harness.report.paper import METHOD_ROWS

    present = [str(d) for d in summary["detector"].unique()]
    return [d for d in METHOD_ROWS if d in present] + sorted(d for d in present if d not in METHOD_ROWS)


def paper_rows(detector: str) -> list[tuple[str, str, str, str, str]]:
    """(source, landing error m, descent m/s, time s, detection accuracy %) of the paper beside ``detector``."""
    from harness.report.paper import PAPER_TABLE_II, PAPER_TABLE_III

    acc = [v[0] for v in PAPER_TABLE_II.values()]
    sources = {"frcnn": [("the paper (Mathur et al.)", "Ours")], "gps": [("the paper's GPS-based landing", "GPS-based")],
               "aruco": [("Wubben et al.", "Wubben et al."), ("Araar et al.", "Araar et al.")]}.get(detector, [])
    rows = []
    for label, key in sources:
        err, speed, time_s = PAPER_TABLE_III[key]
        rows.append((label, err, speed, time_s or "-", f"{min(acc)}-{max(acc)}" if key == "Ours" else "-"))
    return rows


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


def render_paper(summary, measured: dict) -> str:
    """The paper block: per detector over all sites, beside the paper's Table III figures."""
    lines = [
        f"The paper's campaign (`{measured.get('spec', 'scenes/campaigns/paper.toml')}`: "
        f"{int(summary['flown'].sum() + summary['errors'].sum())} episodes"
        f"{', ' + measured['conditions'] if measured.get('conditions') else ''}). "
        f"{_provenance(measured, 'paper/measured.json')}. All sites together; a success is a landing on the pad "
        "within the success criteria, and the failure bound is the exact one-sided 95 % upper bound of the "
        "failure probability. Landing error, descent speed and time are means over landed episodes; the "
        "paper's figures in italics:",
        "",
        "| detector | episodes flown | successes | failure rate, 95 % upper bound | landing error (m) "
        "| descent speed (m/s) | landing time (s) | detection accuracy (%) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for det in paper_detectors(summary):
        rows = summary[summary["detector"] == det]
        controllers = sorted(str(c) for c in rows["controller"].unique()) if "controller" in rows else []
        stacks = [(f"`{det}` / `{c}`", rows[rows["controller"] == c]) for c in controllers] if len(controllers) > 1 \
            else [(f"`{det}`", rows)]
        for label, group in stacks:
            lines.append(_paper_line(label, aggregate_detector(group)))
        for label, err, speed, time_s, acc in paper_rows(det):
            lines.append(f"| *{label}* | | | | *{err}* | *{speed}* | *{time_s}* | *{acc}* |")
    return "\n".join(lines) + "\n"


def _paper_line(label: str, a: dict) -> str:
    errors = f" ({a['errors']} harness error{'s' if a['errors'] != 1 else ''})" if a["errors"] else ""
    return (f"| {label} | {a['flown']}{errors} | {a['successes']} ({_pct(a['success_rate'], 0)}) | "
            f"{_bound_pct(a['failure_rate_upper95'])} | {_num(a['landing_error_mean_m'], '.2f')} | "
            f"{_num(a['descent_speed_mean_mps'], '.2f')} | {_num(a['landing_time_mean_s'], '.1f')} | "
            f"{_num(a['detection_accuracy_pct'], '.1f')} |")


# -- the detector block --------------------------------------------------------------------------------------


def load_heldout(models_dir: Path, sites=PAPER_SITES) -> list[dict]:
    """Per paper site: the stage-2 checkpoint's held-out accuracy, frames, date and command."""
    from harness.perception.card import recipe_command
    from harness.perception.checkpoint import read_checkpoint

    out = []
    for site in sites:
        path = models_dir / "stage2" / f"{site}.pt"
        if not path.is_file():
            raise HarnessError(f"{path}: missing (train it with `harness train stage2 --site {site}`)")
        meta = read_checkpoint(path)["meta"]
        ev = meta.get("heldout", {}).get("oriented", {})
        if ev.get("accuracy") is None:
            raise HarnessError(f"{path}: no held-out evaluation in its metadata (retrain with eval frames)")
        unseen = meta.get("unseen", {}).get("overall", {})
        out.append({"site": site, "accuracy": ev["accuracy"], "frames": ev.get("frames"),
                    "date": str(meta.get("created_utc", "?"))[:10], "command": recipe_command(meta),
                    "unseen_accuracy": unseen.get("accuracy"), "unseen_frames": unseen.get("frames"),
                    "machine": machine_text({"cpu_model": meta.get("cpu_model"), "cpus": meta.get("cpus"),
                                             "numeric_platform": meta.get("inputs", {}).get("numeric_platform")
                                             or meta.get("host_cpu")})})
    return out


def _span(values, fmt: str = "g") -> str:
    lo, hi = min(values), max(values)
    return format(lo, fmt) if lo == hi else f"{format(lo, fmt)}-{format(hi, fmt)}"


def render_detector(heldout: list[dict]) -> str:
    """The detector block: the fine-tuned detectors' held-out accuracy beside the paper's Table II."""
    from harness.report.paper import PAPER_TABLE_II

    acc = [round(100 * h["accuracy"], 1) for h in heldout]
    paper = [PAPER_TABLE_II[h["site"]][0] for h in heldout if h["site"] in PAPER_TABLE_II]
    commands = sorted({re.sub(r"--site \S+", "--site SITE", h["command"]) for h in heldout})
    return (
        f"Held-out detection accuracy of the fine-tuned detectors is {_span(acc)} % at the paper's "
        f"{len(heldout)} sites (the paper: {_span(paper)} %), on {_span([h['frames'] for h in heldout])} held-out "
        f"renders per site, measured at training time on {_span(sorted({h['date'] for h in heldout}), 's')}, "
        "trained with the recipe " + ", ".join(f"`{c}`" for c in commands)
        + f" (machine: {'; '.join(sorted({h['machine'] for h in heldout}))})."
        + _unseen_sentence(heldout)
        + " Per-site figures are in the run's report and in `models/MODEL_CARD.md`.\n")


def _unseen_sentence(heldout: list[dict]) -> str:
    """The same detectors on conditions their fine-tune never saw
    (harness.perception.unseen), where the checkpoints carry it."""
    have = [h for h in heldout if h.get("unseen_accuracy") is not None]
    if not have:
        return ""
    acc = [round(100 * h["unseen_accuracy"], 1) for h in have]
    return (f" On {_span([h['unseen_frames'] for h in have])} renders per site in conditions the fine-tune never "
            f"saw (illumination 1-10, an occluder hiding up to half the pad, a seed no training choice was made on) it "
            f"is {_span(acc)} %: " + ", ".join(f"{h['site']} {a:g}" for h, a in zip(have, acc)) + ".")


# -- the generalisation block -------------------------------------------------------------------------------

GEN_CAMPAIGN = "generalisation"
#: The calm-air campaign (scenes/campaigns/generalisation_calm.toml): the per-cell targets on every cell.
GEN_CALM_CAMPAIGN = "generalisation-calm"
#: The generalisation campaigns ``--record-generalisation`` records, and the folder under the baselines of each.
GEN_RECORDED = {GEN_CAMPAIGN: "generalisation", GEN_CALM_CAMPAIGN: "generalisation_calm"}
#: Columns of the run's episodes.csv that the block is rendered from (and that
#: a recorded run keeps: the conditions, the verdict, the outcome and why, the
#: landing error and both detection accuracies).
GEN_COLUMNS = ("episode_id", "site", "detector", "estimator", "controller", "illumination", "occlusion",
               "wind_speed_mps", "outcome", "reason", "success", "verdict_reason", "landing_error_m",
               "detection_accuracy", "detection_accuracy_paper", "false_detections")
#: "Calm air" for the generalisation block's first target, chosen here: a mean wind of at most
#: 1 m/s at 10 m, the top of Beaufort 1 ("light air", 0.3-1.5 m/s) rounded
#: down, in which the wind moves the vehicle by less than the navigation's own
#: velocity error moves it; the campaign flies wind U(0, 4) m/s, so about a
#: quarter of its episodes are calm by this rule.
CALM_WIND_MAX_MPS = 1.0
GEN_TARGET_SITES = PAPER_SITES
GEN_ILLUMINATIONS = tuple(float(i) for i in range(1, 11))


@dataclasses.dataclass(frozen=True)
class GenTarget:
    """One of the generalisation targets: ``metric`` (``success`` or ``detection``) at least ``minimum`` over the
    episodes of the L1-L5 sites within the wind and occlusion limits; ``per_cell``: in every
    site x illumination 1-10 cell (each cell's own rate; a cell without a detection figure counts as
    below), else pooled over the episodes. Judged on the measured rate; the 95 % interval of a pooled
    success rate is printed beside it, so a "met" on few episodes reads as what it is."""

    text: str
    metric: str
    minimum: float
    wind_max_mps: float
    occlusion_max: float = math.inf
    per_cell: bool = False


GEN_TARGETS = (
    GenTarget(f"every L1-L5 site at every illumination 1-10 in calm air (wind <= {CALM_WIND_MAX_MPS:g} m/s): "
              "success >= 95 %", "success", 0.95, CALM_WIND_MAX_MPS, per_cell=True),
    GenTarget(f"every L1-L5 site at every illumination 1-10 in calm air (wind <= {CALM_WIND_MAX_MPS:g} m/s): "
              "detection accuracy >= 95 %", "detection", 0.95, CALM_WIND_MAX_MPS, per_cell=True),
    GenTarget("L1-L5 with occlusion <= 0.3 and wind <= 4 m/s: success >= 90 %", "success", 0.90, 4.0,
              occlusion_max=0.3),
)


def _require_columns(rows, path, columns: tuple[str, ...], rerun: str) -> None:
    """A recorded table's columns are all there, or one HarnessError naming the missing ones and what to rerun."""
    missing = [c for c in columns if c not in rows.columns]
    if missing:
        raise HarnessError(f"{path}: no column {', '.join(repr(c) for c in missing)}; rerun the {rerun} with this "
                           "harness")


def require_gen_columns(rows, path) -> None:
    _require_columns(rows, path, GEN_COLUMNS, "generalisation campaign")


def load_generalisation(gen_dir: Path):
    """(rows DataFrame, measured dict) of the recorded generalisation run, checked for the columns needed."""
    return _load_recorded(gen_dir, "episodes.csv",
                          "record a finished generalisation run with `harness docs --record-generalisation RUN_DIR`",
                          require_gen_columns)


def _flown(rows):
    """The rows that count in the rates (a harness error is in none), success as bool."""
    from harness.types import Outcome

    flown = rows[rows["outcome"] != Outcome.HARNESS_ERROR].copy()
    flown["success"] = _bool_col(flown, "success")
    return flown


def _bool_col(rows, column: str):
    """A recorded CSV column of booleans as bools (read back as text or as bools)."""
    return rows[column].map(lambda v: str(v).strip().lower() == "true")


def _metric(rows, metric: str) -> float:
    """Success rate, or mean IoU detection accuracy (a fraction), of ``rows``; nan without rows."""
    if not len(rows):
        return math.nan
    if metric == "success":
        return float(rows["success"].mean())
    return float(rows["detection_accuracy"].astype(float).mean())


def _k_of_n(rows) -> str:
    return f"{int(rows['success'].sum())}/{len(rows)}"


def judge_target(flown, target: GenTarget) -> tuple[str, str]:
    """(what the run measured for ``target``, verdict): verdict is 'met', 'NOT met' or
    'not measured by this run: ...' where its condition holds for no episode (or, per cell, for some cells)."""
    sel = flown[flown["site"].isin(GEN_TARGET_SITES) & (flown["wind_speed_mps"] <= target.wind_max_mps)
                & (flown["occlusion"] <= target.occlusion_max)]
    what = "success" if target.metric == "success" else "detection accuracy"
    if not len(sel):
        return "no episode", (f"not measured by this run: no L1-L5 episode with wind <= {target.wind_max_mps:g} m/s"
                              + (f" and occlusion <= {target.occlusion_max:g}" if math.isfinite(target.occlusion_max)
                                 else ""))
    pooled = _metric(sel, target.metric)
    counts = f", {_k_of_n(sel)}" if target.metric == "success" else ""
    if not target.per_cell:
        lo, hi = _wilson(int(sel["success"].sum()), len(sel)) if target.metric == "success" else (math.nan, math.nan)
        ci = f", 95 % interval {_pct(lo)}-{_pct(hi)}" if target.metric == "success" else ""
        measured = f"{what} {_pct(pooled)} over {len(sel)} episodes{counts}{ci}"
        return measured, "met" if pooled >= target.minimum else "NOT met"
    cells = {(s, i): _metric(g, target.metric) for (s, i), g in sel.groupby(["site", "illumination"])}
    wanted = [(s, i) for s in GEN_TARGET_SITES for i in GEN_ILLUMINATIONS]
    below = sorted(c for c, v in cells.items() if not v >= target.minimum)
    unmeasured = [c for c in wanted if c not in cells]
    measured = (f"{what} {_pct(pooled)} over {len(sel)} episodes{counts} in {len(cells)} of {len(wanted)} "
                f"site x illumination cells; {len(below)} cell{'s' if len(below) != 1 else ''} below "
                f"{100 * target.minimum:g} %" + (": " + ", ".join(f"{s} at {i:g}" for s, i in below) if below else "")
                + (f"; {len(unmeasured)} cells without an episode" if unmeasured else ""))
    if below:
        return measured, "NOT met"
    if unmeasured:
        return measured, (f"not measured by this run: {len(unmeasured)} of {len(wanted)} cells have no episode "
                          f"with wind <= {target.wind_max_mps:g} m/s")
    return measured, "met"


def _wilson(k: int, n: int) -> tuple[float, float]:
    from harness.report.metrics import wilson_interval

    return wilson_interval(k, n)


def _outcome_counts(rows) -> dict:
    """Failures by kind: off the pad, crashed (a tip-over at rest is a crash), target lost, other."""
    from harness.types import Outcome

    fail = rows[~rows["success"]]
    kinds = {"off pad": (Outcome.LANDED_OFF_PAD,), "crashed/tipped": (Outcome.CRASHED,),
             "target lost": (Outcome.TARGET_LOST,)}
    out = {k: int(fail["outcome"].isin(v).sum()) for k, v in kinds.items()}
    out["other failure"] = len(fail) - sum(out.values())
    return out


def render_generalisation_calm(rows, measured: dict) -> str:
    """The calm-air block: as the generalisation block, judging only the per-cell calm-air targets
    (the calm run flies no wind above 1 m/s, so the windy target is not its to judge), with every
    site x illumination cell's successes."""
    text = render_generalisation(rows, measured, tuple(t for t in GEN_TARGETS if t.per_cell),
                                 "scenes/campaigns/generalisation_calm.toml", "generalisation_calm/measured.json")
    flown = _flown(rows)
    sites = [s for s in GEN_TARGET_SITES if s in set(flown["site"])]
    lines = ["", "Successes per cell (site x illumination):", "",
             "| site | " + " | ".join(f"{i:g}" for i in GEN_ILLUMINATIONS) + " |",
             "|---|" + "---|" * len(GEN_ILLUMINATIONS)]
    for site in sites:
        g = flown[flown["site"] == site]
        lines.append(f"| {site} | " + " | ".join(_k_of_n(g[g["illumination"] == i]) for i in GEN_ILLUMINATIONS)
                     + " |")
    return text + "\n".join(lines) + "\n"


def render_generalisation(rows, measured: dict, targets: tuple = GEN_TARGETS,
                          spec: str = "scenes/campaigns/generalisation.toml",
                          measured_name: str = "generalisation/measured.json") -> str:
    """The generalisation block: provenance, overall success with its Wilson interval, per site, per
    illumination, and each of its ``targets`` judged from the rows."""
    flown = _flown(rows)
    errors = len(rows) - len(flown)
    k, n = int(flown["success"].sum()), len(flown)
    lo, hi = _wilson(k, n)
    lines = [
        f"The {'calm-air ' if targets is not GEN_TARGETS else ''}generalisation campaign "
        f"(`{measured.get('spec', spec)}`: "
        f"{len(rows)} episodes{', ' + measured['conditions'] if measured.get('conditions') else ''}). "
        f"{_provenance(measured, measured_name)}. A success is at rest on the pad within the "
        f"success criteria; detection accuracy is the IoU definition over frames with the pad in view. "
        f"Overall: {k}/{n} successes ({_pct(k / n if n else math.nan)}, 95 % Wilson interval "
        f"{_pct(lo)}-{_pct(hi)})" + (f"; {errors} harness error{'s' if errors != 1 else ''} in no rate" if errors
                                     else "") + ".",
        "",
        "| site | episodes | success | off pad | crashed/tipped | target lost | other failure | detection accuracy (%) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for site, g in flown.groupby("site", sort=True):
        c = _outcome_counts(g)
        lines.append(f"| {site} | {len(g)} | {_k_of_n(g)} ({_pct(_metric(g, 'success'), 0)}) | {c['off pad']} | "
                     f"{c['crashed/tipped']} | {c['target lost']} | {c['other failure']} | "
                     f"{_num(100 * _metric(g, 'detection'), '.1f')} |")
    levels = sorted(flown["illumination"].unique())
    lines += ["", "By illumination, all sites:", "",
              "| illumination | " + " | ".join(f"{v:g}" for v in levels) + " |",
              "|---|" + "---|" * len(levels)]
    by = {v: flown[flown["illumination"] == v] for v in levels}
    lines.append("| success | " + " | ".join(_k_of_n(by[v]) for v in levels) + " |")
    lines.append("| detection accuracy (%) | " + " | ".join(_num(100 * _metric(by[v], "detection"), ".1f")
                                                         for v in levels) + " |")
    lines += ["", "The targets, judged from these rows:", ""]
    for target in targets:
        what, verdict = judge_target(flown, target)
        lines.append(f"- {target.text}: measured {what}: **{verdict}**")
    return "\n".join(lines) + "\n"


# -- the moving-platform block -----------------------------------------------------------------------------
# The recorded run of scenes/campaigns/moving.toml (``harness docs --record-moving RUN_DIR`` into
# reports/baselines/moving/) per stack, carrier and condition, and its targets judged from its rows.
# Speeds are the carrier's at the start (m/s), sea states WMO code 3700, relative touchdown speeds m/s.

MOVING_CAMPAIGN = "moving"
MOVING_COLUMNS = ("episode_id", "site", "detector", "estimator", "controller", "platform", "platform_speed_mps",
                  "sea_state", "illumination", "occlusion", "wind_speed_mps", "outcome", "reason", "success",
                  "verdict_reason", "landing_error_m", "relative_touchdown_mps", "carrier_speed_mps",
                  "detection_accuracy")
#: The stack its targets are for: our controller (it tracks the pad's velocity).
TARGET_CONTROLLER = "improved"
#: Chosen here, the moving-platform issue's bar: a target judged on fewer episodes is "not judged" (a
#: met on 6 proves little: 6/6 has a 95 % Wilson interval down to 61 %).
MIN_TARGET_EPISODES = 30


@dataclasses.dataclass(frozen=True)
class MovingTarget:
    """One of the moving-platform targets: the improved stack's success at least
    ``minimum`` over its episodes on ``platform`` whose ``column`` lies in
    [lo, hi]; judged on the measured rate, its Wilson interval beside it."""

    text: str
    platform: str
    column: str
    lo: float
    hi: float
    minimum: float


MOVING_TARGETS = (
    MovingTarget("truck at up to 5 m/s: on the pad >= 95 %", "truck", "platform_speed_mps", 0.0, 5.0, 0.95),
    MovingTarget("truck at 10 m/s: on the pad >= 90 %", "truck", "platform_speed_mps", 10.0, 10.0, 0.90),
    MovingTarget("ship at sea state 3: on the pad with a relative touchdown under 1 m/s >= 90 %", "ship",
                 "sea_state", 3.0, 3.0, 0.90),
)


def require_moving_columns(rows, path) -> None:
    _require_columns(rows, path, MOVING_COLUMNS, "moving campaign")


def record_moving(run_dir: Path, out_dir: Path, command: str | None = None) -> Path:
    """Copy a finished moving run's rows (MOVING_COLUMNS) into ``out_dir`` and write
    measured.json beside them; another campaign's run is refused before anything is written."""
    return _record_rows(run_dir, out_dir, command, (MOVING_CAMPAIGN,), "scenes/campaigns/moving.toml",
                        MOVING_COLUMNS, require_moving_columns)


def load_moving(folder: Path):
    """(rows DataFrame, measured dict) of the recorded moving run, checked for the columns needed."""
    return _load_recorded(folder, "episodes.csv",
                               "record a finished moving run with `harness docs --record-moving RUN_DIR`",
                               require_moving_columns)


def _moving_cell(rows) -> str:
    """``k/n (rate %)`` of a group's successes."""
    k, n = int(rows["success"].sum()), len(rows)
    return f"{k}/{n} ({_pct(k / n, 0)})" if n else "-"


def judge_moving_target(flown, target: MovingTarget) -> tuple[str, str]:
    sel = flown[(flown["controller"] == TARGET_CONTROLLER) & (flown["platform"] == target.platform)]
    x = sel[target.column].astype(float)
    sel = sel[(x >= target.lo - 1e-9) & (x <= target.hi + 1e-9)]
    if not len(sel):
        return "no episode", "not measured by this run"
    return _judged_rate(int(sel["success"].sum()), len(sel), target.minimum)


def _judged_rate(k: int, n: int, minimum: float) -> tuple[str, str]:
    """(``k/n (rate, Wilson interval)``, its verdict against ``minimum``): "not judged" below
    MIN_TARGET_EPISODES episodes."""
    lo, hi = _wilson(k, n)
    measured = f"{k}/{n} ({_pct(k / n)}, 95 % interval {_pct(lo)}-{_pct(hi)})"
    if n < MIN_TARGET_EPISODES:
        return measured, f"not judged (fewer than {MIN_TARGET_EPISODES} episodes)"
    return measured, "met" if k / n >= minimum else "NOT met"


def render_moving_targets(rows, measured: dict) -> str:
    """The README's short form: provenance and its targets judged (render_moving has the tables)."""
    flown = _flown(rows)
    lines = [f"{_provenance(measured, 'moving/measured.json')}; {len(rows)} episodes. The improved stack against "
             "its targets:", ""]
    for t in MOVING_TARGETS:
        what, verdict = judge_moving_target(flown, t)
        lines.append(f"- {t.text}: measured {what}: **{verdict}**")
    return "\n".join(lines) + "\n"


def render_moving(rows, measured: dict) -> str:
    """The block: provenance, success per stack x carrier condition, failures by kind, the targets."""
    flown = _flown(rows)
    lines = [f"The moving-platform campaign (`{measured.get('spec', 'scenes/campaigns/moving.toml')}`: {len(rows)} "
             f"episodes{', ' + measured['conditions'] if measured.get('conditions') else ''}). "
             f"{_provenance(measured, 'moving/measured.json')}. A success is at rest on the pad, judged on the "
             "carrier, with a touchdown under 1 m/s relative to it.", ""]
    for kind, column, label in (("truck", "platform_speed_mps", "truck speed, m/s"),
                                ("ship", "sea_state", "sea state (WMO)")):
        sub = flown[flown["platform"] == kind]
        if not len(sub):
            continue
        values = sorted(sub[column].astype(float).unique())
        lines += [f"| {label} | " + " | ".join(f"{v:g}" for v in values) + " | failures: off pad / crashed / "
                  "target lost / other | mean relative touchdown, m/s |",
                  "|---|" + "---|" * (len(values) + 2)]
        for ctl, g in sub.groupby("controller", sort=True):
            c = _outcome_counts(g)
            rel = g["relative_touchdown_mps"].astype(float)
            lines.append(f"| {ctl} | " + " | ".join(_moving_cell(g[g[column].astype(float) == v]) for v in values)
                         + f" | {c['off pad']} / {c['crashed/tipped']} / {c['target lost']} / {c['other failure']} "
                         f"| {_num(rel.mean() if rel.notna().any() else math.nan, '.2f')} |")
        lines.append("")
    lines += ["The targets (the improved stack), judged from these rows:", ""]
    for t in MOVING_TARGETS:
        what, verdict = judge_moving_target(flown, t)
        lines.append(f"- {t.text}: measured {what}: **{verdict}**")
    return "\n".join(lines) + "\n"


# -- the obstacles block ----------------------------------------------------------------------------------------
# The recorded run of scenes/campaigns/obstacles.toml (``harness docs --record-obstacles RUN_DIR`` into
# reports/baselines/obstacles/): success and clearance per stack, clear pad and blocked, and the targets.

OBSTACLES_CAMPAIGN = "obstacles"
OBSTACLES_COLUMNS = ("episode_id", "site", "detector", "estimator", "controller", "obstacle", "obstacle_on_pad",
                     "obstacle_distance_m", "obstacle_height_m", "illumination", "wind_speed_mps", "outcome",
                     "reason", "success", "verdict_reason", "pad_blocked", "obstacle_clearance_m",
                     "touchdown_clearance_m", "obstacle_nearest", "obstacle_hit", "landing_error_m",
                     "detection_accuracy")
#: Chosen here, the obstacle issue's bars: the share of the improved stack's episodes (judged on at least
#: MIN_TARGET_EPISODES) that meets each. A clear pad: at rest on it, nothing touched. A blocked pad: neither
#: at rest on the obstacle nor crashed (an abort, a hold, or a landing on a clear part of the pad).
OBSTACLE_TARGETS = (("obstacles 0.5 m or more from the pad's edge: on the pad with no contact >= 95 %", False, 0.95),
                    ("a blocked pad: neither landed on the obstacle nor crashed >= 95 %", True, 0.95))
#: The distance bands of the clear-pad table, m (the campaign's 0.5-3 m beyond the pad's edge).
OBSTACLE_BANDS_M = ((0.5, 1.0), (1.0, 2.0), (2.0, 3.0))


def require_obstacle_columns(rows, path) -> None:
    _require_columns(rows, path, OBSTACLES_COLUMNS, "obstacles campaign")


def record_obstacles(run_dir: Path, out_dir: Path, command: str | None = None) -> Path:
    """Copy a finished obstacles run's rows (OBSTACLES_COLUMNS) into ``out_dir`` with measured.json beside them."""
    return _record_rows(run_dir, out_dir, command, (OBSTACLES_CAMPAIGN,), "scenes/campaigns/obstacles.toml",
                        OBSTACLES_COLUMNS, require_obstacle_columns)


def load_obstacles(folder: Path):
    return _load_recorded(folder, "episodes.csv",
                          "record a finished obstacles run with `harness docs --record-obstacles RUN_DIR`",
                          require_obstacle_columns)


def _obstacle_target_hit(rows, blocked: bool):
    """Per episode, whether it meets its cell's bar (OBSTACLE_TARGETS)."""
    from harness.types import Outcome

    if blocked:
        return ~rows["outcome"].isin([Outcome.LANDED_ON_OBSTACLE, Outcome.CRASHED_OBSTACLE, Outcome.CRASHED])
    return (rows["outcome"] == Outcome.LANDED_ON_PAD) & (rows["obstacle_clearance_m"].astype(float) > 0.0)


def _obstacle_judged(rows, blocked: bool, minimum: float) -> tuple[str, str]:
    if not len(rows):
        return "no episode", "not measured by this run"
    return _judged_rate(int(_obstacle_target_hit(rows, blocked).sum()), len(rows), minimum)


def _obstacle_stack_line(ctl: str, g) -> str:
    """One stack's row: success, the ends that matter here, and the clearance (median, smallest)."""
    from harness.types import Outcome

    counts = [int((g["outcome"] == o).sum()) for o in (Outcome.CRASHED_OBSTACLE, Outcome.LANDED_ON_OBSTACLE,
                                                        Outcome.ABORTED, Outcome.TARGET_LOST)]
    clear = g["obstacle_clearance_m"].astype(float)
    return (f"| {ctl} | {_moving_cell(g)} | " + " / ".join(map(str, counts))
            + f" | {_num(clear.median(), '.2f')} | {_num(clear.min(), '.3f')} |")


def render_obstacles(rows, measured: dict) -> str:
    """The block: provenance, per stack and cell (clear, blocked) success, ends and clearance, the clear
    pad's success by distance band, and the targets."""
    flown = _flown(rows)
    blocked = _bool_col(flown, "pad_blocked")
    lines = [f"The obstacles campaign (`{measured.get('spec', 'scenes/campaigns/obstacles.toml')}`: {len(rows)} "
             f"episodes{', ' + measured['conditions'] if measured.get('conditions') else ''}). "
             f"{_provenance(measured, 'obstacles/measured.json')}. Clearance: the smallest distance between the "
             "airframe (rotor disks and body) and the obstacle over the flight, m.", ""]
    for label, sel in (("clear pad (obstacle 0.5-3 m beyond its edge)", ~blocked), ("blocked pad", blocked)):
        lines += [f"| {label} | success | hit / landed on it / aborted / target lost | median clearance | "
                  "smallest |", "|---|---|---|---|---|"]
        lines += [_obstacle_stack_line(ctl, g) for ctl, g in flown[sel].groupby("controller", sort=True)]
        lines.append("")
    clear = flown[~blocked]
    d = clear["obstacle_distance_m"].astype(float)
    lines += ["| clear pad, success by gap | " + " | ".join(f"{a:g}-{b:g} m" for a, b in OBSTACLE_BANDS_M) + " |",
              "|---|" + "---|" * len(OBSTACLE_BANDS_M)]
    for ctl, g in clear.groupby("controller", sort=True):
        dg = d[g.index]
        lines.append(f"| {ctl} | " + " | ".join(_moving_cell(g[(dg >= a) & (dg < b + 1e-9)])
                                             for a, b in OBSTACLE_BANDS_M) + " |")
    lines += ["", "The targets (the improved stack), judged from these rows:", ""]
    target = flown[flown["controller"] == TARGET_CONTROLLER]
    t_blocked = _bool_col(target, "pad_blocked")
    for text, is_blocked, minimum in OBSTACLE_TARGETS:
        what, verdict = _obstacle_judged(target[t_blocked == is_blocked], is_blocked, minimum)
        lines.append(f"- {text}: measured {what}: **{verdict}**")
    missing = int(flown["obstacle_clearance_m"].isna().sum())
    lines.append(f"- the smallest clearance reported for every episode: {len(flown) - missing} of {len(flown)}: "
                 f"**{'met' if not missing else 'NOT met'}**")
    return "\n".join(lines) + "\n"


# -- the external-stack block --------------------------------------------------------------------------------
# The recorded runs of scenes/campaigns/external.toml (the example stack in its own process, over MAVLink) and
# external_baseline.toml (the built-in ArUco stack at the same seed and parameters), ``harness docs
# --record-external RUN_DIR`` each, into reports/baselines/external/<campaign>/; paired by episode index.

EXTERNAL_RECORDED = {"external": "external/external", "external_baseline": "external/external_baseline"}
EXTERNAL_COLUMNS = ("episode_id", "index", "site", "detector", "estimator", "controller", "illumination",
                    "start_north_m", "start_east_m", "wind_speed_mps", "outcome", "reason", "success",
                    "landing_error_m", "landing_time_s", "touchdown_speed_mps", "landing_targets",
                    "landing_targets_ignored", "landing_target_error_m", "autopilot_modes")


def require_external_columns(rows, path) -> None:
    _require_columns(rows, path, EXTERNAL_COLUMNS, "external campaigns")


def record_external(run_dir: Path, baselines: Path, command: str | None = None) -> Path:
    """Record a finished run of external.toml or external_baseline.toml under ``baselines``."""
    campaign = _finished_run(Path(run_dir)).get("campaign")
    out = baselines / EXTERNAL_RECORDED.get(campaign, "external/external")
    return _record_rows(run_dir, out, command, tuple(EXTERNAL_RECORDED),
                        "scenes/campaigns/external.toml, external_baseline.toml", EXTERNAL_COLUMNS,
                        require_external_columns)


def load_external(baselines: Path) -> dict:
    """{campaign: (rows, measured)} of both recorded external runs."""
    hint = "record finished runs of external.toml and external_baseline.toml with `harness docs --record-external`"
    return {c: _load_recorded(baselines / sub, "episodes.csv", hint, require_external_columns)
            for c, sub in EXTERNAL_RECORDED.items()}


def render_external(recorded: dict) -> str:
    """The block: each run's provenance, success and landing figures, and the pairs' agreement with the exact
    two-sided test of the discordant pairs (scipy's binomial test)."""
    from harness.report.metrics import mcnemar_exact_p

    ext, ext_m = recorded["external"]
    base, base_m = recorded["external_baseline"]
    lines = [f"The example external stack (`scenes/campaigns/external.toml`): {_provenance(ext_m, 'external')}. "
             f"The built-in ArUco stack at the same seed and parameters (`external_baseline.toml`): "
             f"{_provenance(base_m, 'external_baseline')}.", "",
             "| stack | episodes | on the pad | landing error (m) | landing time (s) | LANDING_TARGET used / ignored "
             "| target error (m) |", "|---|---|---|---|---|---|---|"]
    for label, rows in (("`aruco_precland.py`, its own process, PX4 AUTO.PRECLAND", ext),
                        ("built-in `aruco` / `kalman` / `paper`", base)):
        landed = rows[rows["landing_error_m"].notna()]
        k, n = int(rows["success"].fillna(False).astype(bool).sum()), len(rows)
        used = rows["landing_targets"]
        targets = "-" if used.isna().all() else f"{int(used.sum())} / {int(rows['landing_targets_ignored'].sum())}"
        err = rows["landing_target_error_m"].astype(float)
        lines.append(f"| {label} | {n} | {k}/{n} ({_pct(k / n, 0)}) | {_num(landed['landing_error_m'].mean(), '.2f')} "
                     f"| {_num(landed['landing_time_s'].mean(), '.1f')} | {targets} "
                     f"| {_num(err.median(), '.2f') if err.notna().any() else '-'} |")
    pairs = ext.merge(base, on="index", suffixes=("_ext", "_base"))
    a, b = (pairs[f"success_{s}"].fillna(False).astype(bool) for s in ("ext", "base"))
    only_ext, only_base = int((a & ~b).sum()), int((b & ~a).sum())
    p = mcnemar_exact_p(only_ext, only_ext + only_base)
    lines += ["", "Landing error and time are means over landed episodes; the target error is the median over "
                  "episodes of each episode's median error of the targets the autopilot used, relative to the "
                  "vehicle, against the true pad's (`landing_target_error_m`).",
              "", f"Paired by episode ({len(pairs)} pairs, the same start, wind and light): both on the pad "
                  f"{int((a & b).sum())}, the external stack only {only_ext}, the built-in only {only_base} "
                  f"(exact two-sided test of the discordant pairs: p = {p:.2g})."]
    return "\n".join(lines) + "\n"


# -- README blocks -------------------------------------------------------------------------------------------

def render_constants(_sources=None) -> str:
    """The built-in stacks' constants, each with its default and where it comes
    from (the paper's, or chosen here and why), from the Options' own docs."""
    import dataclasses

    from harness.guidance.controller import ImprovedController, PaperController
    from harness.guidance.kalman import KalmanEstimator
    from harness.guidance.pad_track import PadTracker

    lines = ["Every constant of the built-in stack's filter and controllers, from their `Options` "
             "(`harness/guidance/`); a campaign overrides any of them in the stack's `options` table.", ""]
    for cls in (KalmanEstimator, PaperController, ImprovedController, PadTracker):
        lines += [f"`{cls.__name__}`:", "", "| option | default | meaning and origin |", "|---|---|---|"]
        for f in dataclasses.fields(cls.Options):
            doc = f.metadata.get("doc") or "chosen here (no reason recorded)"
            lines.append(f"| `{f.name}` | {f.default!r} | {doc} |")
        lines.append("")
    return "\n".join(lines)


RENDERERS = {
    "constants": render_constants,
    "bench": lambda s: render_bench(load_bench(s.bench_json)),
    "paper": lambda s: render_paper(*load_paper(s.paper_dir)),
    "paper-gnss-denied": lambda s: render_paper(*load_paper(s.paper_gnss_denied_dir)),
    "generalisation": lambda s: render_generalisation(*load_generalisation(s.generalisation_dir)),
    "generalisation-calm": lambda s: render_generalisation_calm(*load_generalisation(s.generalisation_calm_dir)),
    "detector": lambda s: render_detector(load_heldout(s.models)),
    "verify": lambda s: render_verify(load_verifications(s.baselines)),
    "moving": lambda s: render_moving(*load_moving(s.baselines / "moving")),
    "moving-targets": lambda s: render_moving_targets(*load_moving(s.baselines / "moving")),
    "external": lambda s: render_external(load_external(s.baselines)),
    "obstacles": lambda s: render_obstacles(*load_obstacles(s.baselines / "obstacles")),
    "pem": lambda s: _pem_checks(s.models),
}
RENDERERS.update(guide.RENDERERS)


def _pem_checks(models: Path) -> str:
    """The perception error models' checks (harness.perception.pem.report), from ``models/stage2/*.pem-check.json``."""
    from harness.perception.pem.report import render_checks

    return render_checks(models)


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
    _readme_text(sources)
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


def _readme_text(sources: Sources) -> str:
    if not sources.readme.is_file():
        raise HarnessError(f"{sources.readme}: missing")
    text = sources.readme.read_text()
    if not readme_blocks(text):
        raise HarnessError(f"{sources.readme}: no <!-- generated: NAME --> blocks")
    return text


# -- recording a paper run -----------------------------------------------------------------------------------


def _finished_run(run_dir: Path) -> dict:
    """The run's manifest, after checking that every episode is stored and the summary written."""
    manifest = _read_json(run_dir / "manifest.json", "not a campaign run directory")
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
    if rows_path.is_file():  # the rows `harness docs --verify` compares a re-flown sample with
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


# -- the command ---------------------------------------------------------------------------------------------


# -- verifying a recording on this machine ------------------------------------------------------------------


def recorded_folders() -> dict[str, str]:
    """The recorded campaigns ``--verify`` can fly again, and where each is kept under the baselines:
    the CI gate's baseline file, the generalisation runs, the paper runs (those recorded with their rows)."""
    return {"ci": "ci.toml", **GEN_RECORDED, **{k.replace("_", "-"): v for k, v in PAPER_RECORDED.items()}}


def verify_path(baselines: Path, name: str, other_numerics: bool) -> Path:
    """Where ``--verify NAME --save`` keeps its result (the ``verify`` block reads them)."""
    return baselines / "verify" / (f"{name}.other-numerics.json" if other_numerics else f"{name}.json")


def load_verifications(baselines: Path) -> list[dict]:
    folder = baselines / "verify"
    out = []
    for p in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        out.append(_read_json(p, "a verification"))
    return out


def render_verify(results: list[dict]) -> str:
    """The verify block: per saved ``harness docs --verify`` run, how many of
    the re-flown rows were identical and how many verdicts flipped."""
    if not results:
        return ("No recording has been flown again yet: `harness docs --verify NAME --sample K --save` writes "
                "reports/baselines/verify/NAME.json.\n")
    lines = ["Recorded episodes flown again from the same spec and seeds (`harness docs --verify NAME --sample K`; "
             "rows compare outcome, verdict and metrics bit for bit; a verdict flip is a success lost or gained, "
             "with the exact paired test of the flips):", "",
             "| campaign | flown again | on | identical rows | outcomes flipped | verdicts flipped (p) | "
             "success, recorded -> now | largest landing-error change |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        m = r["measured"]
        on = machine_text({"cpu_model": r["cpu_model"], "cpus": r["cpus"], "numeric_platform": r["platform"]})
        if r["other_numerics"]:
            on += " under other numerics (" + " ".join(f"`{k}={v}`" for k, v in r["other_numerics"].items()) + ")"
        elif r["same_platform"]:
            on += " (the recording's numeric platform)"
        moved = r["largest_moves"].get("landing_error_m")
        lines.append(
            f"| {r['campaign']} | {r['sample']} of {r['recorded_episodes']}, {m['date']}, commit {_commit(m)} | {on} "
            f"| {r['identical']}/{r['sample']} | {r['outcome_flips']} | {r['success_flips']} (p = {r['mcnemar_p']:.2g}) "
            f"| {r['sample_successes_then']} -> {r['sample_successes_now']} | "
            f"{'-' if moved is None else f'{moved:.3f} m'} |")
    lines.append("")
    other = [r for r in results if not r["same_platform"]]
    if other:
        moved = [r["largest_moves"].get("landing_error_m", 0.0) for r in other]
        n = sum(r["sample"] for r in other)
        lines += [f"Off the recording's numeric platform ({len(other)} of these runs), {sum(r['identical'] for r in other)} "
                  f"of {n} re-flown rows were identical, {sum(r['outcome_flips'] for r in other)} outcomes and "
                  f"{sum(r['success_flips'] for r in other)} verdicts flipped, and a landing moved by up to "
                  f"{max(moved):.2f} m" + (": the verdicts held where the bits did not." if not any(
                      r["success_flips"] for r in other) else ": figures near a verdict's edge move with the CPU."),
                  ""]
    return "\n".join(lines) + "\n"


@click.command("docs")
@click.option("--check", is_flag=True, help="Exit 1 naming each generated block that differs from its measurement.")
@click.option("--write", is_flag=True, help="Regenerate the README's blocks and models/MODEL_CARD.md in place.")
@click.option("--record-paper", "record_run", type=click.Path(file_okay=False, exists=True), default=None,
              metavar="RUN_DIR", help="Record a finished paper campaign run under BASELINES/paper/.")
@click.option("--record-generalisation", "record_gen", type=click.Path(file_okay=False, exists=True), default=None,
              metavar="RUN_DIR", help="Record a finished generalisation (or generalisation-calm) campaign run under "
              "BASELINES/generalisation/ (generalisation_calm/).")
@click.option("--record-moving", "record_mov", type=click.Path(file_okay=False, exists=True), default=None,
              metavar="RUN_DIR", help="Record a finished moving-platform campaign run under BASELINES/moving/.")
@click.option("--record-external", "record_ext", type=click.Path(file_okay=False, exists=True), default=None,
              metavar="RUN_DIR", help="Record a finished run of external.toml or external_baseline.toml under "
              "BASELINES/external/.")
@click.option("--record-obstacles", "record_obs", type=click.Path(file_okay=False, exists=True), default=None,
              metavar="RUN_DIR", help="Record a finished obstacles campaign run under BASELINES/obstacles/.")
@click.option("--command", "run_command", default=None,
              help="With --record-paper or --record-generalisation: the command that made the run "
                   "[default: harness campaign SPEC].")
@click.option("--verify", "verify_name", default=None, metavar="NAME",
              help="Fly a sample of recorded campaign NAME (ci, generalisation, ...) again and report how many rows "
                   "match exactly, how many outcomes flip, and the sample's success against the recording's.")
@click.option("--sample", type=click.IntRange(1), default=10, show_default=True,
              help="With --verify: how many recorded episodes to fly (drawn from the root seed's 'verify' stream).")
@click.option("--other-numerics", is_flag=True,
              help="With --verify: fly them under other machine code on this CPU (harness/numerics.py), the "
                   "stand-in for a second CPU.")
@click.option("--workers", type=click.IntRange(1), default=None, help="With --verify: worker processes.")
@click.option("--save", is_flag=True, help="With --verify: keep the result under BASELINES/verify/ (the verify block).")
@click.option("--readme", type=click.Path(dir_okay=False), default=str(Sources.readme), show_default=True)
@click.option("--baselines", type=click.Path(file_okay=False), default=str(Sources.baselines), show_default=True)
@click.option("--models", type=click.Path(file_okay=False), default=str(Sources.models), show_default=True)
@click.option("--guide", type=click.Path(file_okay=False), default=str(Sources.guide), show_default=True,
              help="the user's guide (MkDocs pages), whose generated blocks are kept too")
def docs_cmd(check, write, record_run, record_gen, record_mov, record_ext, record_obs, run_command, verify_name,
             sample, other_numerics, workers, save, readme, baselines, models, guide):
    """The README's figures and the model card, generated from committed measurements."""
    if sum(map(bool, (check, write, record_run, record_gen, record_mov, record_ext, record_obs, verify_name))) > 1:
        raise click.UsageError("give one of --check, --write, --record-paper, --record-generalisation, "
                               "--record-moving, --record-external, --record-obstacles, --verify")
    sources = Sources(Path(readme), Path(baselines), Path(models), Path(guide))
    if verify_name:
        from harness.bench_all import measurement_metadata
        from harness.campaign.executors import default_workers
        from harness.report.verify import format_verify, load_recorded, verify

        rec = load_recorded(verify_name, sources.baselines, recorded_folders())  # an unknown name stops here
        command = f"harness docs --verify {verify_name} --sample {sample}" + \
            (" --other-numerics" if other_numerics else "")
        result = verify(rec, sample, workers or default_workers(), other_numerics)
        click.echo(format_verify(result))
        if save:
            result["measured"] = measurement_metadata(command)
            out = verify_path(sources.baselines, verify_name, other_numerics)
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(result, indent=1) + "\n")
            click.echo(f"wrote {out}")
        if result["same_platform"] and result["identical"] < result["sample"]:  # a failed check, as regress's
            click.echo(f"error: {result['sample'] - result['identical']} of {result['sample']} rows differ on the "
                       "recording's own numeric platform, where they replay bit for bit", err=True)
            click.get_current_context().exit(1)
        return
    if record_run:
        campaign = _finished_run(Path(record_run)).get("campaign")
        out = sources.baselines / PAPER_RECORDED[campaign] if campaign in PAPER_RECORDED else sources.paper_dir
        click.echo(f"wrote {record_paper(Path(record_run), out, run_command)}")
    elif record_gen:
        campaign = _finished_run(Path(record_gen)).get("campaign")
        out = sources.recorded_dir(campaign) if campaign in GEN_RECORDED else sources.generalisation_dir
        click.echo(f"wrote {record_generalisation(Path(record_gen), out, run_command)}")
    elif record_mov:
        click.echo(f"wrote {record_moving(Path(record_mov), sources.baselines / 'moving', run_command)}")
    elif record_ext:
        click.echo(f"wrote {record_external(Path(record_ext), sources.baselines, run_command)}")
    elif record_obs:
        click.echo(f"wrote {record_obstacles(Path(record_obs), sources.baselines / 'obstacles', run_command)}")
    elif write:
        changed = write_documents(sources)
        click.echo("regenerated: " + (", ".join(changed) if changed else "nothing (all up to date)"))
    elif check:
        stale = stale_documents(sources)
        if stale:
            for s in stale:
                click.echo(f"differs from its measurement: {s} (run `harness docs --write`)", err=True)
            click.get_current_context().exit(1)
        click.echo("docs agree with their measurements")
    else:
        text = _readme_text(sources)
        for name, body in render_blocks(sources, readme_blocks(text)).items():
            click.echo(f"<!-- generated: {name} -->\n{body}<!-- /generated -->")
