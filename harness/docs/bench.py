"""The ``bench`` block: the speed figures of ``reports/baselines/bench.json``
(written by ``harness bench all --json --out reports/baselines/bench.json``),
each beside the baseline timed in the same run, and the speed targets judged
from them.

Machines of one kind differ in speed more than the physics does, so every
figure is printed with its baseline and every target but the detector's is a
ratio to one.
"""

from __future__ import annotations

from pathlib import Path

from harness.docs.fmt import num, read_json
from harness.errors import HarnessError
from harness.measured import provenance_sentence as _provenance

BENCH_KEYS = {
    "dynamics": ("real_time_factor", "steps_per_s", "physics_hz", "baseline_real_time_factor"),
    "render": ("ms_per_frame", "width_px", "height_px", "configs"),
    "detector": ("ms_per_frame", "threads", "baseline_ms_per_frame"),
    "episode": ("oracle_real_time_factor", "full_real_time_factor", "perception_slowdown"),
    "campaign": ("episodes_per_min_1_worker", "episodes_per_min_2_workers", "speedup_2_workers"),
}


def load_bench(path: Path) -> dict:
    """bench.json, checked to hold every bench with the keys the README uses."""
    doc = read_json(path, "write it with `harness bench all --json --out reports/baselines/bench.json`")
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
    ref = f"torchvision mobilenet-v3-320 Faster R-CNN: {num(det.get('baseline_ms_per_frame'), '.1f')} ms"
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
        lines.append(f"| {name} | {num(oracle.get(name), '.3f')} | {num(full.get(name), '.3f')} |")
    if ep.get("full_real_time_factor_at_detect_10ms") is not None:
        lines += ["", f"Full perception without the detector: {ep['full_real_time_factor_without_detector']:.2f}x "
                  f"real time; with a {ep.get('projected_detect_ms', 10.0):g} ms detector: "
                  f"{ep['full_real_time_factor_at_detect_10ms']:.2f}x (projected)."]
    return lines


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"bench": lambda s: render_bench(load_bench(s.bench_json))}
