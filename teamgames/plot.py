"""Figures: ratios against the discount, certified value intervals, solve times, ratio distributions.

Every function draws on a fresh :class:`matplotlib.figure.Figure` (no pyplot state, so it works with
any backend, ``Agg`` included) or on the ``ax`` it is given, labels its axes with their units, adds
a legend, and returns the figure.  The data are sweep rows, as returned by
:func:`teamgames.sweep.read_sweep` (dicts keyed by :data:`teamgames.sweep.SWEEP_COLUMNS`), so the
figures of a notebook, of the docs and of ``teamgames plot`` are the same code.

The reference lines are the paper's, from :mod:`teamgames.symbolic`: the normal-form bound
``m^(n-2)`` on ``E_cor / E_dec`` (Basilico et al., 2016; :func:`~teamgames.symbolic.pou_factor`) and
the paper's lower bound ``m^(k(n-2)) (1 - gamma)^k`` for the ``k``-state chain (Propositions 1 and 2,
Appendix A.2; :func:`~teamgames.symbolic.paper_bound`), next to the closed form it is derived from,
``R^k`` with ``R = (m^(n-1) (1 - gamma) + gamma) / (m (1 - gamma) + gamma)``
(:func:`~teamgames.symbolic.ratio_factor`).

Examples
--------
>>> from teamgames.symbolic import chain_ratio
>>> rows = [{"kind": "family", "family": "chain", "m": 2, "n": 3, "k": 2, "gamma": g,
...          "ratio": float(chain_ratio(2, 3, 2, g))} for g in (0.1, 0.5, 0.9)]
>>> fig = ratio_vs_gamma(rows)
>>> fig.axes[0].get_xlabel()
'discount $\\\\gamma$ (dimensionless)'
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = [
    "ratio_vs_gamma",
    "value_intervals",
    "solve_time_vs_size",
    "ratio_distribution",
    "sweep_figures",
    "learning_curves",
    "claim_regions",
    "save_figure",
]

Row = Mapping[str, Any]


def _closed_form_ratio(m: int, n: int, k: int, gamma: float) -> float:
    """The paper's closed form ``R^k`` (:func:`teamgames.symbolic.ratio_factor`), finite at gamma = 0."""
    from .symbolic import ratio_factor

    return float(ratio_factor(m, n, float(gamma))) ** k


def _lower_bound(m: int, n: int, k: int, gamma: float) -> float:
    from .symbolic import paper_bound

    return float(paper_bound(m, n, k, float(gamma)))


def _normal_form_bound(m: int, n: int) -> float:
    from .symbolic import pou_factor

    return float(pou_factor([m] * (n - 1)))


def _axes(ax: Axes | None, *, figsize: tuple[float, float] = (8.0, 4.2)) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax  # type: ignore[return-value]
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots()


def _legend(ax: Axes) -> None:
    """A legend outside the plotting area, on the right, so it never hides data."""
    ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)


def _plain_log_ticks(ax: Axes, axis: str = "y") -> None:
    """Tick labels like ``2``, ``0.5`` instead of ``2 x 10^0`` on a logarithmic axis."""
    from matplotlib.ticker import FuncFormatter

    fmt = FuncFormatter(lambda v, _pos: f"{v:g}")
    target = ax.yaxis if axis == "y" else ax.xaxis
    lo, hi = ax.get_ylim() if axis == "y" else ax.get_xlim()
    target.set_major_formatter(fmt)
    if lo > 0 and hi / lo < 30:  # minor labels only where there are few decades to label
        target.set_minor_formatter(fmt)


