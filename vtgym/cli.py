"""Command line: ``vtgym simulate``, ``vtgym irregularity``, ``vtgym report``,
``vtgym presets``, ``vtgym contact``, and commands that other packages register.

Plugins: a distribution adds a subcommand through the entry-point group
``vtgym.commands``; each entry point is a callable ``register(subparsers)`` that adds its
subparser (``subparsers.add_parser(name, ...)``) and sets ``func`` (``set_defaults(func=
...)``, called with the parsed arguments, returning the exit code). A plugin is loaded only
when its command is invoked (or for ``vtgym --help``); one that fails to load leaves every
other command working and reports its error only when it is invoked.

Errors in the options (paths, ranges, formats) are checked before anything runs; they
print ``vtgym <command>: error: <option> ...`` on stderr and return exit code 2.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from .config import ConfigError, list_presets, parse_override

PLUGIN_GROUP = "vtgym.commands"
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
MAX_PROFILE_SAMPLES = 20_000_000  # vtgym irregularity: 160 MB per array


class UsageError(Exception):
    """A bad command-line value; the message names the option (exit code 2)."""


def _error(command: str, message) -> int:
    print(f"vtgym {command}: error: {message}", file=sys.stderr)
    return 2


# ----------------------------------------------------------------------------- checks
def _output_path(option: str, value: str, suffixes: tuple[str, ...]) -> Path:
    """Check an output file before the work: a known suffix (appended when the name has
    none), an existing writable folder, not a folder itself. Returns the path written."""
    p = Path(value).expanduser()
    if p.is_dir() or not p.name or p.name in (".", ".."):
        raise UsageError(f"{option} {value}: is a folder; give a file name in it, e.g. "
                         f"{p / ('run' + suffixes[0])}")
    suffix = p.suffix.lower()
    if not suffix:
        p = p.with_name(p.name + suffixes[0])
        if p.is_dir():
            raise UsageError(f"{option} {value}: {p} is a folder; give another file name")
    elif suffix not in suffixes:
        raise UsageError(f"{option} {value}: the file name must end in "
                         f"{' or '.join(suffixes)} (got {p.suffix!r})")
    folder = p.parent
    if not folder.is_dir():
        raise UsageError(f"{option} {value}: folder {str(folder)!r} does not exist "
                         f"(create it first)")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {value}: folder {str(folder)!r} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise UsageError(f"{option} {value}: file exists and is not writable")
    return p


def _positive(option: str, value, allow_none: bool = True):
    if value is None and allow_none:
        return
    if value is None or not math.isfinite(value) or value <= 0:
        raise UsageError(f"{option} {value}: must be a finite number > 0")


def _record_hz(text):
    """--record-hz: a rate in Hz, or 'physics' (every physics step: numerics.record_hz
    null). Only the spelling is read here; the config checks the rate (numerics.record_hz)
    as it checks one given by --set or a YAML file."""
    if text == "physics":
        return None
    try:
        return float(text)
    except ValueError:
        raise UsageError(f"--record-hz {text}: must be a number (Hz) or 'physics' (every "
                         f"physics step)") from None


# simulate's flags that set a config field: the config validates them (one rule whatever
# the route: flag, --set, YAML, Python), its errors named here by the flag given
SIMULATE_FLAGS = {"duration_s": "--duration", "speed_kmh": "--speed",
                  "numerics.record_hz": "--record-hz"}


def _config_error(exc: ConfigError, scenario: str, flags: dict, overrides: dict) -> str:
    """A ConfigError of the scenario as built from the command line, prefixed by where the
    offending value came from: the flag (``--speed 0: speed_kmh = 0 ...``), the ``--set``
    key, or the scenario itself."""
    key = getattr(exc, "parameter", None)
    if key in flags:
        return f"{SIMULATE_FLAGS[key]} {flags[key]}: {exc}"
    for related in (key, *getattr(exc, "also", ())):
        for k in overrides:
            if related is not None and (related == k or related.startswith(k + ".")
                                        or k.startswith(related + ".")):
                return f"--set {k}: {exc}"
    if overrides and key is None:
        return f"--set: {exc}"
    return f"scenario {scenario}: {exc}"


def _record_note(cfg) -> str | None:
    """The note for a record rate met from above (numerics.record_hz at or above
    RECORD_FLOOR_HZ that does not divide the physics rate), so that it is not silent."""
    from .config import record_steps

    hz, dt = cfg.numerics.record_hz, cfg.numerics.dt_s
    if hz is None:
        return None
    n = record_steps(hz, dt)
    if abs(n * dt * hz - 1.0) <= 1e-9:
        return None
    return (f"numerics.record_hz = {hz:g} Hz does not divide the physics rate {1 / dt:g} Hz: "
            f"recording every {n} physics step{'s' if n > 1 else ''}, {1 / (n * dt):g} Hz "
            f"(a rate of 1 kHz or more is a floor)")


def _seed(value: int):
    if value < 0:
        raise UsageError(f"--seed {value}: must be an integer >= 0")


def _input_file(option: str, value) -> Path:
    p = Path(value).expanduser()
    if not p.exists():
        raise UsageError(f"{option} {value}: no such file")
    if not p.is_file():
        raise UsageError(f"{option} {value}: not a file")
    if not os.access(p, os.R_OK):
        raise UsageError(f"{option} {value}: not readable")
    return p


# ----------------------------------------------------------------------------- simulate
def _first_line(path: Path) -> str:
    """The first line that is neither blank nor a ``#`` comment, lower-cased, no spaces."""
    with path.open(newline="") as fh:
        for line in fh:
            if line.strip() and not line.lstrip().startswith("#"):
                return "".join(line.split()).lower()
    return ""


