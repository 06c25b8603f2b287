"""The env's control step for the whole batch as one compiled call, :func:`env_step`: the
actions checked for non-finite values, then

* :func:`apply_actions`: residual base command, clip, actuator law, and the enabled
  actuators' forces into the model's actuator-force array;
* the model's batch kernel over the control step's physics steps
  (:func:`vtgym.physics.bundle.run_model`);
* :func:`after_physics`: reward terms and flags (:func:`vtgym.envs.tasks.task_step`), the
  velocity estimators' update, the sensor observations
  (:func:`vtgym.control.assemble_observations`) and, where the observation has no further
  parts (noise, delay, previews, ...), its clipped float32 form;
* :func:`episode_info`: the episode flags and the info row.

The arguments come bundled (:mod:`vtgym.physics.bundle`): the env's as one
:class:`~vtgym.physics.bundle.ArgBundle`, the model's kernel arguments as another, so the call
unboxes two pointers where the separate calls unboxed ~110 arrays (~10 us of a 60 us step).

Each is the same arithmetic as the functions it calls, in the same order; the env keeps the
Python path for what needs Python (a classical base controller, observation noise from the
runs' generators, the delay line).
"""

from __future__ import annotations

import math

from numba import njit

from ..control import OBS_BOUND, actuator_step, assemble_observations, leaky_integrate
from ..physics.bundle import run_model, run_model_parallel
from .tasks import O_COST, O_FINITE, task_step

__all__ = ["apply_actions", "after_physics", "episode_info", "first_non_finite", "env_step",
           "env_step_parallel"]


@njit(cache=True)
def first_non_finite(a):
    """Flat index of the first non-finite entry of the 2-D ``a``, or -1."""
    n_cols = a.shape[1]
    for b in range(a.shape[0]):
        for j in range(n_cols):
            if not math.isfinite(a[b, j]):
                return b * n_cols + j
    return -1


@njit(cache=True, _nrt=False)  # allocates nothing (see after_physics)
def apply_actions(action, residual, residual_scale, skyhook_Ns_per_m, v_est, skyhook_velocity,
                  base_cmd, force_limit, last_action, force, alpha, max_du, active,
                  model_force):
    """The actions (n_envs, n_act, in [-1, 1] nominally) to actuator forces.

    Residual control (``residual``): a = residual_scale a - c v / F_max
    (``skyhook_Ns_per_m`` > 0: the built-in skyhook on the estimates ``v_est[:,
    skyhook_velocity]``) + base_cmd / F_max (``base_cmd``: zeros without a base); then
    ``last_action`` = clip(a, -1, 1), the actuator law moves ``force`` toward
    ``last_action F_max``, and ``model_force[:, active] = force``, 0 elsewhere.
    """
    n_env, n_act = action.shape
    for b in range(n_env):
        for j in range(n_act):
            a = action[b, j]
            if residual:
                a = residual_scale * a
                if skyhook_Ns_per_m > 0.0:
                    a = a - skyhook_Ns_per_m * v_est[b, skyhook_velocity[j]] / force_limit
                a = a + base_cmd[b, j] / force_limit
            last_action[b, j] = min(1.0, max(-1.0, a))
    actuator_step(last_action, force, force_limit, alpha, max_du, force_limit)
    for b in range(n_env):
        model_force[b, :] = 0.0  # the disabled actuators stay passive
        for j in range(n_act):
            model_force[b, active[j]] = force[b, j]


# Without reference counting (numba's _nrt=False), as the task's functions it calls: they
# allocate nothing, and each call would otherwise incref and decref every array it is
# given (two atomic operations each, ~3.4 ns apiece here: ~0.5 us of an env step).
@njit(cache=True, _nrt=False)
def after_physics(rec, ch, sos_v, sos_l, state_v, state_l, P0, H_lim, stroke_limit, force,
                  force_limit, X, term_signal, term_scale, limits, airborne_s, climb_s, steps,
                  signals, terms, out,
                  update_velocity, v_state, velocity_idx, v_decay, v_gain, n_v_obs,
                  last, sensor_idx, sensor_scale, speed, last_action, v_scale, raw,
                  finalise, obs):
    """Score the control step just run (``rec``: its samples), update the velocity
    estimators from its last sample (``update_velocity``), and write each run's sensor
    observations (from ``last``, the final channels) into ``raw[:, :sensor_dim]``; with
    ``finalise``, also ``obs`` = clip(raw, +-OBS_BOUND) as float32, NaN as 0
    (:func:`vtgym.control.finalise_observation`)."""
    task_step(rec, ch, sos_v, sos_l, state_v, state_l, P0, H_lim, stroke_limit, force,
              force_limit, X, term_signal, term_scale, limits, airborne_s, climb_s, steps,
              signals, terms, out)
    if update_velocity:
        leaky_integrate(v_state, rec[:, rec.shape[1] - 1], v_decay, v_gain, velocity_idx)
    assemble_observations(last, sensor_idx, sensor_scale, speed, last_action,
                          v_state[:, :n_v_obs], v_scale, raw)
    if finalise:
        for b in range(raw.shape[0]):
            for j in range(raw.shape[1]):
                x = raw[b, j]
                if math.isnan(x):
                    obs[b, j] = 0.0
                else:
                    obs[b, j] = min(OBS_BOUND, max(-OBS_BOUND, x))


