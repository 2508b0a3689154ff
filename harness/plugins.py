"""The three pluggable roles of a landing stack, what each may know, and how specs name them.

A landing stack under test is a Detector, an Estimator and a Controller. Each
is a small Protocol below, with a base class (DetectorBase, EstimatorBase,
ControllerBase) whose null defaults let a plug-in write only what differs;
examples/templates/ holds a template for each. The harness's own
implementations:

- detectors: ``frcnn`` (the paper's Faster R-CNN), ``aruco``; and the
  reference detectors ``gps`` and ``oracle`` (below)
- estimators: ``kalman`` (the paper's Kalman filter), ``passthrough``
- controllers: ``paper`` (the paper's PID state controller), ``improved``

What a stack knows is what a vehicle would. A detector receives a ``Frame``
(the image, its capture time, the camera model); an estimator and a
controller receive detections and the navigation estimate (``NavState``: the
autopilot's belief of its height, velocity and attitude, never the truth).
Before an episode, each role's ``reset(ctx)`` gets an ``EpisodeContext``: the
camera, the loop period, its random streams, the site's name and the
``priors`` the site file declares (``priors = ["pad_size_m", ...]``: what a
stack may know in advance, e.g. the pad's size for the improved controller).
The truth, the true state and the pad's position in the world are reachable
from none of these: asking for them is an AttributeError, which ends the
episode as a failure of that stack (STACK_ERROR).

Reference detectors (``reference = True``) are not stacks under test but the
harness's yardsticks: the oracle (ground truth plus noise) and GPS-based
landing (the pad's surveyed position seen from the navigation's position).
They receive a ``ReferenceView`` as well; only classes of
harness.perception.baselines may be reference detectors.

A spec names an implementation by its built-in name or by an import path
``package.module:ClassName``. A class may declare a dataclass ``Options``; the
spec's options table is validated against it (unknown keys and bad values are
errors, like every other key) and passed to the constructor: ``cls(options)``.
A class without ``Options`` takes no options: ``cls()``.

Every call happens at the camera rate (20 Hz by default), in this order:
``frame -> detector.detect -> estimator.update -> controller.step -> Setpoint``.

Before anything flies, every implementation a campaign names is built once
and, where it defines one, its ``preflight(site_name)`` is called for each
site it will fly: the place to load and check what the episode will need,
e.g. the Faster R-CNN detector loads the site's checkpoint there, so a
missing or corrupt file is one error at load, not a failed row per episode.
An exception raised by the stack during an episode (reset, detect, update,
step) is a failure of that stack (STACK_ERROR).
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from harness.config import ConfigError, from_dict
from harness.errors import HarnessError
from harness.seeding import Streams
from harness.types import CameraModel, Detection, Estimate, Frame, FrameTruth, NavState, Setpoint, VehicleState

#: The facts about a site a stack may be told in advance, when its site file
#: declares them: pad_size_m (length along the pad's x, width along its y, m,
#: as flown: pad_scale applied), pad_kind (white, helipad, box, aruco),
#: pad_height_m (the pad's top above the ground, m); and of its carrier
#: (harness.dynamics.platform_spec): carrier_kind (static, truck, ship),
#: carrier_surface_height_m (the bed's or deck's top above the road or the
#: mean sea, m: the pad lies on it) and carrier_max_speed_mps (an upper bound
#: of the carrier's speed, m/s), what its operator knows. Never its motion.
PRIOR_NAMES = ("pad_size_m", "pad_kind", "pad_height_m", "carrier_kind", "carrier_surface_height_m",
               "carrier_max_speed_mps")


class Priors:
    """The priors a site declares, as attributes; any other name is an AttributeError."""

    def __init__(self, site_name: str, values: dict[str, Any]):
        unknown = sorted(set(values) - set(PRIOR_NAMES))
        if unknown:
            raise HarnessError(f"site {site_name!r}: unknown prior {unknown[0]!r}; known: {', '.join(PRIOR_NAMES)}")
        object.__setattr__(self, "_site", site_name)
        object.__setattr__(self, "_values", dict(values))

    def __getattr__(self, name: str) -> Any:
        values = object.__getattribute__(self, "_values")
        if name in values:
            return values[name]
        site = object.__getattribute__(self, "_site")
        raise AttributeError(f"prior {name!r} is not declared by site {site!r} (its site file's priors = "
                             f"[...] holds {sorted(values) or 'none'}; a stack knows only what the site declares)")

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("priors are read-only")

    def __contains__(self, name: str) -> bool:
        return name in object.__getattribute__(self, "_values")

    def __repr__(self) -> str:
        return f"Priors({object.__getattribute__(self, '_site')!r}, {object.__getattribute__(self, '_values')!r})"


#: The harness's own random streams (the episode's conditions, the navigation
#: errors, the latency): a stack's streams are derived beside them, never these.
HARNESS_STREAMS = ("scenario", "turbulence", "sensor", "latency", "texture", "occluder", "camera", "platform",
                   "depth")


class RoleStreams:
    """The episode's named random streams as a stack may use them: ``rng(name)``
    and ``int_seed(name)`` for its own names (e.g. "detector"), not the
    harness's (which would replay the episode's conditions)."""

    __slots__ = ("_streams",)

    def __init__(self, streams: Streams):
        object.__setattr__(self, "_streams", streams)

    def _check(self, name: str) -> None:
        if name in HARNESS_STREAMS:
            raise AttributeError(f"stream {name!r} is the harness's own (the episode's conditions); "
                                 "a stack draws from streams of its own names, e.g. 'detector'")

    def rng(self, name: str):
        self._check(name)
        return self._streams.rng(name)

    def int_seed(self, name: str) -> int:
        self._check(name)
        return self._streams.int_seed(name)


@dataclass(frozen=True, slots=True)
class EpisodeContext:
    """What a role may know about the episode before it starts.

    camera: the camera model (intrinsics, mounting). control_dt_s: period of
    the detector/estimator/controller loop, s. streams: this episode's named
    random streams; each role takes its own (``streams.rng("detector")``),
    never a global RNG. site_name: the site's name (e.g. to pick a checkpoint
    fine-tuned for it). priors: what the site file declares a stack may know
    (Priors). cg_height_m: height of the vehicle's centre of gravity above
    its skids' contact when it rests on them, m (height above the skids =
    nav.alt_m - cg_height_m): a property of the vehicle, known to its owner.
    """

    camera: CameraModel
    control_dt_s: float
    streams: Streams
    priors: Priors
    site_name: str = ""
    cg_height_m: float = 0.0

    def __getattr__(self, name: str):
        raise AttributeError(f"EpisodeContext has no {name!r}: a stack is given the camera, control_dt_s, streams, "
                             "site_name, priors and cg_height_m, never the scene, the pad's position or its "
                             "carrier's motion")


@dataclass(frozen=True)
class ReferenceView:
    """What the harness shows its reference detectors (oracle, GPS, a perception
    error model), never a stack under test: the frame's ground truth, the
    navigation estimate, the true state, the pad's surveyed corners (4, 3) in
    world NED, m, and the episode's illumination level (1-10: the condition a
    perception error model is fitted over; NaN where not given)."""

    truth: FrameTruth
    nav: NavState
    state: VehicleState
    pad_corners_ned_m: np.ndarray
    illumination: float = float("nan")


@runtime_checkable
class Detector(Protocol):
    """Finds the landing site in a frame.

    needs_image: False for a detector that uses no image; the episode then
    skips rendering, which is far faster. frame_policy: what happens to frames
    that arrive while the detector is still busy with one (processing
    latency): "drop" them, or keep the "latest" for when it is free.
    """

    needs_image: bool

    def reset(self, ctx: EpisodeContext) -> None: ...

    def detect(self, frame: Frame) -> Detection | None: ...


@runtime_checkable
class Estimator(Protocol):
    """Turns detections (or their absence: None) into an Estimate.

    nav: the navigation estimate at the frame's time (NavState), e.g. its
    attitude, to predict the image motion of the camera's own rotation.
    """

    def reset(self, ctx: EpisodeContext) -> None: ...

    def update(self, t_s: float, detection: Detection | None, nav: NavState) -> Estimate: ...


@runtime_checkable
class Controller(Protocol):
    """Turns the estimate and the navigation estimate into a Setpoint.

    nav: the vehicle state as the autopilot's own navigation gives it
    (height above ground, velocity, attitude), SI, NED.
    """

    def reset(self, ctx: EpisodeContext) -> None: ...

    def step(self, t_s: float, estimate: Estimate, nav: NavState) -> Setpoint: ...


class DetectorBase:
    """A detector with null defaults: override ``detect`` (and ``reset`` to keep
    what you need from the context). Options: declare a dataclass ``Options``
    and take it in ``__init__(self, options)``."""

    needs_image = True
    frame_policy = "drop"

    def preflight(self, site_name: str) -> None:
        """Check that what the episode at ``site_name`` needs is there (raise HarnessError if not)."""

    def reset(self, ctx: EpisodeContext) -> None:
        self.ctx = ctx

    def detect(self, frame: Frame) -> Detection | None:
        return None


class EstimatorBase:
    """An estimator with null defaults: it passes each detection through as the
    estimate (no filtering). Override ``update`` to filter."""

    def preflight(self, site_name: str) -> None:
        """Check that what the episode at ``site_name`` needs is there."""

    def reset(self, ctx: EpisodeContext) -> None:
        self.ctx = ctx

    def update(self, t_s: float, detection: Detection | None, nav: NavState) -> Estimate:
        from harness.guidance.states import states_from_corners

        if detection is None:
            return Estimate(None)
        return Estimate(states_from_corners(detection.corners_px), age_s=0.0, accepted=True)


class ControllerBase:
    """A controller with null defaults: it holds position. Override ``step``."""

    def preflight(self, site_name: str) -> None:
        """Check that what the episode at ``site_name`` needs is there."""

    def reset(self, ctx: EpisodeContext) -> None:
        self.ctx = ctx

    def step(self, t_s: float, estimate: Estimate, nav: NavState) -> Setpoint:
        return Setpoint.hold()


#: The modules whose detectors may declare ``reference = True`` and see the truth: the harness's own yardsticks.
REFERENCE_MODULES = ("harness.perception.baselines", "harness.perception.pem.detector")


BUILTIN: dict[str, dict[str, str]] = {
    "detector": {
        "frcnn": "harness.perception.frcnn:FrcnnDetector",
        "aruco": "harness.perception.baselines:ArucoDetector",
        "gps": "harness.perception.baselines:GpsDetector",
        "oracle": "harness.perception.baselines:OracleDetector",
        "pem": "harness.perception.pem.detector:PemDetector",  # the Faster R-CNN's perception error model
        "external": "harness.external.session:ExternalStack",  # a process over MAVLink (campaign.stack)
    },
    "estimator": {
        "kalman": "harness.guidance.kalman:KalmanEstimator",
        "passthrough": "harness.guidance.kalman:PassthroughEstimator",
        "external": "harness.external.session:ExternalEstimator",
    },
    "controller": {
        "paper": "harness.guidance.controller:PaperController",
        "improved": "harness.guidance.controller:ImprovedController",
        "external": "harness.external.session:ExternalController",
    },
}

_PROTOCOLS = {"detector": Detector, "estimator": Estimator, "controller": Controller}
_METHODS = {"detector": ("reset", "detect"), "estimator": ("reset", "update"), "controller": ("reset", "step")}


def resolve_class(role: str, name: str, source: str = "<spec>", path: str = "") -> type:
    """The class a spec names for ``role``: a built-in name or ``module:Class``."""
    where = path or role
    target = BUILTIN[role].get(name, name)
    if ":" not in target:
        known = ", ".join(BUILTIN[role])
        raise ConfigError(source, where, f"unknown {role} {name!r}; use one of {known} or an import path 'module:Class'")
    mod_name, _, cls_name = target.partition(":")
    try:
        mod = importlib.import_module(mod_name)
    except Exception as e:  # an import error of a user's plug-in is reported, not swallowed
        hint = ""
        if isinstance(e, ModuleNotFoundError) and e.name == mod_name.split(".")[0]:  # the top package itself
            hint = (f"; Python finds {mod_name.split('.')[0]!r} on its path: run from the folder that holds it, "
                    "or set PYTHONPATH to that folder")
        raise ConfigError(source, where, f"cannot import {target!r}: {type(e).__name__}: {e}{hint}") from None
    cls = getattr(mod, cls_name, None)
    if cls is None:
        raise ConfigError(source, where, f"cannot import {target!r}: module {mod_name!r} has no {cls_name!r}")
    missing = [m for m in _METHODS[role] if not callable(getattr(cls, m, None))]
    if missing:
        raise ConfigError(source, where, f"{target!r} is not a {role}: it lacks {', '.join(missing)}()")
    return cls


def plugin_folders(names) -> list[str]:
    """The folders a campaign's plug-ins (``module:Class`` names, already
    imported) were imported from, where Python would not find them by itself
    (not under the interpreter's prefix): what PYTHONPATH must hold for a
    replay of their episodes in another shell."""
    import sys

    out = []
    for name in names:
        if ":" not in name:
            continue
        mod_name = name.partition(":")[0]
        if mod_name.split(".")[0] == "harness":  # the harness's own classes by import path: found wherever it runs
            continue
        mod = sys.modules.get(mod_name)
        f = getattr(mod, "__file__", None)
        if not f:
            continue
        folder = Path(f).resolve().parent
        for _ in range(mod_name.count(".") + (Path(f).name == "__init__.py")):
            folder = folder.parent
        if not folder.is_relative_to(Path(sys.prefix).resolve()) and str(folder) not in out:
            out.append(str(folder))
    return out


def validate_options(cls: type, options: dict | None, source: str = "<spec>", path: str = "") -> Any:
    """The validated options object for ``cls`` (None for a class with no Options)."""
    opts_cls = getattr(cls, "Options", None)
    options = options or {}
    if opts_cls is None:
        if options:
            key = sorted(options)[0]
            raise ConfigError(source, f"{path}.{key}" if path else key, f"unknown key ({cls.__name__} takes no options)")
        return None
    if not dataclasses.is_dataclass(opts_cls):
        raise ConfigError(source, path, f"{cls.__name__}.Options must be a dataclass")
    return from_dict(opts_cls, options, source=source, path=path)


def build(role: str, name: str, options: dict | None = None, source: str = "<spec>", path: str = "") -> Any:
    """Instantiate the implementation of ``role`` named ``name`` with ``options``."""
    cls = resolve_class(role, name, source, path)
    opts = validate_options(cls, options, source, f"{path}_options" if path else f"{role}_options")
    if role == "detector" and getattr(cls, "reference", False) and cls.__module__ not in REFERENCE_MODULES:
        raise ConfigError(source, path or role, f"{name!r} declares reference = True: only the harness's own "
                                                "reference detectors (oracle, gps, pem) may see the truth")
    given = _GIVEN.get()
    obj = given[role] if given and role in given else (cls(opts) if opts is not None else cls())
    if role == "detector" and not hasattr(obj, "needs_image"):
        raise ConfigError(source, path or role, f"{name!r} is not a detector: it lacks the attribute needs_image")
    if role == "detector" and getattr(obj, "frame_policy", "drop") not in ("drop", "latest"):
        raise ConfigError(source, path or role, f"{name!r}: frame_policy must be 'drop' or 'latest', "
                                                f"got {obj.frame_policy!r}")
    return obj



#: Instances that ``build`` hands out instead of constructing (``given_instances``); None: construct.
_GIVEN: contextvars.ContextVar[dict[str, Any] | None] = contextvars.ContextVar("given_instances", default=None)


@contextlib.contextmanager
def given_instances(instances: dict[str, Any]):
    """Within the block, ``build`` returns ``instances[role]`` for each role
    given (after checking the spec's name and options as ever) instead of
    constructing one. Why: ``harness check-plugin`` flies one instance
    through two episodes, as a vehicle's process keeps its stack, to see that
    its ``reset`` clears what the first episode left."""
    token = _GIVEN.set(dict(instances))
    try:
        yield
    finally:
        _GIVEN.reset(token)


def preflight(obj: Any, site_name: str, source: str = "<spec>", path: str = "") -> None:
    """Call ``obj.preflight(site_name)`` where the implementation defines it.

    A HarnessError it raises (a missing checkpoint) passes through as it is;
    any other exception becomes a ConfigError naming the entry: the stack
    cannot fly this site, which is bad input, found before anything flies.
    """
    fn = getattr(obj, "preflight", None)
    if not callable(fn):
        return
    try:
        fn(site_name)
    except ConfigError:
        raise
    except HarnessError as e:
        if not path:
            raise
        raise ConfigError(source, path, str(e)) from None
    except Exception as e:
        raise ConfigError(source, path or type(obj).__name__,
                          f"preflight for site {site_name!r} failed: {type(e).__name__}: {e}") from None