def _irregularity_input(scenario, overrides: dict, path: Path | None) -> dict:
    """simulate()'s keyword for ``--irregularity-file``, by the scenario's model.

    The spatial model reads the five-column geometry file (``distance_m,left_vertical_mm,
    right_vertical_mm,left_lateral_mm,right_lateral_mm``) or the two-column profile (the
    same on both rails) with ``read_geometry_csv`` and gets it as ``profile``; the vertical
    model keeps reading the two-column file itself (``irregularity_file``), and of a
    five-column file takes the vertical of the rail ``excitation.rail`` names (``mean``:
    the mean of the two rails), saying so on stderr."""
    if path is None:
        return {}
    from .config import load_scenario
    from .excitation import GEOMETRY_HEADER, read_geometry_csv

    cfg = load_scenario(scenario, overrides=overrides)
    if cfg.model != "vertical":
        return {"profile": read_geometry_csv(path)}
    if _first_line(path) != GEOMETRY_HEADER:
        return {"irregularity_file": path}
    g = read_geometry_csv(path)
    rail = getattr(cfg.excitation, "rail", "mean")
    if rail in ("left", "right"):
        z, what = g[f"{rail}_vertical_m"], f"the {rail} rail's vertical column"
    else:
        z = 0.5 * (g["left_vertical_m"] + g["right_vertical_m"])
        what = "the mean vertical of the two rails"
    print(f"vtgym simulate: note: --irregularity-file {path}: five-column rail geometry on "
          f"model = vertical: using {what} (excitation.rail = {rail}); the lateral columns "
          f"are ignored", file=sys.stderr)
    return {"profile": (g["distance_m"], z)}


