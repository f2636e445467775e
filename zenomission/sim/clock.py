"""The vehicle stub with its sensor on a simulated clock, for stubs served to other processes.

Navigation instants come at ``NAV_HZ`` and readings at the sensor's frequency, each at
exact multiples of its period, as in :func:`zenomission.sim.run.simulate`; the vehicle
is integrated between them in steps of at most ``MAX_STEP_S``. ``sitl`` (MAVLink) and
``sitl --ros`` drive it to the wall clock times their speed-up.

The scenario's world holds here as in ``simulate``: the current sets the vehicle, the
navigation the stub publishes is :attr:`StubClock.reported_ne_m` (the true position plus
the scenario's navigation error), and the sensor samples the true position, with its lag,
and loses its dropout's share of readings (``on_reading`` is not called for them).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from zenomission.estimate import vehicle_model
from zenomission.geo import FastFrame
from zenomission.params import Params
from zenomission.sim.field import Field
from zenomission.sim.navigation import NavErrorModel
from zenomission.sim.run import MAX_STEP_S, NAV_HZ
from zenomission.sim.scenario import Scenario
from zenomission.sim.sensor import Sensor
from zenomission.sim.vehicle import Vehicle


class StubClock:
    """A :class:`Vehicle` at the scenario's start and a :class:`Sensor` on its field."""

    def __init__(self, params: Params, scenario: Scenario) -> None:
        self.fast = FastFrame(params.area.frame)
        self.home_ll_deg = scenario.start_ll_deg or params.launch_ll_deg
        n0, e0 = self.fast.ll2ned(*self.home_ll_deg)
        self.vehicle = Vehicle(self.fast.ll2ned, n0, e0, model=vehicle_model(params))
        self.vehicle.current_ne_mps = scenario.current_ne_mps
        if scenario.nav.active:  # steering by its own estimate from the start
            self.vehicle.nav_dn_m, self.vehicle.nav_de_m = scenario.nav.bias_ne_m
        self.sensor = Sensor.for_scenario(
            Field.from_scenario(scenario, self.fast),
            scenario,
            params,
            np.random.default_rng(scenario.seed),
            np.random.default_rng([scenario.seed, 2]),
        )
        self._nav_error = (
            NavErrorModel(scenario.nav, np.random.default_rng([scenario.seed, 3]))
            if scenario.nav.active
            else None
        )
        #: The position the vehicle reports (NED m), updated at each navigation instant;
        #: before the first (a stub waiting at t = 0 for a command), the truth and the bias.
        bn, be = scenario.nav.bias_ne_m if scenario.nav.active else (0.0, 0.0)
        self.reported_ne_m = (n0 + bn, e0 + be)
        self.t_s = 0.0
        self._nav_k = 0
        self._sen_k = 0

    def advance_to(
        self,
        target_s: float,
        on_nav: Callable[[], None],
        on_reading: Callable[[float], None],
        max_events: int = 200,
    ) -> None:
        """Advance to ``target_s`` (s), calling ``on_nav()`` at each navigation instant and
        ``on_reading(c_pct)`` at each sensor instant (at most ``max_events`` of them)."""
        for _ in range(max_events):
            t_nav = self._nav_k / NAV_HZ
            t_sen = self._sen_k / self.sensor.frequency_hz
            t_next = min(t_nav, t_sen)
            if t_next > target_s:
                return
            while self.t_s < t_next - 1e-12:
                dt = min(MAX_STEP_S, t_next - self.t_s)
                self.vehicle.advance(dt)
                self.t_s += dt
            self.t_s = t_next
            v = self.vehicle
            if t_nav <= t_sen:  # navigation first when both are due, as in simulate
                self._nav_k += 1
                self.reported_ne_m = (v.n, v.e)
                if self._nav_error is not None:
                    dn, de = self._nav_error.offset_ne_m(self.t_s)
                    self.reported_ne_m = (v.n + dn, v.e + de)
                    v.nav_dn_m, v.nav_de_m = self._nav_error.steering_ne_m
                on_nav()
            if t_sen <= t_nav:
                self._sen_k += 1
                c = self.sensor.sample(v.n, v.e, self.t_s)
                if c is not None:
                    on_reading(c)
