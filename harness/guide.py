"""The user's guide (``docs/``, built by MkDocs): its reference pages,
generated from the code, never typed.

Each reference page holds one generated block (``<!-- generated: NAME -->``,
harness.docs.engine), which ``harness docs write`` fills and ``harness docs
check`` (run by the test suite) compares, like the README's measurement
blocks:

- ``ref-parameters``: every campaign parameter, from harness.campaign.params
  (the table ``--explain`` reads), and every ``[campaign]`` key;
- ``ref-cli``: every command and option, from the click commands themselves;
- ``ref-columns``: every row column (harness.episode.result: kind, unit,
  meaning) and every telemetry column (harness.episode.telemetry.SCHEMA);
- ``ref-data``: every shipped site and campaign, with its description;
- ``ref-sea``: the ship's deck motion per sea state;
- ``ref-camera-json``: every key of the camera JSON an external stack is given.
"""

from __future__ import annotations

import re
from pathlib import Path

from harness import paths


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def render_parameters(_sources=None) -> str:
    """The campaign keys and parameters, as tables."""
    from harness.campaign.explain import _limits
    from harness.campaign.params import PARAMS, aliases
    from harness.campaign.spec import CampaignFields

    lines = ["| `[campaign]` key | limits | doc |", "|---|---|---|"]
    for key, info in CampaignFields.model_fields.items():
        lines.append(f"| `{key}` | {_cell(_limits(info) or '-')} | {_cell(info.description or '')} |")
    lines += ["", "| `[campaign.params]` name | unit | range | default | doc |", "|---|---|---|---|---|"]
    for name, p in PARAMS.items():
        same = aliases(name)
        also = f". The same field as {', '.join(f'`{a}`' for a in same)}: a campaign gives one of them." if same else ""
        lines.append(f"| `{name}` | {_cell(p.unit)} | {_cell(p.range_text)} | {_cell(p.default_text)} | "
                     f"{_cell(p.doc)}{also} |")
    return "\n".join(lines) + "\n"


def _option_extras(p) -> str:
    """What ``--help`` adds to an option's help: its choices, its default
    (where it has one and its help does not already give it), required."""
    import click

    out = ""
    if isinstance(p.type, click.Choice) and "|" not in (p.help or ""):
        out += " [" + " | ".join(map(str, p.type.choices)) + "]"
    has_default = not (p.is_flag or p.default in (None, False, ()) or "UNSET" in repr(p.default)
                       or callable(p.default))
    if has_default and "[default:" not in (p.help or ""):
        out += f" [default: {_default_text(p)}]"
    if p.required:
        out += " [required]"
    return out


def _default_text(p) -> str:
    """An option's default as it reads on any machine: a path under the
    shipped data relative to it, a count of CPUs as words."""
    import os

    if p.name == "workers" and p.default == os.cpu_count():
        return "the number of CPUs"
    text = str(p.default)
    root = str(paths.SHIPPED_ROOT.resolve())
    return text.replace(root + os.sep, "").replace(root, ".")


def _command_rows(name: str, cmd) -> list[str]:
    import click

    out = [f"### `harness {name}`", "", _cell((cmd.help or "").strip().split("\n\n")[0]), ""]
    params = [p for p in cmd.params if not getattr(p, "hidden", False)]
    if params:
        out += ["| argument or option | help |", "|---|---|"]
        for p in params:
            if isinstance(p, click.Argument):
                out.append(f"| `{p.human_readable_name}` | argument |")
            else:
                flags = ", ".join(f"`{o}`" for o in p.opts + p.secondary_opts)
                out.append(f"| {flags} | {_cell((p.help or '') + _option_extras(p))} |")
        out.append("")
    return out


def render_cli(_sources=None) -> str:
    """Every command and option, from the click commands (imported here,
    which `harness --help` itself never does)."""
    import importlib

    import click

    from harness.cli import BENCH_COMMANDS, COMMANDS

    def load(target: str):
        mod, attr = target.split(":")
        return getattr(importlib.import_module(mod), attr)

    lines: list[str] = []
    for name, (target, _) in COMMANDS.items():
        cmd = load(target)
        if isinstance(cmd, click.Group):
            if any(not getattr(p, "hidden", False) for p in cmd.params):  # a group that runs alone too (docs)
                lines += _command_rows(name, cmd)
            for sub, subcmd in cmd.commands.items():
                lines += _command_rows(f"{name} {sub}", subcmd)
        else:
            lines += _command_rows(name, cmd)
    for name, (target, _) in BENCH_COMMANDS.items():
        lines += _command_rows(f"bench {name}", load(target))
    return "\n".join(lines)