def _cmd_simulate(args) -> int:
    try:
        out = _output_path("--out", args.out, (".npz",)) if args.out else None
        plot = _output_path("--plot", args.plot, PLOT_SUFFIXES) if args.plot else None
        _seed(args.seed)
        profile_file = (_input_file("--irregularity-file", args.irregularity_file)
                        if args.irregularity_file else None)
        set_keys = dict(parse_override(s) for s in args.set)
        # the flags only map onto config fields; a flag left out keeps the scenario's value
        typed = {"duration_s": args.duration, "speed_kmh": args.speed,
                 "numerics.record_hz": args.record_hz}
        typed = {key: value for key, value in typed.items() if value is not None}
        flags = {key: _record_hz(value) if key == "numerics.record_hz" else value
                 for key, value in typed.items()}
    except UsageError as exc:
        return _error("simulate", exc)
    except ConfigError as exc:
        return _error("simulate", f"--set: {exc}")
    overrides = {**set_keys, **flags}
    if args.extend_profile:
        overrides["excitation.extend_profile"] = True
    from .config import load_scenario

    scenario = args.scenario or "default"
    try:  # every value checked by the config before anything is compiled or run
        note = _record_note(load_scenario(scenario, overrides=overrides))
    except ConfigError as exc:
        return _error("simulate", _config_error(exc, scenario, typed, set_keys))
    if note is not None:
        print(f"vtgym simulate: note: {note}", file=sys.stderr)

    from .excitation import ProfileTooShortError
    from .simulation import SimulationDivergedError, simulate

    # simulate() prints the compile notice of the model it runs (with its measured time)
    try:
        file_kw = _irregularity_input(scenario, overrides, profile_file)
        result = simulate(scenario, overrides=overrides, seed=args.seed,
                          progress=not args.quiet,
                          record_forces_at_physics_rate=args.forces_at_physics_rate or None,
                          **file_kw)
        if profile_file is not None:
            result.metadata["irregularity_file"] = str(profile_file)
    except ProfileTooShortError as exc:
        where = f"--irregularity-file {args.irregularity_file}: " if profile_file else ""
        return _error("simulate", f"{where}{exc}")
    except (ConfigError, SimulationDivergedError) as exc:
        msg = str(exc)
        if msg.startswith("record_hz"):  # the CLI's name for it
            msg = "--record-hz" + msg[len("record_hz"):]
        return _error("simulate", msg)
    from .simulation import format_metrics_table

    metrics = result.metrics()
    print(result.format_summary())
    print()
    print(format_metrics_table(metrics))
    try:
        if out is not None:
            result.save(out)  # ``out`` ends in .npz, so numpy writes exactly this file
            print(f"saved               {out}")
        if plot is not None:
            result.plot(plot)
            print(f"plot                {plot}")
    except OSError as exc:
        print(f"vtgym simulate: error: cannot write the output: {exc}", file=sys.stderr)
        return 1
    failures = limit_failures(metrics, result.wheel_lift())
    if args.fail_on_limit and failures:
        print(f"vtgym simulate: --fail-on-limit: {'; '.join(failures)} (exit code "
              f"{EXIT_LIMIT})", file=sys.stderr)
        return EXIT_LIMIT
    return 0


# vtgym simulate --fail-on-limit: the exit code of a finished run that failed a limit
EXIT_LIMIT = 3
SIMULATE_EXIT_CODES = (
    "exit codes: 0 the run finished, whatever its verdicts (unless --fail-on-limit); 1 an "
    "output (--out, --plot) could not be written; 2 a bad option, scenario or parameter, or "
    f"a run that diverged; {EXIT_LIMIT} with --fail-on-limit: an index FAILed its limit or "
    "a wheel left the rail (the outputs are written first); 141 when the reader of stdout "
    "went away (vtgym simulate | head)")


def limit_failures(metrics: dict, lift=None) -> list[str]:
    """What fails a run for ``--fail-on-limit``: the wheel lift (a
    :class:`vtgym.metrics.WheelLift`, or None) and every index whose verdict is not a pass
    (``FAIL``, ``wheel off rail``, ``undefined``), by name; empty when all pass."""
    failures = [lift.describe()] if lift is not None else []
    by_verdict: dict[str, list[str]] = {}
    for m in metrics.values():
        if m.passed is False:
            by_verdict.setdefault(m.verdict, []).append(m.name)
    failures += [f"{verdict}: {', '.join(names)}" for verdict, names in by_verdict.items()]
    return failures


