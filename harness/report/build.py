"""Write a run's report from its stored rows: report.html, episodes.csv, summary CSVs.

``write_report(run_dir)`` reads RUN_DIR/rows (harness.campaign.store), merges
them into episodes.parquet / episodes.csv, writes summary.csv (one row per
site x detector x estimator x controller: success rate (the verdict: at rest
on the pad) with a Wilson 95% interval and the exact 95% upper bound of the
failure probability, landing error mean / median / p95 / CEP50 in m, touchdown speed m/s,
landing time s, detection accuracy %, ms per frame, CPU %), table_ii.csv and
table_iii.csv (the paper's tables beside ours), and a self-contained
report.html: every figure is an inline base64 PNG, no external URL, so it
opens offline. Each failed episode is listed with the command that replays
it; a stack's own exception with its traceback.
"""

from __future__ import annotations

import base64
import html
import json
import math
import shlex
from pathlib import Path

import jinja2
import pandas as pd
from markupsafe import Markup

from harness.campaign.store import RunStore
from harness.errors import HarnessError
from harness.report import moving_plots, obstacle_plots, plots
from harness.report.metrics import (
    GROUP_KEYS,
    OUTCOME_COUNTS,
    failure_sentence,
    landing_target_counts,
    require_verdict,
    summarize,
    summary_table,
    with_stack_names,
)
from harness.report.paper import table_ii, table_iii
from harness.types import Outcome

MAX_FAILED_TRACKS = 8
#: Failed episodes whose camera frames are re-rendered into the report: the
#: first of each site first, so a run whose failures crowd at one site still
#: shows every failing site's frames (each strip renders four frames: a
#: fraction of a second, plus the site's scene once).
MAX_FAILED_STRIPS_PER_SITE = 2
MAX_FAILED_STRIPS = 8


def _fmt(v, digits: int = 3) -> str:
    if v is None or v is pd.NA:
        return "-"
    if isinstance(v, float):
        if math.isnan(v):
            return "-"
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)


#: Column headers of the page's tables where the CSV's name says less than it counts.
HEADER_LABELS = {"errors": "harness errors"}


