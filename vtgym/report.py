"""Run reports: indices against their limits, time traces, car-body acceleration PSD (and,
for a spatial run, the lateral ride and safety indices and a lateral figure)."""

from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np


def _figures(result, outdir: Path, stem: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import welch

    from .metrics import weighting_response
    from .simulation import wheel_labels

    a = result.arrays
    t = a["t"]
    fs = 1.0 / float(np.median(np.diff(t)))
    spatial = result.model_name == "spatial"
    paths = []
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax[0].plot(t, a["carbody_acc"], lw=0.7, label="centre")
    ax[0].plot(t, a["carbody_acc_front"], lw=0.5, label="above front bogie")
    ax[0].plot(t, a["carbody_acc_rear"], lw=0.5, label="above rear bogie")
    ax[0].set_ylabel("car-body acc. [m/s²]" if not spatial else "car-body vertical acc. [m/s²]")
    if spatial:  # (n, 4, 2): wheelset and side
        P = a["wheel_rail_force"].reshape(len(t), -1)
        for k, lab in enumerate(wheel_labels(a["wheel_rail_force"].shape[1])):
            ax[1].plot(t, P[:, k] / 1e3, lw=0.5, label=f"wheel {lab}")
    else:
        for i in range(4):
            ax[1].plot(t, a["wheel_rail_force"][:, i] / 1e3, lw=0.5, label=f"wheel {i + 1}")
    ax[1].axhline(np.mean(result.static_wheel_force) / 1e3, color="k", ls=":", lw=0.8)
    ax[1].set_ylabel("wheel–rail force [kN]")
    ax[1].set_xlabel("time [s]")
    for x in ax:
        x.grid(alpha=0.3)
        x.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    p = outdir / f"{stem}_traces.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    paths.append(p)

    fig, ax = plt.subplots(figsize=(10, 4))
    nper = int(min(len(t), 10 * fs))
    f, S = welch(a["carbody_acc"], fs=fs, nperseg=nper)
    keep = (f > 0.1) & (f < 200)
    ax.loglog(f[keep], S[keep], lw=0.8, label="car-body acc. (centre)")
    ax.axvspan(0.5, 20.0, color="tab:green", alpha=0.08, label="passenger comfort band 0.5–20 Hz")
    ax2 = ax.twinx()
    ax2.semilogx(f[keep], np.abs(weighting_response("Wb", f[keep])), "k--", lw=0.8,
                 label="Wb weighting")
    ax2.set_ylabel("|Wb|")
    ax.set_ylim(max(S[keep].max() * 1e-8, 1e-30), S[keep].max() * 3)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("PSD [(m/s²)²/Hz]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="lower left")
    ax2.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    p = outdir / f"{stem}_psd.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    paths.append(p)
    if spatial:
        paths.append(_lateral_figure(plt, result, outdir / f"{stem}_lateral.png", fs))
    return paths


def _lateral_figure(plt, result, path: Path, fs: float) -> Path:
    """A spatial run's lateral figure: car-body lateral acceleration traces (centre, above
    the bogies) and their PSDs with the Wd weighting; Q/P and the wheelset lateral force
    against their limits."""
    from scipy.signal import welch

    from .metrics import weighting_response
    from .simulation import wheel_labels

    a = result.arrays
    t = a["t"]
    lat = a["carbody_lateral_acc"]
    names = ("centre", "above front bogie", "above rear bogie")
    fig, ax = plt.subplots(2, 2, figsize=(13, 7))
    for j in range(lat.shape[1]):
        ax[0, 0].plot(t, lat[:, j], lw=0.7 if j == 0 else 0.5, label=names[j])
    ax[0, 0].set_ylabel("car-body lateral acc. [m/s²]")
    ax[0, 0].set_xlabel("time [s]")
    nper = int(min(len(t), 10 * fs))
    top = 0.0
    for j in range(lat.shape[1]):
        f, S = welch(lat[:, j], fs=fs, nperseg=nper)
        keep = (f > 0.1) & (f < 200)
        ax[0, 1].loglog(f[keep], S[keep], lw=0.8, label=names[j])
        top = max(top, float(S[keep].max()))
    ax[0, 1].axvspan(0.5, 20.0, color="tab:green", alpha=0.08,
                     label="passenger comfort band 0.5–20 Hz")
    if top > 0:
        ax[0, 1].set_ylim(max(top * 1e-8, 1e-30), top * 3)
    ax[0, 1].set_xlabel("frequency [Hz]")
    ax[0, 1].set_ylabel("lateral acc. PSD [(m/s²)²/Hz]")
    ax2 = ax[0, 1].twinx()
    ax2.semilogx(f[keep], np.abs(weighting_response("Wd", f[keep])), "k--", lw=0.8,
                 label="Wd weighting")
    ax2.set_ylabel("|Wd|")
    ax2.legend(fontsize=7, loc="upper right")
    n = len(t)
    P = a["wheel_rail_force"].reshape(n, -1)
    Q = a["lateral_wheel_rail_force"].reshape(n, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        qp = np.where(P > 0, np.abs(Q) / P, np.nan)
    for k, lab in enumerate(wheel_labels(a["wheel_rail_force"].shape[1])):
        ax[1, 0].plot(t, qp[:, k], lw=0.5, label=lab)
    ax[1, 0].axhline(0.8, color="r", ls="--", lw=0.8, label="limit 0.8")
    ax[1, 0].set_ylabel("derailment coefficient |Q|/P")
    ax[1, 0].set_xlabel("time [s]")
    H = a["axle_lateral_force"] / 1e3
    h_lim = 10.0 + 2.0 * float(np.mean(result.static_wheel_force)) / 3e3
    for i in range(H.shape[1]):
        ax[1, 1].plot(t, H[:, i], lw=0.6, label=f"wheelset {i + 1}")
    for sgn in (-1, 1):
        ax[1, 1].axhline(sgn * h_lim, color="r", ls="--", lw=0.8,
                         label=f"Prud'homme ±{h_lim:.1f} kN" if sgn > 0 else None)
    ax[1, 1].set_ylabel("wheelset lateral force H [kN]")
    ax[1, 1].set_xlabel("time [s]")
    for x in ax.ravel():
        x.grid(alpha=0.3, which="both")
        x.legend(fontsize=6, loc="lower left" if x is ax[0, 1] else "upper right", ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _sections(metrics) -> list[tuple[str, dict]]:
    """(heading, metrics) per report section (vtgym.metrics.metric_group), in the order of
    METRIC_GROUPS, leaving out empty ones."""
    from .metrics import METRIC_GROUPS, metric_group

    groups = {g: {} for g in METRIC_GROUPS}
    for k, m in metrics.items():
        groups[metric_group(m.name)][k] = m
    return [(METRIC_GROUPS[g], ms) for g, ms in groups.items() if ms]


def _rows(metrics):
    """(index, value, unit, limit, utilisation, verdict, source) per index: an index
    without a value (Q/P of a wheel off the rail) reads ``undefined`` with the reason in
    its source cell; the verdict is :attr:`vtgym.metrics.Metric.verdict` (``wheel off
    rail`` on the contact-force safety indices of a run in which a wheel left the rail)."""
    rows = []
    for m in metrics.values():
        scale, unit = (1e-3, "kN") if m.unit == "N" else (1.0, m.unit)
        value = "undefined" if m.value is None else f"{m.value * scale:.4g}"
        source = m.source if not m.undefined else f"{m.source}; undefined: {m.undefined}"
        rows.append((m.name, value, unit,
                     "" if m.limit is None else f"{m.limit * scale:.4g}",
                     "" if m.utilisation is None else f"{100 * m.utilisation:.0f} %",
                     m.verdict, source))
    return rows


def default_report_path(run_path, fmt: str = "md") -> Path:
    """``<folder>/<run stem>_report.<fmt>`` next to the run file (``run.npz`` ->
    ``run_report.md``, figures ``run_report_traces.png``, ``run_report_psd.png``), so the
    reports of several runs in one folder do not overwrite each other."""
    run_path = Path(run_path)
    return run_path.with_name(f"{run_path.stem}_report.{fmt}")


def write_report(result, out=None, fmt: str = "md", skip_s: float = 0.0,
                 run_path=None) -> Path:
    """Write a Markdown (with PNGs beside it) or self-contained HTML report of a run.

    ``out`` defaults to :func:`default_report_path` of ``run_path`` (the run's file), or
    ``vtgym_report.<fmt>`` in the working folder when neither is given. Markdown figures
    are named after the report: ``<out stem>_traces.png`` and ``<out stem>_psd.png``, and
    for a spatial run ``<out stem>_lateral.png`` (car-body lateral acceleration traces and
    PSD with the Wd weighting, Q/P and wheelset lateral force against their limits); a
    spatial run's indices come in sections: vertical ride, lateral ride, running safety.
    """
    if fmt not in ("md", "html"):
        raise ValueError(f"fmt = {fmt!r}; allowed: 'md', 'html'")
    md = result.metadata
    if out:
        out = Path(out)
    elif run_path is not None:
        out = default_report_path(run_path, fmt)
    else:
        out = Path(f"vtgym_report.{fmt}")
    outdir = out.parent
    outdir.mkdir(parents=True, exist_ok=True)
    pngs = _figures(result, outdir, out.stem if fmt == "md" else out.stem + "_embed")
    metrics = result.metrics(skip_s)
    rows = _rows(metrics)
    # a spatial run's indices in sections (vertical ride, lateral ride, running safety)
    sections = ([(h, _rows(ms)) for h, ms in _sections(metrics)]
                if result.model_name == "spatial" else [(None, rows)])
    head = ("index", "value", "unit", "limit", "utilisation", "verdict", "limit source")
    title = (f"{md.get('vehicle', '?')} on {md.get('track', '?')} at "
             f"{md.get('speed_kmh', 0):.0f} km/h")
    s = result.summary()
    facts = [("simulated", f"{s['duration_s']:.2f} s, {s['distance_m']:.0f} m"),
             ("seed", str(md.get("seed"))), ("controller", str(md.get("controller"))),
             ("time step", f"{md.get('dt_s')} s")]
    lift = result.wheel_lift()
    if lift is not None:
        facts.append(("verdict", lift.describe()))
    if "derailment_coefficient_max" in s:  # spatial
        mdl = md.get("model") or {}
        facts += [("model", f"spatial ({mdl.get('n_dof', '?')} DOF, wheel "
                            f"{mdl.get('wheel', '?')} on rail {mdl.get('rail', '?')}, creep law "
                            f"{mdl.get('creep_law', '?')})"),
                  ("static loads", f"wheel {s['static_wheel_force_N'] / 1e3:.2f} kN, axle "
                                   f"{s['static_axle_load_N'] / 1e3:.2f} kN (wheelset lateral "
                                   f"force limit 10 + P0/3 = "
                                   f"{s['wheelset_lateral_force_limit_N'] / 1e3:.1f} kN)")]
        if md.get("irregularity_file"):
            facts.append(("irregularity file", str(md["irregularity_file"])))
    if fmt == "md":
        lines = [f"# vtgym run: {title}", ""]
        lines += [f"- {k}: {v}" for k, v in facts] + [""]
        for heading, sec_rows in sections:
            if heading is not None:
                lines += [f"## {heading}", ""]
            lines.append("| " + " | ".join(head) + " |")
            lines.append("|" + "---|" * len(head))
            lines += ["| " + " | ".join(r) + " |" for r in sec_rows]
            lines.append("")
        lines += [f"![{p.stem}]({p.name})" for p in pngs]
        out.write_text("\n".join(lines) + "\n")
    elif fmt == "html":
        imgs = "".join(
            f'<img src="data:image/png;base64,{base64.b64encode(p.read_bytes()).decode()}" '
            f'style="max-width:100%"><br>' for p in pngs)
        tables = "".join(
            ("" if heading is None else f"<h2>{html.escape(heading)}</h2>")
            + "<table><tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>" + "".join(
                "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                for r in sec_rows) + "</table>"
            for heading, sec_rows in sections)
        out.write_text(
            f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
            f"</title><style>body{{font-family:sans-serif;max-width:1000px;margin:auto}}"
            f"td,th{{border:1px solid #ccc;padding:3px 8px}}table{{border-collapse:collapse}}"
            f"</style></head><body><h1>vtgym run: {html.escape(title)}</h1><ul>"
            + "".join(f"<li>{k}: {html.escape(v)}</li>" for k, v in facts)
            + f"</ul>{tables}{imgs}</body></html>")
        for p in pngs:
            p.unlink()
    else:
        raise ValueError(f"fmt = {fmt!r}; allowed: 'md', 'html'")
    return out
