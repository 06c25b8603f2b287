"""Fuzzing of what a user hands the compiled code: actions, reset options, snapshots and
controller outputs, for one target per process (``tests/test_fuzz_inputs.py`` runs each in a
subprocess with a timeout, so that a segfault, a heap corruption found at exit or a hang
fails that test instead of killing the suite).

Every case is either accepted or refused with a ``ValueError`` that names who was called;
any other exception is a failure, and so is an accepted case whose value the rule below
refuses, or a refused one that it accepts. The rule (the documented contract of
:mod:`vtgym.arrays`): an array-like of exactly the expected shape, of real numbers (ints or
floats; no booleans, objects, strings or complex numbers), all finite.

Usage: ``python tests/fuzz_driver.py TARGET --cases N --seed S``; TARGET one of
``vertical-single``, ``vertical-vector``, ``spatial-single``, ``spatial-vector``,
``vertical-simulate``, ``spatial-simulate``, ``vertical-sb3``. Prints one line per kind of
case and ``fuzz ok: ...`` at the end; exits 1 on the first failure, naming the case.
"""

from __future__ import annotations

import argparse
import faulthandler
import math
import sys
import warnings

import numpy as np

EXTREMES = (np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0, 1.0, -1.0, 1e-300)
DTYPES = (np.float64, np.float32, np.float16, np.int64, np.int8, np.uint8, np.bool_, object,
          np.complex128, np.str_)
SIZES = (0, 1, 2, 3, 4, 5, 6, 8, 64)


class FuzzFailure(AssertionError):
    pass


def random_value(rng, expected_shape):
    """A random action-like value: mostly arrays near the expected shape, of every dtype,
    with extremes sprinkled in; also lists, tuples, scalars, None, strings, dicts, views."""
    form = rng.integers(12)
    if form == 0:
        return [None, "1", {}, {"a": 1}, b"x", 1j, True, 3, 0.5, math.nan,
                [[1, 2], [3]]][rng.integers(11)]
    if rng.random() < 0.4:
        shape = tuple(expected_shape)
    else:
        ndim = int(rng.integers(0, 4))
        shape = tuple(int(rng.choice(SIZES)) for _ in range(ndim))
        if rng.random() < 0.3 and len(expected_shape):  # off by one somewhere
            shape = list(expected_shape)
            i = int(rng.integers(len(shape)))
            shape[i] = max(shape[i] + int(rng.choice((-1, 1, 2))), 0)
            shape = tuple(shape)
    values = rng.uniform(-1.5, 1.5, size=shape)
    if values.size and rng.random() < 0.4:
        flat = values.reshape(-1)
        for _ in range(int(rng.integers(1, 3))):
            flat[int(rng.integers(flat.size))] = rng.choice(EXTREMES)
    dtype = DTYPES[int(rng.integers(len(DTYPES)))] if rng.random() < 0.5 else np.float64
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # overflow and invalid casts are part of the input
        if dtype is object:
            arr = values.astype(object)
        elif dtype is np.str_:
            arr = values.astype(str)
        else:
            arr = values.astype(dtype)
    if form == 1:
        return arr.tolist()
    if form == 2 and arr.ndim:
        return tuple(arr.tolist())
    if form == 3 and arr.ndim and arr.shape[0] > 1:
        return np.repeat(arr, 2, axis=0)[::2]  # a non-contiguous view of the same values
    if form == 4 and arr.ndim == 2:
        return np.asfortranarray(arr)
    if form == 5 and arr.ndim == 0:
        return arr.item()
    return arr


def contract_accepts(value, expected_shape) -> bool:
    """The documented rule (vtgym.arrays.as_float_array), written independently."""
    if value is None or isinstance(value, (str, bytes, dict, set)):
        return False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = np.asarray(value)
    except (ValueError, TypeError):
        return False
    if arr.dtype.kind not in "iuf" or arr.shape != tuple(expected_shape):
        return False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return bool(np.isfinite(arr.astype(np.float64)).all())


def expect_refusal_or_success(call, accepted: bool, label: str, who: str):
    """Run ``call``; a refusal must be a ValueError naming ``who``; the outcome must match
    ``accepted`` (None: either)."""
    try:
        out = call()
    except ValueError as exc:
        if who not in str(exc):
            raise FuzzFailure(f"{label}: refusal does not name {who!r}: {exc}") from exc
        if accepted:
            raise FuzzFailure(f"{label}: refused a value the contract accepts: {exc}") from exc
        return None
    except Exception as exc:  # noqa: BLE001 - any other exception is the failure we look for
        raise FuzzFailure(f"{label}: {type(exc).__name__} instead of a ValueError: {exc}") \
            from exc
    if accepted is False:
        raise FuzzFailure(f"{label}: accepted a value the contract refuses")
    return out