#: The meaning of each row column that is not a campaign parameter (those
#: carry their parameter's doc), with its unit where its name does not say it.
ROW_DOCS = {
    "episode_id": "ROOTSEED-INDEX: what `harness run --from RUN --episode ID` replays",
    "index": "the episode's index in its campaign", "root_seed": "the campaign's root seed",
    "site": "the landing site", "detector": "the detector's name or import path",
    "estimator": "the estimator's name or import path", "controller": "the controller's name or import path",
    "outcome": "LANDED_ON_PAD, LANDED_OFF_PAD, CRASHED, TARGET_LOST, TIMEOUT, FLEW_AWAY, STACK_ERROR or HARNESS_ERROR",
    "reason": "what ended the episode, in words", "success": "landed on the pad within the campaign's success criteria",
    "verdict_reason": "why the verdict is what it is", "landing_error_m": "horizontal distance of the CG at rest from the pad centre, m",
    "landing_error_north_m": "its north part, m", "landing_error_east_m": "its east part, m",
    "on_pad": "the CG at rest over the pad's footprint", "pad_margin_m": "distance from the CG to the pad's nearest edge (negative: off), m",
    "heading_error_rad": "heading at rest against the pad's nearest axis, rad",
    "touchdown_speed_mps": "vertical speed at first skid contact (relative to a moving carrier's deck), m/s", "mean_descent_speed_mps": "mean descent speed, m/s",
    "landing_time_s": "time from the start to rest, s", "rest_height_m": "height of what the skids rest on, m",
    "relative_touchdown_mps": "speed at first contact relative to the surface touched (on a moving carrier, its pad "
                              "point), all three axes, m/s",
    "carrier_speed_mps": "the moving carrier's speed over the ground at touchdown, m/s (none on the ground)",
    "deck_roll_deg": "the carrier's roll at touchdown, deg (a ship's deck; 0 on a truck)",
    "deck_pitch_deg": "the carrier's pitch at touchdown, deg",
    "pad_blocked": "an obstacle's footprint covers part of the pad, so aborting is right (none without obstacles)",
    "obstacle_clearance_m": "the smallest distance between the airframe (rotor disks and body) and any obstacle "
                            "over the flight, m; <= 0 is a touch (none without obstacles)",
    "touchdown_clearance_m": "the airframe's clearance to the obstacles at the first skid contact, m",
    "obstacle_nearest": "the obstacle the smallest clearance was to",
    "obstacle_hit": "the obstacle the airframe touched in flight ('' for none)",
    "landing_targets": "an external stack's LANDING_TARGET messages its autopilot used (none in-process)",
    "landing_targets_ignored": "its LANDING_TARGET messages the autopilot ignored (a frame or form it does not "
                               "take, as PX4 or ArduPilot would)",
    "landing_target_error_m": "median horizontal error of the targets it used, relative to the vehicle, against "
                              "the true pad's at the frame's capture, m (the harness's measure, from the truth)",
    "mavlink_ignored": "its setpoints and commands the autopilot ignored (a frame, mask or command it does not take), "
                       "and MAVLink from any sender but the stack (another address, port or system id)",
    "autopilot_modes": "the external stack's autopilot modes in order (hold>offboard>land, ...)",
    "detection_accuracy": "share of frames with the pad visible whose best box has IoU >= 0.5",
    "detection_accuracy_paper": "the paper's accuracy: every frame, a false detection counting against",
    "false_detections": "detections where no pad was in view, or off it", "frames": "camera frames of the episode",
    "frames_visible": "frames with at least 30 % of the pad visible", "frames_dropped": "frames dropped while the detector was busy",
    "detections_lost": "frames without a detection while the pad was visible",
    "est_age_p95_s": "95th percentile of the estimate's age, s", "est_age_max_s": "largest age of the estimate, s",
    "est_error_p95_px": "95th percentile of the estimate's centre error, px",
    "nav_pos_err_rms_m": "RMS horizontal position error of the navigation estimate, m",
    "nav_vel_err_rms_mps": "RMS velocity error of the navigation estimate, m/s",
    "nav_alt_err_rms_m": "RMS height error of the navigation estimate, m",
    "nav_heading_err_rms_deg": "RMS heading error of the navigation estimate, deg",
    "mean_frame_ms": "mean wall time of the detector per frame on this machine, ms (a timing column)",
    "cpu_percent": "CPU use of the episode (a timing column)", "sim_time_s": "simulated time flown, s",
    "wall_time_s": "wall time of the episode (a timing column)", "version": "the harness version",
    "config_hash": "hash of the episode's spec", "spec_json": "the whole EpisodeSpec: the row replays from it",
    "traceback": "the stack's or the harness's traceback, where one raised", "host": "the machine (a timing column)",
}


