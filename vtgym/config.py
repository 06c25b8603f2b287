"""Typed, validated configuration: vehicles, tracks, excitation, numerics, scenarios.

Presets are YAML files under the top-level ``configs/`` folder (shipped as the package
``vtgym.presets``). Every number carries its unit in its name (``_kg``, ``_N_per_m``,
``_Ns_per_m``, ``_m``, ``_s``, ``_Pa``...). Loading validates each field against its allowed
range and raises :class:`ConfigError` naming the parameter, the range and the value.

Overrides use dotted keys, from Python (``load_scenario("default", **{"vehicle.carbody_mass_kg":
3e4})`` or ``overrides={...}``) and from the CLI (``--set vehicle.carbody_mass_kg=3e4``).
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import numbers
import re
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

import yaml


# libyaml's parser where PyYAML has it (about 10x the pure-Python one: a scenario's three
# files in ~3 ms instead of ~26 ms, a tenth of a 10 s default run); the same documents
class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """YAML 1.1 (PyYAML) reads 1.0e5 as a string; physical configs mean the number."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$""", re.X),
    list("-+0123456789"))


def load_yaml(text: str):
    """``yaml.safe_load`` that also reads exponents without a sign or dot (1e5) as floats."""
    return yaml.load(text, Loader=_Loader)

__all__ = [
    "ConfigError",
    "VehicleConfig",
    "BallastedTrackConfig",
    "SlabTrackConfig",
    "RigidTrackConfig",
    "DefectConfig",
    "SupportDefectConfig",
    "LateralDefectConfig",
    "ExcitationConfig",
    "CurveConfig",
    "NumericsConfig",
    "ControlConfig",
    "ScenarioConfig",
    "list_presets",
    "load_vehicle",
    "load_track",
    "load_scenario",
    "parse_override",
]


class ConfigError(ValueError):
    """A configuration value is missing, unknown or outside its allowed range.

    ``parameter``: the dotted config key the error is about where there is one (e.g.
    ``"speed_kmh"``, ``"numerics.record_hz"``), so that a front end can name its own option
    for it (the CLI's ``--speed`` for ``speed_kmh``); ``None`` otherwise. ``also``: the
    other keys of a combination refused together (a curve on a model without one:
    ``parameter="curve"``, ``also=("model",)``)."""

    def __init__(self, *args, parameter: str | None = None, also: tuple = ()):
        super().__init__(*args)
        self.parameter = parameter
        self.also = tuple(also)


# --------------------------------------------------------------------------- validation
POS = (0.0, math.inf, False)  # strictly positive
NONNEG = (0.0, math.inf, True)  # zero allowed


def _param(default: Any = dataclasses.MISSING, *, rng=None, doc: str = "", **kw):
    """A dataclass field with an allowed range ``(lo, hi, lo_inclusive)`` and a doc string."""
    meta = {"range": rng, "doc": doc}
    if default is dataclasses.MISSING and "default_factory" not in kw:
        return field(metadata=meta, **kw)
    if "default_factory" in kw:
        return field(metadata=meta, **kw)
    return field(default=default, metadata=meta, **kw)


def _range_text(rng) -> str:
    lo, hi, lo_inclusive = rng
    lo_s = "(-inf" if math.isinf(lo) else f"{'[' if lo_inclusive else '('}{lo:g}"
    return f"{lo_s}, {'inf)' if math.isinf(hi) else f'{hi:g}]'}"