def check_finite_step(out, label):
    obs, reward = out[0], out[1]
    if not (np.isfinite(obs).all() and np.isfinite(reward).all()):
        raise FuzzFailure(f"{label}: a non-finite observation or reward after an accepted "
                          f"action")


PLAUSIBLE_OPTIONS = {"speed_kmh": lambda rng: float(rng.uniform(20.0, 300.0)),
                     "profile_seed": lambda rng: int(rng.integers(2**40)),
                     "spectrum": lambda rng: str(rng.choice(("china_hsr", "german_low"))),
                     "vehicle": lambda rng: {"carbody_mass_kg": float(rng.uniform(3e4, 4e4))},
                     "contact": lambda rng: 0, "spectrum_class": lambda rng: 5,
                     "curve_radius_m": lambda rng: float(rng.uniform(800.0, 5000.0))}


def random_option_value(rng, key):
    """A value for reset option ``key``: half the time a plausible one, else anything."""
    if key in PLAUSIBLE_OPTIONS and rng.random() < 0.5:
        return PLAUSIBLE_OPTIONS[key](rng)
    pick = int(rng.integers(10))
    return [rng.uniform(-500, 500), float(rng.choice(EXTREMES)), int(rng.integers(-5, 10)),
            "x", None, [1.0, 2.0], np.array(rng.uniform(0, 400)), True,
            {"carbody_mass_kg": float(rng.choice((3e4, -1.0, np.nan, 1e300)))},
            rng.uniform(1e3, 1e5)][pick]


