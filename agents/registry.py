"""Controllers by name: specs (type + gains) from ``configs/agents/controllers.yaml``.

A spec is a mapping with ``type`` (passive, skyhook, groundhook, hybrid, lqg, policy on the
vertical model; lateral_skyhook, modal_skyhook, spatial_skyhook, spatial_combined,
lqg_lateral on the spatial model; scheduled, two of them blended by a measured level:
:mod:`agents.scheduled`) and the constructor's keyword arguments;
scenario-dependent values (the passive damper c2, the control rate, the force limit, the
LQG design speed and, for ``lqg_lateral``, the vehicle it linearises) come from the
scenario it runs on.

Your own controller, without editing the package:

* ``type: "package.module:Name"``: an import path (the module importable from where the
  benchmark runs, e.g. on ``PYTHONPATH``), or
* ``type: name`` of an entry point in the group ``vtgym.controllers`` of an installed
  package (``[project.entry-points."vtgym.controllers"] mine = "pkg.mod:Name"``);

with the other keys its parameters. The object named is a factory: a class with
``from_scenario(scenario, **params)`` (as the shipped controllers), else a callable
``factory(scenario, **params)``; what it returns is a controller: ``controller(measurement)
-> forces`` (one per actuator, N), optionally ``reset(seed=None)``, ``name``, ``models``
(the models it drives) and ``control_rate_hz`` (the rate it was designed for).
"""

from __future__ import annotations

import copy
import functools
import importlib
import inspect
from importlib import metadata
from pathlib import Path

from vtgym.config import load_yaml, preset_dir

from .controllers import (
    GroundhookController,
    HybridController,
    PassiveController,
    SkyhookController,
)
from .lateral import (
    LateralSkyhookController,
    ModalSkyhookController,
    SpatialCombinedController,
    SpatialVerticalSkyhookController,
)
from .lqg import LQGController
from .lqg_lateral import LateralLQGController

__all__ = ["CONTROLLER_TYPES", "DEFAULT_CONTROLLERS_FILE", "ENTRY_POINT_GROUP",
           "load_controller_specs", "make_controller", "resolve_controller_type"]

REPO = Path(__file__).resolve().parent.parent
DEFAULT_CONTROLLERS_FILE = "controllers.yaml"
CONTROLLER_TYPES = ("passive", "skyhook", "groundhook", "hybrid", "lqg", "policy",
                    "lateral_skyhook", "modal_skyhook", "spatial_skyhook", "spatial_combined",
                    "lqg_lateral", "scheduled")
# the spatial model's classical controllers (agents.lateral, agents.lqg_lateral)
SPATIAL_TYPES = {"lateral_skyhook": LateralSkyhookController,
                 "modal_skyhook": ModalSkyhookController,
                 "spatial_skyhook": SpatialVerticalSkyhookController,
                 "spatial_combined": SpatialCombinedController,
                 "lqg_lateral": LateralLQGController}


ENTRY_POINT_GROUP = "vtgym.controllers"


def installed_controllers() -> dict:
    """{name: entry point} of the ``vtgym.controllers`` group (installed packages)."""
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _allowed_types() -> str:
    plugins = sorted(installed_controllers())
    return (f"{', '.join(CONTROLLER_TYPES)}, an import path 'package.module:Name', or an "
            f"installed '{ENTRY_POINT_GROUP}' entry point"
            + (f" ({', '.join(plugins)})" if plugins else " (none installed)"))


def is_builtin_type(kind) -> bool:
    return isinstance(kind, str) and kind in CONTROLLER_TYPES


def resolve_controller_type(kind: str):
    """The factory a spec's ``type`` names outside the built-ins: an import path
    ``module:attr`` (attr may be dotted) or an entry point of ``vtgym.controllers``;
    ValueError naming the type and what is allowed."""
    if not isinstance(kind, str) or not kind:
        raise ValueError(f"controller type {kind!r}: allowed {_allowed_types()}")
    if ":" in kind:
        module, _, attr = kind.partition(":")
        try:
            obj = importlib.import_module(module)
        except ImportError as e:
            raise ValueError(f"controller type {kind!r}: cannot import {module!r} ({e}); "
                             f"is it on PYTHONPATH?") from e
        for part in attr.split("."):
            if not hasattr(obj, part):
                raise ValueError(f"controller type {kind!r}: {module!r} has no {attr!r}")
            obj = getattr(obj, part)
        return obj
    eps = installed_controllers()
    if kind in eps:
        return eps[kind].load()
    raise ValueError(f"controller type {kind!r}: allowed {_allowed_types()}")


