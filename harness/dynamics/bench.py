"""``harness bench dynamics``: speed of the vehicle + autopilot at 240 Hz.

A 40 s scripted flight from 10 m: hover, lateral moves north and east, back,
descent, the autopilot's landing, touchdown and sitting on the pad, with the
setpoints sent at the control rate (20 Hz) and the autopilot and physics at
240 Hz, on one core (one process, one thread). Figures: physics steps per
wall-clock second and the real-time factor (simulated s per wall s); the
baseline, in the same run, is JSBSim's own shipped F450 model (engines and
propellers, no autopilot) stepped for the same simulated time.
"""

from __future__ import annotations

import json
import time

import click
import numpy as np

from harness.dynamics.flight import Flight
from harness.dynamics.vehicle import _quiet_stdout
from harness.dynamics.wind import WindSpec
from harness.seeding import Streams
from harness.types import Setpoint


def scripted_setpoint(t_s: float, alt_m: float) -> Setpoint:
    """The bench's flight plan: NED velocity setpoints (m/s) by time (s)."""
    if t_s < 5.0:
        return Setpoint(np.zeros(3))
    if t_s < 10.0:
        return Setpoint(np.array([1.0, 0.0, 0.0]))
    if t_s < 15.0:
        return Setpoint(np.array([0.0, 1.0, 0.0]), yaw_rate_rps=0.3)
    if t_s < 20.0:
        return Setpoint(np.array([-1.0, -1.0, 0.0]))
    if alt_m > 1.5:
        return Setpoint(np.array([0.0, 0.0, 0.8]))
    return Setpoint(np.zeros(3), land=True)


def run_dynamics_bench(sim_s: float = 40.0, physics_hz: int = 240, control_hz: int = 20, seed: int = 0) -> dict:
    """Fly the scripted flight and time it; returns the figures as a dict."""
    t0 = time.perf_counter()
    flight = Flight(
        "f450", physics_hz, control_hz, init_pos_ned_m=np.array([0.0, 0.0, -10.0]),
        wind=WindSpec(speed_mps=2.0, from_deg=300.0, turbulence="light"), streams=Streams.from_seed(seed),
    )
    setup_s = time.perf_counter() - t0
    n_control = int(round(sim_s * control_hz))
    state = flight.state
    cpu0, t1 = time.process_time(), time.perf_counter()
    for _ in range(n_control):
        state = flight.step(scripted_setpoint(state.t_s, state.alt_m))
    wall_s = time.perf_counter() - t1
    cpu_s = time.process_time() - cpu0
    status = flight.status
    flight.close()
    steps = n_control * flight.steps_per_control
    base_rtf = _baseline_rtf(sim_s, physics_hz)
    rtf = sim_s / wall_s
    return {
        "real_time_factor": rtf,
        "steps_per_s": steps / wall_s,
        "sim_s": sim_s,
        "wall_s": wall_s,
        "cpu_s": cpu_s,
        "setup_ms": setup_s * 1e3,
        "physics_hz": physics_hz,
        "control_hz": control_hz,
        "phase": status.phase,
        "touchdown_vd_mps": None if status.touchdown is None else float(status.touchdown.vel_ned_mps[2]),
        "baseline": "JSBSim's shipped F450 (engines + propellers, no autopilot), fdm.run() alone",
        "baseline_real_time_factor": base_rtf,
        "ratio_to_baseline": rtf / base_rtf,
    }


def _baseline_rtf(sim_s: float, physics_hz: int) -> float:
    import jsbsim

    with _quiet_stdout():
        fdm = jsbsim.FGFDMExec(None, None)
        fdm.set_debug_level(0)
        fdm.set_dt(1.0 / physics_hz)
        fdm.load_model("F450")
        fdm["ic/h-agl-ft"] = 33.0
        fdm.run_ic()
    run = fdm.run
    n = int(round(sim_s * physics_hz))
    t0 = time.perf_counter()
    for _ in range(n):
        run()
    return sim_s / (time.perf_counter() - t0)


@click.command("dynamics")
@click.option("--sim-s", default=40.0, show_default=True, help="simulated seconds of the scripted flight")
@click.option("--control-hz", default=20, show_default=True, help="setpoint rate, Hz (must divide 240)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def bench_dynamics_cmd(sim_s: float, control_hz: int, as_json: bool):
    """Steps per second and real-time factor of the vehicle + autopilot at 240 Hz."""
    r = run_dynamics_bench(sim_s=sim_s, control_hz=control_hz)
    if as_json:
        click.echo(json.dumps(r))
        return
    click.echo(f"scripted flight: {r['sim_s']:.0f} s at {r['physics_hz']} Hz physics/autopilot, "
               f"{r['control_hz']} Hz setpoints, one core -> {r['phase']}")
    click.echo(f"  steps per second   {r['steps_per_s']:10.0f}")
    click.echo(f"  real-time factor   {r['real_time_factor']:10.0f} x   (wall {r['wall_s']:.3f} s, cpu {r['cpu_s']:.3f} s)")
    click.echo(f"  set-up             {r['setup_ms']:10.1f} ms")
    click.echo(f"  baseline (JSBSim F450, run() only) {r['baseline_real_time_factor']:.0f} x; "
               f"ratio {r['ratio_to_baseline']:.2f}")
