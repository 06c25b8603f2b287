"""vtgym: railway vehicle-track coupled dynamics (Zhai) for learning-based control."""

from .runtime import configure_threading

# before anything compiles a parallel kernel: a threading layer that survives fork()
configure_threading()

import importlib  # noqa: E402

from . import envs  # noqa: E402,F401  (registers the gymnasium ids; the env classes load on use)

# the package's API, imported on first use: ``import vtgym`` costs gymnasium's registry,
# not numba, scipy and the models (about 0.2 s against 1.6 s)
_LAZY = {"ConfigError": "config", "list_presets": "config", "load_scenario": "config",
         "load_track": "config", "load_vehicle": "config",
         "CoupledModel": "physics", "UnstableTimeStepError": "physics",
         "VerticalModel": "physics", "make_model": "physics", "model_names": "physics",
         "register_model": "physics",
         "SimulationDivergedError": "simulation", "SimulationResult": "simulation",
         "simulate": "simulation"}


def __getattr__(name):
    module = _LAZY.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f".{module}", __name__), name)
    elif not name.startswith("__"):  # a submodule: vtgym.curves, vtgym.metrics ...
        try:
            value = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as e:
            if e.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__version__ = "0.1.0"

__all__ = ["ConfigError", "CoupledModel", "SimulationDivergedError", "SimulationResult",
           "UnstableTimeStepError", "VerticalModel", "list_presets", "load_scenario",
           "load_track", "load_vehicle", "make_model", "model_names", "register_model",
           "simulate"]