def is_factory(obj) -> bool:
    """A class, a function, a method (``MyController.from_scenario``), a ``partial`` or an
    object with ``from_scenario``: what builds a controller for a scenario (anything else
    callable is taken for a controller itself)."""
    return (inspect.isclass(obj) or inspect.isfunction(obj) or inspect.ismethod(obj)
            or isinstance(obj, functools.partial) or hasattr(obj, "from_scenario"))


def _from_factory(factory, name: str, scenario, kw: dict):
    if hasattr(factory, "from_scenario"):
        ctl = factory.from_scenario(scenario, **kw)
    else:
        ctl = factory(scenario, **kw)
    if not callable(ctl):
        raise ValueError(f"controller {name!r}: its factory returned {type(ctl).__name__}, "
                         f"not a controller (callable measurement -> forces)")
    try:
        if getattr(ctl, "name", None) in (None, ""):
            ctl.name = name
    except AttributeError:  # a controller that keeps no attributes
        pass
    return ctl


def load_controller_specs(path=None) -> dict:
    """{name: spec} from a YAML file (default: the shipped ``controllers.yaml``)."""
    path = Path(path) if path is not None else preset_dir("agents") / DEFAULT_CONTROLLERS_FILE
    if not path.is_file():
        raise FileNotFoundError(f"controller specs file {path} not found")
    specs = load_yaml(path.read_text()) or {}
    if not isinstance(specs, dict):
        raise ValueError(f"{path}: expected a mapping of controller name -> spec")
    for name, spec in specs.items():
        if not isinstance(spec, dict) or "type" not in spec:
            raise ValueError(f"{path}: controller {name!r} needs a mapping with 'type': "
                             f"{_allowed_types()}")
        if not is_builtin_type(spec["type"]):
            try:  # an import path or an entry point: found now, not after the first runs
                resolve_controller_type(spec["type"])
            except ValueError as e:
                raise ValueError(f"{path}: controller {name!r}: {e}") from None
    return specs


def resolve_policy_path(path) -> Path:
    """A policy path as given, else relative to the repository (``agents/pretrained/...``)."""
    p = Path(path)
    if p.with_suffix(".zip").is_file() or p.is_absolute():
        return p
    return REPO / p


def make_controller(name: str, spec, scenario):
    """A fresh controller for ``scenario`` (a ``ScenarioConfig``) from its spec: a mapping
    (``type`` and parameters; ``type`` a built-in, an import path or an entry point), a
    factory (a class with ``from_scenario``, a class or function taking the scenario) or
    a controller instance (a deep copy of it: each run starts from its state)."""
    if not isinstance(spec, dict):
        if is_factory(spec):
            return _from_factory(spec, name, scenario, {})
        if callable(spec):
            return copy.deepcopy(spec)
        raise ValueError(f"controller {name!r}: a spec mapping, a factory or a controller "
                         f"(callable measurement -> forces), not {type(spec).__name__}")
    kw = {k: v for k, v in spec.items() if k not in ("type", "description")}
    kind = spec["type"]
    if not is_builtin_type(kind):
        return _from_factory(resolve_controller_type(kind), name, scenario, kw)
    if kind == "passive":
        return PassiveController()
    if kind == "lqg":
        ctl = LQGController.from_scenario(scenario, name=name, **kw)
    elif kind == "scheduled":
        from .scheduled import ScheduledController
        ctl = ScheduledController.from_scenario(scenario, name=name, **kw)
    elif kind in SPATIAL_TYPES:
        ctl = SPATIAL_TYPES[kind].from_scenario(scenario, name=name, **kw)
    elif kind == "policy":
        from .policy import PolicyController
        ctl = PolicyController(resolve_policy_path(kw.pop("path")), name=name,
                               scenario=scenario, **kw)
    else:
        cls = {"skyhook": SkyhookController, "groundhook": GroundhookController,
               "hybrid": HybridController}[kind]
        ctl = cls.from_scenario(scenario, name=name, **kw)
    return ctl
