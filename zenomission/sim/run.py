"""One closed-loop run: vehicle stub, sensor, link, planner, on a simulated clock (no wall time).

Events are processed in time order: navigation at ``NAV_HZ`` (10 Hz) and sensor samples
at the sensor's frequency, each at exact multiples of its period, and the link's
deliveries (a command reaching the vehicle, its answer reaching the planner: see
:mod:`zenomission.sim.link`). The vehicle is integrated between events. One record per
sensor sample (:mod:`zenomission.record`), written as the run goes when a
:class:`~zenomission.record.LogWriter` is given.

The run ends when the planner is done, when the commander gives up on the vehicle, or
at ``max_time_s``: the planner then sends the vehicle home and the run is marked timed
out (``RunResult.stopped`` says why).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Final

import numpy as np

from zenomission.collector import collector_paused
from zenomission.errors import interruption
from zenomission.estimate import vehicle_model
from zenomission.geo import FastFrame
from zenomission.mission import Mission
from zenomission.nav import NavStatus
from zenomission.params import Params
from zenomission.planning.planner import Planner, Tracker
from zenomission.planning.sequencer import Sequencer
from zenomission.record import LogWriter, RunResult
from zenomission.sim.autopilot import SimAutopilot
from zenomission.sim.field import Field
from zenomission.sim.link import SimLink
from zenomission.sim.navigation import NavErrorModel
from zenomission.sim.scenario import Scenario
from zenomission.sim.sensor import Sensor
from zenomission.sim.vehicle import State, Vehicle

NAV_HZ: Final = 10.0
#: The vehicles ``simulate`` flies: Zeno's mission manager, or ArduPilot.
AUTOPILOTS: Final = ("zeno", "ardupilot")
#: How the loop steps: ``block`` takes the planner's quiet paths where nothing can
#: happen (see :meth:`Planner.quiet_tick`), ``step`` calls it in full on every step (the
#: reference: both give the same log, byte for byte).
STEPPINGS: Final = ("block", "step")
#: The vehicle is integrated in steps no longer than this (s).
MAX_STEP_S: Final = 0.1


class _Clock:
    """The simulated time (s), shared by the loop and the link."""

    t_s = 0.0


def simulate(
    params: Params,
    scenario: Scenario,
    tracker: Tracker,
    seed: int | None = None,
    max_time_s: float = 7200.0,
    progress: Callable[[float], None] | None = None,
    replay: Mission | None = None,
    writer: LogWriter | None = None,
    autopilot: str = "zeno",
    frame: str = "sub",
    stepping: str = "block",
) -> RunResult:
    """Run one mission in closed loop until the planner is done or ``max_time_s`` (s).

    ``seed`` overrides the scenario's; it seeds every random draw (sensor noise, link
    losses). With ``replay`` the planner flies that mission, from its home, instead of
    exploring. With ``writer`` the log is written as the run goes (the caller closes it).
    ``autopilot`` is the vehicle's: Zeno's mission manager (``zeno``) or ArduPilot
    (``ardupilot``, :mod:`zenomission.sim.autopilot`; ``frame`` ``sub`` or ``boat``).
    """
    if stepping not in STEPPINGS:
        raise ValueError(f"stepping {stepping!r}: one of {', '.join(STEPPINGS)}")
    quiet = stepping == "block"
    if autopilot not in AUTOPILOTS:
        raise ValueError(f"autopilot {autopilot!r}: one of {', '.join(AUTOPILOTS)}")
    run_seed = scenario.seed if seed is None else seed
    rng = np.random.default_rng(run_seed)
    fast = FastFrame(params.area.frame)
    start_ll = replay.home_ll_deg if replay else (scenario.start_ll_deg or params.launch_ll_deg)
    n0, e0 = fast.ll2ned(*start_ll)
    yaw0 = 0.0
    if replay:  # at rest facing the first waypoint, as the estimate assumes
        n1, e1 = fast.ll2ned(*replay.waypoints[0].ll)
        yaw0 = math.atan2(e1 - e0, n1 - n0)
    vehicle = Vehicle(fast.ll2ned, n0, e0, yaw_rad=yaw0, model=vehicle_model(params))
    vehicle.current_ne_mps = scenario.current_ne_mps
    if scenario.nav.active:  # steering by its own estimate from the start
        vehicle.nav_dn_m, vehicle.nav_de_m = scenario.nav.bias_ne_m
    moving_water = scenario.current_ne_mps != (0.0, 0.0)
    world = Field.from_scenario(scenario, fast)
    # Each kind of draw has its own generator, so that adding one leaves the others alone.
    sensor = Sensor.for_scenario(world, scenario, params, rng, np.random.default_rng([run_seed, 2]))
    nav_error = (
        NavErrorModel(scenario.nav, np.random.default_rng([run_seed, 3]))
        if scenario.nav.active
        else None
    )
    told: tuple[float, float] | None = None
    result = RunResult(
        params=params, scenario=scenario, tracker=tracker.name, seed=run_seed, field_=world
    )
    pending: list[str] = []
    clock = _Clock()

    def log(t_s: float, text: str) -> None:
        pending.append(text)
        result.event_list.append((t_s, text))

    link: SimLink | SimAutopilot
    commander: Sequencer | SimAutopilot
    reported = [n0, e0]  # the last position reported (NED m): an autopilot steers from it
    if autopilot == "ardupilot":
        link = commander = SimAutopilot(
            vehicle,
            fast,
            scenario.link,
            np.random.default_rng([run_seed, 1]),
            now=lambda: clock.t_s,
            here=lambda: (reported[0], reported[1]),
            log=lambda text: log(clock.t_s, text),
            frame=frame,
        )
    else:
        link = SimLink(
            vehicle,
            scenario.link,
            np.random.default_rng([run_seed, 1]),
            now=lambda: clock.t_s,
            log=lambda text: log(clock.t_s, text),
        )
        commander = Sequencer(link, lambda text: log(clock.t_s, text))
    planner = Planner(params, tracker, commander, log, replay=replay.waypoints if replay else None)
    planner.set_budget(max_time_s, f"--max-time {max_time_s:g} s")
    result.planner = planner

    def reached(i: int) -> None:
        if link.state() != "GUIDED":  # a GUIDED target is no waypoint of the plan
            log(clock.t_s, f"reached waypoint {i}")

    vehicle.on_reached = reached
    silence = sorted(scenario.nav_silence)

    nav_k = 0
    sen_k = 0
    sensor_period = 1.0 / sensor.frequency_hz
    t = 0.0
    next_progress = 0.0
    ned2ll = fast.ned2ll_flat  # the fix as lat, lon: a flat frame in the loop (see its error)
    with collector_paused():  # see zenomission/collector.py
        try:
            while True:
                t_nav = nav_k / NAV_HZ
                t_sen = sen_k * sensor_period
                t_next = min(t_nav, t_sen, link.next_due())
                if t_next > max_time_s:
                    clock.t_s = planner.t_s = max(t, planner.t_s)
                    planner.time_up(
                        f"--max-time {max_time_s:g} s reached: sending the vehicle home"
                    )
                    commander.step(planner.t_s)
                    result.timed_out = True
                    result.stopped = f"--max-time {max_time_s:g} s reached before the mission ended"
                    break
                while t < t_next - 1e-12:
                    dt = t_next - t if t_next - t < MAX_STEP_S else MAX_STEP_S
                    vehicle.advance(dt)
                    t += dt
                    clock.t_s = t
                t = clock.t_s = t_next
                if planner.t_s < t:
                    planner.t_s = t
                link.deliver(t)
                if t_nav <= t_next and t_nav <= t_sen:  # navigation first when both are due
                    nav_k += 1
                    if not silence or not any(s <= t < s + d for s, d in silence):
                        pn, pe = vehicle.n, vehicle.e
                        if nav_error is not None:
                            dn, de = nav_error.offset_ne_m(t)
                            pn, pe = pn + dn, pe + de
                            vehicle.nav_dn_m, vehicle.nav_de_m = nav_error.steering_ne_m
                            told = (pn, pe)
                        reported[0], reported[1] = pn, pe
                        lat, lon = ned2ll(pn, pe)
                        speed, course = vehicle.speed, None
                        if moving_water:  # over ground, as a GPS or a DVL reports it
                            vn, ve = vehicle.ground_velocity_ne_mps()
                            speed, course = math.hypot(vn, ve), math.atan2(ve, vn)
                        nav = NavStatus(
                            t,
                            lat,
                            lon,
                            vehicle.depth,
                            vehicle.yaw,
                            speed,
                            link.state(),
                            vehicle.index,
                            (pn, pe),
                            course,
                        )
                        planner.on_nav(nav)
                    if not (quiet and planner.quiet_tick(t)):
                        planner.tick(t)
                if t_sen <= t_next and t_sen <= t_nav:
                    sen_k += 1
                    # The sensor samples the water where the vehicle is, not where it says it is.
                    reading = sensor.sample(vehicle.n, vehicle.e, t)
                    if reading is None:  # lost on the way: the planner never hears of it
                        continue
                    c = reading
                    planner.on_reading(t, c)
                    k = result.add(
                        t,
                        (vehicle.n, vehicle.e),
                        vehicle.depth,
                        vehicle.yaw,
                        vehicle.state_name,
                        planner.phase,
                        c,
                        vehicle.index,
                        told,
                    )
                    if pending:
                        result.attach(k, pending)
                        pending.clear()
                    if writer is not None:
                        writer.update(result)
                    if progress is not None and t >= next_progress:
                        progress(t)
                        next_progress = t + 10.0
                if commander.failure is not None:
                    result.stopped = commander.failure
                    break
                if planner.phase == "done" and vehicle.state is State.COMPLETED:
                    if isinstance(commander, SimAutopilot):
                        commander.hold()  # as fly leaves it: holding at the recovery point
                    break
        except KeyboardInterrupt as exc:
            # Ctrl-C or SIGTERM (see cli.options.sigterm_as_interrupt): keep what was recorded.
            result.interrupted = interruption(exc)
            result.stopped = "interrupted"
    if pending and result.t:
        result.attach(len(result.t) - 1, pending)
    if result.stopped is None and planner.cut_short is not None:
        result.stopped = f"cut short by the {planner.cut_short}"
    return result
