"""The env's cheap resets: the profile built as the runs go (profile_lead_m) and the
pre-rolled start state computed once per vehicle and speed. Both must leave every episode
exactly what the whole-profile, always-pre-rolling path gives."""

import numpy as np
import pytest

import vtgym
from vtgym.envs import EnvConfig, SuspensionCore

EPISODE = {"episode_s": 3.0}  # 250 m at 300 km/h: the lazily built profile is extended


def _core(lazy: bool, n_envs: int = 2, **kw) -> SuspensionCore:
    cfg = EnvConfig(**{**EPISODE, **kw})
    model = None
    if not lazy:  # the same model, holding each run's profile whole
        sc = cfg.resolve_scenario()
        v = sc.speed_m_per_s
        model = vtgym.VerticalModel(sc, n_envs=n_envs,
                                    distance_m=v * cfg.episode_s + 2 * v * cfg.control_dt_s
                                    + cfg.preview_m + 5.0)
    return SuspensionCore(cfg, n_envs=n_envs, model=model)


def _episode(core, seeds, n_steps, rng_seed=0):
    obs = core.reset_envs(range(core.n_envs), [np.random.default_rng(s) for s in seeds])
    actions = np.random.default_rng(rng_seed).uniform(-1, 1, (n_steps, core.n_envs,
                                                              core.n_actuators))
    out = [obs.copy()]
    for a in actions:
        obs, reward, term, trunc, _ = core.step(a)
        assert not term.any()
        out.append(np.concatenate([obs.ravel(), reward]))
    return out


def test_a_lazily_built_profile_gives_the_whole_profiles_episode_to_the_last_bit():
    lazy, whole = _core(True, preview_m=20.0), _core(False, preview_m=20.0)
    assert lazy.model.profile_lead_m is not None and whole.model.profile_lead_m is None
    n = lazy.episode_steps - 1
    a = _episode(lazy, (3, 4), n)
    # a reset builds only ~100 m (+ the preview) ahead: the rest is NaN until needed
    fresh = _core(True, preview_m=20.0)
    fresh.reset_envs([0, 1], [np.random.default_rng(3), np.random.default_rng(4)])
    assert np.isnan(fresh.model.z0[0, -1]) and fresh.model.profile_built[0] < 0.6 * \
        fresh.model.n_grid
    b = _episode(whole, (3, 4), n)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    built = lazy.model.profile_built
    assert np.array_equal(lazy.model.z0[:, :built.min()], whole.model.z0[:, :built.min()])
    # the preview read ahead never met an unbuilt point
    assert all(np.isfinite(x).all() for x in a)


def test_the_pre_rolled_start_is_reused_only_where_it_is_the_same_state():
    core = _core(True, n_envs=1)
    core.reset_envs([0], [np.random.default_rng(1)])
    assert len(core.model._preroll_cache) == 1
    core.reset_envs([0], [np.random.default_rng(2)])  # another profile: a cache hit
    assert len(core.model._preroll_cache) == 1
    hit = {k: np.copy(getattr(core.model, k)) for k in ("X", "V", "A", "Aprev", "last")}
    fresh = _core(True, n_envs=1)
    fresh.reset_envs([0], [np.random.default_rng(2)])
    # ... and no cache: the whole pre-roll on the run's own profile
    uncached = _core(True, n_envs=1)
    uncached.model._preroll_plan = lambda b, n_pre, qsv: (None, 0)
    uncached.reset_envs([0], [np.random.default_rng(2)])
    for k, v in hit.items():
        assert np.array_equal(v, getattr(fresh.model, k)), k
        assert np.array_equal(v, getattr(uncached.model, k)), k
    # another speed or vehicle is another state
    core.reset_envs([0], [np.random.default_rng(2)], options={"speed_kmh": 250.0})
    core.reset_envs([0], [np.random.default_rng(2)],
                    options={"vehicle": {"carbody_mass_kg": 40000.0}})
    assert len(core.model._preroll_cache) == 3
    # a wheel flat or a support defect meets the pre-roll: never cached
    m = core.model
    assert m._preroll_plan(0, 2000, True)[0] is not None
    m.set_wheel_flats(np.full((1, 4, 5), 1e-4), 2.87)
    assert m._preroll_plan(0, 2000, True) == (None, 0)
    m.set_wheel_flats(None)
    m.set_support_defects(0, np.ones((1, 3, 5)))
    assert m._preroll_plan(0, 2000, True) == (None, 0)