def _table_html(df: pd.DataFrame, pct: tuple[str, ...] = ()) -> str:
    head = "".join(f"<th>{html.escape(HEADER_LABELS.get(str(c), str(c)))}</th>" for c in df.columns)
    body = []
    for _, r in df.iterrows():
        cells = []
        for c in df.columns:
            v = r[c]
            s = f"{100 * v:.1f}%" if c in pct and isinstance(v, float) and not math.isnan(v) else _fmt(v)
            cells.append(f"<td>{html.escape(s)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _param_columns(manifest: dict, df: pd.DataFrame, varied_only: bool) -> tuple[str, ...]:
    from harness.episode.result import COLUMN_OF

    params = (manifest.get("campaign_spec") or {}).get("params") or {}
    cols = []
    for name, dist in sorted(params.items()):
        col = COLUMN_OF.get(name, name)  # an alias shows in its field's column (distortion: distortion_k1)
        kind = dist.get("kind") if isinstance(dist, dict) else None
        if (kind != "fixed" if varied_only else kind == "grid") and kind and col in df.columns and col not in cols:
            cols.append(col)
    return tuple(cols)


def grid_columns(manifest: dict, df: pd.DataFrame) -> tuple[str, ...]:
    """The row columns of the campaign's grid parameters (its conditions: e.g.
    nav or latency_ms crossed with the stacks), so the summary keeps them apart."""
    return _param_columns(manifest, df, varied_only=False)


def varied_columns(manifest: dict, df: pd.DataFrame) -> tuple[str, ...]:
    """The row columns of every parameter the campaign varies (grid or drawn from a
    distribution): an episode's conditions, as a failed episode's line names them."""
    return _param_columns(manifest, df, varied_only=True)


def conditions_of(row, columns: tuple[str, ...]) -> str:
    """``illumination 4, occlusion 0.123, ...``: a row's values of ``columns``."""
    return ", ".join(f"{c} {_fmt(row[c])}" for c in columns)


def strip_rows(failed: pd.DataFrame, per_site: int = MAX_FAILED_STRIPS_PER_SITE,
               total: int = MAX_FAILED_STRIPS) -> pd.DataFrame:
    """The failed episodes to re-render frames of: the first ``per_site`` of each site, taken
    round by round (every site's first failure before any site's second), at most ``total``, in run order."""
    rank = failed.groupby("site", sort=False).cumcount()
    picked = rank[rank < per_site].sort_values(kind="stable").head(total).index
    return failed[failed.index.isin(picked)]


def _sentence(text: str) -> str:
    return text[:1].upper() + text[1:] + "."


def _criteria_text(manifest: dict) -> str:
    """The campaign's success criteria in words (from the manifest's spec)."""
    c = (manifest.get("campaign_spec") or {}).get("success")
    if c is None:
        from harness.config import to_dict
        from harness.verdict import SuccessCriteria

        c = to_dict(SuccessCriteria())
    parts = ["at rest on the pad" if c.get("on_pad", True) else "at rest anywhere (on_pad = false)",
             f"touchdown at most {c.get('max_touchdown_mps')} m/s"]
    if c.get("max_error_m") is not None:
        parts.append(f"landing error at most {c['max_error_m']} m")
    if c.get("max_heading_deg") is not None:
        parts.append(f"heading error at most {c['max_heading_deg']} deg")
    return "; ".join(parts)


def replay_command(run_dir: Path, episode_id: str) -> str:
    """The command that replays a stored episode, from any shell: with the
    PYTHONPATH its plug-ins were imported from (the manifest's plugin_paths)."""
    paths = _plugin_paths(str(run_dir))
    env = f"PYTHONPATH={shlex.quote(':'.join(paths))} " if paths else ""
    return f"{env}harness run --from {shlex.quote(str(run_dir))} --episode {shlex.quote(episode_id)}"


def _plugin_paths(run_dir: str) -> tuple[str, ...]:
    try:
        manifest = json.loads((Path(run_dir) / "manifest.json").read_text())
    except (OSError, ValueError):
        return ()
    return tuple(manifest.get("plugin_paths") or ())


TEMPLATE = jinja2.Template("""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>harness report: {{ name }}</title>
<style>
body { font-family: sans-serif; margin: 1.5em; color: #222; max-width: 1400px; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 13px; }
/* a wide table scrolls in its own box; the page never scrolls sideways (1280 px and up) */
table:not(.meta) { display: block; overflow-x: auto; max-width: 100%; }
.meta code { overflow-wrap: anywhere; }
th, td { border: 1px solid #bbb; padding: 3px 7px; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
code, pre { background: #f4f4f4; font-size: 12px; } pre { padding: 6px; overflow-x: auto; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.3em 0; }
.meta td, .verdict td { text-align: left; } .bad { color: #a00; }
</style></head><body>
<h1>Campaign report: {{ name }}</h1>
<h2 id="verdict">Verdict per landing stack</h2>
<table class="verdict"><thead><tr><th>landing stack</th><th>flown</th><th>successes (Wilson 95%)</th><th>failure probability, 95% upper bound</th><th>how it failed</th><th>failed episodes</th></tr></thead><tbody>
{% for v in verdicts %}<tr><td>{{ v.stack }}</td><td>{{ v.flown }}</td><td>{{ v.success }}</td><td>{{ v.bound }}</td><td{% if v.modes != "-" %} class="bad"{% endif %}>{{ v.modes }}</td><td>{% for e in v.failed %}<a href="#ep-{{ e }}">{{ e }}</a>{% if not loop.last %}, {% endif %}{% endfor %}{% if v.more %} and {{ v.more }} more{% endif %}{% if not v.failed %}-{% endif %}</td></tr>
{% endfor %}</tbody></table>
{% for w in stack_warnings %}<p class="bad">{{ w }}</p>
{% endfor %}<p>Each stack alone, never pooled with another. Success: at rest on the pad within the criteria ({{ criteria }}).
The bound: {% for s in bounds_by_stack %}{{ s }}{% if not loop.last %} {% endif %}{% endfor %}
Each failed episode's replay command is in <a href="#failed">Failed episodes</a>.</p>
<table class="meta">
<tr><td>run directory</td><td><code>{{ run_dir }}</code></td></tr>
<tr><td>episodes</td><td>{{ n_rows }} stored of {{ n_expected }}: {{ successes }} succeeded, {{ n_failed }} failed ({{ outcome_text }}){% if errors %}, <span class="bad">{{ errors }} harness errors (not counted)</span>{% endif %}</td></tr>
<tr><td>success criteria</td><td>{{ criteria }}</td></tr>
<tr><td>navigation</td><td>{{ navigation }}</td></tr>
<tr><td>processing latency</td><td{% if not latency_modelled %} class="bad"{% endif %}>{{ latency }}</td></tr>
<tr><td>root seed / campaign hash / version</td><td>{{ seed }} / {{ chash }} / {{ version }}</td></tr>
</table>
<h2>Summary per site and landing stack</h2>
<p><b>Success</b> = the vehicle came to rest upright on the pad (its CG over the pad's footprint) with the
touchdown and any further limits of the success criteria above. Every flown episode counts, including those
whose stack raised an exception (STACK_ERROR); only harness errors are kept out. The interval is Wilson's 95%;
<b>failure_rate_upper95</b> is the exact (Clopper-Pearson) one-sided 95% upper bound of the failure probability.
Error statistics over landed episodes (on or off the pad): horizontal distance of the CG at rest to the pad centre, m;
CEP50 is the radius about the mean touchdown point holding half the touchdowns.</p>
{{ summary_html }}
<p>Detection accuracy, two definitions: <b>detection_accuracy_pct</b> (IoU) over frames with the pad visible;
<b>detection_accuracy_paper_pct</b> (the paper's) over all frames, a frame without the pad correct only without a
detection (see Table II below for both in full).</p>
<h2>Table II equivalent: detection accuracy, frame time, CPU (our method: frcnn)</h2>
<p>Ours from this campaign beside the paper's Table II (dual-core i3-4010U, Gazebo).
"episodes" counts flown episodes; "harness errors" counts faults of the harness, listed at the end (a stack's
own exceptions are flown episodes, failed). Sites and methods this campaign did not fly are left out here (the
CSV files keep the paper's figures for them){% if not_flown %}: {{ not_flown }}{% endif %}. Two definitions of
detection accuracy: <b>accuracy_pct</b> (IoU) is the share of frames with the pad visible (at least 30% of it in
frame and unhidden) whose detection has IoU &ge; 0.5 with the true box; frames without the pad do not count.
<b>accuracy_paper_def_pct</b> (the paper's) is correct frames over all frames: a frame with the pad visible is
correct when the detection hits, a frame with no pad in view only when there is no detection, and a frame where
the pad is in view but mostly hidden or cut off (under 30%) when there is no detection or a hit; every false
detection therefore counts against it.</p>
{{ t2_html }}
<h2>Table III equivalent: comparison with GPS-based and fiducial landing</h2>
<p>Accuracy = mean landing error, m; landing speed = mean descent speed, m/s; time = landing time, s (landed episodes).</p>
{{ t3_html }}
<h2>Touchdown points</h2>
<img alt="touchdown scatter" src="data:image/png;base64,{{ img_scatter }}">
<h2>Landing error against illumination, wind and occlusion</h2>
<img alt="error against conditions" src="data:image/png;base64,{{ img_error }}">
<h2>Success-rate heatmap</h2>
<img alt="success heatmap" src="data:image/png;base64,{{ img_heat }}">
{% if search %}<h2>Failures found</h2>
<p>This run is a failure search (<code>harness search</code>, sampler <b>{{ search.sampler }}</b>, seed {{ search.seed }}):
{{ search.episodes }} episodes chosen adaptively to minimise the robustness margin (negative exactly when an episode
fails the success criteria), then {{ search.shrink_episodes }} episodes shrinking each distinct failure toward the
campaign's nominal values. <b>{{ search.failures_found }} failing episodes</b> ({{ search.rate }} of those flown;
{{ search.distinct_failures }} distinct), lowest margin {{ search.min_margin }}.
{% if search.random %}Random sampling of the same space with the same budget and seed
(<code>{{ search.random.run_dir }}</code>) found {{ search.random.failures_found }} in {{ search.random.episodes }}:
<b>{{ search.ratio_text }}</b>.{% endif %}
The rates elsewhere in this report are over these searched episodes, not a random sample of the campaign: they
estimate nothing about its failure probability.</p>
{% for f in search.shrunk %}<h3>{{ f.shrunk_id }}: {{ f.kind }} (shrunk from {{ f.episode_id }}{% if not f.complete %}; the shrink budget ran out{% endif %})</h3>
<p>Margin {{ f.margin }} found, {{ f.shrunk_margin }} shrunk, after {{ f.shrink_episodes }} shrinking episodes.
Replay: <code>{{ f.replay }}</code></p>
<table><thead><tr><th>parameter</th><th>nominal</th><th>found ({{ f.episode_id }})</th><th>shrunk ({{ f.shrunk_id }})</th><th>off nominal</th></tr></thead><tbody>
{% for p in f.params %}<tr><td>{{ p.name }}</td><td>{{ p.nominal }}</td><td>{{ p.found }}</td><td>{{ p.shrunk }}</td><td{% if p.changed %} class="bad"{% endif %}>{{ "yes" if p.changed else "no" }}</td></tr>
{% endfor %}</tbody></table>
{% if f.jpg %}<p>Camera frames re-rendered from its telemetry, truth green, detection red, estimate yellow:<br>
<img alt="frames of {{ f.shrunk_id }}" src="data:image/jpeg;base64,{{ f.jpg }}"></p>
{% else %}<p>No frames: {{ f.no_frames }}.</p>{% endif %}
{% endfor %}{% if search.not_shrunk %}<p>Not shrunk (the shrink budget ran out first): {{ search.not_shrunk|join(", ") }}.</p>{% endif %}
{% endif %}
{% if img_moving %}<h2>On moving platforms: against the truck's speed and the sea state</h2>
<p>Success (Wilson 95 % intervals) and landing error on the carrier (its pad where it is at the end), per stack.</p>
<img alt="on moving platforms" src="data:image/png;base64,{{ img_moving }}">
{% endif %}{% if img_obstacles %}<h2>Among obstacles: against the obstacle's distance from the pad</h2>
<p>Success (Wilson 95 % intervals) and the airframe's smallest clearance to the obstacle, per stack; a blocked
pad's episodes at 0.</p>
<img alt="among obstacles" src="data:image/png;base64,{{ img_obstacles }}">
{% endif %}{% for h in site_heats %}<h2>Success and detection accuracy by site and {{ h.column }}</h2>
<img alt="by site and {{ h.column }}" src="data:image/png;base64,{{ h.png }}">
{% endfor %}
<h2 id="failed">Failed episodes</h2>
{% if img_tracks %}<img alt="failed trajectories" src="data:image/png;base64,{{ img_tracks }}">{% endif %}
{% if strips %}<p>Camera frames of the first {{ per_site }} failed episode(s) of each site (at most {{ max_strips }}),
re-rendered from their telemetry, truth green, detection red, estimate yellow.</p>{% endif %}
{% for s in strips %}<p><b>{{ s.id }}</b> at {{ s.site }}{% if s.conditions %} ({{ s.conditions }}){% endif %}: {{ s.outcome }} ({{ s.reason }}); video: <code>{{ s.cmd }}</code><br>
<img alt="frames of {{ s.id }}" src="data:image/jpeg;base64,{{ s.jpg }}"></p>
{% endfor %}
{% if failed %}
<table><thead><tr><th>episode</th><th>site</th><th>stack</th><th>conditions</th><th>outcome</th><th>why it failed</th><th>landing error, m</th><th>replay</th></tr></thead><tbody>
{% for f in failed %}<tr id="ep-{{ f.id }}"><td>{{ f.id }}</td><td>{{ f.site }}</td><td>{{ f.stack }}</td><td>{{ f.conditions }}</td><td class="bad">{{ f.outcome }}</td><td>{{ f.why }}</td><td>{{ f.error }}</td><td><code>{{ f.cmd }}</code></td></tr>
{% endfor %}</tbody></table>
{% else %}<p>No failed episodes.</p>{% endif %}
{% if stack_errors %}<h2>Exceptions raised by the stack under test</h2>
{% for e in stack_errors %}<details><summary>{{ e.id }}: {{ e.reason }} &mdash; <code>{{ e.cmd }}</code></summary>{% if e.kept %}<p>All it printed, and its MAVLink traffic: <code>{{ e.kept }}</code></p>{% endif %}<pre>{{ e.traceback }}</pre></details>
{% endfor %}{% endif %}
{% if error_rows %}<h2>Harness errors</h2>
<p class="bad">The harness itself failed in these episodes; they are in no rate, and the campaign exited non-zero.</p>
{% for e in error_rows %}<details><summary>{{ e.id }}: {{ e.reason }} &mdash; <code>{{ e.cmd }}</code></summary><pre>{{ e.traceback }}</pre></details>
{% endfor %}{% endif %}
<p>Files: episodes.csv, episodes.parquet, summary.csv, table_ii.csv, table_iii.csv, telemetry/&lt;episode&gt;.parquet.</p>
</body></html>
""", autoescape=True)


def _search_section(run_dir: Path, store: RunStore) -> dict | None:
    """The "Failures found" section of a failure search's run (its search.json,
    harness.search), each shrunk counterexample with its parameters against
    nominal, its frame strip (for a detector that sees images) and replay."""
    import json

    from harness.plugins import resolve_class
    from harness.report.frames import frame_strip

    path = run_dir / "search.json"
    if not path.is_file():
        return None
    s = json.loads(path.read_text())
    shrunk = []
    for f in s["shrunk"]:
        spec, row = store.stored_episode(f["shrunk_id"])
        jpg, no_frames = None, ""
        if not getattr(resolve_class("detector", row["detector"]), "needs_image", True):
            no_frames = f"the {row['detector']} detector is image-free, so this episode rendered no camera frames"
        else:
            tel = store.telemetry(f["shrunk_id"])
            data = frame_strip(spec, tel) if tel is not None else None
            if data is None:
                no_frames = "no telemetry with the vehicle's pose to render them from"
            else:
                jpg = base64.b64encode(data).decode("ascii")
        params = [{"name": d["name"], "nominal": _fmt(d["nominal"]), "found": _fmt(f["original_values"][d["name"]]),
                   "shrunk": _fmt(f["values"][d["name"]]), "changed": d["name"] in f["changed"]}
                  for d in s["dimensions"]]
        shrunk.append({**f, "margin": _fmt(f["margin"]), "shrunk_margin": _fmt(f["shrunk_margin"]), "params": params,
                       "jpg": jpg, "no_frames": no_frames})
    rate = s["failures_per_episode"]
    return {**s, "shrunk": shrunk, "min_margin": _fmt(s["min_margin"]),
            "rate": "-" if rate is None else f"{100 * rate:.1f} %"}


def write_report(run_dir: str | Path) -> Path:
    """(Re)generate the report of a run from its stored rows; returns report.html's path."""
    run_dir = Path(run_dir)
    store = RunStore(run_dir)
    manifest = store.manifest()
    df = store.merge()
    if df.empty:
        raise HarnessError(f"{run_dir}: no stored episodes to report")
    df = with_stack_names(df)
    conditions = grid_columns(manifest, df)
    summary = summary_table(df, GROUP_KEYS + conditions)
    summary.to_csv(run_dir / "summary.csv", index=False)
    t2, t3 = table_ii(df), table_iii(df)
    t2.to_csv(run_dir / "table_ii.csv", index=False)
    t3.to_csv(run_dir / "table_iii.csv", index=False)

    require_verdict(df)
    flown = df["outcome"] != Outcome.HARNESS_ERROR
    failed_rows = df[flown & ~df["success"].fillna(False).astype(bool)]
    tracks = _failed_tracks(store, failed_rows)
    varied = varied_columns(manifest, df)
    strips = _frame_strips(run_dir, store, failed_rows, varied)
    overall = summarize(df)
    search = _search_section(run_dir, store)
    page = TEMPLATE.render(
        search=search,
        **_overview(run_dir, manifest, df, overall),
        **_summary_context(summary, conditions),
        t2_html=Markup(_table_html(_flown_only(t2, "site"), pct=("success_rate", "failure_rate_upper95"))),
        t3_html=Markup(_table_html(_flown_only(t3, "method"), pct=("success_rate", "failure_rate_upper95"))),
        not_flown=_not_flown_text(t2, t3),
        **_figures(df, summary, conditions, tracks),
        strips=strips, per_site=MAX_FAILED_STRIPS_PER_SITE, max_strips=MAX_FAILED_STRIPS,
        **_failure_lists(run_dir, df, failed_rows, varied),
    )
    out = run_dir / "report.html"
    out.write_text(page, encoding="utf-8")
    return out


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def _failed_tracks(store: RunStore, failed_rows: pd.DataFrame) -> list[tuple[dict, pd.DataFrame]]:
    """(row, telemetry) of the first MAX_FAILED_TRACKS failed episodes that have telemetry."""
    tracks = []
    for _, r in failed_rows.head(MAX_FAILED_TRACKS).iterrows():
        tel = store.telemetry(r["episode_id"])
        if tel is not None and len(tel):
            tracks.append((r.to_dict(), tel))
    return tracks


def _frame_strips(run_dir: Path, store: RunStore, failed_rows: pd.DataFrame, varied: tuple[str, ...]) -> list[dict]:
    """The camera frames of the failed episodes ``strip_rows`` picks (every failing
    site's first before any second), re-rendered from their telemetry, each with
    its conditions and replay command."""
    from harness.report.frames import frame_strip

    strips = []
    for _, r in strip_rows(failed_rows).iterrows():
        tel = store.telemetry(r["episode_id"])
        jpg = frame_strip(store.row_spec(r.to_dict()), tel) if tel is not None and len(tel) else None
        if jpg is not None:
            strips.append({"id": r["episode_id"], "site": r["site"], "outcome": r["outcome"], "reason": r["reason"],
                           "conditions": conditions_of(r, varied), "jpg": _b64(jpg),
                           "cmd": replay_command(run_dir, r["episode_id"])})
    return strips


def _flown_only(t: pd.DataFrame, key: str) -> pd.DataFrame:
    """A paper table (table_ii / table_iii) for the page: only the rows of what
    this campaign flew (a method's further paper rows follow its first)."""
    keep, flown = [], False
    for _, r in t.iterrows():
        if r[key] != "":  # a site, or a method's first row
            flown = bool(pd.notna(r["episodes"]) and r["episodes"] > 0)
        keep.append(flown)
    return t[keep]


def _not_flown_text(t2: pd.DataFrame, t3: pd.DataFrame) -> str:
    sites = [str(r["site"]) for _, r in t2.iterrows() if not r["episodes"]]
    methods = [str(r["method"]) for _, r in t3.iterrows() if r["method"] != "" and not r["episodes"]]
    parts = ([f"sites {', '.join(sites)}"] if sites else []) + ([f"methods {', '.join(methods)}"] if methods else [])
    return "; ".join(parts)


#: chosen here: failed episodes linked from a stack's verdict row (the rest are counted; all are listed below)
VERDICT_LINKS = 5


def _by_stack(df: pd.DataFrame) -> tuple[list[dict], list[str]]:
    """Per landing stack: its verdict row (flown, successes with Wilson's 95 %
    interval, the failure bound, its failure modes with counts, its failed
    episodes) and its failure bound in words. Never pooled: unlike stacks
    averaged into one rate say nothing of any of them."""
    verdicts, bounds = [], []
    for (d, e, c), g in df.groupby(["detector", "estimator", "controller"], sort=True):
        m = summarize(g)
        label = f"{d} / {e} / {c}"
        if not m["flown"]:
            verdicts.append({"stack": label, "flown": 0, "success": "no episode flown", "bound": "-", "modes": "-",
                             "failed": [], "more": 0})
            continue
        flown = g[g["outcome"] != Outcome.HARNESS_ERROR]
        failed = flown[~flown["success"].fillna(False).astype(bool)]
        modes = failed["outcome"].value_counts()
        verdicts.append({
            "stack": label, "flown": m["flown"],
            "success": f"{m['successes']}/{m['flown']} ({100 * m['success_rate']:.1f}%, "
                       f"{100 * m['success_lo95']:.1f}-{100 * m['success_hi95']:.1f}%)",
            "bound": f"{100 * m['failure_rate_upper95']:.1f}%",
            "modes": ", ".join(f"{o} {n}" for o, n in modes.items()) or "-",
            "failed": list(failed["episode_id"][:VERDICT_LINKS]), "more": max(0, len(failed) - VERDICT_LINKS)})
        bounds.append(f"{label}: {_sentence(failure_sentence(m['failures'], m['flown']))}")
    return verdicts, bounds


def _target_warnings(df: pd.DataFrame, run_dir: Path) -> list[str]:
    """A line per external stack whose LANDING_TARGETs the autopilot mostly ignored (its frame or validity
    not what the autopilot takes): such a stack lands without its vision and fails quietly otherwise."""
    out = []
    for (d, e, c), g in df.groupby(["detector", "estimator", "controller"], sort=True):
        t = landing_target_counts(g)
        used, ignored = t.get("landing_targets", 0), t.get("landing_targets_ignored", 0)
        if ignored > used:
            out.append(f"{d} / {e} / {c}: the autopilot ignored {ignored} of its {used + ignored} LANDING_TARGET "
                       "messages (the frame or validity it takes: see the STATUSTEXT in "
                       f"{run_dir}/stack/<episode_id>/mavlink.tlog); the landings did not use its vision.")
    return out


def _overview(run_dir: Path, manifest: dict, df: pd.DataFrame, overall: dict) -> dict:
    """The report's head: the campaign, its counts and outcomes, the success
    and failure bound of each landing stack, the criteria and provenance."""
    outcome_text = ", ".join(f"{overall[o.lower()]} {o.lower().replace('_', ' ')}"
                             for o in OUTCOME_COUNTS if overall[o.lower()]) or "no episode flown"
    return dict(
        name=manifest.get("campaign", run_dir.name), run_dir=str(run_dir), n_rows=len(df),
        n_expected=manifest.get("n_episodes", len(df)),
        successes=overall["successes"], n_failed=overall["failures"], errors=overall["errors"],
        outcome_text=outcome_text,
        **dict(zip(("verdicts", "bounds_by_stack"), _by_stack(df), strict=True)),
        stack_warnings=_target_warnings(df, run_dir),
        criteria=_criteria_text(manifest),
        **_knowledge_text(df),
        seed=manifest.get("root_seed"), chash=manifest.get("campaign_hash"), version=manifest.get("version"),
    )


def _knowledge_text(df: pd.DataFrame) -> dict:
    """What the stack was given, in the report's head: the navigation (level
    and, under EKF2, the GNSS receiver) and the processing latency, saying
    plainly when none was modelled (every detection reaching the stack the
    instant its frame was captured, which no computer does)."""
    def values(col: str) -> list:
        return sorted({str(v) for v in df[col].dropna()}) if col in df else []

    navs = []
    for nav in values("nav"):
        rows = df[df["nav"].astype(str) == nav]
        gnss = sorted({str(v) for v in rows["gnss"].dropna()}) if nav == "ekf2" and "gnss" in rows else []
        navs.append(f"{nav} (GNSS {', '.join(gnss)})" if gnss else nav)
    lat = df["latency_ms"].dropna().astype(float) if "latency_ms" in df else pd.Series(dtype=float)
    modelled = bool(len(lat)) and float(lat.max()) > 0.0
    if modelled:
        latency = (f"{lat.min():g} ms" if lat.min() == lat.max() else f"{lat.min():g}-{lat.max():g} ms") + \
            " from a frame's capture to its detection reaching the stack"
    else:
        latency = ("none modelled: every detection reached the stack the instant its frame was captured "
                   "(set latency_ms or device for a real computer's)")
    return {"navigation": ", ".join(navs) or "-", "latency": latency, "latency_modelled": modelled}


SUMMARY_SHOWN = ("site", "detector", "estimator", "controller")
SUMMARY_FIGURES = ("flown", "successes", "errors", "success_rate",
                   "success_lo95", "success_hi95", "failure_rate_upper95", "landed_rate", "landing_error_mean_m",
                   "landing_error_median_m", "landing_error_p95_m", "cep50_m", "touchdown_speed_mean_mps",
                   "landing_time_mean_s", "detection_accuracy_pct", "detection_accuracy_paper_pct", "frame_ms_mean",
                   "cpu_percent_mean")


def _summary_context(summary: pd.DataFrame, conditions: list[str]) -> dict:
    """The summary table (stack, grid conditions, then the figures; each row's
    failure bound is its failure_rate_upper95 column, the stacks' in words head the report)."""
    show = [*SUMMARY_SHOWN, *conditions, *SUMMARY_FIGURES,
            *(c for c in ("landing_targets", "landing_targets_ignored", "landing_target_error_median_m")
              if c in summary)]
    return dict(
        summary_html=Markup(_table_html(summary[show], pct=("success_rate", "success_lo95", "success_hi95",
                                                             "failure_rate_upper95", "landed_rate"))),
    )


def _figures(df: pd.DataFrame, summary: pd.DataFrame, conditions: list[str],
             tracks: list[tuple[dict, pd.DataFrame]]) -> dict:
    """The report's plots as base64 PNGs."""
    return dict(
        img_scatter=_b64(plots.touchdown_scatter(df)),
        img_error=_b64(plots.error_against(df)),
        img_heat=_b64(plots.success_heatmap(summary, conditions)),
        site_heats=[{"column": c, "png": _b64(png)} for c in ("illumination", "occlusion")
                    if (png := plots.site_condition_heatmaps(df, c)) is not None],
        img_tracks=_b64(plots.failed_trajectories(tracks)) if tracks else "",
        img_moving=_b64(png) if (png := moving_plots.moving_platform_curves(df)) is not None else "",
        img_obstacles=_b64(png) if (png := obstacle_plots.obstacle_curves(df)) is not None else "",
    )


def _failure_lists(run_dir: Path, df: pd.DataFrame, failed_rows: pd.DataFrame, varied: tuple[str, ...]) -> dict:
    """Every failed episode with its conditions and replay command; the stack's exceptions and
    the harness errors with their tracebacks."""

    def rows_with_traceback(outcome: str) -> list[dict]:
        return [{"id": r["episode_id"], "reason": r["reason"], "traceback": r["traceback"] or "(no traceback)",
                 "cmd": replay_command(run_dir, r["episode_id"]),
                 "kept": str(kept) if (kept := RunStore(run_dir).files_dir(r["episode_id"])).is_dir() else ""}
                for _, r in df[df["outcome"] == outcome].iterrows()]

    return dict(
        failed=[{"id": r["episode_id"], "site": r["site"], "stack": f"{r['detector']} / {r['estimator']} / {r['controller']}",
                 "conditions": conditions_of(r, varied), "outcome": r["outcome"],
                 "why": r.get("verdict_reason") or r["reason"],
                 "error": _fmt(r["landing_error_m"]), "cmd": replay_command(run_dir, r["episode_id"])}
                for _, r in failed_rows.iterrows()],
        stack_errors=rows_with_traceback(Outcome.STACK_ERROR),
        error_rows=rows_with_traceback(Outcome.HARNESS_ERROR),
    )
