"""The report's plots (matplotlib, the `plot` extra): error against time with its Pareto
front, and convergence over subdivision levels or samples per pixel.
"""

from __future__ import annotations

import io
import math

import numpy as np

from cg4render.io.image import write_bytes
from cg4render.tools.compare.jobs import SHADES


def pareto_front(points):
    """Indices of the points no other point beats on both time and error (lower is better).

    points : sequence of (time, error). Returns indices sorted by time.
    """
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def _matrix_order(rows):
    return sorted(rows, key=lambda r: r.get("index", 0))


def save_figure(fig, path: str) -> None:
    """A matplotlib figure to a PNG without a Software stamp (same bytes every run)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    write_bytes(path, buf.getvalue())


def log_seconds_axis(ax) -> None:
    """A log x axis whose ticks are 1, 2 and 5 times powers of ten, written as plain
    numbers (0.02, 0.5, 1, 20), with unlabelled minor ticks between: never 3.2x10^-1."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    ax.set_xscale("log")
    axis = ax.xaxis
    axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_locator(LogLocator(base=10.0, subs=tuple(range(1, 10))))
    axis.set_minor_formatter(NullFormatter())


def plot_error_vs_time(rows, path: str, title: str) -> bool:
    """error_vs_time.png: each case a point (median time on a log axis, RMSE) with a bar
    from its fastest to its slowest repeat, one marker per HSR, one colour per shading,
    float32 hollow, the Pareto front (of the medians) drawn. False if matplotlib is absent
    (a dependency, imported only here and by `cg4render chromaticity`)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    ok = [r for r in rows if r["status"] == "ok" and r.get("rmse") is not None]
    # stable styles: the matrix order (hsr as given, shadings flat, gouraud, phong)
    hsrs = list(dict.fromkeys(r["hsr"] for r in _matrix_order(rows)))
    shades = sorted(dict.fromkeys(r["shade"] for r in rows),
                    key=lambda s: SHADES.index(s) if s in SHADES else len(SHADES))
    markers = dict(zip(hsrs, "osD^vP*X"))
    colours = dict(zip(shades,
                       ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple",
                        "tab:brown"]))
    fig, ax = plt.subplots(figsize=(7.5, 5), dpi=100)
    points = [(r["times"]["total"]["median"], r["rmse"]) for r in ok]
    for r, (t, e) in zip(ok, points):
        if r["precision"] == "float64":   # filled; float32 hollow, in the shading's colour
            style = {"color": colours[r["shade"]], "edgecolors": "black", "linewidths": 0.4}
        else:
            style = {"facecolors": "none", "edgecolors": colours[r["shade"]], "linewidths": 1.2}
        ax.scatter(t, e, marker=markers[r["hsr"]], s=45, zorder=3, **style)
        spread = r["times"]["total"]
        if spread["max"] > spread["min"]:   # the fastest and slowest of the repeats
            ax.errorbar([t], [e], xerr=[[t - spread["min"]], [spread["max"] - t]], fmt="none",
                        ecolor=colours[r["shade"]], elinewidth=1.0, capsize=2.5, zorder=2.5)
    front = pareto_front(points)
    if len(front) > 1:
        ax.step([points[i][0] for i in front], [points[i][1] for i in front], where="post",
                color="gray", linestyle="--", linewidth=1, zorder=2, label="Pareto front")
    elif front:
        ax.scatter([points[front[0]][0]], [points[front[0]][1]], s=160, facecolors="none",
                   edgecolors="gray", zorder=2, label="Pareto front")
    for hsr, m in markers.items():
        ax.scatter([], [], marker=m, color="white", edgecolors="black", label=f"hsr {hsr}")
    for shade, c in colours.items():
        ax.scatter([], [], marker="s", color=c, label=f"shade {shade}")
    if any(r["precision"] != "float64" for r in ok):
        ax.scatter([], [], marker="s", facecolors="none", edgecolors="black",
                   label="hollow: float32")
    if points:
        log_seconds_axis(ax)
    ax.set_xlabel("median time per render, s (log); bars: fastest to slowest repeat")
    ax.set_ylabel("RMSE against the reference (linear RGB)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    save_figure(fig, path)
    return True


def sampling_curves(rows) -> dict:
    """Edge error against samples per pixel: {label: ([N, ...], [edge RMSE, ...], rate)}.

    One curve per (scene, level, hsr, shade, precision, halftone, aa) with two or more
    sample counts (the one-sample case belongs to every aa's curve). The rate is the
    least-squares slope of log(edge RMSE) on log(N): error ~ N^rate (about -0.5 for a
    straight edge under a stratified grid's box estimate, steeper where it is exact).
    """
    ok = [r for r in rows if r["status"] == "ok" and r.get("rmse_edge") is not None]
    groups = {}
    for r in ok:
        base = (r["scene"], r["subdivide"], r["hsr"], r["shade"], r["precision"],
                r["halftone"])
        for aa in ([r["aa"]] if r["aa"] else sorted({x["aa"] for x in ok if x["aa"]})):
            groups.setdefault(base + (aa,), {})[r["samples"]] = r["rmse_edge"]
    curves = {}
    for (scene, level, hsr, shade, precision, tone, aa), by_n in groups.items():
        n = sorted(by_n)
        if len(n) < 2:
            continue
        err = [by_n[k] for k in n]
        positive = [(k, e) for k, e in zip(n, err) if e > 0]
        rate = None
        if len(positive) >= 2:
            rate = float(np.polyfit(np.log([k for k, _ in positive]),
                                    np.log([e for _, e in positive]), 1)[0])
        label = " ".join(str(x) for x in (scene, "" if level is None else f"sub{level}", hsr,
                                          shade, precision if precision != "float64" else "",
                                          tone, aa) if x)
        curves[label] = (n, err, rate)
    return curves


def plot_convergence(rows, path: str, title: str, sweep: bool = True) -> bool:
    """convergence.png: with a sweep, RMSE against triangle count and against time, one
    line per (scene, hsr, shade, samples) through the levels (Gouraud against Phong),
    and where the reference splits the error, interior RMSE (shading error) against
    triangle count; with two or more sample counts, edge RMSE against samples per
    pixel, the fitted rate in each label (see `sampling_curves`)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    curves = sampling_curves(rows)
    ok = [r for r in rows if r["status"] == "ok" and r.get("rmse") is not None
          and r.get("subdivide") is not None] if sweep else []
    split = any(r.get("rmse_interior") is not None for r in ok)
    n_panels = (2 + split if sweep else 0) + (1 if curves else 0)
    if not n_panels:
        return False
    fig, axes = plt.subplots(1, n_panels, figsize=(5.5 * n_panels, 4.5), dpi=100,
                             squeeze=False)
    axes = list(axes[0])
    if sweep:
        ax1, ax2 = axes[0], axes[1 + split]
        ax_interior = axes[1] if split else None
        groups = {}
        for r in ok:
            groups.setdefault((r["scene"], r["hsr"], r["shade"], r["precision"],
                               r["halftone"], r["samples"], r["aa"]), []).append(r)
        for (scene, hsr, shade, precision, tone, n, aa), rs in groups.items():
            rs.sort(key=lambda r: r["subdivide"])
            label = " ".join(str(x) for x in (scene, hsr, shade,
                                              precision if precision != "float64" else "",
                                              tone, f"{aa}{n}" if n > 1 else "") if x)
            tris = [r["counts"].get("triangles", 0) for r in rs]
            times = [r["times"]["total"]["median"] for r in rs]
            errs = [r["rmse"] for r in rs]
            ax1.plot(tris, errs, marker="o", label=label)
            ax2.plot(times, errs, marker="o", label=label)
            if ax_interior is not None:
                ax_interior.plot(tris, [r.get("rmse_interior") or np.nan for r in rs],
                                 marker="o", label=label)
        panels = [(ax1, "triangles (log)", "RMSE against the finest Phong reference"),
                  (ax2, "median time per render, s (log)",
                   "RMSE against the finest Phong reference")]
        if ax_interior is not None:
            panels.append((ax_interior, "triangles (log)",
                           "interior RMSE (shading error; edge pixels left out)"))
        for ax, xlabel, ylabel in panels:
            if ok:
                log_seconds_axis(ax) if ax is ax2 else ax.set_xscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.grid(True, which="both", alpha=0.3)
        ax1.legend(fontsize=7)
    if curves:
        ax = axes[-1]
        for label, (n, err, rate) in curves.items():
            rate_text = "" if rate is None else f" (N^{rate:.2f})"
            ax.plot(n, err, marker="o", label=label + rate_text)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("samples per pixel N (log)")
        ax.set_ylabel("edge RMSE against the reference")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    return True