def fuzz_env(target: str, n_cases: int, seed: int) -> str:
    import gymnasium as gym

    import vtgym

    model, interface = target.split("-")
    env_id = vtgym.envs.ENV_ID if model == "vertical" else vtgym.envs.SPATIAL_ENV_ID
    n_envs = 1 if interface == "single" else 3
    if interface == "single":
        env = gym.make(env_id, disable_env_checker=True).unwrapped
        shape = env.action_space.shape
    elif interface == "vector":
        env = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point")
        shape = env.action_space.shape
    else:  # the SB3 adapter
        from vtgym.envs.sb3 import SuspensionSB3VecEnv

        env = SuspensionSB3VecEnv(num_envs=n_envs, seed=0, model=model)
        shape = (n_envs, env.action_space.shape[0])
    who = type(env).__name__
    rng = np.random.default_rng(seed)
    if interface == "sb3":
        env.reset()
        step = lambda a: (env.step_async(a), env.step_wait())[1]  # noqa: E731
    else:
        env.reset(seed=seed)
        step = env.step
    counts = {"accepted": 0, "refused": 0}
    for case in range(n_cases):
        value = random_value(rng, shape)
        ok = contract_accepts(value, shape)
        label = f"{target} step case {case}: {describe(value)}"
        out = expect_refusal_or_success(lambda v=value: step(v), ok, label, who)
        counts["accepted" if ok else "refused"] += 1
        if out is None and case % 50 == 49:  # the env still steps after the refusals
            out = step(np.zeros(shape))
        if out is not None:
            check_finite_step(out, label)
            if interface == "single" and (out[2] or out[3]):
                env.reset()
    lines = [f"step: {counts['accepted']} accepted, {counts['refused']} refused"]
    if interface == "sb3":
        return "; ".join(lines)
    core = env.core if interface == "single" else env.unwrapped.core
    # reset options: random keys and values; the env resets or refuses, then still steps
    n_opt = max(n_cases // 10, 20)
    keys = list(core.RESET_OPTIONS) + ["speed", "seed"]
    refused = 0
    for case in range(n_opt):
        options = {}
        for _ in range(int(rng.integers(1, 3))):
            key = str(rng.choice(keys))
            options[key] = random_option_value(rng, key)
        label = f"{target} reset case {case}: options {options!r}"
        try:
            obs, _ = env.reset(seed=int(rng.integers(1000)), options=options)
        except ValueError as exc:
            if who not in str(exc) and "reset" not in str(exc):
                raise FuzzFailure(f"{label}: refusal names no caller: {exc}") from exc
            refused += 1
            env.reset(seed=case)
            continue
        except Exception as exc:  # noqa: BLE001
            raise FuzzFailure(f"{label}: {type(exc).__name__}: {exc}") from exc
        if not np.isfinite(obs).all():
            raise FuzzFailure(f"{label}: non-finite reset observation")
        check_finite_step(step(np.zeros(shape)), label)
    lines.append(f"reset(options): {n_opt - refused} accepted, {refused} refused")
    # snapshots: a real one with one entry changed (shape, dtype, NaN, missing, unknown)
    set_state = env.set_state if interface == "single" else (
        lambda s: core.set_state(0, s))
    get_state = env.get_state if interface == "single" else (lambda: core.get_state(0))
    snapshot = get_state()
    array_keys = [k for k, v in snapshot.items() if isinstance(v, np.ndarray)]
    n_state = max(n_cases // 4, 20)
    refused = 0
    for case in range(n_state):
        state = dict(snapshot)
        key = str(rng.choice(array_keys))
        kind = int(rng.integers(5))
        good = state[key]
        if kind == 0:
            del state[key]
        elif kind == 1:
            state["model.nonsense"] = np.zeros(3)
        else:
            state[key] = random_value(rng, good.shape)
        accepted = False if kind < 2 else contract_like_state(state[key], good, key)
        label = f"{target} set_state case {case}: {key} -> {describe(state.get(key))}"
        name = f"{who}.set_state" if interface == "single" else "set_state"
        try:
            set_state(state)
        except ValueError as exc:
            if name not in str(exc):
                raise FuzzFailure(f"{label}: refusal does not name {name!r}: {exc}") from exc
            refused += 1
            continue
        except Exception as exc:  # noqa: BLE001
            raise FuzzFailure(f"{label}: {type(exc).__name__}: {exc}") from exc
        if accepted is False:
            raise FuzzFailure(f"{label}: accepted a snapshot the contract refuses")
        set_state(snapshot)  # back to the real one: the env still steps
    check_finite_step(step(np.zeros(shape)), f"{target} after the snapshots")
    lines.append(f"set_state: {n_state - refused} accepted, {refused} refused")
    return "; ".join(lines)


def contract_like_state(value, good: np.ndarray, key: str) -> bool | None:
    """Whether a snapshot entry is acceptable: the live entry's shape, a dtype of its kind
    (bool for bool, integers for integers, real numbers for floats), finite where the state
    must be. None: the driver does not decide (a finite float array of the right shape may
    hold values the physics later diverges on; the setter may take it)."""
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        return False
    if arr.shape != good.shape:
        return False
    kind = good.dtype.kind
    if kind == "b":
        return arr.dtype.kind == "b"
    if kind in "iu":
        return arr.dtype.kind in "iu"
    if arr.dtype.kind not in "iuf":
        return False
    return None


def describe(value) -> str:
    if isinstance(value, np.ndarray):
        return f"ndarray {value.shape} {value.dtype}"
    text = repr(value)
    return text if len(text) < 80 else text[:77] + "..."


def fuzz_simulate(target: str, n_cases: int, seed: int) -> str:
    import vtgym

    model = target.split("-")[0]
    scenario = "default" if model == "vertical" else "spatial"
    cfg = vtgym.load_scenario(scenario).replace(model=model)
    model_ = vtgym.make_model(cfg)  # one model for every case (simulate resets it)
    n_act = len(model_.actuator_names)
    rng = np.random.default_rng(seed)
    counts = {"accepted": 0, "refused": 0}
    for case in range(n_cases):
        value = random_value(rng, (n_act,))
        ok = contract_accepts(value, (n_act,))
        label = f"{target} case {case}: controller returns {describe(value)}"
        result = expect_refusal_or_success(
            lambda v=value, c=case: vtgym.simulate(cfg, duration=0.004,
                                                   controller=lambda m: v, seed=c,
                                                   model=model_),
            ok, label, "controller")
        counts["accepted" if ok else "refused"] += 1
        if result is not None and not np.isfinite(result.wheel_rail_force).all():
            raise FuzzFailure(f"{label}: non-finite wheel-rail forces")
    return f"simulate: {counts['accepted']} accepted, {counts['refused']} refused"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("target")
    p.add_argument("--cases", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--hang-s", type=float, default=600.0,
                   help="dump every thread's traceback and exit after this long")
    a = p.parse_args(argv)
    faulthandler.enable()
    faulthandler.dump_traceback_later(a.hang_s, exit=True)
    try:
        if a.target.endswith("simulate"):
            summary = fuzz_simulate(a.target, a.cases, a.seed)
        else:
            summary = fuzz_env(a.target, a.cases, a.seed)
    except FuzzFailure as exc:
        print(f"fuzz FAILED: {exc}", flush=True)
        return 1
    print(f"fuzz ok: {a.target}: {summary}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
