"""State controllers: the paper's PID state controller and an improved one.

Both turn the estimator's image states into a Setpoint for the PX4-like
autopilot (NED velocity, yaw rate, land flag) at the control rate.

Image-to-body axes (docs/architecture.md camera mounting): image x (right) is body right,
image y (down) is body backward; a pad to the right of the image centre needs
a velocity to the right. theta (angle of the pad's edge to the image
horizontal) equals minus the vehicle's yaw relative to the pad, folded, so a
yaw-rate command of +k * theta aligns the vehicle.

Heights: ``h_m`` below is the height of the skids above the ground,
``nav.alt_m - ctx.cg_height_m`` (the navigation's estimate, never the truth).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from harness.config import spec_field
from harness.frames import R_WB_from_euler
from harness.guidance.pad_track import PadTracker
from harness.plugins import EpisodeContext
from harness.types import Estimate, NavState, Setpoint


class Pid:
    """A PID on a scalar error with output clamp and anti-windup (integrator
    frozen while the output saturates). Gains per unit of error."""

    def __init__(self, kp: float, ki: float, kd: float, limit: float, dt_s: float):
        self.kp, self.ki, self.kd, self.limit, self.dt = kp, ki, kd, limit, dt_s
        self.i = 0.0
        self.prev: float | None = None

    def reset(self) -> None:
        self.i, self.prev = 0.0, None

    def __call__(self, err: float) -> float:
        d = 0.0 if self.prev is None else (err - self.prev) / self.dt
        self.prev = err
        u = self.kp * err + self.ki * self.i + self.kd * d
        if abs(u) < self.limit:
            self.i += err * self.dt
        return max(-self.limit, min(self.limit, u))


def body_to_ned(v_fwd: float, v_right: float, yaw_rad: float) -> tuple[float, float]:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return c * v_fwd - s * v_right, s * v_fwd + c * v_right


def _image_fill(s, camera) -> float:
    """The pad box's longer side over the image's shorter side (1: the box
    spans the image). W and H follow the pad's edges, not the image axes
    (theta is folded), hence the conservative pairing."""
    return max(s.w_px, s.h_px) / min(camera.width_px, camera.height_px)


#: Chosen here: a box whose extent comes this close to the image edge may be
#: cut by it, px.
EDGE_MARGIN_PX = 3.0


def _axes_in_view(s, camera, margin_px: float = EDGE_MARGIN_PX) -> tuple[bool, bool]:
    """Whether the pad's box lies inside the image along image x, and along
    image y (its extent along each from W, H and theta, px), at least
    ``margin_px`` from its edges: along an axis where it does, the box's
    centre locates the pad's centre."""
    c, sn = abs(math.cos(s.theta_rad)), abs(math.sin(s.theta_rad))
    ex, ey = 0.5 * (s.w_px * c + s.h_px * sn), 0.5 * (s.w_px * sn + s.h_px * c)
    m = margin_px
    return (m + ex <= s.xc_px <= camera.width_px - 1 - m - ex, m + ey <= s.yc_px <= camera.height_px - 1 - m - ey)


def _clamp(x: float, lo: float, hi: float) -> float:
    return max(lo, min(hi, x))


