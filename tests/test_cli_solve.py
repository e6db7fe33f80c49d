"""``teamgames solve``: output formats, exit codes and the exact chain value."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest

import teamgames as tg
from teamgames.cli import main
from teamgames.results import SolveResult

CHAIN = ["--family", "chain", "--m", "3", "--n", "4", "--k", "5", "--gamma", "9/10"]


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_chain_exact_json_in_a_subprocess():
    # the acceptance command, run as a user would
    proc = subprocess.run([sys.executable, "-m", "teamgames.cli", "solve", *CHAIN,
                           "--equilibrium", "correlated", "--exact", "--format", "json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""          # no progress line with --format json
    data = json.loads(proc.stdout)
    g, p = Fraction(9, 10), Fraction(1, 3)
    assert data["exact"] == "135/512" == str(g**4 * p**5 / (1 - (1 - p) * g) ** 5)
    for key in ("value", "lower", "upper", "values", "exact", "equilibrium", "iterations", "seconds"):
        assert key in data
    assert data["equilibrium"] == "correlated"
    assert data["lower"] <= 135 / 512 <= data["upper"]
    assert len(data["values"]) == 5
    assert data["team_policy"]["format"] == "teamgames.policy/1"
    assert data["team_policy"]["kind"] == "joint"


def test_text_output_is_a_table(capsys):
    code, out, err = run(capsys, "solve", "--family", "chain", "--m", "2", "--n", "3", "--k", "2",
                         "--gamma", "9/10", "--exact")
    assert code == 0
    assert "certified interval" in out and "90/121" in out
    assert "state" in out and "S2" in out
    assert err == ""                 # not a terminal: no progress line


def test_family_as_positional_and_game_file(tmp_path, capsys):
    from teamgames.io import save_game

    game = tg.chain(2, 3, 3, "1/2")
    path = tmp_path / "g.json"
    save_game(game, path)
    code, out, _ = run(capsys, "solve", str(path), "--exact", "--format", "json")
    assert code == 0
    a = json.loads(out)
    code, out, _ = run(capsys, "solve", "chain", "--m", "2", "--n", "3", "--k", "3", "--gamma", "1/2",
                       "--exact", "--format", "json")
    assert code == 0
    b = json.loads(out)
    assert a["exact"] == b["exact"] is not None


def test_options_reach_the_solver(capsys):
    base = ["solve", "--family", "random", "--states", "4", "--team-actions", "2,2",
            "--adversary-actions", "2", "--seed", "3", "--gamma", "0.9", "--format", "json"]
    vals = []
    for extra in (["--method", "value"], ["--backend", "highs"], ["--backend", "clarabel"],
                  ["--tol", "1e-6"]):
        code, out, _ = run(capsys, *base, *extra)
        assert code == 0
        d = json.loads(out)
        vals.append(d["value"])
        if "--method" in extra:
            assert d["method"] == "value"
        if "--backend" in extra:
            assert d["backend"] == extra[1]
    assert np.ptp(vals) < 1e-5
    code, out, _ = run(capsys, *base, "--no-policy")
    assert "team_policy" not in json.loads(out)


def test_save_policy_then_evaluate(tmp_path, capsys):
    pol = tmp_path / "p.json"
    code, out, _ = run(capsys, "solve", *CHAIN, "--exact", "--save-policy", str(pol), "--format", "json")
    assert code == 0
    from teamgames.evaluate import worst_case_value
    from teamgames.io import load_policy

    game = tg.chain(3, 4, 5, "9/10")
    p = load_policy(pol, game) if _load_policy_takes_game() else load_policy(pol)
    assert worst_case_value(game, p, exact_arithmetic=True).exact == Fraction(135, 512)


def _load_policy_takes_game() -> bool:
    import inspect

    from teamgames.io import load_policy

    return len(inspect.signature(load_policy).parameters) > 1


@pytest.mark.parametrize("argv", [
    ["solve"],                                                             # no game
    ["solve", "--family", "chain", "--m", "2"],                            # missing parameters
    ["solve", *CHAIN, "--tol", "-1"],                                      # bad tolerance
    ["solve", *CHAIN, "--tol", "abc"],
    ["solve", *CHAIN, "--method", "newton"],
    ["solve", *CHAIN, "--backend", "gurobi"],
    ["solve", *CHAIN, "--equilibrium", "nash"],
    ["solve", *CHAIN, "--time-limit", "0"],
    ["solve", *CHAIN, "--max-iter", "0"],
    ["solve", "--family", "random", "--states", "2", "--team-actions", "2", "--adversary-actions", "2",
     "--exact"],                                                           # --exact on a float game
    ["solve", "/nonexistent/game.json"],
])
def test_bad_input_exits_2_with_one_line(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.strip() and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_solver_failure_exits_1(monkeypatch, capsys):
    import teamgames.correlated as cor
    from teamgames.errors import SolverError

    def boom(*a, **k):
        raise SolverError("HiGHS failed on the stage LPs", status="infeasible")

    monkeypatch.setattr(cor, "solve_correlated", boom)
    code, out, err = run(capsys, "solve", *CHAIN)
    assert code == 1 and "solver failure" in err and "infeasible" in err


def _fake_dec_result(game, value, exact=None):
    pol = tg.uniform_product_policy(game)
    v = np.full(game.n_states, value)
    return SolveResult(equilibrium="decentralized", value=value, lower=value - 1e-9, upper=value + 1e-9,
                       values=v, values_lower=v - 1e-9, values_upper=v + 1e-9, team_policy=pol,
                       adversary_policy=None, status="optimal", iterations=1, seconds=0.0,
                       method="fake", backend="fake", exact=exact)


def test_both_reports_the_ratio_interval(monkeypatch, capsys):
    import teamgames.decentralized as dec

    seen = {}

    def fake(game, *, tol, time_limit, exact, progress=None, **kw):
        seen.update(tol=tol, time_limit=time_limit, exact=exact, **kw)
        return _fake_dec_result(game, 0.1, exact=Fraction(1, 10))

    monkeypatch.setattr(dec, "solve_decentralized", fake)
    code, out, _ = run(capsys, "solve", "--family", "chain", "--m", "2", "--n", "3", "--k", "2",
                       "--gamma", "9/10", "--equilibrium", "both", "--format", "json", "--tol", "1e-7",
                       "--time-limit", "30", "--max-iter", "7")
    assert code == 0
    # every option reaches the decentralized solver, --max-iter included
    assert seen == {"tol": 1e-7, "time_limit": 30.0, "exact": False, "max_iter": 7}
    data = json.loads(out)
    assert data["equilibrium"] == "both"
    c, d, r = data["correlated"], data["decentralized"], data["ratio"]
    assert c["equilibrium"] == "correlated" and d["equilibrium"] == "decentralized"
    assert d["team_policy"]["kind"] == "product"
    assert r["lower"] == pytest.approx(c["lower"] / d["upper"])
    assert r["upper"] == pytest.approx(c["upper"] / d["lower"])
    assert r["lower"] <= (90 / 121) / 0.1 <= r["upper"]
    code, out, _ = run(capsys, "solve", "--family", "chain", "--m", "2", "--n", "3", "--k", "2",
                       "--gamma", "9/10", "--equilibrium", "both")
    assert code == 0 and "E_cor / E_dec" in out


def test_ratio_undefined_when_dec_lower_not_positive():
    from teamgames.commands.solve import ratio_interval

    game = tg.chain(2, 3, 2, "1/2")
    cor_res = _fake_dec_result(game, 0.5)
    dec_res = _fake_dec_result(game, 0.0)
    r = ratio_interval(cor_res, dec_res)
    assert r["lower"] is None and r["upper"] is None and "not positive" in r["reason"]


_HELP_PROBE = """
import contextlib, io, sys
from teamgames.cli import COMMANDS, main
for command in [[], *([c] for c in COMMANDS)]:
    with contextlib.redirect_stdout(io.StringIO()) as out:
        try:
            main([*command, "--help"])
        except SystemExit:
            pass
    assert "usage: teamgames" in out.getvalue(), command
