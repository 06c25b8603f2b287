"""What an env tells of a run whose state went non-finite (issue 33): the same diagnosis
``vtgym.simulate`` raises with (:func:`vtgym.simulation.diagnose_divergence`), in the
terminated run's info.

A run's physics is replayed from a copy of its step state taken at most ``window``
control steps before, with the actuator forces each control step applied. Copies cost one
``np.copyto`` per step-state array every ``window`` steps and one of the actuator forces
per step (the batch's, not per run): what a step pays is under a microsecond; the replay
itself runs only when a run has diverged."""

from __future__ import annotations

import numpy as np

from ..simulation import diagnose_divergence, divergence_message, replay_snapshot

__all__ = ["DivergenceWatch"]


class DivergenceWatch:
    """Keeps what replays the last few control steps of each run of ``model``.

    ``before_step()`` before each control step, ``after_step()`` after it (the actuator
    forces it applied), ``restart(envs)`` after a reset of runs, ``diagnose(b)`` once run
    ``b`` went non-finite: the diagnosis dict with its ``message``."""

    def __init__(self, model, n_sub: int, window: int = 16):
        self.model = model
        self.n_sub = int(n_sub)
        self.window = int(window)
        self.keys = [k for k in model.STEP_STATE if getattr(model, k, None) is not None]
        self.snapshot = {k: np.empty_like(getattr(model, k)) for k in self.keys}
        self.forces = np.zeros((self.window,) + model.actuator_force.shape)
        self._slots = list(self.forces)  # views, one per step of the window
        self._applied = model.actuator_force
        self.count = 0  # control steps since the batch's copy
        self.since = np.zeros(model.n_envs, dtype=np.int64)  # a run's copy, in those steps

    def restart(self, envs) -> None:
        """A reset's runs: their copies from the state they start at."""
        for k in self.keys:
            self.snapshot[k][envs] = getattr(self.model, k)[envs]
        self._applied = self.model.actuator_force
        self.since[envs] = self.count

    def before_step(self) -> None:
        if self.count == self.window:  # a new window for every run
            for k in self.keys:
                np.copyto(self.snapshot[k], getattr(self.model, k))
            self._applied = self.model.actuator_force  # (rebound by a model rebuilt)
            self.count = 0
            self.since[:] = 0

    def after_step(self) -> None:
        count = self.count
        np.copyto(self._slots[count], self._applied)
        self.count = count + 1

    def diagnose(self, b: int) -> dict:
        """Run ``b``'s diagnosis (it diverged in the last control step). The batch's other
        runs are stepped by the replay and put back as they were."""
        m = self.model
        others = [replay_snapshot(m, j) if j != b else None for j in range(m.n_envs)]
        start = replay_snapshot(m, b)  # the run's set-up (vehicle, tables) as it is
        for k in self.keys:
            start[k] = self.snapshot[k][b].copy()
        first = int(self.since[b])
        forces = self.forces[first:self.count, b]
        try:
            info = diagnose_divergence(m, start, len(forces) * self.n_sub, b, forces=forces,
                                       steps_per_force=self.n_sub)
        except Exception as exc:  # a diagnosis only: never mask the termination
            info = {"cause": "unreproduced", "error": f"{type(exc).__name__}: {exc}"}
        finally:
            for j, snap in enumerate(others):
                if snap is not None:
                    for k, v in snap.items():
                        getattr(m, k)[j] = v
        t = float(m.t[b])
        info["message"] = divergence_message(m, info, t)
        return info
