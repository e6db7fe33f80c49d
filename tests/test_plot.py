"""Figures: reference curves, labelled axes and legends, and the ``teamgames plot`` command."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from teamgames import plot
from teamgames.cli import main
from teamgames.sweep import SweepTask, run_sweep


def _random_rows(n: int = 6) -> list[dict]:
    return [{"kind": "random", "states": 2, "team_actions": "2x2" if s % 2 else "2x2x2",
             "adversary_actions": 2, "successors": None, "seed": s, "ratio": 1.0 + 0.1 * s,
             "cor_value": 1.0 + s, "cor_lower": 0.9 + s, "cor_upper": 1.1 + s, "dec_value": 0.8,
             "dec_lower": 0.8, "dec_upper": 0.8, "cor_seconds": 0.01, "dec_seconds": 0.2}
            for s in range(n)]


def _family_rows() -> list[dict]:
    # E_cor / E_dec of the chain, hand-derived: ((m^(n-1)(1-g) + g) / (m(1-g) + g))^k
    return [{"kind": "family", "family": "chain", "m": m, "n": 3, "k": 2, "gamma": g,
             "ratio": ((m ** 2 * (1 - g) + g) / (m * (1 - g) + g)) ** 2} for m in (2, 3) for g in (0.2, 0.5, 0.8)]


def test_reference_curves_pass_through_known_points():
    # at gamma = 0 the chain is decided at once: the closed form and the lower bound are m^(k(n-2))
    rows = [{"kind": "family", "m": 3, "n": 4, "k": 2, "gamma": 0.5, "ratio": 10.0}]
    lines = {line.get_label(): line for line in plot.ratio_vs_gamma(rows).axes[0].get_lines()}
    closed = next(v for k, v in lines.items() if "closed form" in k)
    lower = next(v for k, v in lines.items() if "lower bound" in k)
    assert closed.get_xdata()[0] == 0.0 and closed.get_ydata()[0] == pytest.approx(3.0 ** 4)
    assert lower.get_ydata()[0] == pytest.approx(3.0 ** 4)
    # Appendix A.2's inequality: the lower bound stays below the closed form
    assert np.all(np.nan_to_num(lower.get_ydata(), nan=0.0) <= closed.get_ydata() + 1e-9)
    nf = next(v for k, v in lines.items() if "normal-form" in k)
    assert set(nf.get_ydata()) == {9.0}  # m^(n-2)


def _legend_of(fig: Figure):
    legends = list(fig.legends) + [a.get_legend() for a in fig.axes if a.get_legend() is not None]
    assert len(legends) == 1
    return legends[0]


def _check_labelled(fig: Figure) -> None:
    ax = fig.axes[0]
    assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title()
    assert "(" in ax.get_xlabel() or "(" in ax.get_ylabel()  # a unit in parentheses
    assert _legend_of(fig).get_texts()


def test_ratio_vs_gamma_draws_data_and_reference_lines():
    fig = plot.ratio_vs_gamma(_family_rows())
    _check_labelled(fig)
    ax = fig.axes[0]
    horizontal = {round(float(line.get_ydata()[0]), 9) for line in ax.get_lines()
                  if len(set(np.asarray(line.get_ydata(), float))) == 1}
    assert {2.0, 3.0} <= horizontal  # m^(n-2) for m = 2 and 3, n = 3
    texts = " ".join(t.get_text() for t in _legend_of(fig).get_texts())
    assert "lower bound" in texts and "normal-form bound" in texts and "closed form" in texts
    assert ax.get_yscale() == "log"


@pytest.mark.parametrize("fn", [plot.value_intervals, plot.solve_time_vs_size, plot.ratio_distribution])
def test_sweep_figures_are_labelled(fn):
    _check_labelled(fn(_random_rows()))


def test_figures_refuse_rows_without_data():
    with pytest.raises(ValueError, match="ratio_vs_gamma"):
        plot.ratio_vs_gamma(_random_rows())
    assert set(plot.sweep_figures(_random_rows())) == {"ratio-distribution", "value-intervals", "solve-time"}


def test_draws_on_given_axes():
    fig = Figure()
    ax1, ax2 = fig.subplots(1, 2)
    assert plot.ratio_distribution(_random_rows(), ax=ax2) is fig
    assert ax2.get_ylabel() and not ax1.get_ylabel()


def _fake(task):
    s = task.params["seed"]
    return {"cor_value": 2.0 + s, "cor_lower": 2.0 + s, "cor_upper": 2.0 + s, "cor_status": "optimal",
            "cor_seconds": 0.01, "dec_value": 1.0, "dec_lower": 1.0, "dec_upper": 1.0,
            "dec_status": "optimal", "dec_seconds": 0.02, "ratio": 2.0 + s}


def test_plot_command_writes_figures(tmp_path, capsys):
    csv = tmp_path / "s.csv"
    tasks = [SweepTask(f"t{s}", "random", {"states": 2, "team_actions": [2, 2], "adversary_actions": 2,
                                           "gamma": 0.9, "seed": s}) for s in range(4)]
    run_sweep(tasks, csv, n_jobs=1, task_function=_fake)
    out = tmp_path / "fig.png"
    assert main(["plot", str(csv), "-o", str(out), "--figure", "ratio-distribution"]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert main(["plot", str(csv), "-o", str(tmp_path / "all.svg"), "--figure", "all"]) == 0
    assert {p.name for p in tmp_path.glob("all-*.svg")} == {
        "all-ratio-distribution.svg", "all-value-intervals.svg", "all-solve-time.svg"}
    capsys.readouterr()
    assert main(["plot", str(csv), "-o", str(out), "--figure", "ratio-vs-gamma"]) == 2
    assert main(["plot", str(csv), "-o", str(tmp_path / "x.txt")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 2 and "ratio-vs-gamma" in err


def _run(values, learner="q"):
    return {"format": "teamgames.run/1", "learner": learner, "adversary": "best-response",
            "e_cor": 0.75, "e_dec": 0.5, "curve": {"steps": list(range(0, 10 * len(values), 10)),
                                                    "worst_case_value": values}}


def test_learning_curves_draw_runs_and_equilibrium_lines(tmp_path):
    fig = plot.learning_curves([_run([0.1, 0.4, 0.7]), _run([0.2, 0.45], "pg")])
    _check_labelled(fig)
    ax = fig.axes[0]
    ys = sorted(float(line.get_ydata()[0]) for line in ax.get_lines()
                if len(set(np.asarray(line.get_ydata(), float))) == 1)
    assert ys == [0.5, 0.75]  # E_dec and E_cor drawn once each
    with pytest.raises(ValueError, match="curve"):
        plot.learning_curves([{"format": "teamgames.run/1"}])
    import json
    files = []
    for i, r in enumerate((_run([0.1, 0.3]), _run([0.2, 0.6], "pg"))):
        p = tmp_path / f"run{i}.json"
        p.write_text(json.dumps(r))
        files.append(str(p))
    assert main(["plot", *files, "-o", str(tmp_path / "curve.png")]) == 0
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_claim_regions_draw_each_status():
    items = [{"claim": "a", "status": "holds", "gamma_bound": None},
             {"claim": "b", "status": "holds-conditionally", "gamma_bound": 0.25},
             {"claim": "c", "status": "fails", "gamma_bound": 0.0}]
    fig = plot.claim_regions(items)
    _check_labelled(fig)
    ax = fig.axes[0]
    widths = sorted(round(p.get_width(), 9) for p in ax.patches)
    assert widths == [0.25, 1.0]  # the holding claim over [0, 1), the conditional one below its bound
    assert [t.get_text() for t in ax.get_yticklabels()] == ["a", "b", "c"]


def test_plot_command_refuses_files_that_are_not_runs(tmp_path, capsys):
    import json

    game = tmp_path / "g.json"
    game.write_text(json.dumps({"format": "teamgames.game/1"}))
    assert main(["plot", str(game), "-o", str(tmp_path / "f.png")]) == 2
    broken = tmp_path / "r.json"
    broken.write_text(json.dumps({"format": "teamgames.run/1", "curve": {"steps": [1, 2]}}))
    assert main(["plot", str(broken), "-o", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "teamgames.run/1" in err[0] and "curve" in err[1]


# ------------------------------------------------------------ readable figures (issue 12 B)


def _curve_run(values, learner="q", *, signal=1, steps_per_point=10):
    run = _run(values, learner)
    run["settings"] = {"signal": signal}
    run["curve"]["steps"] = [steps_per_point * i for i in range(len(values))]
    return run


def _outside_every_axes(fig: Figure, legend) -> bool:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    box = legend.get_window_extent(renderer)
    return all(not box.overlaps(ax.get_window_extent(renderer)) for ax in fig.axes)


def test_environment_steps_and_gradient_iterations_never_share_an_x_axis():
    q = _curve_run([0.1, 0.5, 0.7], "q", steps_per_point=500_000)  # 10^6 environment steps
    pg = _curve_run([0.2, 0.4, 0.5], "pg", steps_per_point=1500)  # 3,000 iterations
    fig = plot.learning_curves([q, pg])
    assert len(fig.axes) == 2
    for ax in fig.axes:
        maxima = {round(max(line.get_xdata()), 6) for line in ax.get_lines() if len(line.get_xdata()) == 3}
        assert len(maxima) == 1  # one unit per panel: 10^6 steps or 3,000 iterations, not both
    labels = sorted(ax.get_xlabel() for ax in fig.axes)
    assert "environment steps" in labels[0] and "policy-gradient iterations" in labels[1]
    with pytest.raises(ValueError, match="units"):
        plot.learning_curves([q, pg], ax=Figure().subplots())


def test_fourteen_seeds_make_one_small_legend_entry_outside_the_curves():
    runs = [_curve_run([0.1 * s, 0.5, 0.7]) for s in range(14)]
    fig = plot.learning_curves(runs)
    legend = _legend_of(fig)
    texts = [t.get_text() for t in legend.get_texts()]
    assert len(texts) == 3 and any("14 runs" in t for t in texts)  # the setting, E_cor, E_dec
    assert _outside_every_axes(fig, legend)
    assert fig.axes[0].get_position().width > 0.7  # the curves keep the width


def test_fourteen_settings_keep_the_legend_outside_and_the_width():
    runs = [_curve_run([0.1 * s, 0.5, 0.7], signal=s + 2) for s in range(14)]
    fig = plot.learning_curves(runs)
    legend = _legend_of(fig)
    assert len(legend.get_texts()) == 16 and _outside_every_axes(fig, legend)
    assert fig.axes[0].get_position().width > 0.7


def test_coinciding_curves_get_distinct_markers_and_a_note():
    a = _curve_run([0.1, 0.5, 0.7], signal=2)
    b = _curve_run([0.1, 0.5, 0.7], signal=4)
    fig = plot.learning_curves([a, b])
    curves = [line for line in fig.axes[0].get_lines() if len(line.get_xdata()) == 3]
    assert len({line.get_marker() for line in curves}) == 2
    note = fig.get_supxlabel()
    assert "q K=2 vs best-response and q K=4 vs best-response coincide" in note
    same = _run([0.1, 0.2])
    same["e_dec"] = same["e_cor"]
    assert "E_{cor} = E_{dec}" in plot.learning_curves([same]).get_supxlabel()


def test_value_intervals_order_rows_by_parameters_and_share_one_scale():
    import random

    rows = _random_rows(12)
    shuffled = rows[:]
    random.Random(3).shuffle(shuffled)  # the order in which tasks happened to finish
    ticks = [[t.get_text() for t in plot.value_intervals(rs).axes[0].get_yticklabels()] for rs in (rows, shuffled)]
    assert ticks[0] == ticks[1]
    seeds = [int(t.rsplit("seed=", 1)[1]) for t in ticks[0]]
    # by team shape ("2x2" before "2x2x2"), then by seed as a number (9 before 10)
    assert seeds == [1, 3, 5, 7, 9, 11, 0, 2, 4, 6, 8, 10]
    fig = plot.value_intervals(rows)
    ax = fig.axes[0]
    assert "E_{cor}" in ax.get_xlabel()
    cor, dec = (c for c in ax.containers)
    assert np.allclose(cor.lines[0].get_xdata(), 1.0)  # each game's E_cor on the one relative scale
    order = [int(t.get_text().rsplit("seed=", 1)[1]) for t in ax.get_yticklabels()]
    assert np.allclose(dec.lines[0].get_xdata(), [0.8 / (1.0 + s) for s in order])


@pytest.mark.slow  # test_same_bytes.py::test_plot_of_a_sweep checks this figure, stricter, in the fast loop
@pytest.mark.parametrize("suffix", ["png", "svg", "pdf"])
def test_the_same_data_give_the_same_figure_bytes(tmp_path, suffix):
    csv = tmp_path / "s.csv"
    tasks = [SweepTask(f"t{s}", "random", {"states": 2, "team_actions": [2, 2], "adversary_actions": 2,
                                           "gamma": 0.9, "seed": s}) for s in range(3)]
    run_sweep(tasks, csv, n_jobs=1, task_function=_fake)
    a, b = tmp_path / f"a.{suffix}", tmp_path / f"b.{suffix}"
    assert main(["plot", str(csv), "-o", str(a), "--figure", "value-intervals"]) == 0
    assert main(["plot", str(csv), "-o", str(b), "--figure", "value-intervals"]) == 0
    assert a.read_bytes() == b.read_bytes()