class PaperController:
    """The paper's state controller ("Kalman Filter based Controller"), faithfully.

    - PID on Xc - Xic and Yc - Yic (pixels) -> horizontal velocity setpoints.
    - PID on theta -> yaw-rate setpoint.
    - Altitude by the paper's rule: Z_e = K |W - H|; while the condition holds
      the target altitude steps down by Z_f: Z_pos = Z_i - Z_f. The paper does
      not state the condition exactly; we read it as "the vehicle is aligned
      with the site (centroid and theta within tolerance), the previous step
      has been reached, and Z_i > Z_e". The altitude target is flown by a
      proportional vertical-velocity command (PX4 would fly a position
      setpoint the same way).
    - Final landing sequence: once aligned below ``final_alt_m`` (0.3 m), stop
      commanding and let the autopilot descend at ``land_speed_mps``.
    - Our one addition: a large pad outgrows the camera's view well above
      0.3 m (L3, 1.2 m long, fills a 60 deg image below about 1.4 m), where a
      box no longer says where the pad's centre is and detectors degrade.
      The final landing sequence therefore also starts when the aligned
      pad's box spans ``commit_fill`` of the image's width or height (beyond
      that the image edges soon clip the box along that direction), or
      when the detections stop below ``blind_commit_alt_m`` right after an
      aligned step (the paper's 0.3 m rule cannot fire there; hovering blind
      would only end in TARGET_LOST). Set commit_fill = 1 and
      blind_commit_alt_m = 0 for the paper's rule alone.
    - Without a valid estimate (none yet, or older than ``hold_after_s``):
      hold position and altitude.
    """

    @dataclass(frozen=True)
    class Options:
        kp_xy: float = spec_field(0.0025, lo=0.0, doc="(m/s) per px. Chosen here: the paper gives the PID, not its "
                                  "gains; at 10 m a 100 px (1.8 m) offset commands 0.25 m/s")
        ki_xy: float = spec_field(0.0002, lo=0.0, doc="(m/s) per px s. Chosen here: a slow integral, against a steady wind")
        kd_xy: float = spec_field(0.0004, lo=0.0, doc="(m/s) per px/s. Chosen here: damps the overshoot of kp_xy")
        kp_yaw: float = spec_field(0.8, lo=0.0, doc="(rad/s) per rad. Chosen here: 10 deg off the pad's axes turns at 0.14 rad/s")
        ki_yaw: float = spec_field(0.05, lo=0.0, doc="Chosen here: a slow integral")
        kd_yaw: float = spec_field(0.05, lo=0.0, doc="Chosen here: light damping")
        max_speed_xy_mps: float = spec_field(1.0, lo=0.0, lo_open=True, doc="Chosen here: well inside the autopilot's tilt limit")
        max_yaw_rate_rps: float = spec_field(0.6, lo=0.0, lo_open=True, doc="Chosen here: under the autopilot's 1.5 rad/s")
        k_alt_m_per_px: float = spec_field(1e-4, lo=0.0, doc="K of the paper's Z_e = K |W - H|, m/px; its value is not "
                                           "given. Chosen here: Z_e stays under 0.05 m, so the rule rarely binds")
        z_step_m: float = spec_field(0.5, lo=0.0, lo_open=True, doc="the paper's Z_f, m; not given. Chosen here: "
                                     "20 steps from 10 m")
        z_reached_m: float = spec_field(0.15, lo=0.0, lo_open=True, doc="a step counts as reached within this, m. "
                                        "Chosen here: the paper does not state the condition")
        kz_per_s: float = spec_field(1.0, lo=0.0, lo_open=True, doc="vertical speed per metre of altitude error, 1/s. "
                                     "Chosen here: a mean descent of about 0.27 m/s, the paper's is 0.25 m/s")
        max_descent_mps: float = spec_field(0.5, lo=0.0, lo_open=True, doc="Chosen here: twice the paper's mean descent")
        align_tol_px: float = spec_field(40.0, lo=0.0, lo_open=True, doc="aligned within this centroid offset, px. "
                                         "Chosen here: the paper does not state its alignment condition")
        align_tol_theta_rad: float = spec_field(0.15, lo=0.0, lo_open=True, doc="aligned within this theta, rad "
                                                "(8.6 deg). Chosen here, as align_tol_px")
        final_alt_m: float = spec_field(0.3, lo=0.0, doc="the paper's: the final landing sequence starts below 0.3 m")
        blind_commit_alt_m: float = spec_field(1.5, lo=0.0, doc="land blind when detections stop below this, m. "
                                               "Ours (class docstring): the pad outgrows the view")
        commit_fill: float = spec_field(0.6, lo=0.0, lo_open=True, hi=1.0, doc="land once the box spans this share "
                                        "of the image. Ours (class docstring): beyond it the edges clip the box")
        land_speed_mps: float = spec_field(0.25, lo=0.0, lo_open=True, doc="the paper's mean descent speed, 0.25 m/s")
        hold_after_s: float = spec_field(0.5, lo=0.0, doc="hold after this long without an estimate, s. Chosen "
                                         "here: ten frames")

    def __init__(self, options: PaperController.Options | None = None):
        self.opt = options or PaperController.Options()

    def reset(self, ctx: EpisodeContext) -> None:
        o, dt = self.opt, ctx.control_dt_s
        self.ctx = ctx
        self.cx = float(ctx.camera.K[0, 2])
        self.cy = float(ctx.camera.K[1, 2])
        self.pid_x = Pid(o.kp_xy, o.ki_xy, o.kd_xy, o.max_speed_xy_mps, dt)
        self.pid_y = Pid(o.kp_xy, o.ki_xy, o.kd_xy, o.max_speed_xy_mps, dt)
        self.pid_yaw = Pid(o.kp_yaw, o.ki_yaw, o.kd_yaw, o.max_yaw_rate_rps, dt)
        self.z_target_m: float | None = None
        self.landing = False
        self.was_aligned = False

    def _vertical(self, h_m: float) -> float:
        o = self.opt
        return _clamp(o.kz_per_s * (h_m - self.z_target_m), -o.max_descent_mps, o.max_descent_mps)

    def step(self, t_s: float, estimate: Estimate, nav: NavState) -> Setpoint:
        o = self.opt
        h_m = nav.alt_m - self.ctx.cg_height_m
        if self.z_target_m is None:
            self.z_target_m = h_m
        if self.landing:
            return Setpoint(np.array([0.0, 0.0, o.land_speed_mps]), 0.0, land=True)
        if not estimate.valid or estimate.age_s > o.hold_after_s:
            if h_m < max(o.final_alt_m, o.blind_commit_alt_m) and self.was_aligned:
                # a pad larger than the view near the ground: the last step was
                # aligned, so the final landing sequence starts
                self.landing = True
                return Setpoint(np.array([0.0, 0.0, o.land_speed_mps]), 0.0, land=True)
            self.pid_x.reset(), self.pid_y.reset(), self.pid_yaw.reset()
            return Setpoint(np.array([0.0, 0.0, self._vertical(h_m)]), 0.0)
        s = estimate.states
        ex, ey = s.xc_px - self.cx, s.yc_px - self.cy
        v_right = self.pid_x(ex)
        v_fwd = -self.pid_y(ey)
        yaw_rate = self.pid_yaw(s.theta_rad)
        aligned = abs(ex) < o.align_tol_px and abs(ey) < o.align_tol_px and abs(s.theta_rad) < o.align_tol_theta_rad
        self.was_aligned = aligned
        fill = _image_fill(s, self.ctx.camera)
        if aligned and (h_m < o.final_alt_m or fill >= o.commit_fill):
            self.landing = True
            return Setpoint(np.array([0.0, 0.0, o.land_speed_mps]), 0.0, land=True)
        z_e = o.k_alt_m_per_px * abs(s.w_px - s.h_px)
        if aligned and h_m > z_e and abs(h_m - self.z_target_m) < o.z_reached_m:
            self.z_target_m = max(h_m - o.z_step_m, 0.0)  # Z_pos = Z_i - Z_f
        vn, ve = body_to_ned(v_fwd, v_right, nav.yaw_rad)
        return Setpoint(np.array([vn, ve, self._vertical(h_m)]), yaw_rate)