# where each column of the info row comes from (SuspensionCore._plan_info's info spec)
INFO_SOURCES = ("term", "cost", "last", "force", "signal", "x_lead", "t")
I_TERM, I_COST, I_LAST, I_FORCE, I_SIGNAL, I_X_LEAD, I_T = range(len(INFO_SOURCES))


@njit(cache=True)
def episode_info(out, signals, airborne_s, climb_s, steps, max_airborne_s, max_climb_s,
                 bump_index, episode_steps, terminated, truncated, terms, last, force, x_lead,
                 t, col_source, col_index, info, flag_signal_idx, signal_flags, n_done):
    """Each run's episode flags and its step's info row, after :func:`after_physics`.

    ``terminated``: a non-finite state (``out[:, O_FINITE] == 0``), airborne or flange
    climbing beyond their time limits, or (``bump_index >= 0``) a bump-stop contact;
    ``truncated``: the episode's last step otherwise; ``n_done[0]``: how many runs ended.
    ``info[b, c]``: column c's source (``col_source[c]``, one of :data:`INFO_SOURCES`) at
    its index ``col_index[c]`` (a reward term, a channel of ``last``, an actuator, a
    signal); ``signal_flags[b, k]`` = ``signals[b, flag_signal_idx[k]] > 0`` (the info's
    flags, for the batch's dict: a numpy comparison per flag cost ~1 us a step)."""
    done = 0
    for b in range(out.shape[0]):
        term = (out[b, O_FINITE] <= 0 or airborne_s[b] > max_airborne_s
                or climb_s[b] > max_climb_s
                or (bump_index >= 0 and signals[b, bump_index] > 0))
        terminated[b] = term
        truncated[b] = steps[b] >= episode_steps and not term
        done += term or truncated[b]
        for k in range(flag_signal_idx.shape[0]):
            signal_flags[b, k] = signals[b, flag_signal_idx[k]] > 0
        for c in range(col_source.shape[0]):
            src, i = col_source[c], col_index[c]
            if src == I_TERM:
                info[b, c] = terms[b, i]
            elif src == I_COST:
                info[b, c] = out[b, O_COST]
            elif src == I_LAST:
                info[b, c] = last[b, i]
            elif src == I_FORCE:
                info[b, c] = force[b, i]
            elif src == I_SIGNAL:
                info[b, c] = signals[b, i]
            elif src == I_X_LEAD:
                info[b, c] = x_lead[b]
            else:
                info[b, c] = t[b]
    n_done[0] = done


@njit(cache=True)
def env_step(task, physics, action, n_sub, record_every):
    """One control step of every run: -1, or (nothing done) the flat index of the first
    non-finite action.

    ``task``: the env's bundle, args = (the arguments of :func:`apply_actions` after the
    actions, those of :func:`after_physics` (``rec`` first), those of
    :func:`episode_info`); ``physics``: the model's bundled kernel arguments; ``n_sub``
    physics steps, each recorded into ``rec`` (``record_every`` 1, or -1: the vehicle's
    channels only, for a task that reads no track channel)."""
    bad = first_non_finite(action)
    if bad >= 0:
        return bad
    actuator_args, after_args, info_args = task.args
    apply_actions(action, *actuator_args)
    run_model(physics.args, n_sub, 1, 1 if record_every > 0 else 0, after_args[0])
    after_physics(*after_args)
    episode_info(*info_args)
    return -1


@njit(cache=True)
def env_step_parallel(task, physics, action, n_sub, record_every):
    """:func:`env_step` with the physics' runs over threads (numba's threads started
    first: :mod:`vtgym.physics.bundle`)."""
    bad = first_non_finite(action)
    if bad >= 0:
        return bad
    actuator_args, after_args, info_args = task.args
    apply_actions(action, *actuator_args)
    run_model_parallel(physics.args, n_sub, 1, 1 if record_every > 0 else 0, after_args[0])
    after_physics(*after_args)
    episode_info(*info_args)
    return -1