def _finite(x: Any) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def ratio_vs_gamma(rows: Sequence[Row], *, ax: Axes | None = None, bounds: bool = True,
                   closed_form: bool = True, log: bool = True) -> Figure:
    """``E_cor / E_dec`` against the discount, one line per ``(m, n, k)``, with the paper's bounds.

    Parameters
    ----------
    rows
        Sweep rows of family tasks (``m, n, k, gamma, ratio``; ``ratio_lower/ratio_upper`` are drawn as
        the certified interval when present).
    ax
        Axes to draw on; a new figure if None.
    bounds
        Draw the normal-form bound ``m^(n-2)`` (horizontal) and the lower bound
        ``m^(k(n-2)) (1-gamma)^k``.
    closed_form
        Draw the paper's closed-form ratio for comparison.
    log
        Logarithmic ratio axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _axes(ax)
    groups: dict[tuple[int, int, int], list[Row]] = defaultdict(list)
    for r in rows:
        if r.get("kind", "family") == "family" and _finite(r.get("ratio")) and r.get("gamma") is not None:
            groups[(int(r["m"]), int(r["n"]), int(r.get("k") or 2))].append(r)
    if not groups:
        raise ValueError("ratio_vs_gamma: no family rows with a finite ratio")
    cycle = iter(range(100))
    drawn_nf: set[float] = set()
    floor = min(float(r["ratio"]) for rs in groups.values() for r in rs)
    for (m, n, k), rs in sorted(groups.items()):
        rs = sorted(rs, key=lambda r: r["gamma"])
        color = f"C{next(cycle) % 10}"
        g = np.array([r["gamma"] for r in rs], float)
        y = np.array([r["ratio"] for r in rs], float)
        lo = np.array([r.get("ratio_lower") if _finite(r.get("ratio_lower")) else v for r, v in zip(rs, y, strict=True)])
        hi = np.array([r.get("ratio_upper") if _finite(r.get("ratio_upper")) else v for r, v in zip(rs, y, strict=True)])
        ax.errorbar(g, y, yerr=[np.maximum(y - lo, 0), np.maximum(hi - y, 0)], fmt="o-", color=color,
                    capsize=3, label=f"computed, m={m}, n={n}, k={k}")
        grid = np.linspace(0.0, max(0.99, float(g.max())), 200)
        floor = min(floor, float(lo.min()), 1.0)
        if closed_form:
            cf = [_closed_form_ratio(m, n, k, x) for x in grid]
            floor = min(floor, min(cf))
            ax.plot(grid, cf, ":", color=color,
                    label=f"paper's closed form, m={m}, n={n}, k={k}")
        if bounds:
            nf = _normal_form_bound(m, n)
            if nf not in drawn_nf:  # one line per distinct bound
                drawn_nf.add(nf)
                ax.axhline(nf, color=color, ls="--", lw=1, label=f"normal-form bound $m^{{n-2}}$ = {nf:g}")
            lb = np.array([_lower_bound(m, n, k, x) for x in grid])
            ax.plot(grid, np.where(lb > 0, lb, np.nan), "-.", color=color, lw=1,
                    label=f"paper's lower bound $m^{{k(n-2)}}(1-\\gamma)^k$, m={m}, n={n}, k={k}")
    if log:
        ax.set_yscale("log")
        ax.set_ylim(bottom=floor / 2)  # the lower bound tends to 0 as gamma -> 1: keep the data in view
        _plain_log_ticks(ax)
    ax.set_xlabel(r"discount $\gamma$ (dimensionless)")
    ax.set_ylabel(r"$E_{cor} / E_{dec}$ (ratio, dimensionless)")
    ax.set_title("Price of uncorrelation in the chain games")
    _legend(ax)
    return fig


def _label(r: Row) -> str:
    if r.get("kind") == "family":
        return f"{r.get('family', 'chain')} m={r['m']} n={r['n']} k={r.get('k')} $\\gamma$={r.get('gamma_text', r['gamma'])}"
    if r.get("kind") == "random":
        return f"S={r['states']} team={r['team_actions']} b={r['adversary_actions']} seed={r['seed']}"
    return str(r.get("task_id", "?"))


def value_intervals(rows: Sequence[Row], *, ax: Axes | None = None, max_rows: int = 40) -> Figure:
    """The certified intervals ``[lower, upper]`` of ``E_cor`` and ``E_dec``, one row per task.

    Parameters
    ----------
    rows
        Sweep rows with ``cor_lower/cor_upper/cor_value`` and/or the ``dec_`` columns.
    ax
        Axes to draw on; a new figure if None.
    max_rows
        Only the first ``max_rows`` tasks are drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rs = [r for r in rows if any(_finite(r.get(f"{p}_value")) for p in ("cor", "dec"))][:max_rows]
    if not rs:
        raise ValueError("value_intervals: no rows with solver values")
    fig, ax = _axes(ax, figsize=(6.4, max(2.5, 0.32 * len(rs) + 1.2)))
    y = np.arange(len(rs), dtype=float)
    for off, pre, name, color in ((-0.15, "cor", r"$E_{cor}$ (correlated)", "C0"),
                                  (0.15, "dec", r"$E_{dec}$ (decentralized)", "C1")):
        pts = [(i, r[f"{pre}_value"], r.get(f"{pre}_lower"), r.get(f"{pre}_upper"))
               for i, r in enumerate(rs) if _finite(r.get(f"{pre}_value"))]
        if not pts:
            continue
        idx = np.array([p[0] for p in pts])
        v = np.array([p[1] for p in pts], float)
        lo = np.array([p[2] if _finite(p[2]) else p[1] for p in pts], float)
        hi = np.array([p[3] if _finite(p[3]) else p[1] for p in pts], float)
        ax.errorbar(v, y[idx] + off, xerr=[np.maximum(v - lo, 0), np.maximum(hi - v, 0)], fmt="o",
                    color=color, capsize=3, label=f"{name}: value and certified interval")
    ax.set_yticks(y, [_label(r) for r in rs], fontsize="x-small")
    ax.invert_yaxis()
    ax.set_xlabel("value at the initial distribution (expected discounted team reward)")
    ax.set_ylabel("game (task)")
    ax.set_title("Certified value intervals")
    _legend(ax)
    return fig