print(" ".join(m for m in ("numpy", "scipy", "highspy", "matplotlib") if m in sys.modules))
"""


def test_help_imports_no_numerical_library():
    """``teamgames --help`` and every command's ``--help`` start fast because they import none of
    the heavy libraries (the start-up time itself is measured in ``bench/``, not here)."""
    proc = subprocess.run([sys.executable, "-c", _HELP_PROBE], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == ""


def test_both_with_the_real_decentralized_solver_keeps_stdout_pure_json():
    # native solvers may print banners to fd 1; with --format json stdout must be the object only
    proc = subprocess.run([sys.executable, "-m", "teamgames.cli", "solve", "--family", "chain",
                           "--m", "2", "--n", "3", "--k", "2", "--gamma", "9/10", "--equilibrium",
                           "both", "--exact", "--format", "json", "--no-policy"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    cor, dec, ratio = data["correlated"], data["decentralized"], data["ratio"]
    assert cor["exact"] == "90/121"
    assert dec["lower"] <= cor["lower"] + 1e-12          # E_dec <= E_cor
    assert ratio["lower"] <= ratio["upper"]
    assert dec["lower_exact"] == "90/169"                 # gamma q^2 / (1 - (1 - q) gamma)^2, q = 1/4
    assert dec["exact"] is None                           # its upper bound is a float: not a proof
    assert ratio["exact"] is None                         # so no exact ratio is claimed
    assert ratio["lower"] <= float(Fraction(cor["exact"]) / Fraction(dec["lower_exact"])) <= ratio["upper"]


def test_both_text_labels_an_unproven_decentralized_value(capsys):
    # the policy's exact value is a lower bound, printed as such; nothing claims a proof of E_dec
    code, out, _ = run(capsys, "solve", "--family", "chain", "--m", "2", "--n", "3", "--k", "2",
                       "--gamma", "9/10", "--equilibrium", "both", "--exact")
    assert code == 0
    lines = out.splitlines()
    table = lines[lines.index(next(ln for ln in lines if ln.startswith("quantity"))) + 2:]
    table = table[:table.index("")]
    rows = {ln.split("  ")[0]: ln.split() for ln in table}
    assert rows["E_cor"][-1] == "yes" and rows["E_dec"][-1] == "no"
    assert rows["E_cor / E_dec"][-1] == "no"                      # one of its values is not proven
    assert "E_cor = 0.7438016529 (exact: 90/121): proven" in out
    assert "E_dec: not proven exactly" in out and "(exact: 90/169) is a proven lower bound" in out
    assert "lower_exact" not in out                               # no internal field names
