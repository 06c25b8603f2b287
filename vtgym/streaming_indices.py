"""Ride and safety indices computed while a run goes, so a long run need not keep its
channels at the physics rate (``simulate(record_hz=...)`` below it).

What each index needs, and what this keeps of every chunk of physics-rate samples:

* **Safety** (wheel-load reduction, P max/min, Q/P, wheelset lateral force H, overturning):
  each is the extreme over the samples of a function of *one* sample's wheel-rail forces.
  Of every chunk this keeps the samples at which any of those functions (the ones in
  :mod:`vtgym.metrics`, per wheel or wheelset) takes its chunk maximum or minimum; the
  extremes over the kept samples are then exactly the extremes over the run, at the physics
  rate, whatever the recording rate. So is the first loss of contact of every wheel
  (``SimulationResult.wheel_lift``): the minimum of a chunk in which a wheel's force
  reaches zero is kept at its first zero sample (``argmin``: the first of equal values).
* **Ride** (Sperling, Wb/Wk/Wd RMS, the 2 m acceleration statistic, comfort, the bogie's
  lateral peak): they live below 100 Hz, so the car-body (and bogie lateral) accelerations
  go through a streaming 8th-order Butterworth low-pass at 0.4 of the ride rate and are
  kept at :data:`RIDE_HZ` (1 kHz; at any time step, every n-th sample with n the largest
  that keeps the rate >= 1 kHz). Measured on the default scenario against the physics-rate
  record (tests/test_simulate_api.py): within 0.3 % on every ride index.

Memory for an hour: the ride record, 1 kHz x (2 + channels) x 8 bytes = 144 MB (vertical, 3
accelerations) or 288 MB (spatial, 8); the kept force samples, a few per chunk.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy import signal

from .metrics import (
    derailment_coefficient,
    outward_lateral_forces,
    overturning_coefficient,
    sos_sample,
    wheelset_lateral_force,
)

__all__ = ["StreamingIndices", "RIDE_HZ", "RIDE_CHANNELS"]

RIDE_HZ = 1000.0
# the accelerations the ride indices read, where the model has them
RIDE_CHANNELS = ("carbody_acc", "carbody_acc_front", "carbody_acc_rear", "carbody_lateral_acc",
                 "bogie_lateral_acc")


class StreamingIndices:
    """Feed it the physics-rate rows of a run, chunk by chunk (:meth:`add`); it keeps the
    ride accelerations at :data:`RIDE_HZ` and the force samples at the extremes
    (:meth:`arrays`, stored with a result under ``indices``)."""

    def __init__(self, layout, dt_s: float, n_rows_max: int):
        rate = 1.0 / dt_s
        # every n-th physics sample, n the largest that keeps the ride rate >= RIDE_HZ (any
        # time step works: 1e-4 s gives exactly 1 kHz; a physics rate below it keeps all)
        self.decimation = max(1, int(math.floor(rate / RIDE_HZ + 1e-9)))
        self.ride_hz = rate / self.decimation
        self.layout = layout
        self.ride_names = [n for n in RIDE_CHANNELS if n in layout]
        self._ride_cols = np.concatenate([layout.indices(n) for n in self.ride_names]).astype(
            np.int64)
        self._t, self._x = layout.offset("t"), layout.offset("x_lead")
        self._P = layout.indices("wheel_rail_force")
        self._Q = (layout.indices("lateral_wheel_rail_force")
                   if "lateral_wheel_rail_force" in layout else None)
        self._P_shape = layout["wheel_rail_force"].shape
        # the wheelset lateral force channel (the run summary's H), where the model has it
        self._H = (layout.indices("axle_lateral_force") if "axle_lateral_force" in layout
                   else None)
        self._force_cols = np.concatenate(
            [[self._t], self._P] + [c for c in (self._Q, self._H) if c is not None]
        ).astype(np.int64)
        # anti-aliasing below the ride rate's Nyquist frequency (none needed when it is the
        # physics rate itself: no sections)
        self.sos = (signal.butter(8, 0.4 * self.ride_hz, fs=rate, output="sos")
                    if self.decimation > 1 else np.zeros((0, 6)))
        # the sections' states, (n_sections, n_columns, 2) as metrics.sos_sample has them
        self._zi = np.zeros((self.sos.shape[0], len(self._ride_cols), 2))
        n_ride = n_rows_max // self.decimation + 1
        self._ride = np.zeros((n_ride, 2 + len(self._ride_cols)))
        self._n_ride = 0
        self._phase = 0  # physics samples since the last kept ride sample
        self._force_rows: list[np.ndarray] = []

    def add(self, rows: np.ndarray) -> None:
        """The next physics-rate rows (n, layout.size) of the run."""
        if not len(rows):
            return
        rows = np.ascontiguousarray(rows, dtype=np.float64)
        if len(self.sos) and self._phase == 0 and self._n_ride == 0:
            # start in the steady state of the first sample
            self._zi = np.ascontiguousarray(signal.sosfilt_zi(self.sos)[:, None, :]
                                            * rows[0, self._ride_cols][None, :, None])
        # keep every decimation-th sample, continuing the phase across chunks
        first = (self.decimation - 1 - self._phase) % self.decimation
        n = len(range(first, len(rows), self.decimation))
        out = self._ride[self._n_ride:self._n_ride + n]
        _lowpass_and_keep(rows, self._ride_cols, self._t, self._x, self.sos, self._zi, first,
                          self.decimation, out)
        self._n_ride += n
        self._phase = (self._phase + len(rows)) % self.decimation
        self._force_rows.append(rows[self._extreme_samples(rows)][:, self._force_cols])

    def _extreme_samples(self, rows) -> np.ndarray:
        """The rows at which a safety index's per-sample function has its chunk max/min."""
        n = len(rows)
        P = rows[:, self._P]
        picks = [P.argmax(axis=0), P.argmin(axis=0)]
        if self._Q is not None:
            Q = rows[:, self._Q]
            P3 = P.reshape(n, -1, 2)
            ql, qr = outward_lateral_forces(Q.reshape(P3.shape))
            pl, pr = P3[..., 0], P3[..., 1]

            def per_sample(f, *args):
                # the metrics' functions reduce over axis 0 (time): one row of n x k
                # columns gives every sample's value
                return f(*(np.reshape(x, (1, -1)) for x in args)).reshape(n, -1)

            for value in (np.abs(Q), per_sample(derailment_coefficient, np.abs(Q), P),
                          per_sample(derailment_coefficient, ql, pl),
                          per_sample(derailment_coefficient, qr, pr),
                          per_sample(wheelset_lateral_force, ql, qr),
                          per_sample(overturning_coefficient, pl, pr)):
                picks.append(value.argmax(axis=0))
        if self._H is not None:
            picks.append(np.abs(rows[:, self._H]).argmax(axis=0))
        return np.unique(np.concatenate(picks))

    def arrays(self) -> dict:
        """``ride_t``, ``ride_x_lead``, ``ride_<channel>`` at RIDE_HZ; ``peak_t``,
        ``peak_wheel_rail_force`` (and ``peak_lateral_wheel_rail_force``) at the kept
        samples."""
        ride = self._ride[:self._n_ride]
        out = {"ride_t": ride[:, 0].copy(), "ride_x_lead": ride[:, 1].copy()}
        col = 2
        for name in self.ride_names:
            shape = self.layout[name].shape
            k = int(np.prod(shape))
            out[f"ride_{name}"] = ride[:, col:col + k].reshape((len(ride),) + shape).copy()
            col += k
        f = (np.concatenate(self._force_rows) if self._force_rows
             else np.zeros((0, len(self._force_cols))))
        order = np.argsort(f[:, 0], kind="stable")
        f = f[order]
        n_p = len(self._P)
        out["peak_t"] = f[:, 0].copy()
        out["peak_wheel_rail_force"] = f[:, 1:1 + n_p].reshape((len(f),) + self._P_shape)
        col = 1 + n_p
        if self._Q is not None:
            out["peak_lateral_wheel_rail_force"] = f[:, col:col + n_p].reshape(
                (len(f),) + self._P_shape)
            col += n_p
        if self._H is not None:
            out["peak_axle_lateral_force"] = f[:, col:]
        return out


@njit(cache=True)
def _lowpass_and_keep(rows, cols, t_col, x_col, sos, zi, first, decimation, out):
    """Columns ``cols`` of ``rows`` through the cascade of second-order sections ``sos``
    (n_sections, 6; none: unfiltered) with state ``zi`` (n_sections, len(cols), 2), updated
    in place (:func:`vtgym.metrics.sos_sample`: scipy's sosfilt arithmetic, so the same
    numbers); rows ``first``, ``first + decimation``, ... kept into ``out`` as [t, x_lead,
    filtered columns]. One pass, without sosfilt's copies of the columns and its per-call
    set-up."""
    k = 0
    next_kept = first
    for n in range(rows.shape[0]):
        keep = n == next_kept
        if keep:
            out[k, 0] = rows[n, t_col]
            out[k, 1] = rows[n, x_col]
        for c in range(cols.shape[0]):
            y = sos_sample(sos, zi, c, rows[n, cols[c]])
            if keep:
                out[k, 2 + c] = y
        if keep:
            k += 1
            next_kept += decimation
