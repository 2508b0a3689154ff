"""The contract between the loop and the stack under test: the call wrapper and the return checks.

Every call into the detector, estimator or controller goes through
``stack_call``: whatever the stack raises is the stack's fault (a
``StackFault``, which ends the episode as STACK_ERROR with its traceback),
not the harness's. What the call returns is checked here too (``check_*``),
so a result that breaks its contract (a detector returning a dict, a
Setpoint with a NaN) is the stack's fault at the step it happened, named at
the plug-in's own method with what to return instead, rather than a harness
error some steps later.

An external stack (harness.external) fills the three places with the
harness's own code (its session and faces, ``HarnessSide``): there only what
the stack's process did (a ``StackProcessFault``) is the stack's fault, and
any other exception is the harness's own failure.
"""

from __future__ import annotations

import math
import os
import traceback

import numpy as np

from harness.types import Detection, Estimate, ImageStates, Setpoint


class StackFault(Exception):
    """The detector, estimator or controller under test raised, or broke its
    contract (a detector returning something that is not a Detection, say):
    a failure of that stack, recorded as STACK_ERROR with the traceback.

    role: the place that failed ("detector", "estimator", "controller", or
    "stack" for an external stack's process); traceback: the text stored in
    the row (None: none to store)."""

    def __init__(self, role: str, message: str, tb: str | None):
        super().__init__(f"{role} raised {message}")
        self.role, self.traceback = role, tb


class StackProcessFault(StackFault):
    """An external stack's process failed (it hung, exited with a non-zero
    status, broke the stream's framing): the stack's fault, told with the
    last lines the process printed (``tail``, the row's traceback) instead of
    the harness's own traceback, which says nothing about the stack."""

    def __init__(self, message: str, tail: str = ""):
        super().__init__("stack", message, tail or None)
        self.args = (f"external stack: {message}",)
        self.tail = tail


class HarnessSide:
    """A marker base class: the harness's own code in a role's place (an
    external stack's session and its faces, harness.external.session). An
    exception its methods raise, other than a StackProcessFault, is a fault
    of the harness, not of the stack under test."""


def stack_call(role: str, fn, *args, **kwargs):
    """fn(*args) of the stack under test; whatever it raises is the stack's fault, except where ``fn`` is
    the harness's own side of an external stack (its autopilot and endpoint: a bound method of a
    ``HarnessSide``), whose exceptions are the harness's: only what the stack's process did (a
    StackProcessFault) is the stack's there."""
    try:
        return fn(*args, **kwargs)
    except StackProcessFault:
        raise  # an external stack's failure: what its process printed, not our traceback
    except Exception as e:
        if isinstance(getattr(fn, "__self__", None), HarnessSide):
            raise  # the harness's own code in an external stack's place: its fault, a harness error
        raise StackFault(role, f"{type(e).__name__}: {e}", traceback.format_exc()) from e


#: What each role's result must be built with, named in its contract error.
CONTRACT_HINTS = {
    "detector": "return None or a Detection: Detection.from_box((x0, y0, x1, y1), score) for a plain box, "
                "Detection(corners_px, bbox_xyxy, score) for corners (harness.types)",
    "estimator": "return an Estimate (harness.types)",
    "controller": "return a Setpoint (harness.types)",
}


def where(method) -> tuple[str, str]:
    """(``file:line``, the traceback line) of a plug-in's bound method: its own
    source, not the harness's check that found the fault."""
    import inspect

    fn = getattr(method, "__func__", method)
    try:
        path = inspect.getsourcefile(fn) or "?"
        line = inspect.getsourcelines(fn)[1]
    except (OSError, TypeError):
        return "?", ""
    name = getattr(fn, "__qualname__", getattr(fn, "__name__", "?"))
    return f"{os.path.basename(path)}:{line}, {name}", f'  File "{path}", line {line}, in {name}\n'


def contract_error(role: str, what: str, method=None) -> StackFault:
    """The stack's fault of a result that breaks its contract, named at the
    plug-in's method that returned it (``method``) with what to return instead."""
    at_file, frame = where(method) if method is not None else ("", "")
    at = f" ({at_file})" if at_file else ""
    return StackFault(role, f"a contract error: {what}{at}; {CONTRACT_HINTS[role]}",
                      f"Traceback: the {role}'s result, as its method returned it\n{frame}"
                      f"{role} contract: {what}\n")


def finite(a, shape: tuple[int, ...]) -> bool:
    """Whether ``a`` converts to a float array of exactly ``shape`` with every value finite."""
    if type(a) is np.ndarray and a.dtype == np.float64:  # the usual case: no conversion to try
        x = a
    else:
        try:
            x = np.asarray(a, dtype=float)
        except (TypeError, ValueError):
            return False
    # a few values (corners, a box, a velocity) at 20 Hz: plain floats are several times faster than a ufunc
    return x.shape == shape and all(map(math.isfinite, x.ravel().tolist()))


def check_detection(det, method=None):
    """A detector's result: None, or a Detection with finite (4, 2) corners and a 4-value box (px)."""
    if det is None:
        return None
    if not isinstance(det, Detection):
        raise contract_error("detector", f"it returned {type(det).__name__}, not a Detection or None", method)
    if not (finite(det.corners_px, (4, 2)) and finite(det.bbox_xyxy, (4,))):
        raise contract_error("detector", "its Detection needs finite corners_px (4, 2) and bbox_xyxy (4,)", method)
    return det


def check_estimate(est, method=None):
    """An estimator's result: an Estimate whose states, if any, are ImageStates."""
    if not isinstance(est, Estimate):
        raise contract_error("estimator", f"it returned {type(est).__name__}, not an Estimate", method)
    if est.states is not None and not isinstance(est.states, ImageStates):
        raise contract_error("estimator", f"Estimate.states is {type(est.states).__name__}, not ImageStates or None",
                             method)
    return est


def check_setpoint(sp, method=None):
    """A controller's result: a Setpoint with a finite velocity (NED, m/s) and yaw rate (rad/s)."""
    if not isinstance(sp, Setpoint):
        raise contract_error("controller", f"it returned {type(sp).__name__}, not a Setpoint", method)
    if not (finite(sp.vel_ned_mps, (3,)) and math.isfinite(float(sp.yaw_rate_rps))):
        raise contract_error("controller", "its Setpoint needs a finite vel_ned_mps (3,) and yaw_rate_rps", method)
    return sp