class ImprovedController:
    """Our controller: metric errors from the estimate, attitude-compensated,
    steered by a pad tracker that knows the navigation's velocity error.

    - The pad centre's ray (from Xc, Yc and the intrinsics) is rotated by the
      vehicle's attitude into the level frame and intersected with the pad's
      top (the ground, or ``pad_height_m`` above it where the site declares
      it: a box), plus the camera's mounting offset from the CG, giving the
      pad's horizontal offset from the CG in metres (NED): no
      coupling of tilt into position error, and gains that do not change
      with altitude (the paper's pixel gains do, by f / h).
    - The height is the mean of the autopilot's and the one the box size and
      the known pad size give (h = f sqrt(L W_pad / (W H))) where the two
      agree within 30%; the autopilot's alone where they do not (a pad cut by
      the image edge looks too small).
    - Each fresh (accepted) estimate's offset goes into a PadTracker
      (harness.guidance.pad_track): the pad's offset from the vehicle in NED
      and the navigation's velocity error, dead-reckoned between detections
      by the navigation's velocity. A box the image edge cuts still goes in:
      while approaching with a larger noise (``cut_box_sigma``: its centre no
      longer locates the pad's centre), while landing only along the image
      axis it is not cut across (a detector's box on the part of a pad that
      outgrows the view can lie anywhere along the cut axis). Why: the autopilot's velocity loop closes on an
      estimated velocity that is off by about 0.1 m/s (harness.dynamics.
      navigation), so a vehicle told to stand still drifts at minus that
      error: 0.1 m/s for the 3-5 s of a blind final descent is the pad's
      half-width. The navigation's position is no reference either: its
      error wanders at up to 0.2 m/s (this controller held the pad in the
      navigation's position frame before and landed 0.3-1.1 m off under a
      typical navigation). PX4's precision landing also falls back to a
      last known target position.
    - PD on the tracked offset (the derivative from the tracker's relative
      velocity), plus the tracked velocity error fed forward (the velocity
      loop flies the command minus the error); yaw by PID on theta.
    - On a moving carrier (the site's ``carrier_kind`` prior): the pad lies on
      its bed or deck (``carrier_surface_height_m`` above the ground or sea),
      and the tracker's b holds the pad's velocity plus the navigation's error
      (harness.guidance.pad_track): its prior is the vehicle's own velocity
      (the approach matched the carrier's), spread ``carrier_prior_share`` of
      the speed bound, and it may change at ``carrier_accel_sigma_mps2``; fed
      forward, the vehicle flies with the pad and the PD closes the offset.
      Nothing of the carrier's motion is given: only what the camera sees and
      the navigation says.
    - Continuous descent inside a cone: descend at a speed that falls off with
      the horizontal error (fast high, slow near the ground), hold while the
      error exceeds the cone; final landing below ``final_alt_m`` above the
      pad's top, or blind from below ``blind_commit_alt_m`` when the pad
      outgrows the view right after a centred step (as in PaperController).
    - During the final landing and while the estimate is lost it steers
      towards the tracked pad, the velocity error fed forward, and keeps
      learning that error from the detections. On a long pad
      (``long_pad_aspect``) those detections are fused, from the landing
      commit on, only across the pad's long axis (the direction taken from
      the last whole box before the commit): near the ground a detector may
      box only one end of a pad that fills the view along its length (L1's
      1.8 x 0.5 m pad), a box whose centre is still right across the pad.
      Freezing the learned velocity error instead (``freeze_vel_error_landing``,
      the previous default) leaves it stale while the navigation's error
      wanders through a landing of several seconds, and the PD loop, with no
      integral, then settles that stale error's share off the pad (0.2-0.3 m
      on the 0.5 m box of L4, where the skids need 0.15 m).
    """

    @dataclass(frozen=True)
    class Options:
        kp_pos_per_s: float = spec_field(0.9, lo=0.0, doc="(m/s) per m of offset. Chosen here: a time constant "
                                         "of about 1 s, slower than the autopilot's velocity loop")
        kd_pos: float = spec_field(0.1, lo=0.0, doc="Chosen here: light damping of the metric offset")
        kp_yaw: float = spec_field(0.8, lo=0.0, doc="(rad/s) per rad. Chosen here, as the paper controller's")
        max_speed_xy_mps: float = spec_field(1.5, lo=0.0, lo_open=True, doc="Chosen here: inside the tilt limit")
        max_yaw_rate_rps: float = spec_field(0.6, lo=0.0, lo_open=True, doc="Chosen here, as the paper controller's")
        descent_high_mps: float = spec_field(0.7, lo=0.0, lo_open=True, doc="descent speed above slow_alt_m. "
                                             "Chosen here: PX4's landing speed (MPC_LAND_SPEED 0.7 m/s)")
        descent_low_mps: float = spec_field(0.3, lo=0.0, lo_open=True, doc="descent speed below slow_alt_m. "
                                            "Chosen here: time to re-centre near the ground")
        slow_alt_m: float = spec_field(2.0, lo=0.0, doc="Chosen here: below it the pad soon fills the view")
        cone_m_per_m: float = spec_field(0.15, lo=0.0, lo_open=True, doc="allowed offset per metre of height. "
                                         "Chosen here: about 8.5 deg off the vertical")
        cone_min_m: float = spec_field(0.06, lo=0.0, lo_open=True, doc="Chosen here: the cone's floor near the ground")
        final_alt_m: float = spec_field(0.3, lo=0.0, doc="the paper's final-landing height")
        land_speed_mps: float = spec_field(0.6, lo=0.0, lo_open=True, doc="Chosen here: PX4's MPC_LAND_SPEED is "
                                           "0.7 m/s; 0.6 keeps touchdowns near 0.5 m/s, half the crash limit, and "
                                           "halves the blind final descent, during which the navigation's velocity "
                                           "error carries the vehicle")
        land_tol_m: float = spec_field(0.05, lo=0.0, lo_open=True, doc="Chosen here: centred within 5 cm to land "
                                       "below final_alt_m")
        blind_commit_alt_m: float = spec_field(1.5, lo=0.0, doc="land blind when detections stop below this, m. "
                                               "Chosen here, as the paper controller's")
        commit_fill: float = spec_field(0.6, lo=0.0, lo_open=True, hi=1.0, doc="land once the box spans this share "
                                        "of the image. Chosen here, as the paper controller's")
        hold_after_s: float = spec_field(0.5, lo=0.0, doc="hold after this long without an estimate, s. Chosen here")
        carrier_commit_size_ratio: float = spec_field(0.7, lo=0.0, doc="on a moving carrier, a box commits the "
                                                      "landing by its fill only where the height its size gives is "
                                                      "at least this share of the navigation's. Chosen here, as the "
                                                      "height fusion's 30 %: the ship detector boxed the deck's bare "
                                                      "edge at 0.44 of the height and committed a landing into the sea")
        land_max_speed_mps: float = spec_field(0.5, lo=0.0, doc="horizontal speed limit while landing, m/s. "
                                               "Chosen here: gentle corrections in ground effect")
        meas_sigma_m: float = spec_field(0.02, lo=0.0, lo_open=True, doc="offset measurement noise floor, m. "
                                         "Chosen here: a few pixels near the ground")
        meas_sigma_per_m: float = spec_field(0.015, lo=0.0, doc="offset noise per metre of height, m/m. Chosen "
                                             "here: 3 px of centroid noise (0.005) plus a 0.5 deg tilt error (0.009)")
        meas_sigma_rel: float = spec_field(0.15, lo=0.0, doc="offset noise per metre of offset: the height's "
                                           "error scales the offset. Chosen here: a baro error of 15 %")
        vel_error_sigma_mps: float = spec_field(PadTracker.Options.vel_error_sigma_mps, lo=0.0, lo_open=True,
                                                doc="the PadTracker's (harness.guidance.pad_track), m/s. "
                                                "Chosen here, as its own default says why")
        vel_error_tau_s: float = spec_field(PadTracker.Options.vel_error_tau_s, lo=0.0, lo_open=True,
                                            doc="the PadTracker's, s. Chosen here, as its own "
                                            "default says why")
        cut_box_sigma: float = spec_field(0.1, doc="noise added to a box the image edge cuts while approaching, "
                                          "per metre of the pad's length; negative: only its uncut axes are used, as "
                                          "while landing. Chosen here on oracle episodes under a typical navigation "
                                          "(seeds 1-8): 0.1 landed closer than 0.5, 2 or leaving cut boxes out")
        size_ratio_max: float = spec_field(2.5, lo=1.0, doc="a box whose size and the pad's give a height more "
                                           "than this factor off the navigation's is not fused. Chosen here: wide of a "
                                           "0.5 m baro error at 0.5 m, narrow enough to drop the small false boxes a "
                                           "detector finds on a pad that fills the view")
        freeze_vel_error_landing: bool = spec_field(False, doc="from the landing commit on, detections move the "
                                                    "tracked pad only, not the learned velocity error "
                                                    "(PadTracker.freeze_vel_error). Ours; off since the stage-2 "
                                                    "detectors box a long pad whole nearer the ground: with "
                                                    "long_pad_aspect instead it landed 16 of 18 development "
                                                    "episodes on L1, L2 and L4 in calm air where freezing "
                                                    "landed 13 (seed 8888, never a reported run)")
        long_pad_aspect: float = spec_field(2.5, lo=0.0, doc="a pad at least this many times longer than wide "
                                            "is fused, from the landing commit on, only across its long axis (0: "
                                            "never). Ours (class docstring). Chosen here: such a pad fills the view "
                                            "along its length while its width is well inside it (L1 is 3.6; every "
                                            "other shipped pad is under 1.4, its two axes cut about together)")
        carrier_accel_sigma_mps2: float = spec_field(1.0, lo=0.0, doc="on a moving carrier (the site's "
                                                     "carrier_kind prior), how fast the pad's velocity may change, "
                                                     "m/s^2 (PadTracker). Chosen here: a truck braking or turning "
                                                     "gently, a deck's surge and heave")
        carrier_prior_share: float = spec_field(0.25, lo=0.0, lo_open=True, doc="the pad's velocity prior on a "
                                                "moving carrier: the vehicle's own velocity (its approach matched "
                                                "the carrier's), spread this share of the carrier_max_speed_mps "
                                                "prior. Chosen here: a matched approach within a quarter of the "
                                                "speed bound")
        carrier_freeze_landing: bool = spec_field(True, doc="on a moving carrier, from the landing commit on "
                                                  "detections move the tracked pad only, not its velocity (learned "
                                                  "on the approach). Ours: near the deck a detector's box on a pad "
                                                  "that outgrows the view can jump, and a jump read as the pad's "
                                                  "velocity carried the vehicle off a 10 m/s truck's pad "
                                                  "(development seed 9003, never a reported run)")
        turn_window_s: float = spec_field(3.0, lo=0.0, lo_open=True, doc="on a truck, the span over "
                                          "which the tracked pad velocity's rate of turn is fitted, s. Chosen here: "
                                          "a few of the tracker's 1 s time constants")
        turn_min_speed_mps: float = spec_field(1.0, lo=0.0, doc="on a truck, the tracked speed below "
                                               "which no turn is fitted (its heading is noise), m/s. Chosen here")
        edge_anchor_sigma_m: float = spec_field(0.05, lo=0.0, doc="on a moving carrier, noise added to a pad "
                                                "centre found from a cut box's inside edge (_cut_box_offset), m. "
                                                "Chosen here: the box edge's few pixels and the side's choice")
        lead_full_alt_m: float = spec_field(3.0, lo=0.0, doc="on a moving carrier, above this height (the "
                                            "skids above the pad) the vehicle stands off the pad so its camera's "
                                            "axis points at it (_view_lead_m), m. Chosen here: the pad then fills "
                                            "a fifth of the view")
        lead_tilt_tau_s: float = spec_field(3.0, lo=0.0, lo_open=True, doc="on a moving carrier, the time "
                                            "constant of the mean tilt the stand-off is taken at, s. Chosen here: "
                                            "slower than the position loop's 1 s, so the two do not chase each other")
        carrier_edge_margin_px: float = spec_field(12.0, lo=0.0, doc="on a moving carrier, a box that comes "
                                                   "this close to the image edge is taken as cut by it, px "
                                                   "(EDGE_MARGIN_PX, 3, elsewhere). Chosen here on development "
                                                   "seeds 37001-37002 (trucks at 5 and 10 m/s, 12 episodes each, "
                                                   "never a reported run): 12 landed 18 of 24 on the pad, 3 landed "
                                                   "14, 25 landed 7 of 12 on 37001. The filtered box of a pad that "
                                                   "outgrows the view stops a few pixels short of the edge, and, "
                                                   "read as whole, its centre pulled the landing off the pad. Off "
                                                   "the development seeds no gain was measured: the recorded "
                                                   "campaign's 90 truck episodes (seed 60613) landed 51 with 12 and "
                                                   "51 with 3, 14 flips each way")
        lead_zero_alt_m: float = spec_field(1.0, lo=0.0, doc="on a moving carrier, below this height it stands "
                                            "right over the pad, m. Chosen here: a second of descent before the "
                                            "final landing")
        feed_forward: bool = spec_field(True, doc="command the tracked navigation velocity error on top (the "
                                        "velocity loop flies the command minus it). Ours (class docstring)")
        abort_when_blocked: int = spec_field(3, lo=0, doc="call the landing off (Setpoint.abort) once this many "
                                             "accepted estimates in a row judged the pad's area blocked (a detector "
                                             "with a depth image: harness.perception.zone); 0: never. Chosen here: "
                                             "0.15 s of frames, so one noisy depth frame aborts nothing")

    def __init__(self, options: ImprovedController.Options | None = None):
        self.opt = options or ImprovedController.Options()

    def reset(self, ctx: EpisodeContext) -> None:
        o = self.opt
        self.ctx = ctx
        self.blocked_in_a_row = 0
        self.Kinv = np.linalg.inv(ctx.camera.K)
        self.R_BC = ctx.camera.R_BC
        self.t_BC = np.asarray(ctx.camera.t_BC_m, float)
        length_m, width_m = ctx.priors.pad_size_m  # a prior the site declares (harness.plugins)
        self.pad_area_m2 = float(length_m * width_m)
        self.pad_long_m = float(max(length_m, width_m))
        self.pad_sides_m = (float(length_m), float(width_m))
        aspect = float(max(length_m, width_m) / max(min(length_m, width_m), 1e-6))
        self.long_pad = 0.0 < o.long_pad_aspect <= aspect
        # a long pad's short axis on the ground (unit north, east), from the last
        # whole box before the landing commit (the approach alone updates it)
        self.short_axis: np.ndarray | None = None
        # the pad's top above the ground where the site declares it (a box), m
        self.pad_top_m = float(ctx.priors.pad_height_m) if "pad_height_m" in ctx.priors else 0.0
        # on a moving carrier (what its site declares): the pad lies on its bed or deck, and moves
        kind = ctx.priors.carrier_kind if "carrier_kind" in ctx.priors else "static"
        self.moving = kind != "static"
        # a road vehicle turns steadily; a ship's velocity over a landing swings with the waves instead
        self.on_road = kind == "truck"
        if "carrier_surface_height_m" in ctx.priors:
            self.pad_top_m += float(ctx.priors.carrier_surface_height_m)
        bound = float(ctx.priors.carrier_max_speed_mps) if "carrier_max_speed_mps" in ctx.priors else 0.0
        self.f = float(ctx.camera.K[0, 0])
        self.yaw_pid = Pid(o.kp_yaw, 0.05, 0.05, o.max_yaw_rate_rps, ctx.control_dt_s)
        self.tracker = PadTracker(PadTracker.Options(
            vel_error_sigma_mps=o.vel_error_sigma_mps, vel_error_tau_s=o.vel_error_tau_s,
            carrier_accel_sigma_mps2=o.carrier_accel_sigma_mps2 if self.moving else 0.0), ctx.control_dt_s)
        self.carrier_prior_sigma_mps = max(o.vel_error_sigma_mps, o.carrier_prior_share * bound)
        self.landing = False
        self.mean_tilt: np.ndarray | None = None  # roll, pitch averaged (_view_lead_m)
        self.heading_log: list[tuple[float, float]] = []  # the tracked pad velocity's heading (_follow_turn)
        self.turn_rate_rps = 0.0
        self.was_centred = False
        self.hold_alt_m: float | None = None

    def _command(self, nav: NavState, limit_mps: float, kd: float = 0.0, lead_m=None) -> np.ndarray:
        """Horizontal velocity command towards the tracked pad, m/s (NED): PD on
        the offset (less ``lead_m``, where the vehicle should stand off it)
        plus the navigation's velocity error fed forward."""
        if not self.tracker.ready:  # nothing seen yet: hold still, or on a carrier fly on with it
            return np.asarray(nav.vel_ned_mps[:2], float).copy() if self.moving else np.zeros(2)
        r, b = self.tracker.offset_m, self.tracker.vel_error_mps
        if lead_m is not None:
            r = r - lead_m
        r_dot = -(np.asarray(nav.vel_ned_mps[:2], float) - b)  # the pad's motion relative to the vehicle
        v = self.opt.kp_pos_per_s * r + kd * r_dot
        speed = float(np.hypot(*v))
        if speed > limit_mps:
            v *= limit_mps / speed
        return v + b if self.opt.feed_forward else v

    def _measure(self, estimate: Estimate, nav: NavState, h_cam_m: float) -> None:
        """Fuse a fresh estimate's pad offset into the tracker: whole where the
        box lies inside the image; where the image edge cuts it, while
        approaching, whole with ``cut_box_sigma`` more noise, and while
        landing (the pad outgrows the view, and a detector's box on what is
        left of it can be anywhere) only along the image axes it is not cut
        across."""
        if not (estimate.valid and estimate.accepted):
            return
        o, s = self.opt, estimate.states
        inside = _axes_in_view(s, self.ctx.camera, o.carrier_edge_margin_px if self.moving else EDGE_MARGIN_PX)
        # a box whose size says the pad is far nearer or farther than the
        # navigation's height is not the pad (a cut box is smaller, so only
        # "far farther" is checked for it)
        h_nav = max(nav.alt_m - self.pad_top_m, 0.05)
        h_box = self.f * math.sqrt(self.pad_area_m2 / max(s.w_px * s.h_px, 1.0)) if s.w_px > 0 and s.h_px > 0 else math.inf
        if h_box > o.size_ratio_max * h_nav or (all(inside) and h_box < h_nav / o.size_ratio_max):
            return
        err = self.pad_offset_ned_m(s.xc_px, s.yc_px, nav, h_cam_m)
        sigma = o.meas_sigma_m + o.meas_sigma_per_m * h_cam_m + o.meas_sigma_rel * float(np.hypot(*err))
        if self.moving and not all(inside):
            z = self._cut_box_offset(s, nav, h_cam_m, inside, o.carrier_edge_margin_px)
            if z is not None:
                self.tracker.update(z, sigma + o.edge_anchor_sigma_m)
            return
        if self.landing and self.short_axis is not None:
            R_WC = self._R_WC(nav)
            u = self.short_axis
            # the image axis nearer to the pad's short axis must not cut the box
            nearer = 0 if abs(float(u @ R_WC[:2, 0])) >= abs(float(u @ R_WC[:2, 1])) else 1
            if inside[nearer]:
                self.tracker.update_along(float(u @ err), u, sigma)
            return
        if all(inside):
            self.tracker.update(err, sigma)
        elif not self.landing and o.cut_box_sigma >= 0:
            self.tracker.update(err, sigma + o.cut_box_sigma * self.pad_long_m)  # a cut box's centre is off
        else:
            R_WC = self._R_WC(nav)
            for axis in (0, 1):  # image x, image y
                u = R_WC[:2, axis]  # that image axis on the ground, NED
                n = float(np.hypot(*u))
                if inside[axis] and n > 1e-6:
                    self.tracker.update_along(float(u @ err) / n, u / n, sigma)

    def _cut_box_offset(self, s, nav: NavState, h_cam_m: float, inside: tuple[bool, bool],
                        margin_px: float) -> np.ndarray | None:
        """On a moving carrier, the pad centre's offset (north, east, m) from
        a box the image edge cuts along one image axis: the box's edge inside
        the image, moved by half the pad's side along that axis towards the
        cut. Why: flying with a fast carrier tilts the vehicle, and its
        downward camera with it, so the pad below sits near the image's edge
        and a cut box's centre, biased towards the image, would say the pad is
        nearer than it is (the vehicle lags and lands behind). The side is
        the one of the pad's known sides (a prior) that the uncut extent is
        not. The cut edge is the one nearer the image's border, and a box
        with both ends within ``margin_px`` of it (the margin that judged it
        cut, ``carrier_edge_margin_px``) has no edge to go by. Why the
        nearer one: a filtered box's edge at a border that the pad has
        outgrown stops a few pixels inside it, and the fixed 4 px test this
        replaced took such an edge, 4-12 px in, for the pad's own and
        placed the centre half a side the wrong way (development seeds
        37001 and 37101). None where the box is cut along both axes, or at
        both ends of one."""
        if inside[0] == inside[1]:
            return None
        c, sn = abs(math.cos(s.theta_rad)), abs(math.sin(s.theta_rad))
        ex, ey = 0.5 * (s.w_px * c + s.h_px * sn), 0.5 * (s.w_px * sn + s.h_px * c)
        cut_y = not inside[1]
        lo, hi = (s.yc_px - ey, s.yc_px + ey) if cut_y else (s.xc_px - ex, s.xc_px + ex)
        size = self.ctx.camera.height_px if cut_y else self.ctx.camera.width_px
        if lo < margin_px + 1.0 and hi > size - 2.0 - margin_px:  # cut at both ends: no edge to go by
            return None
        toward = -1.0 if lo < size - 1.0 - hi else 1.0  # towards the cut edge: the one nearer the border
        if cut_y:
            x_px, y_px, across_px = s.xc_px, s.yc_px - toward * ey, 2.0 * ex
        else:
            x_px, y_px, across_px = s.xc_px - toward * ex, s.yc_px, 2.0 * ey
        edge = self.pad_offset_ned_m(x_px, y_px, nav, h_cam_m)
        R_WC = self._R_WC(nav)
        u = toward * (R_WC[:2, 1] if cut_y else R_WC[:2, 0])
        n = float(np.hypot(*u))
        if n < 1e-6:
            return None
        across_m = across_px * max(h_cam_m, 0.05) / self.f
        length_m, width_m = self.pad_sides_m
        side = length_m if abs(across_m - width_m) <= abs(across_m - length_m) else width_m
        return edge + (u / n) * 0.5 * side

    def _follow_turn(self, t_s: float) -> None:
        """On a truck (the carrier_kind prior): while the tracked pad velocity is learned,
        keep its heading's history and rate of turn (a line fitted to the last
        ``turn_window_s``); once it is frozen for the final landing, turn it
        at that rate, as a carrier in a steady turn turns its velocity."""
        o = self.opt
        if not self.tracker.ready:
            return
        if self.tracker.vel_error_frozen:
            self.tracker.turn_vel_error(self.turn_rate_rps * self.ctx.control_dt_s)
            return
        b = self.tracker.vel_error_mps
        if float(np.hypot(*b)) < o.turn_min_speed_mps:
            self.heading_log.clear()
            self.turn_rate_rps = 0.0
            return
        self.heading_log.append((t_s, math.atan2(b[1], b[0])))
        while self.heading_log and t_s - self.heading_log[0][0] > o.turn_window_s:
            self.heading_log.pop(0)
        if len(self.heading_log) >= 10:
            ts, hs = np.array(self.heading_log).T
            self.turn_rate_rps = float(np.polyfit(ts - ts[0], np.unwrap(hs), 1)[0])

    def _view_lead_m(self, nav: NavState, h_cam_m: float, h_m: float) -> np.ndarray:
        """On a moving carrier, where the vehicle stands off the pad while high
        (north, east, m): where its camera's optical axis meets the pad's
        plane. Why: flying with a fast carrier tilts the vehicle, and with it
        the downward camera, by tens of degrees, so over the pad the pad sits
        at the image's edge or out of it; standing off by the axis' offset
        keeps it in the middle of the view. The share of it falls from 1
        above ``lead_full_alt_m`` to 0 at ``lead_zero_alt_m``, so the vehicle
        is over the pad for the final landing."""
        o = self.opt
        # the tilt it flies at on average (lead_tilt_tau_s), not this step's: the lead must not chase the tilt
        # its own commands cause
        a = min(1.0, self.ctx.control_dt_s / o.lead_tilt_tau_s)
        tilt = np.asarray(nav.euler_rad[:2], float)
        self.mean_tilt = tilt.copy() if self.mean_tilt is None else self.mean_tilt + a * (tilt - self.mean_tilt)
        share = _clamp((h_m - o.lead_zero_alt_m) / max(o.lead_full_alt_m - o.lead_zero_alt_m, 1e-6), 0.0, 1.0)
        if share <= 0.0:
            return np.zeros(2)
        K = self.ctx.camera.K
        level = dataclasses.replace(nav, euler_rad=np.array([*self.mean_tilt, nav.euler_rad[2]]))
        return share * self.pad_offset_ned_m(float(K[0, 2]), float(K[1, 2]), level, h_cam_m)

    def _R_WC(self, nav: NavState) -> np.ndarray:
        """The camera's axes in the world (NED) at the navigation's attitude."""
        return R_WB_from_euler(*nav.euler_rad) @ self.R_BC

    def _long_pad_short_axis(self, s, nav: NavState) -> np.ndarray | None:
        """The pad's short axis on the ground (unit north, east) from a whole
        box's edges, or None for a pad that is not long (``long_pad_aspect``)."""
        if not self.long_pad or not all(_axes_in_view(s, self.ctx.camera)):
            return None
        R_WC = self._R_WC(nav)
        # the W edge's direction in the image, then on the ground
        w_dir = math.cos(s.theta_rad) * R_WC[:2, 0] + math.sin(s.theta_rad) * R_WC[:2, 1]
        h_dir = -math.sin(s.theta_rad) * R_WC[:2, 0] + math.cos(s.theta_rad) * R_WC[:2, 1]
        short = h_dir if s.w_px >= s.h_px else w_dir
        n = float(np.hypot(*short))
        return short / n if n > 1e-6 else None

    def _landing(self, estimate: Estimate, nav: NavState, h_cam_m: float) -> Setpoint:
        o = self.opt
        if o.freeze_vel_error_landing or (self.moving and o.carrier_freeze_landing):
            self.tracker.freeze_vel_error()
        self._measure(estimate, nav, h_cam_m)
        v = self._command(nav, o.land_max_speed_mps)
        return Setpoint(np.array([v[0], v[1], o.land_speed_mps]), 0.0, land=True)

    def pad_offset_ned_m(self, xc: float, yc: float, nav: NavState, h_cg_m: float) -> np.ndarray:
        """Horizontal (north, east) offset of the pad centre from the vehicle's
        CG, m, for a CG ``h_cg_m`` above the pad's top; the camera's mounting
        offset (t_BC_m, body FRD) rotated by the attitude is added."""
        R_WB = R_WB_from_euler(*nav.euler_rad)
        ray_w = R_WB @ (self.R_BC @ (self.Kinv @ np.array([xc, yc, 1.0])))
        if ray_w[2] <= 1e-6:
            return np.zeros(2)
        cam_w = R_WB @ self.t_BC  # the camera's origin from the CG, NED
        h = max(h_cg_m - float(cam_w[2]), 0.05)  # the camera's height above the pad's top
        return cam_w[:2] + ray_w[:2] * (h / ray_w[2])

    def _blocked(self, estimate: Estimate) -> bool:
        """Whether to call the landing off: ``abort_when_blocked`` accepted estimates in a row judged the pad blocked."""
        if not (self.opt.abort_when_blocked and estimate.accepted and estimate.zone_clear is not None):
            return False
        self.blocked_in_a_row = 0 if estimate.zone_clear else self.blocked_in_a_row + 1
        return self.blocked_in_a_row >= self.opt.abort_when_blocked

    def step(self, t_s: float, estimate: Estimate, nav: NavState) -> Setpoint:
        o = self.opt
        if self._blocked(estimate):
            return Setpoint(np.zeros(3), 0.0, abort=True)
        if self.moving and not self.tracker.ready:  # the pad moves as the vehicle does, until seen otherwise
            self.tracker.start_moving(nav.vel_ned_mps, self.carrier_prior_sigma_mps)
        if self.on_road:
            self._follow_turn(t_s)
        self.tracker.predict(nav.vel_ned_mps)
        h_cam = nav.alt_m - self.pad_top_m  # the CG above the pad's top (the camera is t_BC_m from it)
        h_m = h_cam - self.ctx.cg_height_m  # the skids above the pad's top
        if self.landing:
            return self._landing(estimate, nav, h_cam)
        if not estimate.valid or estimate.age_s > o.hold_after_s:
            if h_m < o.blind_commit_alt_m and self.was_centred:
                self.landing = True  # the pad outgrew the view right above it
                return self._landing(estimate, nav, h_cam)
            self.hold_alt_m = h_m if self.hold_alt_m is None else self.hold_alt_m
            v = self._command(nav, o.max_speed_xy_mps)
            return Setpoint(np.array([v[0], v[1], _clamp(0.8 * (h_m - self.hold_alt_m), -0.5, 0.5)]), 0.0)
        self.hold_alt_m = None
        s = estimate.states
        h_box, h_nav = math.inf, h_cam  # the box's height, and the navigation's before the two are fused
        if s.w_px > 4 and s.h_px > 4:
            h_box = self.f * math.sqrt(self.pad_area_m2 / (s.w_px * s.h_px))
            # a pad cut by the image edge looks smaller, so the box height is an
            # upper bound; trust it only where it agrees with navigation
            if 0.7 * h_cam < h_box < 1.3 * h_cam:
                h_cam = 0.5 * (h_cam + h_box)
        # on a carrier, a box far larger than the pad can look from the navigation's height (the bare edge of
        # a deck or bed boxed as the pad) commits no landing by its fill
        fill_ok = not self.moving or h_box >= o.carrier_commit_size_ratio * h_nav
        self._measure(estimate, nav, h_cam)
        axis = self._long_pad_short_axis(s, nav)
        self.short_axis = axis if axis is not None else self.short_axis
        if not self.tracker.ready:  # a valid estimate that was never accepted cannot happen; be safe
            return Setpoint.hold()
        lead = self._view_lead_m(nav, h_cam, h_m) if self.moving else None
        v = self._command(nav, o.max_speed_xy_mps, kd=o.kd_pos, lead_m=lead)
        yaw_rate = self.yaw_pid(s.theta_rad)
        e = float(np.hypot(*(self.tracker.offset_m - (lead if lead is not None else 0.0))))
        cone = max(o.cone_min_m, o.cone_m_per_m * h_m)
        self.was_centred = e < cone
        fill = _image_fill(s, self.ctx.camera)
        low = h_m < o.final_alt_m or (fill >= o.commit_fill and fill_ok)
        if low and e < max(o.land_tol_m, cone) and abs(s.theta_rad) < 0.15:
            self.landing = True
            return self._landing(Estimate(None), nav, h_cam)  # this step's estimate is fused already
        base = o.descent_high_mps if h_m > o.slow_alt_m else o.descent_low_mps
        # below the final-landing height an unaligned vehicle holds and re-centres
        vz = base * max(0.0, 1.0 - e / cone) if h_m > o.final_alt_m else 0.0
        return Setpoint(np.array([v[0], v[1], vz]), yaw_rate)