# ----------------------------------------------------------------------------- irregularity
def _parse_band(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        band = tuple(float(v) for v in parts)
    except ValueError:
        band = ()
    if len(band) != 2 or not all(math.isfinite(v) for v in band) or not 0 < band[0] < band[1]:
        raise UsageError(f"--band {text!r}: takes two wavelengths in m as MIN,MAX with "
                         f"0 < MIN < MAX, e.g. --band 2,200")
    return band


def _irregularity_spectrum(args):
    from .spectra import get_spectrum

    if args.spectrum == "fra":
        if args.cls is None:
            raise UsageError("--class is required with --spectrum fra (FRA track class "
                             "1..6; 6 is the smoothest)")
        if not 1 <= args.cls <= 6:
            raise UsageError(f"--class {args.cls}: FRA track class must be 1..6")
    elif args.cls is not None:
        raise UsageError(f"--class {args.cls}: applies to --spectrum fra only (got --spectrum "
                         f"{args.spectrum})")
    if args.short_wave and args.spectrum != "china_trunk":
        raise UsageError(f"--short-wave: applies to --spectrum china_trunk only (got "
                         f"--spectrum {args.spectrum})")
    try:
        return get_spectrum(args.spectrum, args.component, args.cls, args.short_wave)
    except ValueError as exc:
        raise UsageError(f"--component {args.component}: {exc}") from None


def _cmd_irregularity(args) -> int:
    import numpy as np

    try:
        out = _output_path("--out", args.out, (".csv",))
        plot = _output_path("--plot", args.plot, PLOT_SUFFIXES) if args.plot else None
        spec = _irregularity_spectrum(args)
        band = _parse_band(args.band) if args.band else tuple(spec.band_m)
        _positive("--length", args.length, allow_none=False)
        _seed(args.seed)
        if args.dx is not None:
            if not math.isfinite(args.dx) or not 0 < args.dx <= band[0] / 2:
                raise UsageError(
                    f"--dx {args.dx}: the sample spacing must be > 0 and at most half the "
                    f"shortest wavelength of the band ({band[0]:g} m), i.e. in "
                    f"(0, {band[0] / 2:g}] m (default: {min(0.05, band[0] / 40):g} m)")
        dx = args.dx if args.dx is not None else min(0.05, band[0] / 40.0)
        n = args.length / dx
        if n > MAX_PROFILE_SAMPLES:
            raise UsageError(f"--length {args.length:g}: {n:.3g} samples at dx {dx:g} m; at "
                             f"most {MAX_PROFILE_SAMPLES:.0e} (use a larger --dx or a "
                             f"shorter --length)")
    except UsageError as exc:
        return _error("irregularity", exc)

    from .excitation import write_profile_csv
    from .irregularity import RandomProfile

    gen = RandomProfile(spec, band_m=band, seed=args.seed, dx_m=dx)
    x, z = gen.sample(0.0, args.length)
    write_profile_csv(out, x, z)
    rms = float(np.sqrt(np.mean(z**2)))
    print(f"{spec.name} {spec.component}: {args.length:g} m, seed {args.seed}, band "
          f"{gen.band_m[0]:g}-{gen.band_m[1]:g} m, dx {gen.dx:g} m")
    print(f"RMS {rms * 1e3:.3f} mm (spectrum over the band: {spec.rms(gen.band_m) * 1e3:.3f} mm)"
          f"{'' if spec.verified else '  [spectrum coefficients unverified]'}")
    print(f"saved {out}")
    if plot is not None:
        _plot_profile(plot, x, z, spec, gen.band_m)
        print(f"plot  {plot}")
    return 0


def _plot_profile(path, x, z, spec, band):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from scipy.signal import welch

    dx = x[1] - x[0]
    seg = min(len(z), int(round(4 * band[1] / dx)))
    n, S = welch(z, fs=1 / dx, nperseg=seg, window="hann")
    keep = (n >= 1 / band[1]) & (n <= 1 / band[0])
    fig, ax = plt.subplots(2, 1, figsize=(9, 7))
    ax[0].plot(x, z * 1e3, lw=0.6)
    ax[0].set_xlabel("distance [m]")
    ax[0].set_ylabel("elevation [mm]")
    ax[0].set_title(f"{spec.name} {spec.component}")
    ax[1].loglog(n[keep], S[keep] * 1e6, lw=0.8, label="sample (Welch)")
    nn = np.geomspace(1 / band[1], 1 / band[0], 300)
    ax[1].loglog(nn, spec.density(nn) * 1e6, "k--", lw=1.0, label="target")
    ax[1].set_xlabel("spatial frequency [1/m]")
    ax[1].set_ylabel("PSD [mm²/(1/m)]")
    for a in ax:
        a.grid(alpha=0.3, which="both")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------- report
def _run_file(value) -> Path:
    import zipfile

    p = _input_file("RUN", value)
    if p.suffix.lower() != ".npz" or not zipfile.is_zipfile(p):
        kind = ("a CSV profile" if p.suffix.lower() == ".csv"
                else "not a .npz archive" if not zipfile.is_zipfile(p) else f"a {p.suffix} file")
        raise UsageError(f"RUN {value}: {kind}; `vtgym report` reads the .npz that "
                         f"`vtgym simulate --out run.npz` writes")
    return p


REPORT_ARRAYS = ("t", "x_lead", "carbody_acc", "carbody_acc_front", "carbody_acc_rear",
                 "wheel_rail_force")


def _cmd_report(args) -> int:
    if args.html or args.md:
        fmt = "html" if args.html else "md"
    else:  # neither flag: the --out suffix decides
        fmt = ("html" if args.out and Path(args.out).suffix.lower() in (".html", ".htm")
               else "md")
    try:
        run = _run_file(args.run)
        if args.out:
            out = _output_path("--out", args.out,
                               (".html", ".htm") if fmt == "html" else (".md",))
        else:
            from .report import default_report_path

            out = _output_path("--out (default)", str(default_report_path(run, fmt)),
                               (f".{fmt}",))
        if not (math.isfinite(args.skip) and args.skip >= 0):
            raise UsageError(f"--skip {args.skip}: must be a number of seconds >= 0")
    except UsageError as exc:
        return _error("report", exc)

    from .report import write_report
    from .simulation import SimulationResult

    try:
        result = SimulationResult.load(run)
        missing = [k for k in REPORT_ARRAYS if k not in result.arrays]
        if missing:
            raise KeyError(", ".join(missing))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        detail = f"missing {exc.args[0]}" if isinstance(exc, KeyError) else exc
        return _error("report", f"RUN {args.run}: not a vtgym run file ({detail}); "
                                f"`vtgym report` reads what `vtgym simulate --out` writes")
    t = result.arrays["t"]
    duration = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    if args.skip >= duration:
        return _error("report", f"--skip {args.skip:g}: must be shorter than the run "
                                f"({duration:.3g} s)")
    path = write_report(result, out, fmt=fmt, skip_s=args.skip)
    print(f"report {path}")
    return 0


# ----------------------------------------------------------------------------- hunting
def _stderr_line(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # a closed stream must not stop the analysis
        pass


def _cmd_hunting(args) -> int:
    try:
        out = _output_path("--out", args.out, (".csv",)) if args.out else None
        plot = _output_path("--plot", args.plot, PLOT_SUFFIXES) if args.plot else None
        _positive("--duration", args.duration)
        _positive("--disturbance-mm", args.disturbance_mm)
        overrides = dict(parse_override(s) for s in args.set)
    except UsageError as exc:
        return _error("hunting", exc)
    except ConfigError as exc:
        return _error("hunting", f"--set: {exc}")
    from .hunting import hunting_analysis, parse_speeds
    from .runtime import compile_notice

    try:
        speeds = parse_speeds(args.speeds)
    except ConfigError as exc:
        return _error("hunting", f"--speeds {exc}")
    compile_notice("hunting analysis")
    try:
        # progress to stderr, a line per step: the default sweep takes half a minute
        result = hunting_analysis(args.scenario or "hunting", speeds, overrides,
                                  nonlinear=not args.linear_only, duration_s=args.duration,
                                  disturbance_mm=args.disturbance_mm,
                                  progress=_stderr_line)
    except (ConfigError, RuntimeError) as exc:
        return _error("hunting", exc)
    print(result.format_summary())
    try:
        if out is not None:
            result.write_csv(out)
            print(f"saved               {out}")
        if plot is not None:
            result.plot(plot)
            print(f"plot                {plot}")
    except OSError as exc:
        print(f"vtgym hunting: error: cannot write the output: {exc}", file=sys.stderr)
        return 1
    return 0


# ----------------------------------------------------------------------------- others
def _cmd_presets(args) -> int:
    for kind in ("vehicles", "tracks", "scenarios"):
        print(f"{kind}: {', '.join(list_presets(kind))}")
    return 0


def _cmd_contact(args) -> int:
    try:
        from .contact.cli import add_arguments, run
    except ImportError as exc:
        return _error("contact", f"the contact command is not available in this "
                                 f"installation ({exc})")
    p = argparse.ArgumentParser(prog="vtgym contact",
                                description="Wheel-rail contact (vtgym.contact).")
    add_arguments(p)
    try:
        ns = p.parse_args(args.extra_args)
    except SystemExit as exc:
        return _exit_code(exc)
    rc = run(ns)
    return 0 if rc is None else int(rc)


def _exit_code(exc: SystemExit) -> int:
    code = exc.code
    if code is None:
        return 0
    return code if isinstance(code, int) else 2


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("vtgym")
    except PackageNotFoundError:
        import vtgym

        return str(getattr(vtgym, "__version__", "unknown"))


class _VersionAction(argparse.Action):
    """``--version``: the installed version, looked up only when asked for (the package
    metadata costs ~1 ms a parser otherwise)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show program's version number and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"vtgym {_version()}")  # on stdout, as argparse's own version action
        parser.exit()


# ----------------------------------------------------------------------------- plugins
def _entry_points():
    from importlib.metadata import entry_points

    try:
        return list(entry_points(group=PLUGIN_GROUP))
    except Exception as exc:  # a broken installation's metadata must not stop the CLI
        print(f"vtgym: warning: cannot read the {PLUGIN_GROUP} plugins: {exc}",
              file=sys.stderr)
        return []


def _unavailable(name: str, value: str, exc: BaseException):
    def run(args) -> int:
        print(f"vtgym: warning: the '{name}' command (plugin {value}) failed to load: "
              f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    return run


def _add_plugins(sub, command: str | None) -> None:
    if command in sub.choices:
        return  # a built-in runs: no plugin can shadow it, none need be read (~2 ms)
    for ep in _entry_points():
        name = ep.name
        if name in sub.choices:
            continue  # never shadow a built-in (or an earlier plugin)
        if command is not None and command != name:
            # not invoked: listed by name only, not imported
            p = sub.add_parser(name, help=f"(plugin {ep.value})", add_help=False)
            p.set_defaults(func=None, accepts_extra=True)
            continue
        try:
            register = ep.load()
            register(sub)
            if name not in sub.choices:
                raise RuntimeError(f"{ep.value} did not add a '{name}' subcommand")
        except Exception as exc:
            p = sub.choices.get(name) or sub.add_parser(
                name, help=f"(plugin {ep.value}: failed to load)", add_help=False)
            p.set_defaults(func=_unavailable(name, ep.value, exc), accepts_extra=True)


# ----------------------------------------------------------------------------- parser
def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The CLI parser; ``command`` (the subcommand about to run) limits which plugins are
    imported (None: all, for the help)."""
    p = argparse.ArgumentParser(prog="vtgym", description=(
        "Railway vehicle-track coupled dynamics (Zhai's theory) for control studies."))
    p.add_argument("--version", action=_VersionAction)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simulate", help="run a scenario and print a summary",
                       description="Run a scenario (default: the embedded default scenario).",
                       epilog=SIMULATE_EXIT_CODES)
    s.add_argument("scenario", nargs="?", help="scenario YAML file or preset name")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set vehicle.carbody_mass_kg=3e4, "
                        "--set track=slab, --set numerics.dt_s=5e-5 (repeatable)")
    s.add_argument("--duration", type=float, metavar="S", help="simulated time in s")
    s.add_argument("--speed", type=float, metavar="KMH", help="speed in km/h")
    s.add_argument("--irregularity-file", metavar="FILE.csv",
                   help="rail-top profile, CSV header distance_m,elevation_mm (positive up), "
                        "or rail geometry distance_m,left_vertical_mm,right_vertical_mm,"
                        "left_lateral_mm,right_lateral_mm (lateral towards the right rail +; "
                        "the vertical model takes the mean of the rails' verticals); it must "
                        "cover the whole run")
    s.add_argument("--extend-profile", action="store_true",
                   help="hold the profile's last value after its end instead of refusing a "
                        "profile shorter than the run (excitation.extend_profile)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--record-hz", metavar="HZ",
                   help="recording rate of the channels (default: the scenario's "
                        "numerics.record_hz, 2000 in the presets; 'physics': every physics "
                        "step; sets numerics.record_hz). Below 1 kHz it must divide 1/dt, "
                        "e.g. 200 for an hour's run in under 1 GB; from 1 kHz on it is a "
                        "floor (every n-th step, n the largest keeping the rate at or above "
                        "it; a note says where that is not the rate given). "
                        "The indices are computed at the physics rate whatever it is (force "
                        "extremes at the physics rate, ride from 1 kHz accelerations); the "
                        "record itself misses what lies above half its rate (a joint's P1 "
                        "impact at 2 kHz)")
    s.add_argument("--forces-at-physics-rate", action="store_true",
                   help="below the physics rate, keep the wheel-rail forces at every physics "
                        "step as well (saved with --out, plotted with --plot)")
    s.add_argument("--out", metavar="run.npz",
                   help="save the signals to a .npz (appended to a name without suffix)")
    s.add_argument("--plot", metavar="run.png", help="save time-trace plots (.png, .pdf, .svg)")
    s.add_argument("--quiet", action="store_true", help="no progress output")
    s.add_argument("--fail-on-limit", action="store_true",
                   help=f"exit with code {EXIT_LIMIT} when an index fails its limit or a wheel "
                        f"leaves the rail (for scripts that gate on the verdicts; without it a "
                        f"finished run exits 0 whatever they are)")
    s.set_defaults(func=_cmd_simulate)
    ir = sub.add_parser("irregularity", help="draw a random rail profile from a spectrum",
                        description="Write a seeded random profile as CSV (distance_m,"
                                    "elevation_mm, positive up), the format --irregularity-file "
                                    "reads, and optionally plot it with its PSD.")
    ir.add_argument("--spectrum", required=True,
                    choices=["fra", "german_low", "german_high", "china_hsr", "china_trunk"])
    ir.add_argument("--class", dest="cls", type=int, help="FRA class 1..6 (--spectrum fra)")
    ir.add_argument("--component", default="vertical",
                    help="vertical, alignment, cross_level, gauge (china_trunk: "
                         "vertical_left/right, alignment_left/right, cross_level)")
    ir.add_argument("--length", type=float, required=True, metavar="M")
    ir.add_argument("--seed", type=int, default=0)
    ir.add_argument("--band", metavar="MIN,MAX", help="wavelength band in m, e.g. 2,200")
    ir.add_argument("--dx", type=float, metavar="M",
                    help="sample spacing in m, at most half the band's shortest wavelength "
                         "(default: band min / 40, at most 0.05)")
    ir.add_argument("--short-wave", action="store_true",
                    help="china_trunk: add the short-wave part below 1 m (unverified)")
    ir.add_argument("--out", required=True, metavar="profile.csv")
    ir.add_argument("--plot", metavar="psd.png", help="profile and PSD plot (.png, .pdf, .svg)")
    ir.set_defaults(func=_cmd_irregularity)
    rp = sub.add_parser("report", help="write a report (indices vs limits, plots) of a run",
                        description="Tables of ride and safety indices against their limits, "
                                    "time traces and the car-body acceleration PSD.")
    rp.add_argument("run", metavar="RUN", help="a .npz written by vtgym simulate --out")
    g = rp.add_mutually_exclusive_group()
    g.add_argument("--md", action="store_true", help="Markdown (default)")
    g.add_argument("--html", action="store_true", help="one self-contained HTML file")
    rp.add_argument("--out", help="output file (default: RUN's folder, <RUN stem>_report.md "
                                  "with <RUN stem>_report_*.png figures)")
    rp.add_argument("--skip", type=float, default=0.0, metavar="S",
                    help="leave out the first S seconds")
    rp.set_defaults(func=_cmd_report)
    pr = sub.add_parser("presets", help="list the vehicle, track and scenario presets")
    pr.set_defaults(func=_cmd_presets)
    ct = sub.add_parser("contact", help="wheel-rail contact tools (vtgym contact --help)",
                        add_help=False)
    ct.set_defaults(func=_cmd_contact, accepts_extra=True)
    hu = sub.add_parser("hunting", help="critical hunting speed: eigenvalues and time domain",
                        description="Hunting stability of the spatial model on perfect tangent "
                                    "track (vtgym.hunting): the linear critical speed (least-"
                                    "damped eigenvalue vs speed) and the non-linear one (limit "
                                    "cycles swept up and down: the bifurcation diagram).")
    hu.add_argument("scenario", nargs="?", help="scenario YAML file or preset name "
                                                "(default: hunting)")
    hu.add_argument("--speeds", default="200:600:20", metavar="START:STOP:STEP",
                    help="speeds in km/h, STOP included, or a list a,b,c (default 200:600:20)")
    hu.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config value, e.g. --set "
                         "vehicle.spatial.yaw_damper_damping_Ns_per_m=2e5 (repeatable)")
    hu.add_argument("--duration", type=float, default=6.0, metavar="S",
                    help="simulated time per speed of the time-domain sweeps (default 6); a "
                         "run whose growth time constant exceeds it is reported as not "
                         "judged, and a verdict resting on such runs as undetermined")
    hu.add_argument("--disturbance-mm", type=float, default=1.0, metavar="MM",
                    help="initial lateral shift of every wheelset, upward sweep (default 1)")
    hu.add_argument("--linear-only", action="store_true", help="eigenvalues only")
    hu.add_argument("--out", metavar="hunting.csv", help="write the table as CSV")
    hu.add_argument("--plot", metavar="bifurcation.png",
                    help="damping ratio and bifurcation diagram (.png, .pdf, .svg)")
    hu.set_defaults(func=_cmd_hunting)
    _add_plugins(sub, command)
    return p