def _check_number(name: str, value, rng) -> None:
    """``value`` a finite int or float inside ``rng`` = (lo, hi, lo_inclusive), else a
    ConfigError naming ``name`` and the range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} must be a number, got {value!r}", parameter=name)
    if not math.isfinite(value):
        raise ConfigError(f"{name} must be finite, got {value!r}", parameter=name)
    lo, hi, lo_inclusive = rng
    ok_lo = value >= lo if lo_inclusive else value > lo
    if not ok_lo or value > hi:
        raise ConfigError(f"{name} = {value!r} is outside the allowed range "
                          f"{_range_text(rng)}", parameter=name)


def _check_ranges(obj, prefix: str) -> None:
    for f in fields(obj):
        rng = f.metadata.get("range")
        value = getattr(obj, f.name)
        name = f"{prefix}.{f.name}" if prefix else f.name
        # the annotations are strings (from __future__ import annotations): a flag must be
        # a flag (a string "no" would read as true), a count a whole number
        if f.type == "bool" and not isinstance(value, bool):
            raise ConfigError(f"{name} must be true or false, got {value!r}", parameter=name)
        if rng is None or value is None:
            continue
        _check_number(name, value, rng)
        if f.type in ("int", "int | None") and value != int(value):
            raise ConfigError(f"{name} must be a whole number, got {value!r}", parameter=name)


def _unknown_keys(kind: str, unknown, allowed, section: str = "") -> str:
    """'unknown <kind>(s) a (did you mean 'b'?), c; allowed[ in <section>]: ...': each
    unknown key with its closest allowed one (difflib) where one is close, then every key
    allowed at that level (``section``: the dotted prefix the keys share, named once)."""
    allowed = sorted(allowed)
    full = (lambda k: f"{section}.{k}") if section else (lambda k: k)
    parts = []
    for key in sorted(unknown):
        close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
        parts.append(f"{full(key)} (did you mean {full(close[0])!r}?)" if close
                     else full(key))
    where = f" in {section}" if section else ""
    return f"unknown {kind}(s) {', '.join(parts)}; allowed{where}: {', '.join(allowed)}"


def _from_dict(cls, data: dict, prefix: str):
    """Build dataclass ``cls`` from a mapping, rejecting unknown keys by name."""
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix or cls.__name__} must be a mapping, got {type(data).__name__}")
    names = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(names))
    renamed = getattr(cls, "_RENAMED", {})
    for old in unknown:
        if old in renamed:
            raise ConfigError(f"{prefix}.{old} is no longer a parameter: {renamed[old]}")
    if unknown:
        raise ConfigError(_unknown_keys("parameter", unknown, names, prefix),
                          parameter=f"{prefix}.{unknown[0]}" if prefix else unknown[0])
    kwargs = {}
    for key, value in data.items():
        f = names[key]
        if f.metadata.get("range") is not None and isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                raise ConfigError(f"{prefix}.{key} must be a number, got {value!r}",
                                  parameter=f"{prefix}.{key}") from None
        kwargs[key] = value
    missing = [
        n for n, f in names.items()
        if n not in kwargs and f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise ConfigError(f"missing parameter(s) {', '.join(prefix + '.' + m for m in missing)}")
    obj = cls(**kwargs)
    obj.validate(prefix)
    return obj


class _Config:
    def validate(self, prefix: str = "") -> None:
        _check_ranges(self, prefix)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


# --------------------------------------------------------------------------- vehicle
@dataclass(frozen=True)
class SpatialVehicleConfig(_Config):
    """What the spatial (35-DOF) model needs beyond the vertical set (section ``spatial`` of
    a vehicle preset). Inertias are per body; stiffnesses and dampings per axle box
    (primary) or per bogie side (secondary) unless named otherwise; heights are positive
    up; lateral half-spacings from the vehicle's centre line.
    """

    carbody_roll_inertia_kgm2: float = _param(rng=POS)
    carbody_yaw_inertia_kgm2: float = _param(rng=POS)
    bogie_roll_inertia_kgm2: float = _param(rng=POS)
    bogie_yaw_inertia_kgm2: float = _param(rng=POS)
    wheelset_roll_inertia_kgm2: float = _param(rng=POS)
    wheelset_yaw_inertia_kgm2: float = _param(rng=POS)
    wheelset_spin_inertia_kgm2: float = _param(rng=POS, doc="about the axle")
    primary_half_spacing_m: float = _param(rng=(0.3, 1.5, True), doc="axle boxes, d_w")
    secondary_half_spacing_m: float = _param(rng=(0.3, 1.5, True), doc="air springs, d_s")
    carbody_cg_above_secondary_m: float = _param(rng=(0.0, 4.0, True), doc="H_cb")
    secondary_above_bogie_cg_m: float = _param(rng=(-1.0, 2.0, True), doc="H_bt")
    bogie_cg_above_axle_m: float = _param(rng=(-0.5, 1.0, True), doc="H_tw")
    primary_longitudinal_stiffness_N_per_m: float = _param(rng=POS)
    primary_lateral_stiffness_N_per_m: float = _param(rng=POS)
    secondary_longitudinal_stiffness_N_per_m: float = _param(rng=POS)
    secondary_lateral_stiffness_N_per_m: float = _param(rng=POS)
    secondary_lateral_damping_Ns_per_m: float = _param(rng=NONNEG,
                                                       doc="lateral damper, per bogie side")
    primary_longitudinal_damping_Ns_per_m: float = _param(0.0, rng=NONNEG)
    primary_lateral_damping_Ns_per_m: float = _param(0.0, rng=NONNEG)
    anti_roll_stiffness_Nm_per_rad: float = _param(0.0, rng=NONNEG, doc="per bogie")
    yaw_damper_damping_Ns_per_m: float = _param(0.0, rng=NONNEG, doc="per bogie side, "
                                                "linear part")
    yaw_damper_saturation_force_N: float | None = _param(None, rng=POS, doc="force-velocity "
                                                         "saturation (None: linear)")
    yaw_damper_series_stiffness_N_per_m: float | None = _param(None, rng=POS,
                                                               doc="None: rigid")
    yaw_damper_half_spacing_m: float = _param(1.3, rng=(0.3, 2.0, True))
    lateral_bump_stop_clearance_m: float = _param(0.04, rng=POS)
    lateral_bump_stop_stiffness_N_per_m: float = _param(5.0e6, rng=NONNEG, doc="per bogie")
    wheel_profile: str = "LMA"  # a vtgym.contact wheel preset or a profile file
    back_to_back_m: float = _param(1.353, rng=(1.2, 1.5, True), doc="flange-back distance")
    provenance: str = ""


@dataclass(frozen=True)
class VehicleConfig(_Config):
    """A two-bogie vehicle. Masses and inertias are FULL-vehicle values (the half-vehicle
    model halves them); primary values are per axle box, secondary per bogie per side."""

    carbody_mass_kg: float = _param(rng=POS)
    carbody_pitch_inertia_kgm2: float = _param(rng=POS)
    bogie_mass_kg: float = _param(rng=POS)
    bogie_pitch_inertia_kgm2: float = _param(rng=POS)
    wheelset_mass_kg: float = _param(rng=POS)
    primary_stiffness_N_per_m: float = _param(rng=POS, doc="per axle box")
    primary_damping_Ns_per_m: float = _param(rng=NONNEG, doc="per axle box")
    secondary_stiffness_N_per_m: float = _param(rng=POS, doc="per bogie side")
    secondary_damping_Ns_per_m: float = _param(rng=NONNEG, doc="per bogie side")
    half_bogie_spacing_m: float = _param(rng=(0.0, 50.0, False), doc="lc")
    half_wheelbase_m: float = _param(rng=(0.0, 5.0, False), doc="lt")
    wheel_radius_m: float = _param(rng=(0.1, 1.5, True))
    tread: str = "conical"
    name: str = "custom"
    provenance: str = ""
    spatial: SpatialVehicleConfig | None = None  # the spatial model's extra parameters

    def validate(self, prefix: str = "vehicle") -> None:
        super().validate(prefix)
        if self.tread not in ("conical", "worn"):
            raise ConfigError(f"{prefix}.tread = {self.tread!r}; allowed: 'conical', 'worn'")
        if self.half_wheelbase_m >= self.half_bogie_spacing_m:
            raise ConfigError(
                f"{prefix}.half_wheelbase_m ({self.half_wheelbase_m}) must be smaller than "
                f"{prefix}.half_bogie_spacing_m ({self.half_bogie_spacing_m}): bogies overlap"
            )

    @property
    def wheel_offsets_m(self) -> tuple[float, float, float, float]:
        """Distance of wheels 1..4 behind the leading wheel."""
        lc, lt = self.half_bogie_spacing_m, self.half_wheelbase_m
        return (0.0, 2 * lt, 2 * lc, 2 * lc + 2 * lt)

    @property
    def static_wheel_load_N(self) -> float:
        """(Mc + 2 Mt + 4 Mw) g / 8: the mean static load of one wheel."""
        m = self.carbody_mass_kg + 2 * self.bogie_mass_kg + 4 * self.wheelset_mass_kg
        return m * GRAVITY_M_PER_S2 / 8.0


GRAVITY_M_PER_S2 = 9.81


# --------------------------------------------------------------------------- tracks
_RAIL_FIELDS_DOC = "Euler-Bernoulli rail, per rail"


@dataclass(frozen=True)
class SpatialTrackConfig(_Config):
    """What the spatial model's track needs beyond the vertical set (section ``spatial`` of a
    ballasted or slab track preset). Per rail unless named otherwise. Heights positive up;
    lateral distances from the rail's centre line (pads) or the track's (rails).

    Each rail: vertical bending (the vertical set's E I), lateral bending (E I_z), torsion
    (G K, mass polar moment rho I_0 per metre). Each fastener: the vertical pad of the
    vertical set split into two springs of half its stiffness at +-``pad_half_width_m`` from
    the rail centre, and one lateral spring at the rail foot, ``rail_shear_centre_above_pad_m``
    below the rail's shear centre. Ballasted: one rigid sleeper across both rails (vertical,
    lateral, roll); slab: slab rigid lateral, roll/twist per slab mode (see
    ``vtgym.physics.spatial.track``).
    """

    rail_lateral_second_moment_m4: float = _param(rng=POS, doc="I_z, lateral bending")
    rail_torsion_stiffness_Nm2_per_rad: float = _param(rng=POS, doc="G K")
    rail_polar_inertia_kgm: float = _param(rng=POS, doc="rho I_0, mass polar moment per m")
    rail_half_spacing_m: float = _param(rng=(0.3, 1.5, True),
                                        doc="rail centre from the track centre")
    pad_half_width_m: float = _param(rng=(0.0, 0.3, True),
                                     doc="vertical pad springs at +- this from the rail centre")
    rail_shear_centre_above_pad_m: float = _param(rng=(0.0, 0.3, True),
                                                  doc="height of the lateral pad spring "
                                                  "below the rail's shear centre")
    rail_head_above_shear_centre_m: float = _param(rng=(0.0, 0.3, True),
                                                   doc="rail top above the shear centre "
                                                   "(lever of a lateral wheel force)")
    pad_lateral_stiffness_N_per_m: float = _param(rng=POS)
    pad_lateral_damping_Ns_per_m: float = _param(rng=NONNEG)
    # ballasted track
    sleeper_roll_inertia_kgm2: float | None = _param(None, rng=POS, doc="whole sleeper")
    ballast_lateral_stiffness_N_per_m: float | None = _param(None, rng=POS,
                                                             doc="per sleeper (whole)")
    ballast_lateral_damping_Ns_per_m: float | None = _param(None, rng=NONNEG,
                                                            doc="per sleeper (whole)")
    ballast_cross_shear_stiffness_N_per_m: float | None = _param(
        None, rng=NONNEG, doc="between the two blocks of a sleeper; None: the shear value")
    ballast_cross_shear_damping_Ns_per_m: float | None = _param(
        None, rng=NONNEG, doc="None: the shear value")
    # slab track
    slab_poisson_ratio: float = _param(0.2, rng=(0.0, 0.5, False), doc="twist: G = E/2(1+nu)")
    ca_mortar_lateral_stiffness_N_per_m3: float | None = _param(None, rng=POS,
                                                                doc="per unit area of slab")
    ca_mortar_lateral_damping_Ns_per_m3: float | None = _param(None, rng=NONNEG,
                                                               doc="per unit area of slab")
    # wheel-rail contact geometry
    rail_profile: str = "60N"  # a vtgym.contact rail preset or a profile file
    rail_inclination: str = "1/40"  # 1/40, 1/20 or none
    track_gauge_m: float = _param(1.435, rng=(1.0, 1.7, True))
    gauge_depth_m: float | None = _param(None, rng=(0.0, 0.03, True),
                                         doc="None: 16 mm on 60N/CHN60, else 14 mm")
    provenance: str = ""


@dataclass(frozen=True)
class BallastedTrackConfig(_Config):
    """Rail on pads on sleepers on ballast blocks (shear-coupled) on subgrade; per rail seat."""

    rail_youngs_modulus_Pa: float = _param(rng=POS)
    rail_second_moment_m4: float = _param(rng=POS)
    rail_mass_per_m_kg: float = _param(rng=POS)
    sleeper_spacing_m: float = _param(rng=(0.2, 2.0, True))
    pad_stiffness_N_per_m: float = _param(rng=POS)
    pad_damping_Ns_per_m: float = _param(rng=NONNEG)
    sleeper_mass_kg: float = _param(rng=POS, doc="per rail (half a sleeper)")
    ballast_mass_kg: float = _param(rng=POS, doc="per rail seat")
    ballast_stiffness_N_per_m: float = _param(rng=POS)
    ballast_damping_Ns_per_m: float = _param(rng=NONNEG)
    ballast_shear_stiffness_N_per_m: float = _param(rng=NONNEG)
    ballast_shear_damping_Ns_per_m: float = _param(rng=NONNEG)
    subgrade_stiffness_N_per_m: float = _param(rng=POS)
    subgrade_damping_Ns_per_m: float = _param(rng=NONNEG)
    type: str = "ballasted"
    name: str = "custom"
    provenance: str = ""
    spatial: SpatialTrackConfig | None = None  # the spatial model's extra parameters

    @property
    def support_spacing_m(self) -> float:
        return self.sleeper_spacing_m


@dataclass(frozen=True)
class SlabTrackConfig(_Config):
    """Rail on fasteners on discrete free-free slabs on a CA-mortar layer (rigid base)."""

    rail_youngs_modulus_Pa: float = _param(rng=POS)
    rail_second_moment_m4: float = _param(rng=POS)
    rail_mass_per_m_kg: float = _param(rng=POS)
    fastener_spacing_m: float = _param(rng=(0.2, 2.0, True))
    fastener_stiffness_N_per_m: float = _param(rng=POS)
    fastener_damping_Ns_per_m: float = _param(rng=NONNEG)
    fasteners_per_slab: int = _param(rng=(1.0, 100.0, True))
    slab_width_m: float = _param(rng=POS, doc="whole slab; each rail carries half")
    slab_thickness_m: float = _param(rng=POS)
    slab_density_kg_per_m3: float = _param(rng=POS)
    slab_youngs_modulus_Pa: float = _param(rng=POS)
    ca_mortar_stiffness_N_per_m3: float = _param(rng=POS, doc="per unit area of slab")
    ca_mortar_damping_Ns_per_m3: float = _param(rng=NONNEG, doc="per unit area of slab")
    slab_flexural_modes: int = _param(3, rng=(0.0, 10.0, True))
    type: str = "slab"
    name: str = "custom"
    provenance: str = ""
    spatial: SpatialTrackConfig | None = None  # the spatial model's extra parameters

    @property
    def support_spacing_m(self) -> float:
        return self.fastener_spacing_m

    @property
    def slab_length_m(self) -> float:
        return self.fasteners_per_slab * self.fastener_spacing_m

    def validate(self, prefix: str = "track") -> None:
        super().validate(prefix)
        for n in ("fasteners_per_slab", "slab_flexural_modes"):
            if int(getattr(self, n)) != getattr(self, n):
                raise ConfigError(f"{prefix}.{n} must be a whole number, got {getattr(self, n)}")


@dataclass(frozen=True)
class RigidTrackConfig(_Config):
    """A rigid track: rail displacement is zero; only Hertz springs couple the wheels."""

    type: str = "rigid"
    name: str = "rigid"
    provenance: str = ""

    @property
    def support_spacing_m(self) -> float:
        return 0.6  # only used for the default window sizing; no supports exist


TRACK_TYPES = {"ballasted": BallastedTrackConfig, "slab": SlabTrackConfig,
               "rigid": RigidTrackConfig}
TrackConfig = BallastedTrackConfig | SlabTrackConfig | RigidTrackConfig


# --------------------------------------------------------------------------- excitation
_ANY = None
DEFECT_TYPES = {
    # type: ({required field: range or None}, {optional field: range or None})
    "cosine": ({"position_m": _ANY, "length_m": POS, "depth_mm": _ANY}, {"rail": _ANY}),
    "harmonic": ({"position_m": _ANY, "length_m": POS, "wavelength_m": POS,
                  "amplitude_mm": _ANY}, {"rail": _ANY}),
    "dipped_joint": ({"position_m": _ANY, "total_angle_rad": (0.0, 0.2, False),
                      "half_length_m": POS}, {"rail": _ANY}),
    "step": ({"position_m": _ANY, "height_mm": _ANY}, {"rail": _ANY}),
    "weld": ({"position_m": _ANY, "length_m": POS, "depth_mm": _ANY, "short_length_m": POS,
              "short_depth_mm": _ANY}, {"rail": _ANY}),
    "settlement": ({"position_m": _ANY, "length_m": POS, "depth_mm": _ANY},
                   {"shape": _ANY, "rail": _ANY}),
    "wheel_flat": ({"wheel": (1.0, 4.0, True), "length_m": (0.0, 0.5, False),
                    "first_impact_m": NONNEG}, {"depth_mm": (0.0, 20.0, False)}),
}
SUPPORT_DEFECT_TYPES = {
    "stiffness_zone": ({"position_m": _ANY, "length_m": POS},
                       {"pad_factor": NONNEG, "foundation_factor": NONNEG}),
    "transition": ({"position_m": _ANY, "length_m": POS},
                   {"pad_factor": NONNEG, "foundation_factor": NONNEG, "shape": _ANY}),
    "hanging_sleeper": ({"position_m": _ANY, "gap_mm": (0.0, 50.0, False)},
                        {"count": (1.0, 1000.0, True)}),
    "failed_fastener": ({"position_m": _ANY}, {"count": (1.0, 1000.0, True)}),
}
LATERAL_DEFECT_TYPES = {  # rail-fixed lateral defects (vtgym.excitation.lateral_defect_offsets)
    "alignment_cosine": ({"position_m": _ANY, "length_m": POS, "amplitude_mm": _ANY},
                         {"rail": _ANY}),
    "alignment_kink": ({"position_m": _ANY, "half_length_m": POS, "amplitude_mm": _ANY},
                       {"rail": _ANY}),
    "alignment_harmonic": ({"position_m": _ANY, "length_m": POS, "wavelength_m": POS,
                            "amplitude_mm": _ANY}, {"rail": _ANY}),
    "gauge_cosine": ({"position_m": _ANY, "length_m": POS, "amplitude_mm": _ANY}, {}),
}
_SHAPES = {"settlement": ("basin", "ramp"), "transition": ("linear", "cosine")}
_RAIL_SIDES = ("both", "left", "right")


def _check_typed(obj, table, prefix, kind):
    if obj.type not in table:
        raise ConfigError(f"{prefix}.type = {obj.type!r}; allowed: {', '.join(sorted(table))}")
    required, optional = table[obj.type]
    for f in fields(obj):
        if f.name == "type":
            continue
        value = getattr(obj, f.name)
        if f.name not in required and f.name not in optional:
            if value is not None:
                raise ConfigError(f"{prefix}.{f.name} does not apply to a {obj.type} {kind}; "
                                  f"it takes {', '.join(list(required) + list(optional))}")
            continue
        if value is None:
            if f.name in required:
                raise ConfigError(f"{prefix}.{f.name} is required for a {obj.type} {kind}")
            continue
        if f.name in ("shape", "rail"):
            allowed = _RAIL_SIDES if f.name == "rail" else _SHAPES[obj.type]
            if value not in allowed:
                raise ConfigError(f"{prefix}.{f.name} = {value!r}; allowed: "
                                  f"{', '.join(allowed)}")
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                value):
            raise ConfigError(f"{prefix}.{f.name} must be a finite number, got {value!r}")
        if f.type in ("int", "int | None") and value != int(value):
            raise ConfigError(f"{prefix}.{f.name} must be a whole number, got {value!r}",
                              parameter=f"{prefix}.{f.name}")
        rng = {**required, **optional}[f.name]
        if rng is not None:
            lo, hi, inc = rng
            if not ((value >= lo if inc else value > lo) and value <= hi):
                hi_s = "inf)" if math.isinf(hi) else f"{hi:g}]"
                raise ConfigError(f"{prefix}.{f.name} = {value!r} is outside the allowed range "
                                  f"{'[' if inc else '('}{lo:g}, {hi_s}")


@dataclass(frozen=True)
class DefectConfig(_Config):
    """A local defect (lengths m, depths/heights mm; positive ``depth_mm`` = a dip).

    - ``cosine``: z = -(d/2)(1 - cos(2 pi (x - x0)/L)) on [x0, x0 + L]
    - ``harmonic``: z = a sin(2 pi (x - x0)/wavelength) on [x0, x0 + L] (periodic defect)
    - ``dipped_joint``: V-shaped dip of total angle 2 alpha at x0, each side ``half_length_m``
    - ``step``: rail-top step of ``height_mm`` at x0 (negative = down), followed by the wheel
      centre's envelope over the corner
    - ``weld``: a broad cosine dip (L, d) and a short one (short_length, short_depth), both
      centred at x0
    - ``settlement``: ``basin`` (cosine, like ``cosine``) or ``ramp`` (linear settlement over
      L, then flat at -d: a transition-zone kink)
    - ``wheel_flat``: on ``wheel`` 1..4 (1 leads), chord length L; depth R (1 - cos theta),
      sin theta = L / 2R, unless ``depth_mm`` is given (a rounded flat: longer, shallower);
      a haversine dip in the wheel's own coordinate, first meeting the rail when the vehicle
      has run ``first_impact_m``, then every revolution 2 pi R.

    ``rail`` (rail-fixed defects only): ``both`` (default, None) or ``left``/``right``: the
    rail whose top the spatial model lowers (the vertical model applies every defect in full).
    """

    type: str
    position_m: float | None = None
    length_m: float | None = None
    depth_mm: float | None = None
    total_angle_rad: float | None = None
    half_length_m: float | None = None
    height_mm: float | None = None
    wavelength_m: float | None = None
    amplitude_mm: float | None = None
    short_length_m: float | None = None
    short_depth_mm: float | None = None
    shape: str | None = None
    wheel: int | None = None
    first_impact_m: float | None = None
    rail: str | None = None

    def validate(self, prefix: str = "defect") -> None:
        _check_typed(self, DEFECT_TYPES, prefix, "defect")


@dataclass(frozen=True)
class LateralDefectConfig(_Config):
    """A local lateral defect of the rails (spatial model; lengths m, offsets mm). Lateral
    offsets are positive towards the RIGHT rail (+y), ``rail``: ``both`` (None), ``left``,
    ``right``; see :func:`vtgym.excitation.lateral_defect_offsets`.

    - ``alignment_cosine``: y = (a/2)(1 - cos(2 pi (x - x0)/L)) on [x0, x0 + L]
    - ``alignment_kink``: y = a max(0, 1 - abs(x - x0)/h): a kink of angle 2a/h at x0
    - ``alignment_harmonic``: y = a sin(2 pi (x - x0)/wavelength) on [x0, x0 + L]
    - ``gauge_cosine``: gauge change g = (a/2)(1 - cos(2 pi (x - x0)/L)), a > 0 widening,
      a < 0 narrowing; each rail moves by g/2 (left rail by -g/2, right by +g/2)
    """

    type: str
    position_m: float | None = None
    length_m: float | None = None
    half_length_m: float | None = None
    wavelength_m: float | None = None
    amplitude_mm: float | None = None
    rail: str | None = None

    def validate(self, prefix: str = "lateral_defect") -> None:
        _check_typed(self, LATERAL_DEFECT_TYPES, prefix, "lateral defect")


@dataclass(frozen=True)
class SupportDefectConfig(_Config):
    """A defect of the rail supports (support i sits at x = (i + 1/2) * spacing).

    - ``stiffness_zone``: supports in [x0, x0 + L] get their pad stiffness and damping times
      ``pad_factor`` and their foundation (ballast and subgrade) times ``foundation_factor``
    - ``transition``: the factors ramp from 1 at x0 to their values at x0 + L (``linear`` or
      ``cosine``) and stay there: a stiffness transition (e.g. embankment to bridge)
    - ``hanging_sleeper``: ``count`` sleepers from the first at or after x0 hang with a gap
      ``gap_mm`` above the ballast (unilateral: the ballast acts once the gap closes)
    - ``failed_fastener``: ``count`` supports lose their pad/fastener (k = c = 0)
    """

    type: str
    position_m: float | None = None
    length_m: float | None = None
    pad_factor: float | None = None
    foundation_factor: float | None = None
    shape: str | None = None
    gap_mm: float | None = None
    count: int | None = None

    def validate(self, prefix: str = "support_defect") -> None:
        _check_typed(self, SUPPORT_DEFECT_TYPES, prefix, "support defect")


SPECTRUM_NAMES = ("fra", "german_low", "german_high", "china_hsr", "china_trunk")


@dataclass(frozen=True)
class ExcitationConfig(_Config):
    """What excites the vehicle: the rail-top vertical irregularity seen by every wheel at its
    own position, local defects, wheel flats, and defects of the supports.

    Random profile: ``spectrum`` (``fra`` with ``spectrum_class`` 1..6, ``german_low``,
    ``german_high``, ``china_hsr``, ``china_trunk``), drawn anew from the run's seed over
    ``spectrum_band_m`` (default: the spectrum's band), times ``spectrum_scale``. ``rail``:
    ``mean`` (the vertical-profile component, as the vertical model uses), ``left`` or
    ``right`` (adding half the cross-level). ``profile_file``: CSV ``distance_m,elevation_mm``
    (positive up, distance 0 at the leading wheel's start), added to the random profile (the
    CLI's --irregularity-file replaces the random one). Random and measured profiles are
    ramped in by a raised cosine over the first ``ramp_length_m``; defects are not.
    A measured profile must reach the end of the run's excitation grid (the last wheel
    position incl. the model's margin); ``extend_profile: true`` instead holds its last
    value flat beyond its end (CLI: ``vtgym simulate --extend-profile``).

    Spatial model only (``vtgym.excitation.build_rail_geometry``): ``spatial_components``,
    the random components drawn into the left/right rail geometry (any of ``vertical``,
    ``alignment``, ``cross_level``, ``gauge``); ``lateral_defects``, local lateral defects
    (:class:`LateralDefectConfig`); a defect's ``rail`` puts a vertical defect on one rail.
    """

    extend_profile: bool = False
    spectrum: str | None = None
    spectrum_class: int | None = _param(None, rng=(1.0, 6.0, True))
    spectrum_band_m: tuple | None = None
    spectrum_scale: float = _param(1.0, rng=NONNEG)
    spectrum_short_wave: bool = False
    spectrum_harmonics: int = _param(1000, rng=(10.0, 1e5, True))
    rail: str = "mean"
    profile_file: str | None = None
    ramp_length_m: float = _param(10.0, rng=NONNEG)
    grid_step_m: float = _param(0.01, rng=(1e-4, 1.0, False), doc="profile resampling step")
    defects: tuple = ()
    support_defects: tuple = ()
    lateral_defects: tuple = ()
    spatial_components: tuple = ("vertical", "alignment", "cross_level", "gauge")

    def validate(self, prefix: str = "excitation") -> None:
        super().validate(prefix)
        comps = ("vertical", "alignment", "cross_level", "gauge")
        if (not isinstance(self.spatial_components, (list, tuple))
                or any(c not in comps for c in self.spatial_components)):
            raise ConfigError(f"{prefix}.spatial_components = {self.spatial_components!r} "
                              f"must be a list of {', '.join(comps)}")
        if self.spectrum is not None:
            if self.spectrum not in SPECTRUM_NAMES:
                raise ConfigError(f"{prefix}.spectrum = {self.spectrum!r}; allowed: "
                                  f"{', '.join(SPECTRUM_NAMES)} (or null)")
            if (self.spectrum == "fra") != (self.spectrum_class is not None):
                raise ConfigError(f"{prefix}.spectrum_class (1..6) is required for 'fra' "
                                  f"and only for it")
        if self.spectrum_band_m is not None:
            b = self.spectrum_band_m
            if (not isinstance(b, (list, tuple)) or len(b) != 2
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                               and math.isfinite(v) for v in b) or not 0 < b[0] < b[1]):
                raise ConfigError(f"{prefix}.spectrum_band_m = {b!r} must be [min, max] "
                                  f"finite wavelengths in m with 0 < min < max")
        if self.rail not in ("mean", "left", "right"):
            raise ConfigError(f"{prefix}.rail = {self.rail!r}; allowed: mean, left, right")

    @staticmethod
    def from_dict(data: dict, prefix: str = "excitation") -> ExcitationConfig:
        data = dict(data)
        lists = {}
        for key, cls in (("defects", DefectConfig), ("support_defects", SupportDefectConfig),
                         ("lateral_defects", LateralDefectConfig)):
            raw = data.pop(key, ()) or ()
            if not isinstance(raw, (list, tuple)):
                raise ConfigError(f"{prefix}.{key} must be a list of mappings")
            lists[key] = tuple(_from_dict(cls, d, f"{prefix}.{key}[{i}]")
                               for i, d in enumerate(raw))
        if isinstance(data.get("spectrum_band_m"), list):
            data["spectrum_band_m"] = tuple(data["spectrum_band_m"])
        if isinstance(data.get("spatial_components"), list):
            data["spatial_components"] = tuple(data["spatial_components"])
        cfg = _from_dict(ExcitationConfig, data, prefix)
        return dataclasses.replace(cfg, **lists)


@dataclass(frozen=True)
class NumericsConfig(_Config):
    """Time step, tracking window and output.

    ``track_window``: ``ring`` (default) closes the modelled track into a ring of fixed
    length that the vehicle runs round, so the cost per step does not grow with distance;
    ``fixed`` models a simply supported track long enough for the whole run.
    ``rail_shortest_half_wavelength_m``: the shortest half-wavelength of the rail's modes
    (sets the mode count); ``null`` = one support spacing (see the convergence tests).
    ``rail_static_correction``: put the static flexibility of the truncated short-wavelength
    rail modes back in series with each Hertz spring (keeps the sleeper-passing response
    without the tiny time step those modes would need).
    ``record_hz``: the rate the channels are recorded at (the indices are computed at the
    physics rate whatever it is); ``record_forces_at_physics_rate`` keeps the wheel-rail
    forces at every physics step as well (``SimulationResult.physics_rate``).
    """

    _RENAMED = {"output_decimation": "set numerics.record_hz (the recording rate in Hz; "
                                     "null records every physics step)"}

    dt_s: float = _param(1.0e-4, rng=(1e-7, 1e-2, True))
    track_window: str = "ring"
    window_clearance_m: float = _param(20.0, rng=(5.0, 1000.0, True),
                                       doc="ring length minus the vehicle's wheel span")
    fixed_track_margin_m: float = _param(30.0, rng=(5.0, 1000.0, True))
    rail_shortest_half_wavelength_m: float | None = _param(None, rng=(0.05, 10.0, True))
    rail_static_correction: bool = True
    preroll_s: float = _param(0.2, rng=(0.0, 10.0, True),
                              doc="flat-track run-in before t = 0 (moving-load steady state)")
    # what the indices and plots need: the indices are computed at the physics rate
    # whatever the record keeps (vtgym.streaming_indices); 2 kHz keeps sleeper passing, P2
    # and the car body, not a joint's P1 impact (null: every physics step)
    record_hz: float | None = _param(2000.0, rng=(0.0, 1e7, False),
                                     doc="recording rate of the channels, Hz: every n-th "
                                         "physics step, n the largest that keeps the rate "
                                         ">= it; null records every physics step")
    record_forces_at_physics_rate: bool = False
    # the pad <-> rail-mode products: "folded" by the supports' mirror symmetry (the first
    # radix-2 stages of the real DFT they are; track.PadModeFolding), or "dense" (the plain
    # matrix products: the reference the folded form is tested against)
    pad_projection: str = "folded"

    def validate(self, prefix: str = "numerics") -> None:
        super().validate(prefix)
        if self.pad_projection not in ("folded", "dense"):
            raise ConfigError(f"{prefix}.pad_projection = {self.pad_projection!r}; allowed: "
                              "'folded', 'dense'")
        if self.track_window not in ("ring", "fixed"):
            raise ConfigError(
                f"{prefix}.track_window = {self.track_window!r}; allowed: 'ring', 'fixed'"
            )
        if not isinstance(self.record_forces_at_physics_rate, bool):
            raise ConfigError(f"{prefix}.record_forces_at_physics_rate must be true or false, "
                              f"got {self.record_forces_at_physics_rate!r}")


@dataclass(frozen=True)
class ControlConfig(_Config):
    """How a controller is called: rate (the physics step must divide its period)."""

    control_rate_hz: float = _param(500.0, rng=(1.0, 1e5, True))
    actuator_force_limit_N: float = _param(10000.0, rng=NONNEG)


# --------------------------------------------------------------------------- curve
@dataclass(frozen=True)
class CurveConfig(_Config):
    """One curve of the track alignment (spatial model; see ``vtgym.curves``): tangent up to
    ``start_m`` (distance from the leading wheel's start), a clothoid transition of
    ``transition_in_m`` (curvature and cant linear in distance), the circular curve of
    ``radius_m`` over ``circular_m``, the transition out, tangent. ``direction``: the side
    the curve turns to (``right``: towards +y, curvature positive). ``cant_mm``:
    superelevation of the outer rail over the inner, measured between rail-head centres
    2 b apart, b = ``rail_half_spacing_m`` (None: (gauge + 65 mm)/2, 0.75 m for 1435 mm);
    cant angle = asin(cant / 2 b).
    """

    radius_m: float = _param(rng=(10.0, 1e6, True))
    cant_mm: float = _param(0.0, rng=(0.0, 250.0, True), doc="outer rail higher")
    start_m: float = _param(0.0, rng=(-math.inf, math.inf, True))
    transition_in_m: float = _param(0.0, rng=NONNEG)
    circular_m: float = _param(1.0e4, rng=NONNEG)
    transition_out_m: float = _param(0.0, rng=NONNEG)
    direction: str = "right"
    gauge_mm: float = _param(1435.0, rng=(500.0, 2000.0, True))
    rail_half_spacing_m: float | None = _param(None, rng=(0.2, 1.5, True))

    def validate(self, prefix: str = "curve") -> None:
        super().validate(prefix)
        if self.direction not in ("left", "right"):
            raise ConfigError(f"{prefix}.direction = {self.direction!r}; allowed: left, right")
        if self.cant_mm * 1e-3 >= 2 * self.half_spacing_m:
            raise ConfigError(f"{prefix}.cant_mm = {self.cant_mm} must be below the rail "
                              f"spacing 2 b = {2e3 * self.half_spacing_m:g} mm")

    @property
    def half_spacing_m(self) -> float:
        """b: half the distance between the rail-head centres over which cant is measured."""
        if self.rail_half_spacing_m is not None:
            return float(self.rail_half_spacing_m)
        return (self.gauge_mm + 65.0) * 0.5e-3


CREEP_LAWS = ("linear", "she", "fastsim", "polach", "none")  # none: frictionless (checks)


@dataclass(frozen=True)
class ContactConfig(_Config):
    """Tangential wheel-rail contact of the spatial model (``vtgym.contact``)."""

    creep_law: str = "she"  # linear | she (Shen-Hedrick-Elkins) | fastsim | polach | none
    friction_coefficient: float = _param(0.3, rng=(0.0, 1.0, False),
                                         doc="> 0; creep_law: none for frictionless contact")
    shear_modulus_Pa: float = _param(82.0e9, rng=(1e9, 1e12, True))
    poisson_ratio: float = _param(0.28, rng=(0.0, 0.5, True))
    fastsim_strips: int = _param(8, rng=(2.0, 64.0, True))
    fastsim_cells: int = _param(8, rng=(2.0, 64.0, True))

    def validate(self, prefix: str = "contact") -> None:
        super().validate(prefix)
        if self.creep_law not in CREEP_LAWS:
            raise ConfigError(f"{prefix}.creep_law = {self.creep_law!r}; allowed: "
                              f"{', '.join(CREEP_LAWS)}")


# --------------------------------------------------------------------------- scenario
SPEED_RANGE_KMH = (0.0, 600.0, False)  # (lo, hi, lo_inclusive): > 0, a vehicle that runs
# Record rates at or above this are a floor (a bandwidth: P2 and sleeper passing need
# >= 1 kHz, the streaming ride indices work at 1 kHz, vtgym.streaming_indices.RIDE_HZ): met
# by every n-th physics step, n the largest keeping the rate at or above it, so the presets'
# 2 kHz works at any time step. Below it a record is a coarse grid of its own (e.g. 200 Hz
# for an hour's run) whose rate is used as given: it must divide the physics rate.
RECORD_FLOOR_HZ = 1000.0
# models with a track alignment (ScenarioConfig.curve); a model registered later
# (vtgym.physics.register_model) that has one says so with a class attribute
# ``supports_curves = True``
_CURVE_MODELS = ("spatial",)


def model_represents_curves(model: str) -> bool:
    """Whether the registered model ``model`` runs a scenario's ``curve`` (the spatial
    model does, the vertical one has no track alignment)."""
    if model in _CURVE_MODELS:
        return True
    if model == "vertical":
        return False
    from .physics.registry import model_class

    return bool(model_class(model).supports_curves)


def check_parameter(key: str, value, name: str | None = None) -> float:
    """``value`` for the numeric scenario parameter ``key`` (dotted: ``"speed_kmh"``,
    ``"vehicle.carbody_mass_kg"``, ``"curve.radius_m"``) checked against the range the
    typed config gives it, as a float; a ConfigError naming ``name`` (default: the key) and
    the range otherwise. For values that reach a model without a config round trip (an
    env's reset options), so that they obey the same rule as the config."""
    *path, leaf = key.split(".")
    classes = _SECTIONS.get(tuple(path))
    if classes is None:
        raise ConfigError(_unknown_keys("section", [".".join(path)],
                                        {".".join(k) for k in _SECTIONS if k}), parameter=key)
    ranges = {f.name: f.metadata["range"] for c in classes for f in fields(c)
              if f.metadata.get("range") is not None}
    if leaf not in ranges:
        raise ConfigError(_unknown_keys("numeric parameter", [leaf], ranges, ".".join(path)),
                          parameter=key)
    name = name or key
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name} must be a number, got {value!r}", parameter=key)
    value = float(value)  # numpy scalars too
    _check_number(name, value, ranges[leaf])
    return value


def check_speed_kmh(value, name: str = "speed_kmh") -> float:
    """A speed in km/h as the config allows it: finite, > 0, at most 600; the value as a
    float, or a ConfigError naming ``name`` and the range (e.g. an env's reset option)."""
    return check_parameter("speed_kmh", value, name)


# the one tolerance of "a whole number of physics steps" (relative to the period)
WHOLE_STEPS_RTOL = 1e-6


def whole_steps(period_s: float, dt_s: float) -> int | None:
    """The number of physics steps ``dt_s`` in ``period_s`` when it is a whole number
    (within :data:`WHOLE_STEPS_RTOL` of the period) and at least one; else None. The one
    test of "the physics step divides this period" (control period, record interval)."""
    n = int(round(period_s / dt_s))
    return n if n >= 1 and abs(n * dt_s - period_s) <= WHOLE_STEPS_RTOL * period_s else None


def record_steps(record_hz, dt_s: float, name: str = "numerics.record_hz") -> int:
    """Physics steps per recorded sample for the record rate ``record_hz`` (Hz; ``None``:
    every physics step) at the time step ``dt_s``. A rate that divides the physics rate
    1/dt is kept exactly; one that does not is met from above (every n-th step, n the
    largest keeping the rate at or above it; the physics rate where it is above that)
    at or above :data:`RECORD_FLOOR_HZ`, and refused below it, the error naming ``name``
    and the nearest rates that divide. The same n as ``vtgym.simulation.preset_decimation``
    for every rate accepted here."""
    if record_hz is None:
        return 1
    _check_number(name, record_hz, (0.0, math.inf, False))
    rate = 1.0 / dt_s
    steps = 1.0 / (dt_s * record_hz)  # as preset_decimation computes it
    n = max(1, int(math.floor(steps + 1e-9)))
    if steps < 1.0 - 1e-9:  # no record is faster than the physics
        raise ConfigError(f"{name} = {record_hz:g} Hz is above the physics rate {rate:g} Hz "
                          f"(1/numerics.dt_s); at most {rate:g} Hz, or null (every physics "
                          f"step)", parameter=name)
    if whole_steps(1.0 / record_hz, dt_s) is not None or record_hz >= RECORD_FLOOR_HZ:
        return n
    raise ConfigError(
        f"{name} = {record_hz:g} Hz must divide the physics rate {rate:g} Hz (1/numerics."
        f"dt_s) into a whole number of steps (it gives {steps:.6g}): e.g. {rate / n:.6g} Hz "
        f"(every {n} steps) or {rate / (n + 1):.6g} Hz (every {n + 1}), or null (every "
        f"physics step); a rate of {RECORD_FLOOR_HZ:g} Hz or more is a floor and need not "
        f"divide", parameter=name)


@dataclass(frozen=True)
class ScenarioConfig(_Config):
    vehicle: VehicleConfig
    track: TrackConfig
    speed_kmh: float = _param(300.0, rng=SPEED_RANGE_KMH)
    duration_s: float = _param(3.0, rng=(0.0, 1e5, False))
    excitation: ExcitationConfig = field(default_factory=ExcitationConfig)
    numerics: NumericsConfig = field(default_factory=NumericsConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    name: str = "custom"
    model: str = "vertical"  # a registered coupled model (vtgym.physics.model_names())
    curve: CurveConfig | None = None  # track alignment (spatial model; refused on vertical)
    contact: ContactConfig = field(default_factory=lambda: ContactConfig())

    def validate(self, prefix: str = "") -> None:
        super().validate(prefix)
        from .physics.registry import model_names

        if self.model not in model_names():
            raise ConfigError(f"model = {self.model!r}; allowed: {', '.join(model_names())}",
                              parameter="model")
        # the record rate against this scenario's time step (numerics alone cannot tell
        # a record rate that divides the physics rate from one that does not: they are
        # checked together here, whatever route either came by)
        record_steps(self.numerics.record_hz, self.numerics.dt_s)
        if self.curve is not None and not model_represents_curves(self.model):
            # a curve the model cannot represent would run as tangent track without a word
            raise ConfigError(
                f"curve: the {self.model} model has no track alignment (it would run this "
                f"scenario on tangent track); curves act on the spatial model: choose it with "
                f"model=spatial (CLI: --set model=spatial), or remove the curve (curve=null)",
                parameter="curve", also=("model",))

    @property
    def speed_m_per_s(self) -> float:
        return self.speed_kmh / 3.6

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        exc = d["excitation"]
        # defects as compact mappings (only the fields that apply)
        for key in ("defects", "support_defects", "lateral_defects"):
            exc[key] = [{k: v for k, v in dataclasses.asdict(x).items() if v is not None}
                        for x in getattr(self.excitation, key)]
        if exc["spectrum_band_m"] is not None:
            exc["spectrum_band_m"] = list(exc["spectrum_band_m"])
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    def replace(self, **overrides) -> ScenarioConfig:
        """A copy with dotted-key overrides applied and re-validated."""
        data = self.to_dict()
        for key, value in overrides.items():
            _set_dotted(data, key, value)
        return scenario_from_dict(data)


# dotted section -> the config classes whose numeric fields it holds (check_parameter)
_SECTIONS = {
    (): (ScenarioConfig,),
    ("vehicle",): (VehicleConfig,),
    ("vehicle", "spatial"): (SpatialVehicleConfig,),
    ("track",): tuple(TRACK_TYPES.values()),
    ("track", "spatial"): (SpatialTrackConfig,),
    ("excitation",): (ExcitationConfig,),
    ("numerics",): (NumericsConfig,),
    ("control",): (ControlConfig,),
    ("curve",): (CurveConfig,),
    ("contact",): (ContactConfig,),
}


# --------------------------------------------------------------------------- loading
def _preset_dir(kind: str):
    return resources.files("vtgym.presets").joinpath(kind)


def preset_dir(kind: str) -> Path:
    """The folder of the shipped presets of one kind (vehicles, tracks, scenarios, agents,
    benchmarks): ``configs/<kind>`` in a checkout, ``vtgym/presets/<kind>`` installed."""
    return Path(str(_preset_dir(kind)))


def list_presets(kind: str) -> list[str]:
    """Names of the presets of ``kind`` ('vehicles', 'tracks' or 'scenarios')."""
    d = _preset_dir(kind)
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".yaml"))


def _read_yaml(path) -> dict:
    try:
        text = Path(path).read_text() if not hasattr(path, "read_text") else path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {path}") from None
    try:
        data = load_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return data


def _resolve(kind: str, ref) -> dict:
    """A preset name, a YAML path or an inline mapping -> mapping."""
    if isinstance(ref, dict):
        if "preset" in ref:  # a preset with inline overrides
            base = _resolve(kind, ref["preset"])
            base.update({k: v for k, v in ref.items() if k != "preset"})
            return base
        return dict(ref)
    if isinstance(ref, str):
        if ref.endswith((".yaml", ".yml")):
            return _read_yaml(ref)
        p = _preset_dir(kind).joinpath(ref + ".yaml")
        if not p.is_file():
            raise ConfigError(
                f"unknown {kind[:-1]} preset {ref!r}; available: {', '.join(list_presets(kind))}"
            )
        return _read_yaml(p)
    raise ConfigError(f"{kind[:-1]} must be a preset name, a YAML path or a mapping")


def load_vehicle(ref="hs_passenger", **overrides) -> VehicleConfig:
    data = _resolve("vehicles", ref)
    data.update(overrides)
    spatial = data.get("spatial")
    if spatial is not None and not isinstance(spatial, SpatialVehicleConfig):
        data["spatial"] = _from_dict(SpatialVehicleConfig, spatial, "vehicle.spatial")
    return _from_dict(VehicleConfig, data, "vehicle")


def load_track(ref="ballasted", **overrides) -> TrackConfig:
    data = _resolve("tracks", ref)
    data.update(overrides)
    ttype = data.get("type", "ballasted")
    if ttype not in TRACK_TYPES:
        raise ConfigError(f"track.type = {ttype!r}; allowed: {', '.join(TRACK_TYPES)}")
    spatial = data.get("spatial")
    if spatial is not None and not isinstance(spatial, SpatialTrackConfig):
        data["spatial"] = _from_dict(SpatialTrackConfig, spatial, "track.spatial")
    return _from_dict(TRACK_TYPES[ttype], data, "track")


def scenario_from_dict(data: dict) -> ScenarioConfig:
    data = dict(data)
    allowed = {f.name for f in fields(ScenarioConfig)}
    unknown = set(data) - allowed
    if unknown:
        raise ConfigError(_unknown_keys("scenario parameter", unknown, allowed),
                          parameter=sorted(unknown)[0])
    vehicle = data.pop("vehicle", "hs_passenger")
    track = data.pop("track", "ballasted")
    vehicle = vehicle if isinstance(vehicle, VehicleConfig) else load_vehicle(vehicle)
    track = track if isinstance(track, _Config) else load_track(track)
    exc = data.pop("excitation", {}) or {}
    exc = exc if isinstance(exc, ExcitationConfig) else ExcitationConfig.from_dict(exc)
    num = data.pop("numerics", {}) or {}
    num = num if isinstance(num, NumericsConfig) else _from_dict(NumericsConfig, num, "numerics")
    ctl = data.pop("control", {}) or {}
    ctl = ctl if isinstance(ctl, ControlConfig) else _from_dict(ControlConfig, ctl, "control")
    contact = data.pop("contact", {}) or {}
    if not isinstance(contact, ContactConfig):
        contact = _from_dict(ContactConfig, contact, "contact")
    data["contact"] = contact
    curve = data.pop("curve", None)
    if curve is not None and not isinstance(curve, CurveConfig):
        curve = _from_dict(CurveConfig, curve, "curve")
    cfg = ScenarioConfig(vehicle=vehicle, track=track, excitation=exc, numerics=num,
                         control=ctl, curve=curve, **data)
    cfg.validate("")
    return cfg


def _set_dotted(data: dict, key: str, value) -> None:
    parts = key.split(".")
    node = data
    for i, p in enumerate(parts[:-1]):
        if isinstance(node.get(p), str) or (p in ("vehicle", "track") and p not in node):
            # a preset reference: expand it before overriding one of its fields
            node[p] = _resolve(p + "s" if p != "vehicle" else "vehicles", node.get(p, ""))
        if p not in node or node[p] is None:
            node[p] = {}
        if not isinstance(node[p], dict):
            raise ConfigError(f"cannot set {key}: {'.'.join(parts[:i + 1])} is not a section")
        node = node[p]
    node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """``"a.b=1.5"`` -> ``("a.b", 1.5)``; the value is parsed as YAML (numbers, null, lists)."""
    if "=" not in text:
        raise ConfigError(f"override {text!r} must look like key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError(f"override {text!r} has an empty key")
    try:
        value = load_yaml(raw)
    except yaml.YAMLError:
        value = raw
    return key, value


def load_scenario(ref="default", overrides: dict | None = None, **kw_overrides) -> ScenarioConfig:
    """Load a scenario preset (name), a YAML file (path) or a mapping, then apply overrides.

    ``overrides`` and keyword overrides take dotted keys, e.g. ``{"speed_kmh": 200,
    "track": "slab", "vehicle.carbody_mass_kg": 3.0e4}``.
    """
    if isinstance(ref, ScenarioConfig):
        data = ref.to_dict()
    else:
        data = _resolve("scenarios", ref)
    all_overrides = dict(overrides or {})
    all_overrides.update(kw_overrides)
    # whole-section replacements first (e.g. track: slab), then dotted fields
    for key in sorted(all_overrides, key=lambda k: k.count(".")):
        value = all_overrides[key]
        if key in ("vehicle", "track") and isinstance(data.get(key), dict) and isinstance(
                value, str):
            data[key] = value
        else:
            _set_dotted(data, key, value)
    return scenario_from_dict(data)