def render_columns(_sources=None) -> str:
    """Every row column and every telemetry column."""
    from harness.campaign.params import PARAMS
    from harness.episode.result import COLUMNS, KINDS, PARAM_COLUMNS
    from harness.episode.telemetry import SCHEMA

    lines = ["| row column | kind | meaning |", "|---|---|---|"]
    for c in COLUMNS:
        doc = ROW_DOCS.get(c) or (f"campaign parameter `{PARAM_COLUMNS[c]}`: {PARAMS[PARAM_COLUMNS[c]].doc}"
                                  f" [{PARAMS[PARAM_COLUMNS[c]].unit}]" if c in PARAM_COLUMNS else "")
        if not doc:
            raise KeyError(f"row column {c!r} has no meaning in harness.guide.ROW_DOCS")
        lines.append(f"| `{c}` | {KINDS[c].__name__} | {_cell(doc)} |")
    lines += ["", "| telemetry column | unit | type | meaning |", "|---|---|---|---|"]
    for col in SCHEMA:
        lines.append(f"| `{col.name}` | {_cell(col.unit)} | {col.dtype} | {_cell(col.doc)} |")
    return "\n".join(lines) + "\n"


def render_data(_sources=None) -> str:
    """Every shipped site and campaign (the shipped folders, not HARNESS_PATH's)."""
    from harness.camera.site import load_site
    from harness.config import read_toml

    lines = ["| site | description |", "|---|---|"]
    for p in sorted(paths.SHIPPED_SCENES.glob("*.toml")):
        lines.append(f"| `{p.stem}` | {_cell(load_site(str(p)).description)} |")
    lines += ["", "| campaign | what it is (its file's first comment) |", "|---|---|"]
    for p in sorted((paths.SHIPPED_SCENES / "campaigns").glob("*.toml")):
        lines.append(f"| `{p.stem}` | {_cell(_first_comment(p))} |")
        read_toml(p)  # a shipped campaign that does not parse fails here
    return "\n".join(lines) + "\n"


def _first_comment(path: Path) -> str:
    """The file's leading comment block, joined into one sentence."""
    out = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        out.append(line.lstrip("#").strip())
    return re.sub(r"\s+", " ", " ".join(out)).strip() or "-"


def render_sea(_sources=None) -> str:
    """The ship's deck motion per sea state (harness.dynamics.platform_motion.response_table): the
    sea's significant height and peak period, and the vessel's significant amplitudes."""
    from harness.dynamics.platform_motion import PATROL_VESSEL, WMO_3700_BANDS_M, response_table

    v = PATROL_VESSEL
    lines = [f"The {v.length_m:g} m vessel (beam {v.beam_m:g} m; natural periods heave {v.heave_period_s:g} s, roll "
             f"{v.roll_period_s:g} s, pitch {v.pitch_period_s:g} s; the pad {v.pad_aft_m:g} m aft) at zero speed in "
             "head seas: significant amplitudes (twice the standard deviation); \"pad\" is the pad's vertical motion.",
             "", "| sea state | WMO 3700 band, m | Hs, m | Tp, s | heave, m | roll, deg | pitch, deg | pad, m |",
             "|---|---|---|---|---|---|---|---|"]
    for r in response_table():
        lo, hi = WMO_3700_BANDS_M[r["sea_state"]]
        lines.append(f"| {r['sea_state']} | {lo:g}-{hi:g} | {r['hs_m']:.3f} | {r['tp_s']:.2f} | {float(r['heave_m']):.3f} "
                     f"| {r['roll_deg']:.2f} | {r['pitch_deg']:.2f} | {float(r['pad_m']):.3f} |")
    return "\n".join(lines) + "\n"


def render_camera_json(_sources=None) -> str:
    """The camera JSON an external stack is given (harness.external.video.CAMERA_INFO_FIELDS)."""
    from harness.external.video import CAMERA_INFO_FIELDS

    lines = ["| key | type | unit | meaning |", "|---|---|---|---|"]
    for key, (kind, unit, meaning) in CAMERA_INFO_FIELDS.items():
        lines.append(f"| `{key}` | {kind} | {unit} | {_cell(meaning)} |")
    return "\n".join(lines) + "\n"


RENDERERS = {"ref-parameters": render_parameters, "ref-cli": render_cli, "ref-columns": render_columns,
             "ref-data": render_data, "ref-sea": render_sea, "ref-camera-json": render_camera_json}