def test_the_spatial_models_pre_rolled_start_is_reused_to_the_last_bit():
    """The spatial model's flat pre-roll (vehicle, contact variant and speed alike) is
    computed once: a reset from the cache equals one that pre-rolls all the way."""
    def spatial(cached: bool):
        core = SuspensionCore(EnvConfig(model="spatial", episode_s=0.2), n_envs=1)
        if not cached:
            core.model._preroll_plan = lambda b, n_pre, qsv: (None, 0)
        return core

    core = spatial(True)
    core.reset_envs([0], [np.random.default_rng(1)])
    core.reset_envs([0], [np.random.default_rng(2)])  # a cache hit
    assert len(core.model._preroll_cache) == 1
    uncached = spatial(False)
    uncached.reset_envs([0], [np.random.default_rng(2)])
    for k in ("X", "V", "A", "Aprev", "P0", "stroke_ref", "damper_force", "last"):
        assert np.array_equal(getattr(core.model, k), getattr(uncached.model, k)), k


def _spatial_core(lazy: bool, scenario: str) -> SuspensionCore:
    cfg = EnvConfig(model="spatial", scenario=scenario, episode_s=3.0)
    model = None
    if not lazy:
        sc = cfg.resolve_scenario()
        v = sc.speed_m_per_s
        model = vtgym.make_model(sc, n_envs=1, distance_m=v * cfg.episode_s
                                 + 2 * v * cfg.control_dt_s + cfg.preview_m + 5.0)
    return SuspensionCore(cfg, n_envs=1, model=model)


@pytest.mark.parametrize("scenario", ["spatial", "curve"])
def test_the_spatial_models_lazily_built_geometry_gives_the_whole_episode(scenario):
    """Rail geometry and curve built 100 m ahead and on as the run goes (the curve's lateral
    offset a running integral carried across the pieces): the whole-grid episode to the
    last bit, through a curve's transition."""
    lazy, whole = _spatial_core(True, scenario), _spatial_core(False, scenario)
    assert lazy.model.profile_lead_m is not None and whole.model.profile_lead_m is None
    n = 900  # 1.8 s: 150 m at 300 km/h, past the first piece
    a = _episode(lazy, (5,), n)
    b = _episode(whole, (5,), n)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    built = int(lazy.model.profile_built[0])
    assert built < lazy.model.n_grid
    assert np.array_equal(lazy.model.rails[0, :, :built], whole.model.rails[0, :, :built])
    assert np.array_equal(lazy.model.curve[0, :, :built], whole.model.curve[0, :, :built])


def test_extend_profiles_refuses_a_distance_that_is_not_one():
    core = _core(True, n_envs=1)
    for bad in (float("nan"), float("inf"), -1.0):
        with pytest.raises(ValueError, match="ahead_m"):
            core.model.extend_profiles(bad)


@pytest.mark.parametrize("model_name", ["vertical", "spatial"])
def test_a_per_run_reset_sizes_the_batchs_defect_tables(model_name):
    """A run's support defects and wheel flats set by a per-run reset (the env's path,
    set_excitation(env=b)) go into tables sized for the batch: the same tables the whole
    batch's set-up builds; a run reset without defects then gets intact rows (the vertical
    model had written a transition zone's table into one sized for none: a ValueError)."""
    sc = vtgym.load_scenario("transition_zone", model=model_name, **{
        "excitation.defects": [{"type": "wheel_flat", "wheel": 2, "length_m": 0.05,
                                "first_impact_m": 3.0}]} if model_name == "vertical" else {})
    batch = vtgym.make_model(sc, n_envs=2)
    batch.set_excitation(sc, 7)  # every run at once
    per_run = vtgym.make_model(sc, n_envs=2)
    for b in range(2):
        per_run.set_excitation(sc, 7, env=b)
    assert per_run.sup_tab.shape[1] > 0 and per_run.sup_i0 == batch.sup_i0
    np.testing.assert_array_equal(per_run.sup_tab, batch.sup_tab)
    if model_name == "vertical":
        np.testing.assert_array_equal(per_run.flat_tab, batch.flat_tab)
        assert per_run.flat_tab.max() > 0
    plain = sc.replace(**{"excitation.support_defects": [], "excitation.defects": []})
    per_run.set_excitation(plain, 7, env=1)
    np.testing.assert_array_equal(per_run.sup_tab[1], np.broadcast_to(
        [1.0, 1.0, 1.0, 1.0, 0.0], per_run.sup_tab[1].shape))
    np.testing.assert_array_equal(per_run.sup_tab[0], batch.sup_tab[0])
    if model_name == "vertical":
        assert not per_run.flat_tab[1].any() and per_run.flat_tab[0].max() > 0
    per_run.reset()
    per_run.step(50, 0)
    assert np.isfinite(per_run.X).all()
