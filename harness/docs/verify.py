"""The ``verify`` block, and where ``harness docs verify NAME --save`` keeps
its results: per saved re-flight of a recorded campaign, how many of the
re-flown rows were identical and how many verdicts flipped, on which machine
and numeric platform.

The flying and the comparing are harness.report.verify's; this module says
which recordings can be flown again (recorded_folders) and renders what was
saved under ``reports/baselines/verify/``.
"""

from __future__ import annotations

from pathlib import Path

from harness.docs.fmt import read_json
from harness.docs.generalisation import GEN_RECORDED
from harness.docs.paper import PAPER_RECORDED
from harness.measured import commit_text as _commit
from harness.measured import machine_text


def recorded_folders() -> dict[str, str]:
    """The recorded campaigns ``harness docs verify`` can fly again, and where each is kept under the baselines:
    the CI gate's baseline file, the generalisation runs, the paper runs (those recorded with their rows)."""
    return {"ci": "ci.toml", **GEN_RECORDED, **{k.replace("_", "-"): v for k, v in PAPER_RECORDED.items()}}


def verify_path(baselines: Path, name: str, other_numerics: bool) -> Path:
    """Where ``harness docs verify NAME --save`` keeps its result (the ``verify`` block reads them)."""
    return baselines / "verify" / (f"{name}.other-numerics.json" if other_numerics else f"{name}.json")


def load_verifications(baselines: Path) -> list[dict]:
    folder = baselines / "verify"
    out = []
    for p in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        out.append(read_json(p, "a verification"))
    return out


def render_verify(results: list[dict]) -> str:
    """The verify block: per saved ``harness docs verify`` run, how many of
    the re-flown rows were identical and how many verdicts flipped."""
    if not results:
        return ("No recording has been flown again yet: `harness docs verify NAME --sample K --save` writes "
                "reports/baselines/verify/NAME.json.\n")
    lines = ["Recorded episodes flown again from the same spec and seeds (`harness docs verify NAME --sample K`; "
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


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"verify": lambda s: render_verify(load_verifications(s.baselines))}