def _size(r: Row) -> float | None:
    """Rows of the stage problems: ``S * prod(team_actions) * adversary_actions``."""
    if r.get("kind") == "family":
        m, n, k = int(r["m"]), int(r["n"]), int(r.get("k") or 2)
        return float(k * m ** (n - 1) * m)
    if r.get("kind") == "random":
        team = [int(x) for x in str(r["team_actions"]).split("x") if x]
        return float(int(r["states"]) * math.prod(team) * int(r["adversary_actions"]))
    return None


def solve_time_vs_size(rows: Sequence[Row], *, ax: Axes | None = None) -> Figure:
    """Solver wall time against game size (``S * J * B`` state-action rows), log-log, per solver.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _axes(ax)
    drawn = False
    for pre, name, marker in (("cor", "correlated", "o"), ("dec", "decentralized", "s")):
        pts = [(_size(r), r[f"{pre}_seconds"]) for r in rows
               if _finite(r.get(f"{pre}_seconds")) and _size(r) is not None]
        if not pts:
            continue
        x = np.array([p[0] for p in pts], float)
        t = np.maximum(np.array([p[1] for p in pts], float), 1e-4)
        ax.scatter(x, t, marker=marker, alpha=0.6, label=f"{name} solver")
        sizes = np.unique(x)
        ax.plot(sizes, [np.median(t[x == s]) for s in sizes], "-", alpha=0.8,
                label=f"{name}, median per size")
        drawn = True
    if not drawn:
        raise ValueError("solve_time_vs_size: no rows with solver times")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"game size $S \cdot J \cdot B$ (state, joint team action, adversary action rows)")
    ax.set_ylabel("solve time (s)")
    ax.set_title("Solve time against game size")
    _legend(ax)
    return fig


def ratio_distribution(rows: Sequence[Row], *, ax: Axes | None = None) -> Figure:
    """The distribution of ``E_cor / E_dec`` over random games, one box per team shape.

    Games are grouped by team action counts (``2x2`` = two members with two actions each) and
    adversary actions; each box shows the ratios of its seeds, with every point overlaid.

    Returns
    -------
    matplotlib.figure.Figure
    """
    groups: dict[str, list[float]] = defaultdict(list)
    for r in rows:
        if r.get("kind") == "random" and _finite(r.get("ratio")):
            groups[f"team {r['team_actions']}\nadv {r['adversary_actions']}"].append(float(r["ratio"]))
    if not groups:
        raise ValueError("ratio_distribution: no random-game rows with a finite ratio")

    def order(key: str) -> tuple[int, str]:
        return (len(key.split("\n")[0].split("x")), key)
    names = sorted(groups, key=order)
    fig, ax = _axes(ax, figsize=(max(4.8, 1.1 * len(names) + 2), 4.2))
    data = [groups[k] for k in names]
    ax.boxplot(data, tick_labels=names, showfliers=False)
    for i, d in enumerate(data, start=1):
        jitter = np.linspace(-0.12, 0.12, len(d)) if len(d) > 1 else np.zeros(1)
        ax.plot(i + jitter, d, ".", color="C0", alpha=0.6, label="one random game" if i == 1 else None)
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label=r"$E_{cor} = E_{dec}$")
    ax.set_xlabel("team action counts and adversary actions")
    ax.set_ylabel(r"$E_{cor} / E_{dec}$ (ratio, dimensionless)")
    ax.set_title("Price of uncorrelation on random games")
    ax.tick_params(axis="x", labelsize="x-small")
    _legend(ax)
    return fig


def claim_regions(assessments: Sequence[Any], *, ax: Axes | None = None, title: str | None = None) -> Figure:
    """Where each claim of the paper holds, as intervals of the discount.

    Parameters
    ----------
    assessments
        :class:`teamgames.verify.Assessment` objects (or their ``to_json()`` dicts), e.g.
        ``verify.assess("prop2", m, n, k)``: ``holds`` is drawn over the whole of ``[0, 1)``,
        ``holds-conditionally`` with a ``gamma_bound`` over ``[0, gamma_bound)`` (the conditions of
        the registry on the discount are of the form ``gamma < bound``; other conditions are drawn
        hatched over ``[0, 1)`` and spelled out in the label), ``fails`` as a cross.
    ax
        Axes to draw on; a new figure if None.
    title
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    items = [a.to_json() if hasattr(a, "to_json") else dict(a) for a in assessments]
    if not items:
        raise ValueError("claim_regions: no assessments")
    fig, ax = _axes(ax, figsize=(8.0, max(2.5, 0.36 * len(items) + 1.4)))
    shown: set[str] = set()

    def once(label: str) -> str | None:
        if label in shown:
            return None
        shown.add(label)
        return label
    bound: Any
    for i, a in enumerate(items):
        status, bound = a["status"], a.get("gamma_bound")
        if status == "holds":
            ax.barh(i, 1.0, left=0.0, color="C2", alpha=0.7, label=once("holds for every $\\gamma$"))
        elif status == "holds-conditionally" and _finite(bound) and bound > 0:
            ax.barh(i, bound, left=0.0, color="C0", alpha=0.7,
                    label=once("holds for $\\gamma$ below the bound"))
            ax.text(bound, i, f"  {bound:.4g}", va="center", fontsize="x-small")
        elif status == "holds-conditionally":
            ax.barh(i, 1.0, left=0.0, color="none", edgecolor="C0", hatch="//",
                    label=once("holds under a condition not on $\\gamma$"))
        else:
            ax.plot([0.02], [i], "x", color="C3", ms=9, mew=2, label=once("fails"))
    ax.set_yticks(range(len(items)), [a["claim"] for a in items], fontsize="x-small")
    ax.invert_yaxis()
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel(r"discount $\gamma$ (dimensionless)")
    ax.set_ylabel("claim")
    ax.set_title(title or "Where the paper's claims hold")
    _legend(ax)
    return fig


