"""``harness campaign --explain SPEC``: what a campaign may vary, and how SPEC varies it.

Every line comes from the sources validation uses: the campaign's own keys
from ``CampaignFields`` (their pydantic descriptions and constraints), the
parameters from ``harness.campaign.params.PARAMS`` (unit, range, default and
doc read from the owning dataclass's ``spec_field``), and SPEC's values from
the loaded CampaignSpec. Nothing is retyped here.
"""

from __future__ import annotations

from harness.campaign.params import PARAMS, aliases, value_text
from harness.campaign.spec import CampaignFields, CampaignSpec

_OPS = (("ge", ">="), ("gt", ">"), ("le", "<="), ("lt", "<"))


def _limits(info) -> str:
    """'>= 1, <= 1e+06' from a pydantic field's constraints ('' if none); each
    constraint is an annotated-types object with one of these attributes."""
    return ", ".join(f"{op} {getattr(m, attr):g}" for m in info.metadata for attr, op in _OPS
                     if getattr(m, attr, None) is not None)


def _columns(rows: list[tuple[str, ...]]) -> list[str]:
    """Rows as left-aligned columns, two spaces apart; the last column as it is."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    return ["  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1] for r in rows]


def _campaign_value(spec: CampaignSpec, key: str) -> str:
    if key == "stack":  # loaded as the three roles named "external"
        ext = spec.detectors[0] if spec.detectors[0].name == "external" else None
        return "none" if ext is None else " ".join(ext.options.get("process", ())) or "a stack already running"
    value = getattr(spec, key)
    if key in ("detectors", "estimators", "controllers"):
        return ", ".join(i.name for i in value)
    if key == "sites":
        return ", ".join(value)
    if key == "groups":
        return f"{len(value)} more" if value else "none"
    if key == "success":
        return ", ".join(f"{k} = {value_text(v)}" for k, v in vars(value).items() if v is not None)
    return value_text(value)


def explain(spec: CampaignSpec) -> list[str]:
    """The lines ``--explain`` prints for loaded campaign ``spec``."""
    lines = [f"{spec.source}: campaign {spec.name!r}, {spec.n_episodes} episodes "
             f"({spec.episodes} per cell x {spec.n_cells} cells), root seed {spec.root_seed}", "", "[campaign]"]
    rows = [("key", "limits", "this campaign", "doc")]
    for key, info in CampaignFields.model_fields.items():
        rows.append((key, _limits(info) or "-", _campaign_value(spec, key), info.description or ""))
    lines += _columns(rows)
    lines += ["", "[campaign.params]: every parameter, as `name [unit]: range; default; this campaign`, then its doc",
              "(unit 1: dimensionless; -: a name or true/false; nominal: what a failure search shrinks toward)"]
    for name, p in PARAMS.items():
        d = spec.params.get(name)
        mine = "not set" if d is None else d.text if d.kind == "fixed" else f"{d.text}, nominal {value_text(d.nominal)}"
        same = aliases(name)
        also = f" (the same field as {', '.join(same)}: a campaign gives one of them)" if same else ""
        lines += [f"{name} [{p.unit}]: {p.range_text}; default {p.default_text}; this campaign: {mine}",
                  f"    {p.doc}{also}"]
    return lines