def _command_of(argv) -> str | None:
    for a in argv:
        if not a.startswith("-"):
            return a
    return None


# A reader that stops early (`vtgym simulate curve | head`) closes the pipe, and the next
# write to stdout raises BrokenPipeError (Python ignores SIGPIPE). Unix tools die of SIGPIPE
# there, quietly, and the shell reports 128 + 13 = 141; vtgym does the same by hand: no
# traceback, stdout pointed at /dev/null (so that the interpreter's last flush at exit
# does not raise again) and exit code 141. Not by restoring SIGPIPE's default action,
# which would also kill a command writing to any other pipe or socket (Ray's,
# multiprocessing's); a broken pipe that is not stdout's is raised as it is.
EXIT_BROKEN_PIPE = 141


def _stdout_reader_gone() -> bool:
    """Whether stdout is a pipe (or socket) whose reading end is closed."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a file (a test's capture)
        return False
    try:
        import select

        poll = select.poll()
        poll.register(fd, select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poll.poll(0))
    except (AttributeError, OSError):  # no poll() (Windows): the likeliest culprit
        return True


def main(argv=None) -> int:
    try:
        code = _main(argv)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        return code
    except BrokenPipeError:
        if not _stdout_reader_gone():
            raise
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)
        except (AttributeError, OSError, ValueError):
            pass
        return EXIT_BROKEN_PIPE


def _main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv == ["--version"]:  # before the parser: it loads the plugins' commands
        print(f"vtgym {_version()}")
        return 0
    parser = build_parser(_command_of(argv))
    try:
        args, extra = parser.parse_known_args(argv)
        if extra and not getattr(args, "accepts_extra", False):
            parser.parse_args(argv)  # the standard "unrecognized arguments" error
    except SystemExit as exc:
        return _exit_code(exc)
    args.extra_args = extra
    if args.func is None:  # a plugin listed but not loaded: cannot happen when invoked
        return _error(args.command, "internal error: the plugin was not loaded")
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"vtgym: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
