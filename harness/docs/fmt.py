"""The small formatting helpers every block's sentences and tables share.

A block's figures are formatted here, and only here, so that two blocks
print a missing value, a percentage or a range the same way: '-' for a
missing or NaN figure, a rate as '95.0 %', an upper bound rounded up (never
below the bound), a range of values as 'lo-hi'.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from harness.errors import HarnessError


def num(v, fmt: str) -> str:
    """``v`` formatted, or '-' for a missing or NaN value."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return format(v, fmt)


def bound_pct(v) -> str:
    """An upper bound in %, rounded up (never below the bound) to 0.1."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{math.ceil(1000.0 * v - 1e-9) / 10.0:.1f} %"


def pct(v, digits: int = 1) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.{digits}f} %"


def span(values, fmt: str = "g") -> str:
    lo, hi = min(values), max(values)
    return format(lo, fmt) if lo == hi else f"{format(lo, fmt)}-{format(hi, fmt)}"


def read_json(path: Path, what: str) -> dict:
    if not path.is_file():
        raise HarnessError(f"{path}: missing ({what})")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise HarnessError(f"{path}: not JSON: {e}") from None
