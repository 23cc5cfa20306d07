"""Figures of the operating-speed study; only drawing, every number comes from a result object."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..graphics import pyplot

__all__ = ["plot_sweep", "plot_admissible", "plot_mistuning"]


def _save(fig, path):
    if path is not None:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig


def plot_sweep(result, kind: str = "summary", points: Sequence[str] | None = None, path=None):
    """Draw a :class:`~rollerbattery.study.sweep.SweepResult` (see its ``plot``).

    Parameters
    ----------
    result : SweepResult
        The sweep.
    kind : {"summary", "peak", "gamma", "ratio"}
        Panels to draw.
    points : sequence of str, optional
        Points of the peak acceleration (default: all 15).
    path : str or Path, optional
        Save the figure there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    kinds = {"summary": ("peak", "gamma", "ratio"), "peak": ("peak",), "gamma": ("gamma",), "ratio": ("ratio",)}
    if kind not in kinds:
        raise ValueError(f"kind = {kind!r}: allowed values are {', '.join(kinds)}")
    panels = list(kinds[kind])
    has_ref = "none" in result.designs
    if "ratio" in panels and not has_ref:
        if kind == "ratio":
            raise ValueError("the ratio plot needs the uncontrolled design 'none' in the sweep")
        panels.remove("ratio")
    plt = pyplot(agg=path is not None)
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.0), squeeze=False)
    v = result.speeds
    pk = result.peak(points)
    g = result.dataset["Gamma"]
    where = "all 15 points" if points is None else ", ".join(points)
    for ax, panel in zip(axes[0], panels):
        for k, name in enumerate(result.designs):
            style = dict(color="k", lw=2) if name == "none" else dict(marker="o", ms=3)
            if panel == "peak":
                ax.plot(v, pk.values[k], label=name, **style)
            elif panel == "gamma":
                ax.plot(v, g.values[k], label=name, **style)
            elif name != "none":
                r = result.ratio(points=points)
                ax.plot(v, r["peak_ratio"].values[k], label=f"{name}: peak", **style)
                ax.plot(v, r["gamma_ratio"].values[k], ls="--", color=ax.lines[-1].get_color(),
                        label=f"{name}: Gamma")
        if panel == "peak":
            ax.set_ylabel(f"Max |a| over {where}")
        elif panel == "gamma":
            ax.set_ylabel("Gamma (Eq. 9)")
        else:
            ax.axhline(1.0, color="k", lw=1)
            ax.set_ylabel("controlled / uncontrolled")
        ax.set_xlabel("speed v_T")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def plot_admissible(result, path=None):
    """Peak acceleration against speed with the limit and the admissible speeds marked.

    Parameters
    ----------
    result : AdmissibleResult
        The admissible-speed result.
    path : str or Path, optional
        Save the figure there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = pyplot(agg=path is not None)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    sw = result.sweep
    pk = sw.peak(result.points)
    for k, name in enumerate(sw.designs):
        line, = ax.plot(sw.speeds, pk.values[k], marker="o", ms=2.5, label=name,
                        **({"color": "k"} if name == "none" else {}))
        d = result.designs[name]
        if d["admissible_speed"] is not None:
            ax.axvline(d["admissible_speed"], color=line.get_color(), ls=":", lw=1)
        for c in d["crossings"]:
            ax.plot([c["speed"]], [result.limit], marker="x", color=line.get_color())
    ax.axhline(result.limit, color="r", lw=1, label=f"limit {result.limit:.3g}")
    ax.set_xlabel("speed v_T")
    ax.set_ylabel("Max |a| (" + ("all points" if result.points is None else ", ".join(result.points)) + ")")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def plot_mistuning(result, path=None):
    """Histograms of Gamma and of the peak acceleration of the mistuned samples, per-point spread.

    Parameters
    ----------
    result : MistuningResult
        The mistuning study.
    path : str or Path, optional
        Save the figure there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = pyplot(agg=path is not None)
    ds = result.dataset
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.0), gridspec_kw={"width_ratios": [1, 1, 1.6]})
    ok = ds["status"].values == 0
    for ax, var, nom, unc, lab in ((axes[0], ds["Gamma"].values, ds.attrs["nominal_gamma"],
                                    ds.attrs.get("uncontrolled_gamma"), "Gamma (Eq. 9)"),
                                   (axes[1], ds["peak"].values, ds.attrs["nominal_peak"],
                                    ds.attrs.get("uncontrolled_peak"), "Max |a| over the points")):
        ax.hist(var[ok], bins=max(5, min(30, int(np.sqrt(ok.sum())) + 1)), color="tab:blue", alpha=0.7)
        ax.axvline(nom, color="tab:green", lw=2, label="nominal")
        if unc is not None and np.isfinite(unc):
            ax.axvline(unc, color="k", lw=2, label="uncontrolled")
        ax.set_xlabel(lab)
        ax.set_ylabel("samples")
        ax.legend(fontsize=7)
    rel = ds["Max"].values[ok] / ds["nominal_Max"].values[None, :]
    axes[2].boxplot(rel, tick_labels=[str(p) for p in ds["point"].values])
    axes[2].axhline(1.0, color="tab:green", lw=1)
    axes[2].set_ylabel("Max |a| / nominal")
    axes[2].tick_params(axis="x", labelsize=7)
    fig.suptitle(f"Mistuning of {ds.attrs['design']}: {int(ok.sum())} samples, spread "
                 f"{ds.attrs['spread_text']}, v_T = {ds.attrs['speed']:g}")
    fig.tight_layout()
    return _save(fig, path)