def sweep_figures(rows: Sequence[Row]) -> dict[str, Figure]:
    """The standard figures a sweep's rows support, by name.

    ``"ratio-vs-gamma"`` (family rows with a ratio), ``"ratio-distribution"`` (random rows with a
    ratio), ``"value-intervals"`` and ``"solve-time"`` (any rows with solver values).
    """
    out: dict[str, Figure] = {}
    for name, fn in (("ratio-vs-gamma", ratio_vs_gamma), ("ratio-distribution", ratio_distribution),
                     ("value-intervals", value_intervals), ("solve-time", solve_time_vs_size)):
        try:
            out[name] = fn(rows)
        except ValueError:
            continue
    return out


def save_figure(fig: Figure, path: Any, *, dpi: int = 120) -> None:
    """Write ``fig`` to ``path`` (format from the suffix: .png, .svg, .pdf)."""
    fig.savefig(path, dpi=dpi)


# ------------------------------------------------------------------------------ learning curves


def _run_dict(run: Any) -> Mapping[str, Any]:
    if hasattr(run, "to_json"):  # a teamgames.learning LearningResult
        run = run.to_json()
    if not isinstance(run, Mapping) or run.get("format") != "teamgames.run/1":
        raise ValueError("learning_curves: expected teamgames.run/1 objects (a run file or a LearningResult)")
    curve = run.get("curve")
    if not isinstance(curve, Mapping) or "steps" not in curve or "worst_case_value" not in curve:
        raise ValueError("learning_curves: the run has no curve.steps / curve.worst_case_value")
    if len(curve["steps"]) != len(curve["worst_case_value"]):
        raise ValueError("learning_curves: curve.steps and curve.worst_case_value differ in length")
    return run


