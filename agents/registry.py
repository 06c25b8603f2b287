"""Controllers by name: specs (type + gains) from ``configs/agents/controllers.yaml``.

A spec is a mapping with ``type`` (passive, skyhook, groundhook, hybrid, lqg, policy on the
vertical model; lateral_skyhook, modal_skyhook, spatial_skyhook, spatial_combined,
lqg_lateral on the spatial model) and the constructor's keyword arguments;
scenario-dependent values (the passive damper c2, the control rate, the force limit, the
LQG design speed and, for ``lqg_lateral``, the vehicle it linearises) come from the
scenario it runs on.
"""

from __future__ import annotations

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

__all__ = ["CONTROLLER_TYPES", "DEFAULT_CONTROLLERS_FILE", "load_controller_specs",
           "make_controller"]

REPO = Path(__file__).resolve().parent.parent
DEFAULT_CONTROLLERS_FILE = "controllers.yaml"
CONTROLLER_TYPES = ("passive", "skyhook", "groundhook", "hybrid", "lqg", "policy",
                    "lateral_skyhook", "modal_skyhook", "spatial_skyhook", "spatial_combined",
                    "lqg_lateral")
# the spatial model's classical controllers (agents.lateral, agents.lqg_lateral)
SPATIAL_TYPES = {"lateral_skyhook": LateralSkyhookController,
                 "modal_skyhook": ModalSkyhookController,
                 "spatial_skyhook": SpatialVerticalSkyhookController,
                 "spatial_combined": SpatialCombinedController,
                 "lqg_lateral": LateralLQGController}


def load_controller_specs(path=None) -> dict:
    """{name: spec} from a YAML file (default: the shipped ``controllers.yaml``)."""
    path = Path(path) if path is not None else preset_dir("agents") / DEFAULT_CONTROLLERS_FILE
    if not path.is_file():
        raise FileNotFoundError(f"controller specs file {path} not found")
    specs = load_yaml(path.read_text()) or {}
    if not isinstance(specs, dict):
        raise ValueError(f"{path}: expected a mapping of controller name -> spec")
    for name, spec in specs.items():
        if not isinstance(spec, dict) or spec.get("type") not in CONTROLLER_TYPES:
            raise ValueError(f"{path}: controller {name!r} needs 'type' in "
                             f"{', '.join(CONTROLLER_TYPES)}")
    return specs


def resolve_policy_path(path) -> Path:
    """A policy path as given, else relative to the repository (``agents/pretrained/...``)."""
    p = Path(path)
    if p.with_suffix(".zip").is_file() or p.is_absolute():
        return p
    return REPO / p


def make_controller(name: str, spec: dict, scenario):
    """A fresh controller for ``scenario`` (a ``ScenarioConfig``) from its spec."""
    kw = {k: v for k, v in spec.items() if k not in ("type", "description")}
    kind = spec["type"]
    if kind == "passive":
        return PassiveController()
    if kind == "lqg":
        ctl = LQGController.from_scenario(scenario, name=name, **kw)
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
