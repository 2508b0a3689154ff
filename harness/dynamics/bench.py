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
import os
import time

import click
import numpy as np

from harness import frames
from harness.dynamics.flight import Flight
from harness.dynamics.vehicle import quiet_stdout
from harness.dynamics.wind import WindSpec
from harness.seeding import Streams
from harness.types import Setpoint

#: Where the scripted flight and the baseline start, m above the ground.
START_ALT_M = 10.0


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


def _fly_once(sim_s: float, physics_hz: int, control_hz: int, seed: int) -> dict:
    t0 = time.perf_counter()
    flight = Flight(
        "f450", physics_hz, control_hz, init_pos_ned_m=np.array([0.0, 0.0, -START_ALT_M]),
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
    return {
        "wall_s": wall_s, "cpu_s": cpu_s, "setup_s": setup_s, "steps": n_control * flight.steps_per_control,
        "phase": str(status.phase),
        "touchdown_vd_mps": None if status.touchdown is None else float(status.touchdown.vel_ned_mps[2]),
    }


def run_dynamics_bench(
    sim_s: float = 40.0, physics_hz: int = 240, control_hz: int = 20, seed: int = 0, repeat: int = 5
) -> dict:
    """Fly the scripted flight ``repeat`` times and time it; returns the figures.

    The headline figures are those of the fastest repeat (as timeit advises:
    slower repeats measure the other processes sharing the machine); the
    median and the load average are reported beside them.
    """
    runs = [_fly_once(sim_s, physics_hz, control_hz, seed) for _ in range(max(1, int(repeat)))]
    walls = sorted(r["wall_s"] for r in runs)
    best = min(runs, key=lambda r: r["wall_s"])
    median_wall = walls[len(walls) // 2]
    base_rtf = max(_baseline_rtf(sim_s, physics_hz) for _ in range(max(1, int(repeat))))
    rtf = sim_s / best["wall_s"]
    return {
        "real_time_factor": rtf,
        "steps_per_s": best["steps"] / best["wall_s"],
        "real_time_factor_median": sim_s / median_wall,
        "real_time_factor_cpu": sim_s / best["cpu_s"],
        "repeat": len(runs),
        "sim_s": sim_s,
        "wall_s": best["wall_s"],
        "cpu_s": best["cpu_s"],
        "setup_ms": best["setup_s"] * 1e3,
        "physics_hz": physics_hz,
        "control_hz": control_hz,
        "phase": best["phase"],
        "touchdown_vd_mps": best["touchdown_vd_mps"],
        "baseline": "JSBSim's shipped F450 (engines + propellers, no autopilot), fdm.run() alone",
        "baseline_real_time_factor": base_rtf,
        "ratio_to_baseline": rtf / base_rtf,
        "load_average_1min": os.getloadavg()[0],
    }


def _baseline_rtf(sim_s: float, physics_hz: int) -> float:
    import jsbsim

    with quiet_stdout():
        fdm = jsbsim.FGFDMExec(None, None)
        fdm.set_debug_level(0)
        fdm.set_dt(1.0 / physics_hz)
        fdm.load_model("F450")
        fdm["ic/h-agl-ft"] = frames.m_to_ft(START_ALT_M)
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
@click.option("--repeat", default=5, show_default=True, help="flights timed; the fastest is reported")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def bench_dynamics_cmd(sim_s: float, control_hz: int, repeat: int, as_json: bool):
    """Steps per second and real-time factor of the vehicle + autopilot at 240 Hz."""
    r = run_dynamics_bench(sim_s=sim_s, control_hz=control_hz, repeat=repeat)
    if as_json:
        click.echo(json.dumps(r))
        return
    click.echo(f"scripted flight: {r['sim_s']:.0f} s at {r['physics_hz']} Hz physics/autopilot, "
               f"{r['control_hz']} Hz setpoints, one core -> {r['phase']}")
    click.echo(f"  steps per second   {r['steps_per_s']:10.0f}")
    click.echo(f"  real-time factor   {r['real_time_factor']:10.0f} x   (wall {r['wall_s']:.3f} s, cpu {r['cpu_s']:.3f} s; "
               f"best of {r['repeat']}, median {r['real_time_factor_median']:.0f} x, load {r['load_average_1min']:.1f})")
    click.echo(f"  set-up             {r['setup_ms']:10.1f} ms")
    click.echo(f"  baseline (JSBSim F450, run() only) {r['baseline_real_time_factor']:.0f} x; "
               f"ratio {r['ratio_to_baseline']:.2f}")
