"""The host's wall time of an episode's loop, stage by stage, and the clock reads that measured it.

Machine-dependent, so kept out of the row (which must be the same on every
machine): ``EpisodeOutput.stages`` carries it, ``harness bench episode``
reports it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from harness.dynamics.nav_interface import NavigationModel

#: The stages of one control step, in loop order, as StageTimes reports them.
#: render: the camera image with its truth (Renderer.render); truth: the
#: analytic ground truth of an image-free step (Scene.truth); detect: the
#: detector's detect() (its preprocessing included; ``harness bench episode``
#: splits that off); estimate, control: the estimator's update() and the
#: controller's step(); telemetry: the step's telemetry record; physics: the
#: flight's control period (JSBSim, autopilot); nav: the navigation's share of
#: it (EKF2 and its sensors: ``host_s`` of harness.dynamics.ekf2; 0 for the
#: error-process levels, whose few operations stay in physics); other: the
#: rest of the loop (latency and frame-policy bookkeeping, contract checks,
#: end rules).
STAGES = ("render", "truth", "detect", "estimate", "control", "telemetry", "physics", "nav", "other")


class LoopClock:
    """``time.perf_counter`` (s) that counts its reads: the one clock of an
    episode's stage timers (the loop's, the perception step's and the
    detection pipeline's), so the count StageTimes reports is what the loop
    read, not a figure typed beside it. Why count: ``harness bench episode``
    multiplies the reads by one read's cost for the timers' share of the
    episode's wall time."""

    __slots__ = ("reads",)

    def __init__(self) -> None:
        self.reads = 0

    def __call__(self) -> float:
        self.reads += 1
        return time.perf_counter()


@dataclass
class StageTimes:
    """Host wall time per stage of one episode's loop, s (STAGES), with the
    set-up before it and the scoring after it.

    Why always on: each control step reads the clock about a dozen times
    (some 0.1 us each; ``harness bench episode`` measures it and reports the
    share, well under 1 % of an oracle step), so there is no switch to forget
    and no second code path to keep equal. ``clock_reads``: the wall-clock
    reads the loop's stage timers made (LoopClock: the step's, the physics
    step's, the capture's or truth's, and two pairs around each detector
    run) and the navigation's own (an EKF2's two around each physics step's
    IMU and two around its control-rate sensors); the detector's CPU clock
    (two reads a run, for ``cpu_percent``) is another clock and not counted.
    Never in the row: rows are machine-independent, these are not."""

    steps: int = 0
    setup_s: float = 0.0
    loop_s: float = 0.0
    finish_s: float = 0.0
    stage_s: dict = field(default_factory=lambda: dict.fromkeys(STAGES, 0.0))
    clock_reads: int = 0

    def per_step_ms(self) -> dict:
        """Mean wall time per control step of each stage, ms."""
        n = max(self.steps, 1)
        return {k: 1e3 * v / n for k, v in self.stage_s.items()}

    def account(self, known: dict, navigation: NavigationModel, steps: int, clock: LoopClock) -> None:
        """Fill in the stages from the loop's own timers: ``known``, s per stage
        measured (render, truth, detect, estimate, control, telemetry and
        physics); the navigation's share is split off physics (it is timed
        inside it) and "other" is the rest of ``loop_s``. ``clock``: the
        episode's stage clock, whose reads are counted with the navigation's."""
        known = dict(known)
        nav_s = float(navigation.host_s)  # timed inside the physics stage: split off (NavigationModel)
        known["nav"] = nav_s
        known["physics"] = max(0.0, known["physics"] - nav_s)
        known["other"] = max(0.0, self.loop_s - sum(known.values()))
        self.stage_s.update(known)
        self.steps = steps
        self.clock_reads = clock.reads + int(navigation.clock_reads)