def learning_curves(runs: Sequence[Any], *, labels: Sequence[str] | None = None,
                    ax: Axes | None = None) -> Figure:
    """Worst-case value of the learned team policy against training steps, with ``E_cor`` and ``E_dec``.

    Parameters
    ----------
    runs
        ``teamgames.run/1`` objects (the JSON of a run file, keys ``curve.steps`` and
        ``curve.worst_case_value``, optional ``e_cor``, ``e_dec``, ``learner``, ``adversary``) or
        :class:`teamgames.learning.LearningResult` objects.
    labels
        One legend label per run (default: learner and adversary); runs with the same label (the
        seeds of one setting) share a colour and a legend entry.
    ax
        Axes to draw on; a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
        The curves and, once per distinct value, the horizontal lines of the runs' ``E_cor``
        (dashed) and ``E_dec`` (dotted): the values a learner of joint (signal) policies and of
        product policies can reach at best.
    """
    data = [_run_dict(r) for r in runs]
    if not data:
        raise ValueError("learning_curves: no runs")
    if labels is not None and len(labels) != len(data):
        raise ValueError("learning_curves: one label per run")
    fig, ax = _axes(ax)
    refs: dict[tuple[str, float], None] = {}
    colors: dict[str, str] = {}
    for i, run in enumerate(data):
        name = labels[i] if labels is not None else f"{run.get('learner', 'run')} vs {run.get('adversary', '?')}"
        first = name not in colors
        color = colors.setdefault(name, f"C{len(colors) % 10}")
        ax.plot(run["curve"]["steps"], run["curve"]["worst_case_value"], "-", color=color, alpha=0.8,
                label=name if first else None)
        for key in ("e_cor", "e_dec"):
            if _finite(run.get(key)):
                refs.setdefault((key, round(float(run[key]), 12)), None)
    for key, v in refs:
        ax.axhline(v, color="k", lw=1, ls="--" if key == "e_cor" else ":",
                   label=(r"$E_{cor}$" if key == "e_cor" else r"$E_{dec}$") + f" = {v:.4g}")
    ax.set_xlabel("training steps (environment steps; policy-gradient iterations)")
    ax.set_ylabel("worst-case value (expected discounted reward)")
    ax.set_title("Learning curves against a best-responding adversary")
    _legend(ax)
    return fig
