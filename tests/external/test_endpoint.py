"""The vehicle's MAVLink endpoint and autopilot against a real pymavlink client, no episode:
what it streams, how it answers commands, and which setpoints and landing targets it refuses."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from harness.external.autopilot import ACCEPTED, DENIED, TEMPORARILY_REJECTED, UNSUPPORTED, Autopilot  # noqa: E402
from harness.external.endpoint import Endpoint, statustext_chunks  # noqa: E402
from harness.external.modes import Mode, custom_mode, mode_of  # noqa: E402
from harness.external.precland import MAV_FRAME_BODY_FRD, MAV_FRAME_LOCAL_NED  # noqa: E402
from harness.external.session import free_udp_port  # noqa: E402
from harness.types import NavState  # noqa: E402


def nav_at(t: float, pos=(1.0, -2.0, -5.0), yaw: float = 0.3) -> NavState:
    return NavState(t, np.array(pos, float), np.zeros(3), np.array([0.0, 0.0, yaw]), np.zeros(3), -pos[2], False)


class Link:
    """A stack's side (pymavlink, udpin) and the vehicle's (Endpoint + Autopilot) on localhost."""

    def __init__(self, kind: str = "px4"):
        from harness.camera.renderer import default_camera

        port = free_udp_port()
        self.client = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1, source_component=191)
        self.camera = default_camera()
        self.vehicle = Endpoint(port, kind, camera=self.camera, camera_uri="file:///tmp/camera.json")
        self.pilot = Autopilot(kind, nav_at(0.0))
        self.t = 0.0
        self.said: list[str] = []  # every STATUSTEXT the autopilot had to say, whole

    def step(self, dt: float = 0.05) -> None:
        """One control step of the vehicle: publish, then act on what arrived."""
        self.t += dt
        nav = nav_at(self.t)
        self.said += self.pilot.statustext
        self.vehicle.publish(nav, self.pilot)
        for msg in self.vehicle.receive(0.02):
            self.vehicle.handle(msg, nav, self.pilot)

    def expect(self, kind: str, tries: int = 20):
        for _ in range(tries):
            self.step()
            msg = self.client.recv_match(type=kind, blocking=True, timeout=0.05)
            if msg is not None:
                return msg
        raise AssertionError(f"no {kind} from the vehicle")

    def command(self, cmd: int, *params: float) -> int:
        p = [*params, *[0.0] * (7 - len(params))]
        self.client.mav.command_long_send(1, 1, cmd, 0, *p)
        ack = self.expect("COMMAND_ACK")
        assert ack.command == cmd
        return ack.result

    def close(self) -> None:
        self.client.close()
        self.vehicle.close()


@pytest.fixture
def link():
    ln = Link()
    ln.expect("HEARTBEAT")  # the client now knows the vehicle's address
    ln.client.mav.heartbeat_send(18, 8, 0, 0, 4)
    yield ln
    ln.close()


def test_streams_speak_px4_from_the_estimate(link):
    hb = link.expect("HEARTBEAT")
    assert hb.autopilot == mavutil.mavlink.MAV_AUTOPILOT_PX4 and hb.base_mode & 128  # armed
    assert mode_of("px4", hb.custom_mode) is Mode.HOLD
    pos = link.expect("LOCAL_POSITION_NED")
    assert (pos.x, pos.y, pos.z) == pytest.approx((1.0, -2.0, -5.0))
    assert link.expect("ATTITUDE").yaw == pytest.approx(0.3)
    assert link.expect("EXTENDED_SYS_STATE").landed_state == 2  # in air
    assert abs(link.expect("SYSTEM_TIME").time_boot_ms - link.t * 1e3) <= 100  # simulated time, not wall


def test_commands_are_answered_as_px4_would(link):
    assert link.command(400, 1) == ACCEPTED  # arm: already armed in the air
    assert link.command(400, 0) == DENIED  # disarm in flight
    # offboard needs a setpoint stream first (PX4's commander), then it is accepted
    assert link.command(176, 1, 6, 0) == TEMPORARILY_REJECTED
    link.client.mav.set_position_target_local_ned_send(0, 1, 1, MAV_FRAME_LOCAL_NED, 0b100111000111,
                                                       0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0.0, 0)
    link.step()
    assert link.command(176, 1, 6, 0) == ACCEPTED
    assert link.pilot.mode is Mode.OFFBOARD
    sp = link.pilot.setpoint(nav_at(link.t), landed=False)
    assert sp.vel_ned_mps[0] == pytest.approx(0.5) and not sp.land
    assert link.command(21) == ACCEPTED and link.pilot.mode is Mode.LAND  # NAV_LAND: PX4's plain AUTO.LAND
    assert link.command(176, 1, 4, 9) == ACCEPTED and link.pilot.mode is Mode.PRECLAND
    assert link.command(31337) == UNSUPPORTED
    assert link.pilot.counters.ignored == 1
    assert link.pilot.modes == ["hold", "offboard", "land", "precland"]


def test_a_landing_target_in_the_wrong_frame_is_ignored_and_counted(link):
    def target(frame: int, valid: int = 1):
        link.client.mav.landing_target_send(int(link.t * 1e6), 0, frame, 0.0, 0.0, 5.0, 0.0, 0.0, 0.4, -0.3, 0.0,
                                            [1, 0, 0, 0], 2, valid)
        link.step()

    target(MAV_FRAME_BODY_FRD)  # ArduPilot's frame: PX4 refuses it
    target(MAV_FRAME_LOCAL_NED, valid=0)  # no position: PX4 uses positions only
    assert link.pilot.target is None
    assert link.pilot.counters.landing_targets_ignored == 2 and link.pilot.counters.landing_targets == 0
    first = link.expect("STATUSTEXT")
    chunks = [first]
    while len(chunks[-1].text) == 50:  # a long text comes in MAVLink 2 chunks: one id, chunk_seq 0, 1, ...
        chunks.append(link.expect("STATUSTEXT"))
    assert len(chunks) > 1 and {c.id for c in chunks} == {first.id} and first.id != 0
    assert [c.chunk_seq for c in chunks] == list(range(len(chunks)))
    text = "".join(c.text for c in chunks)
    assert text.startswith("landing target: coordinate frame 12 unsupported") and len(text) > 50
    assert text == link.said[0]
    target(MAV_FRAME_LOCAL_NED)
    assert link.pilot.counters.landing_targets == 1
    assert link.pilot.target.pos_ned_m == pytest.approx([0.4, -0.3, 0.0])


def test_a_statustext_is_cut_into_chunks_as_mavlink_2_cuts_it():
    assert statustext_chunks("short", 7) == [(b"short", 0, 0)]
    assert statustext_chunks("x" * 120, 7) == [(b"x" * 50, 7, 0), (b"x" * 50, 7, 1), (b"x" * 20, 7, 2)]
    assert statustext_chunks("y" * 100, 3)[-1] == (b"", 3, 2)  # a multiple of 50 ends on an empty chunk


def test_ardupilot_takes_body_frd_with_a_distance():
    ln = Link("ardupilot")
    try:
        hb = ln.expect("HEARTBEAT")
        assert hb.autopilot == mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.custom_mode == custom_mode(
            "ardupilot", Mode.HOLD) == 5  # LOITER
        for frame, dist in ((MAV_FRAME_LOCAL_NED, 5.0), (MAV_FRAME_BODY_FRD, 0.0), (MAV_FRAME_BODY_FRD, 5.0)):
            ln.client.mav.landing_target_send(0, 0, frame, 0.0, 0.0, dist, 0, 0, 0.0, 0.0, 5.0, [1, 0, 0, 0], 2, 1)
            ln.step()
        # the image's angles with no distance: ArduPilot needs a rangefinder for those, and none is fitted
        ln.client.mav.landing_target_send(0, 0, MAV_FRAME_BODY_FRD, 0.1, 0.0, 0.0, 0, 0, 0, 0, 0, [1, 0, 0, 0], 2, 0)
        ln.step()
        c = ln.pilot.counters
        assert (c.landing_targets, c.landing_targets_ignored) == (1, 3)
        assert "angles without a distance need a rangefinder: 1" in [f"{k.split(': ', 1)[1]}: {v}"
                                                                     for k, v in c.ignored_why.items()]
        # straight down the body's z from 5 m up: the target is under the vehicle
        assert ln.pilot.target.pos_ned_m == pytest.approx([1.0, -2.0, 0.0])
        assert ln.command(176, 1, 9) == ACCEPTED and ln.pilot.mode is Mode.PRECLAND  # LAND
    finally:
        ln.close()


def test_message_interval_and_requests(link):
    assert link.command(511, mavutil.mavlink.MAVLINK_MSG_ID_ATTITUDE, -1) == ACCEPTED
    link.step()
    while link.client.recv_match(blocking=False) is not None:
        pass
    for _ in range(10):
        link.step()
        msg = link.client.recv_match(type="ATTITUDE", blocking=False)
        assert msg is None
    assert link.command(512, mavutil.mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == ACCEPTED
    assert link.expect("AUTOPILOT_VERSION").capabilities & 8192  # MAVLink 2
    assert link.command(511, mavutil.mavlink.MAVLINK_MSG_ID_DISTANCE_SENSOR, 50000) == DENIED  # none fitted


def test_camera_information_comes_from_the_camera_component(link):
    assert link.command(512, mavutil.mavlink.MAVLINK_MSG_ID_CAMERA_INFORMATION) == ACCEPTED
    info = link.expect("CAMERA_INFORMATION")
    assert info.get_srcComponent() == mavutil.mavlink.MAV_COMP_ID_CAMERA
    assert (info.resolution_h, info.resolution_v) == (link.camera.width_px, link.camera.height_px)
    # the focal length over the sensor width is K's fx over the image width, whatever the pitch
    assert info.focal_length / info.sensor_size_h == pytest.approx(link.camera.K[0][0] / link.camera.width_px, 1e-5)
    assert info.cam_definition_uri == "file:///tmp/camera.json"


def test_the_endpoint_takes_mavlink_only_from_its_stack(link):
    """Once the stack has spoken, another local sender (another port) or the stack's socket under another
    system id cannot command the vehicle: counted, never handled."""
    link.client.mav.heartbeat_send(18, 8, 0, 0, 4)
    link.step()
    assert link.vehicle.peer is not None and link.vehicle.foreign == 0
    intruder = mavutil.mavlink_connection(f"udpout:127.0.0.1:{link.vehicle.sock.getsockname()[1]}",
                                          source_system=1, source_component=191)
    try:
        for _ in range(3):
            intruder.mav.command_long_send(1, 1, 21, 0, 0, 0, 0, 0, 0, 0, 0)  # NAV_LAND
            link.step()
        assert link.pilot.mode is Mode.HOLD and link.vehicle.foreign == 3
        link.client.mav.srcSystem = 42  # the stack's own socket, another system id
        link.client.mav.command_long_send(1, 1, 21, 0, 0, 0, 0, 0, 0, 0, 0)
        link.step()
        assert link.pilot.mode is Mode.HOLD and link.vehicle.foreign == 4
        link.client.mav.srcSystem = 1
        assert link.command(21) == ACCEPTED and link.pilot.mode is Mode.LAND  # the stack itself still can
    finally:
        intruder.close()


def test_obstacle_distance_is_taken_and_not_acted_on_while_landing(link):
    """PX4's collision prevention (CP_DIST) works in Position mode only: in LAND and OFFBOARD an
    OBSTACLE_DISTANCE from a companion computer changes no setpoint, and is not an unknown command."""
    assert link.command(176, 1, 6, 0) == TEMPORARILY_REJECTED
    link.client.mav.set_position_target_local_ned_send(0, 1, 1, MAV_FRAME_LOCAL_NED, 0b100111000111,
                                                       0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0.0, 0)
    link.step()
    assert link.command(176, 1, 6, 0) == ACCEPTED
    for mode_cmd in ((), (21,)):
        if mode_cmd:
            assert link.command(*mode_cmd) == ACCEPTED and link.pilot.mode is Mode.LAND
        before = link.pilot.setpoint(nav_at(link.t), landed=False)
        # 72 sectors of 5 degrees, an obstacle 0.3 m away in every one (cm; MAV_DISTANCE_SENSOR_INFRARED)
        link.client.mav.obstacle_distance_send(int(link.t * 1e6), 3, [30] * 72, 5, 20, 2000)
        got = link.vehicle.receive(0.5)
        assert [m.get_type() for m in got] == ["OBSTACLE_DISTANCE"]
        for msg in got:
            link.vehicle.handle(msg, nav_at(link.t), link.pilot)
        after = link.pilot.setpoint(nav_at(link.t), landed=False)
        assert np.array_equal(before.vel_ned_mps, after.vel_ned_mps) and before.land == after.land
    assert link.pilot.counters.ignored == 0 and link.vehicle.foreign == 0


@pytest.mark.parametrize("kind", ["px4", "ardupilot"])
def test_non_finite_fields_never_reach_the_autopilot(kind):
    """NaN or infinite fields in a setpoint (position, velocity, an unmasked yaw or yaw rate) or a landing
    target (position, distance, angles) are ignored and counted; the same message with finite fields is taken."""
    nan, inf = float("nan"), float("inf")
    pilot = Autopilot(kind, nav_at(0.0))
    nav = nav_at(1.0)

    class Msg:
        def __init__(self, **kw):
            self.__dict__.update(kw)

    vel_only = 0b010111000111  # velocity and yaw rate taken; position, acceleration and yaw ignored
    frame = MAV_FRAME_LOCAL_NED
    bad_setpoints = [dict(vx=nan, vy=0.0, vz=0.0, yaw=0.0, yaw_rate=0.0, type_mask=vel_only),
                     dict(vx=0.5, vy=0.0, vz=0.0, yaw=0.0, yaw_rate=inf, type_mask=vel_only),
                     dict(vx=0.5, vy=0.0, vz=0.0, yaw=nan, yaw_rate=0.0, type_mask=0b100111000111)]  # yaw taken
    for sp in bad_setpoints:
        pilot.offboard_setpoint(Msg(x=0.0, y=0.0, z=0.0, coordinate_frame=frame, **sp), nav)
    assert pilot.counters.setpoints == 0 and pilot.counters.ignored == len(bad_setpoints)
    pilot.offboard_setpoint(Msg(x=0.0, y=0.0, z=0.0, coordinate_frame=frame, **{**bad_setpoints[0], "vx": 0.5}), nav)
    assert pilot.counters.setpoints == 1

    if kind == "px4":
        target = dict(frame=MAV_FRAME_LOCAL_NED, position_valid=1, distance=0.0, angle_x=0.0, angle_y=0.0)
        bad = [dict(x=nan, y=0.0, z=0.0), dict(x=0.0, y=inf, z=0.0)]
    else:
        target = dict(frame=MAV_FRAME_BODY_FRD, x=0.0, y=0.0, z=5.0)
        bad = [dict(position_valid=1, distance=nan), dict(position_valid=0, distance=inf, angle_x=0.1, angle_y=0.0),
               dict(position_valid=0, distance=5.0, angle_x=nan, angle_y=0.0)]
    for b in bad:
        pilot.landing_target(Msg(time_usec=0, **{**target, "x": 0.0, "y": 0.0, "z": 5.0, "distance": 5.0,
                                                "angle_x": 0.0, "angle_y": 0.0, **target, **b}), nav)
    assert pilot.target is None and pilot.counters.landing_targets_ignored == len(bad)
    pilot.landing_target(Msg(time_usec=0, **{"x": 0.3, "y": 0.0, "z": 5.0, "distance": 5.0, "angle_x": 0.0,
                                            "angle_y": 0.0, **target, "position_valid": 1}), nav)
    assert pilot.counters.landing_targets == 1 and np.isfinite(pilot.target.pos_ned_m).all()


def test_a_flood_is_read_up_to_its_budget_and_the_rest_dropped_and_counted(link, monkeypatch):
    """A receive call reads at most RECEIVE_BUDGET datagrams, then drops at most FLOOD_DRAIN more unread
    and counts them, so a stack that sends faster than the harness reads cannot hold the loop (budgets made
    small here so that the socket's own buffer, some 250 small datagrams, holds a flood of them)."""
    from harness.external import endpoint

    monkeypatch.setattr(endpoint, "RECEIVE_BUDGET", 40)
    monkeypatch.setattr(endpoint, "FLOOD_DRAIN", 100)
    while link.vehicle.receive(0.1):  # what the fixture's client sent before
        pass
    for _ in range(200):
        link.client.mav.heartbeat_send(18, 8, 0, 0, 4)
    got = link.vehicle.receive(0.5)
    assert len(got) == 40 and link.vehicle.flooded == 100
    rest = link.vehicle.receive(0.5)
    assert len(rest) == 40 and link.vehicle.flooded == 120  # 60 were left: 40 read, 20 dropped
    link.client.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    assert [m.get_type() for m in link.vehicle.receive(0.5)] == ["COMMAND_LONG"]


def test_a_command_whose_whole_number_parameter_is_not_one_is_denied_and_counted(link):
    """A message id, an interval or a mode that is NaN, infinite or past 32 bits (the fuzzer's find:
    MAV_CMD_SET_MESSAGE_INTERVAL with an infinite id raised inside the endpoint) is DENIED, never converted."""
    inf, nan = float("inf"), float("nan")
    assert link.command(511, inf, 1e6) == DENIED  # SET_MESSAGE_INTERVAL
    assert link.command(511, 30, nan) == DENIED
    assert link.command(512, nan) == DENIED  # REQUEST_MESSAGE
    assert link.command(176, 1, 3e9, 0) == DENIED  # DO_SET_MODE
    assert link.pilot.counters.ignored == 4
    assert link.command(511, 30, 1e5) == ACCEPTED and link.pilot.counters.ignored == 4  # a whole one is taken
