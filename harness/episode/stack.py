"""The stack under test as the loop sees it: one adapter, whether three plug-ins or an external stack.

The loop never asks which kind of stack it flies. It calls the three roles'
places (``detector``, ``estimator``, ``controller``) through the contract
(harness.episode.contract), tells the stack what the perception pipeline did
each step (``after_perception``), asks it for its row columns, its kept
files and the TARGET_LOST rule's timeout, and closes it. ``PluginStack``
answers these for plug-ins (nothing to tell, no columns of its own);
``ExternalStackAdapter`` for an external stack's session
(harness.external.session): the session and its two faces in the three
places, each released frame's messages handed to its autopilot, and the
row's target error scored here, by the harness, against the truth the
session never reads.
"""

from __future__ import annotations

import numpy as np

from harness.episode.end_rules import LOST_TIMEOUT_S
from harness.episode.spec import EpisodeSpec
from harness.external.session import EXTERNAL_ROW_COLUMNS

#: The columns of what a stack detected and estimated, which the harness cannot see inside an external stack's
#: process (None there), and its CPU share, which is the harness's own process's time.
UNSEEN_IN_A_PROCESS = ("detection_accuracy", "detection_accuracy_paper", "false_detections", "est_age_p95_s",
                       "est_age_max_s", "est_error_p95_px", "cpu_percent")


class PluginStack:
    """A stack of three plug-ins (harness.plugins): the detector, estimator and controller as built.

    lost_timeout_s: the TARGET_LOST rule's timeout, s (harness.episode.end_rules): the harness sees the
    estimator's ``accepted`` every step."""

    lost_timeout_s: float | None = LOST_TIMEOUT_S

    def __init__(self, detector, estimator, controller):
        self.detector, self.estimator, self.controller = detector, estimator, controller

    @property
    def files(self) -> dict[str, bytes]:
        """What the episode keeps beside its row of the stack: nothing of plug-ins."""
        return {}

    def bind(self, flight, spec: EpisodeSpec, scene) -> None:
        """Attach the episode's flight and scene before the roles' ``reset``: nothing for plug-ins."""

    def after_perception(self, res, state) -> None:
        """The perception pipeline's StepResult of this step and the true state at it: nothing for plug-ins."""

    def columns(self) -> dict:
        """The row's columns the stack gives, over the perception columns: an external stack's, None here."""
        return dict.fromkeys(EXTERNAL_ROW_COLUMNS)

    def close(self) -> None:
        """Nothing to close for plug-ins."""


class ExternalStackAdapter(PluginStack):
    """An external stack's session (harness.external.session.ExternalStack) in the three places: itself
    in the detector's, its faces in the estimator's and the controller's.

    Why TARGET_LOST is not judged (``lost_timeout_s`` None): the stack's estimate lives in its own
    process. Its estimator face reports ``accepted`` truthfully (a LANDING_TARGET the autopilot used
    since the last step), but a stack may land on its own estimate and send no target at all (an
    offboard stack), so a lost target ends an external episode as its autopilot flies it: a landing
    off the pad, a fly-away, the stack's abort, or the episode's timeout.

    The row's ``landing_target_error_m`` is scored here: the median, over the targets the autopilot used,
    of the horizontal distance (m) between the target relative to the vehicle as the stack saw it (the
    target less the navigation's position at the frame's detection, from the session) and the truth's
    (the pad's true centre at the frame's capture time less the true position when the frame was
    detected), so the navigation's own error, which moves target and vehicle alike, is not counted against
    the stack's perception. Without lockstep video (``rtp-paced``, ``none``) a target reaches the autopilot
    when it arrives, not with a frame's answer: it is scored against the pad and the vehicle at the
    step it arrived."""

    lost_timeout_s = None

    def __init__(self, session):
        super().__init__(session, session.estimator_role, session.controller_role)
        self.session = session
        self._scene = None
        self._true_pos: dict[float, np.ndarray] = {}  # capture time, s -> true position at its detection, NED m
        self._target_err: list[float] = []  # m, one per target the autopilot used
        self._scored = 0  # the session's targets_seen scored so far
        self._step_truth: dict[float, np.ndarray] = {}  # the last step's time, s -> true position, NED m

    @property
    def files(self) -> dict[str, bytes]:
        """The stack's output and the link's traffic (ExternalStack.close)."""
        return self.session.files

    def bind(self, flight, spec: EpisodeSpec, scene) -> None:
        """The session's flight (its navigation and land detector), whether the vehicle streams a
        rangefinder, whether frames carry a depth image; the scene for the target error's truth."""
        self.session.bind(flight, bool(flight.navigation is not None and getattr(spec.nav, "rangefinder", False)),
                          spec.depth_camera)
        self._scene = scene

    def after_perception(self, res, state) -> None:
        """Keep the truth of each frame detected this step; hand a released frame's messages to the
        autopilot (the session's ``release``) and score the targets it used against the truth."""
        for run in res.runs:
            self._true_pos[run.frame.t_s] = np.asarray(state.pos_ned_m, float)
        self._score(self._step_truth)  # those that arrived at the last step's control (no lockstep video)
        if res.released is not None:
            self.session.release(res)
            t_cap = res.released.capture_t_s
            self._score({t: self._true_pos.pop(t) for t in [t for t in self._true_pos if t <= t_cap]})
        self._step_truth = {float(state.t_s): np.asarray(state.pos_ned_m, float)}

    def _score(self, truth: dict[float, np.ndarray]) -> None:
        """Score the session's new targets, each against the pad's true centre at its time less ``truth[t]``."""
        for t, seen_ne in self.session.targets_seen[self._scored:]:
            if t in truth:
                true = self._scene.pad_at(t)[0][:2] - truth[t][:2]
                self._target_err.append(float(np.hypot(*(seen_ne - true))))
        self._scored = len(self.session.targets_seen)

    def columns(self) -> dict:
        """The link's columns, the target error scored here, and None for what the harness cannot see."""
        err = self._target_err
        return {**self.session.columns(), "landing_target_error_m": float(np.median(err)) if err else None,
                **dict.fromkeys(UNSEEN_IN_A_PROCESS)}

    def close(self) -> None:
        """Close the stack's process and sockets (its output kept in ``files``)."""
        self.session.close()


def stack_under_test(spec: EpisodeSpec, roles: list) -> PluginStack:
    """The adapter of the built roles (detector, estimator, controller): an ExternalStackAdapter where all
    three are "external" (the session in the detector's place), else a PluginStack. "external" in some
    roles only is bad input."""
    names = (spec.detector, spec.estimator, spec.controller)
    if "external" not in names:
        return PluginStack(*roles)
    if set(names) != {"external"}:
        from harness.errors import HarnessError

        raise HarnessError("an external stack is the whole stack: name it with campaign.stack, not as one role")
    return ExternalStackAdapter(roles[0])
