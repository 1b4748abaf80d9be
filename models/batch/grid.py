"""The engine's event grid: where Drake's controller, log and watchdog events fall."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from design.settings import ControllerSettings, SimulationSettings, event_grid


@dataclass(frozen=True)
class Grid:
    """The engine steps ``step_s`` at a time; the controller samples every
    ``control_every`` steps, the log every ``log_every`` and the watchdog every
    ``watch_every``, so all of the Drake diagram's event times fall on the grid."""

    step_s: float
    control_every: int
    log_every: int
    watch_every: int
    control_period_s: float
    log_period_s: float  # log samples at k * log_period_s, as Drake times them

    @classmethod
    def of(cls, controller: ControllerSettings, settings: SimulationSettings) -> Grid:
        """The coarsest grid holding the controller, log and watchdog periods: the
        controller period divided by the smallest whole number that makes the other two
        whole multiples of it.  Raises ValueError for a continuous controller, or for
        periods with no such grid (up to 1000 steps per controller period)."""
        if controller.rate_Hz is None:
            raise ValueError("the batched engine needs a sampled controller (rate_Hz)")
        period, log = 1.0 / controller.rate_Hz, settings.log_period_s
        found = event_grid(controller.rate_Hz, log)
        if found is None:
            raise ValueError(f"log period {log} s and controller period {period} s share no grid")
        m, log_every, watch_every = found
        return cls(period / m, m, log_every, watch_every, period, log)

    def last_step(self, duration_s: float) -> int:
        """The index of the last grid time at or before ``duration_s`` (s)."""
        n = int(np.floor(duration_s / self.step_s))
        while (n + 1) * self.step_s <= duration_s:
            n += 1
        while n > 0 and n * self.step_s > duration_s:
            n -= 1
        return n

    def nearest_control(self, k: int) -> int:
        """The grid index of the controller sample nearest step k: the reference sample
        models/simulation.py's watchdog compares with (ReferenceSource.nearest)."""
        return int(self.nearest_controls(np.asarray(k)))

    def nearest_controls(self, k: np.ndarray) -> np.ndarray:
        """``nearest_control`` of every step in ``k`` (int array): numpy's rounding is
        Python's, half to even."""
        nearest = np.round(k * self.step_s / self.control_period_s).astype(np.int64)
        return nearest * self.control_every
