"""The fluorometer: the field sampled at the vehicle, as volts with noise, back to percent.

The Cyclops-7 gives 0..5 V for 0..100 percent of full scale: a linear gain of
``GAIN_V_PER_PCT`` = 0.05 V per percent. Noise is Gaussian with standard deviation
``std_perc`` x full scale (volts), drawn from the run's seeded generator. The sensing
side converts volts back to percent and clips to 0..100, as the report's sensor node did.

A real fluorometer lags: with ``lag_s`` > 0 the output follows the field at the vehicle
through a first-order response of that time constant (so a reading describes where the
vehicle was about ``lag_s`` ago), before the noise. With ``dropout`` > 0 that fraction
of readings is lost on the way (drawn from its own generator): :meth:`Sensor.read_percent`
returns None for them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from typing import Final

import numpy as np

from zenomission.params import Params
from zenomission.sim.field import Field
from zenomission.sim.pointfield import PointField
from zenomission.sim.scenario import Scenario

FULL_SCALE_V: Final = 5.0
GAIN_V_PER_PCT: Final = FULL_SCALE_V / 100.0


def volts2percent(volts: float) -> float:
    """Sensor volts -> percent of full scale, clipped to 0..100."""
    return min(100.0, max(0.0, volts / GAIN_V_PER_PCT))


#: Noise is drawn this many values at a time (same stream for the same seed).
_BLOCK: Final = 4096


@dataclass
class Sensor:
    """Samples ``field`` with noise ``std_perc`` (fraction of full scale) at ``frequency_hz``."""

    field: Field
    std_perc: float
    frequency_hz: float
    rng: np.random.Generator
    lag_s: float = 0.0
    dropout: float = 0.0
    drop_rng: np.random.Generator | None = None
    _noise: list[float] = dataclass_field(default_factory=list, repr=False)
    _lagged: float | None = dataclass_field(default=None, repr=False)
    _lag_t: float = dataclass_field(default=0.0, repr=False)

    def __post_init__(self) -> None:
        self._point: PointField = self.field.point

    @classmethod
    def for_scenario(
        cls,
        world: Field,
        scenario: Scenario,
        params: Params,
        rng: np.random.Generator,
        drop_rng: np.random.Generator | None = None,
    ) -> Sensor:
        """The sensor of a run: the scenario's noise and frequency where it sets them, the
        parameter file's otherwise; the scenario's lag and dropout (``drop_rng`` draws the
        readings lost)."""
        return cls(
            world,
            scenario.std_perc if scenario.std_perc is not None else params.std_perc,
            scenario.frequency_hz if scenario.frequency_hz is not None else params.frequency_hz,
            rng,
            scenario.lag_s,
            scenario.dropout,
            drop_rng,
        )

    def _response_pct(self, n_m: float, e_m: float, t_s: float) -> float:
        """The instrument's noise-free output (percent): the field, through the lag."""
        value = self._point.value_at(n_m, e_m, t_s)
        if self.lag_s <= 0:
            return value
        if self._lagged is None:
            self._lagged = value
        else:
            k = 1.0 - math.exp(-max(0.0, t_s - self._lag_t) / self.lag_s)
            self._lagged += k * (value - self._lagged)
        self._lag_t = t_s
        return self._lagged

    def read_volts(self, n_m: float, e_m: float, t_s: float) -> float:
        """Sensor output (V) at NED (m), time (s) (call once per sample, in time order)."""
        clean = GAIN_V_PER_PCT * self._response_pct(n_m, e_m, t_s)
        if self.std_perc > 0:
            if not self._noise:
                self._noise = self.rng.standard_normal(_BLOCK).tolist()[::-1]
            clean += self._noise.pop() * self.std_perc * FULL_SCALE_V
        return clean

    def read_percent(self, n_m: float, e_m: float, t_s: float) -> float:
        """Reading (percent of full scale, 0..100) at NED (m), time (s)."""
        return volts2percent(self.read_volts(n_m, e_m, t_s))

    def sample(self, n_m: float, e_m: float, t_s: float) -> float | None:
        """A reading (percent) as the planner gets it: None if it was lost (``dropout``)."""
        c = self.read_percent(n_m, e_m, t_s)
        if self.dropout > 0 and self.drop_rng is not None and self.drop_rng.random() < self.dropout:
            return None
        return c
