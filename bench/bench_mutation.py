"""Mutation check of the soundness-critical code of the certified decentralized solver.

Each mutant is an explicit source patch (one exact string replaced) of one module: the two local
bounds, the relaxations' bounds, the rounding margins of ``teamgames/rounding.py`` and the stage
normalization.  A mutant is *weakening* when it moves an upper bound down (or a lower bound up):
the certificate could then miss the value, so some test must fail on it; it is *loosening* when
it only moves an upper bound up (sound, merely weaker), and *sound* when it moves a bound the
weakening way by less than what the derivation leaves spare (its ``reason`` says why): both are
listed, not required to be caught.

Every mutant is applied to a copy of the package in a temporary directory and its targeted
tests (slow ones included) run there (``pytest -x``, ``PYTHONPATH`` at the copy) under a per-mutant time cap; the
unmutated copy must pass the same tests first.  Prints a table and writes JSON to
``bench/results/mutation.json``.

    python bench/bench_mutation.py [--only ID ...] [--cap SECONDS]

The last lines printed are the Markdown table of ``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

LOCAL = "teamgames/decentralized/local.py"
TWO = "teamgames/decentralized/two_member/local.py"
VERTEX = "teamgames/decentralized/relaxations/vertex.py"
MCC = "teamgames/decentralized/relaxations/mccormick.py"
ROUND = "teamgames/rounding.py"
STAGE = "teamgames/decentralized/stage.py"
TMSTAGE = "teamgames/decentralized/two_member/stage.py"

_P = "tests/test_local_bound_press.py::"
_R = "tests/test_local_bound_premises.py::"
T_LOCAL = (_R + "test_multi_member_mu_is_above_the_exact_rayleigh_quotient_of_c2",
           _R + "test_multi_member_margin_covers_the_a_priori_rounding_of_c1",
           _P + "test_kappa_case_regression", _P + "test_multi_member_bound_at_the_centre_is_at_least_f",
           _P + "test_multi_member_bound_at_the_agreement_optimum_is_at_least_its_value",
           _P + "test_multi_member_face_stage_with_a_large_charge",
           _P + "test_multi_member_face_charge_pins_the_centre_mass_on_unplayed_actions",
           "tests/test_local_bound.py::test_at_single_points_the_bound_dominates_the_polynomial_it_bounds",
           "tests/test_local_bound.py::test_the_bound_closes_a_window_around_the_agreement_optimum",
           _P + "test_multi_member_bound_dominates_f_at_its_local_maxima")
T_TWO = (_R + "test_two_member_mu_is_above_the_exact_rayleigh_quotient_of_c2",
         _R + "test_two_member_face_bound_off_the_face_is_at_least_the_closed_form",
         _R + "test_two_member_face_rate_is_at_most_the_exact_rate_off_the_face",
         _R + "test_two_member_bound_at_the_centre_of_a_weakly_coupled_stage_is_at_least_f",
         _P + "test_tm_case1_regression", _P + "test_two_member_bound_at_the_centre_is_at_least_f",
         "tests/test_two_member_local.py::test_local_bound_is_tight_at_an_interior_optimum",
         "tests/test_two_member_local.py::test_agreement_harmonic_closed_form",
         "tests/test_two_member_local.py::test_local_bound_is_above_the_lp_value_everywhere_on_the_region",
         _P + "test_two_member_bound_dominates_f_at_its_local_maxima")
T_RELAX = ("tests/test_relaxation_bounds.py",)
T_ROUND = ("tests/test_rounding_margins.py", "tests/test_rounding.py")
T_SCALE = ("tests/test_rounding_margins.py", "tests/test_relaxation_bounds.py")


@dataclass(frozen=True)
class Mutant:
    id: str
    path: str
    old: str
    new: str
    kind: str          # "weakening", "loosening" or "sound"
    tests: tuple[str, ...]
    reason: str = ""   # why a "sound" mutant cannot move a certificate past the value


M = Mutant
MUTANTS = [
    # ---- multi-member local bound
    M("multi c0 - 1e-9", LOCAL, "c0=c0 + 4 * K * EPS,", "c0=c0 + 4 * K * EPS - 1e-9,", "weakening", T_LOCAL),
    M("multi c0 - 1e-12", LOCAL, "c0=c0 + 4 * K * EPS,", "c0=c0 + 4 * K * EPS - 1e-12,", "weakening", T_LOCAL),
    M("multi c0 + 1e-9", LOCAL, "c0=c0 + 4 * K * EPS,", "c0=c0 + 4 * K * EPS + 1e-9,", "loosening", T_LOCAL),
    M("multi kappa/2", LOCAL, "kappa = tuple((kap * (1 + 8 * K * EPS)", "kappa = tuple(0.5 * (kap * (1 + 8 * K * EPS)",
      "weakening", T_LOCAL),
    M("multi kappa/4", LOCAL, "kappa = tuple((kap * (1 + 8 * K * EPS)", "kappa = tuple(0.25 * (kap * (1 + 8 * K * EPS)",
      "weakening", T_LOCAL),
    M("multi kappa*2", LOCAL, "kappa = tuple((kap * (1 + 8 * K * EPS)", "kappa = tuple(2 * (kap * (1 + 8 * K * EPS)",
      "loosening", T_LOCAL),
    M("multi mu*2", LOCAL, "mu = mu_num + 16 * N", "mu = 2 * mu_num + 16 * N", "weakening", T_LOCAL),
    M("multi mu - 1e-9", LOCAL, "mu = mu_num + 16 * N", "mu = mu_num - 1e-9 + 16 * N", "weakening", T_LOCAL),
    M("multi margins 0", LOCAL, "    margin = 8 * K * EPS * gain * (1 + 2 * T + 2 * T * N)\n",
      "    margin = 0.0\n", "weakening", T_LOCAL),
    M("multi face charge before 0cd1af3", LOCAL,
      "lin = beta * (zc + float(self.centre[Z].sum())) if Z.any() else 0.0", "lin = beta * zc if Z.any() else 0.0",
      "weakening", T_LOCAL),
    M("multi face charge dropped", LOCAL, "            c1 = c1 + beta * Z\n", "            beta = 0.0\n",
      "weakening", T_LOCAL),
    M("multi lambda >= 0 check dropped", LOCAL, "if (lam_min - lam_err < 0).any():", "if False:",
      "weakening", T_LOCAL),
    # ---- two-member local bound
    M("two c0 - 1e-9", TWO, "    c0 = ell0 @ lam_c\n", "    c0 = ell0 @ lam_c - 1e-9\n", "weakening", T_TWO),
    M("two c0 - 1e-12", TWO, "    c0 = ell0 @ lam_c\n", "    c0 = ell0 @ lam_c - 1e-12\n", "sound", T_TWO,
      "the margin 256 (2 m1 + B + 4) eps scale exceeds the coefficient rounding 13 gamma_{2 m1 + B} "
      "scale by more than 1e-12 on every stage (m1 >= 2, scale >= 2)"),
    M("two margins 0", TWO, "    margin = 256 * (2 * m1 + B + 4)", "    margin = 0 * (2 * m1 + B + 4)",
      "weakening", T_TWO),
    M("two mu - 1e-9", TWO, "mu[a] = top + 64 * m1 * EPS * c2norm", "mu[a] = top + 64 * m1 * EPS * c2norm - 1e-9",
      "weakening", T_TWO),
    M("two mu + 1e-9", TWO, "mu[a] = top + 64 * m1 * EPS * c2norm", "mu[a] = top + 64 * m1 * EPS * c2norm + 1e-9",
      "loosening", T_TWO),
    M("two face gamma*2", TWO, "gamma = (cbar[:, None] - c1[:, N]).min(axis=1)",
      "gamma = 2 * (cbar[:, None] - c1[:, N]).min(axis=1)", "weakening", T_TWO),
    M("two kappa/2", TWO, "kappa = float(np.sqrt((Tp * Tp).sum())) * (1 + 16 * m**2 * EPS)",
      "kappa = 0.5 * float(np.sqrt((Tp * Tp).sum())) * (1 + 16 * m**2 * EPS)", "weakening", T_TWO),
    M("two kappa/4", TWO, "kappa = float(np.sqrt((Tp * Tp).sum())) * (1 + 16 * m**2 * EPS)",
      "kappa = 0.25 * float(np.sqrt((Tp * Tp).sum())) * (1 + 16 * m**2 * EPS)", "weakening", T_TWO),
    # ---- relaxations
    M("vertex margin 0", VERTEX, "        self.margin = 4.0 * (self.J", "        self.margin = 0.0 * (self.J",
      "weakening", T_RELAX),
    M("vertex margin*2", VERTEX, "        self.margin = 4.0 * (self.J", "        self.margin = 8.0 * (self.J",
      "loosening", T_RELAX),
    M("vertex bound - 1e-9", VERTEX, "return float((G @ (lam / s)).max()) + self.margin",
      "return float((G @ (lam / s)).max()) + self.margin - 1e-9", "weakening", T_RELAX),
    # ---- rounding margins
    M("gamma_n 0", ROUND, "return 1.01 * nu / (1.0 - nu)", "return 0.0 * nu", "weakening", T_ROUND),
    M("contraction margin 0", ROUND, "return 8 * UNIT_ROUNDOFF * (np.abs(stage_bound) + tail)",
      "return 0 * UNIT_ROUNDOFF * (np.abs(stage_bound) + tail)", "weakening", T_ROUND),
    M("bellman subtraction 0", ROUND, "subtraction = 2 * UNIT_ROUNDOFF * float(absV.max())",
      "subtraction = 0.0", "sound", T_ROUND,
      "redundant: fl(Q - V) = (Q - V)(1 + d), |d| <= u, so the factor 1 + 2u every caller applies to "
      "the float residual already covers the subtraction"),
    # ---- stage normalization
    M("scale residual dropped", STAGE, "return up + self.residual + 8 * EPS *", "return up + 0 * EPS *",
      "weakening", T_SCALE),
    M("scale upper - 1e-9 alpha", STAGE, "up = self.alpha * upper_n + self.beta\n",
      "up = self.alpha * (upper_n - 1e-9) + self.beta\n", "weakening", T_SCALE),
    M("two-member map back margin 0", TMSTAGE, "(Fraction(bound_n) + Fraction(4.0 * EPS))",
      "(Fraction(bound_n) + Fraction(0.0 * EPS))", "weakening", T_SCALE),
]


def _copy(dst: Path) -> None:
    for name in ("teamgames", "tests", "docs", "pyproject.toml", "README.md", "CONTRIBUTING.md"):
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        elif src.exists():
            shutil.copy2(src, dst / name)


def _run(dst: Path, tests: tuple[str, ...], cap: float) -> tuple[str, float, str]:
    env = {**os.environ, "PYTHONPATH": str(dst)}
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:randomly",
           "-p", "no:cacheprovider", "--no-header", "-o", "addopts=--import-mode=importlib", *tests]
    t0 = time.perf_counter()
    try:
        out = subprocess.run(cmd, cwd=dst, env=env, capture_output=True, text=True, timeout=cap)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0, ""
    tail = (out.stdout.strip().splitlines() or [""])[-1]
    failed = [ln.split(" ")[1] for ln in out.stdout.splitlines() if ln.startswith("FAILED ")]
    return ("passed" if out.returncode == 0 else "failed"), time.perf_counter() - t0, (failed[0] if failed else tail)


def _markdown(rows: list[dict]) -> str:
    """The table of ``docs/benchmarks.md`` (the first failing test cut to 72 characters)."""
    out = ["| mutant | module | kind | caught | first failing test | s |", "|---|---|---|---|---|---|"]
    for r in rows:
        by = r["by"].removeprefix("tests/").replace("::", " ").split("[")[0]
        by = by[:72] + "..." if len(by) > 72 else by
        caught = "yes" if r["caught"] else f"no ({r['status']})"
        out.append(f"| {r['id']} | {r['module'].removeprefix('teamgames/')} | {r['kind']} | {caught} | {by} "
                   f"| {r['seconds']} |")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="mutant ids to run (default: all)")
    ap.add_argument("--cap", type=float, default=300.0, help="seconds per mutant (default 300)")
    ap.add_argument("--output", default=str(ROOT / "bench" / "results" / "mutation.json"))
    args = ap.parse_args()
    todo = [m for m in MUTANTS if not args.only or m.id in args.only]
    rows = []
    with tempfile.TemporaryDirectory(prefix="mutation-") as tmp:
        base = Path(tmp) / "base"
        _copy(base)
        for tests in sorted({m.tests for m in todo}):
            status, sec, why = _run(base, tests, args.cap)
            if status != "passed":
                raise SystemExit(f"baseline {' '.join(tests)}: {status} ({why})")
        for m in todo:
            work = Path(tmp) / "work"
            if work.exists():
                shutil.rmtree(work)
            shutil.copytree(base, work)
            f = work / m.path
            src = f.read_text()
            if src.count(m.old) != 1:
                raise SystemExit(f"{m.id}: the patched text occurs {src.count(m.old)} times in {m.path}")
            f.write_text(src.replace(m.old, m.new))
            status, sec, why = _run(work, m.tests, args.cap)
            caught = status == "failed"
            rows.append({"id": m.id, "module": m.path, "kind": m.kind, "caught": caught, "status": status,
                         "seconds": round(sec, 1), "by": why if caught else "", "reason": m.reason})
            print(f"{m.id:34s} {m.kind:10s} {'caught' if caught else status:8s} {sec:6.1f}s  {why if caught else ''}",
                  flush=True)
    weak = [r for r in rows if r["kind"] == "weakening"]
    summary = {"weakening": len(weak), "weakening_caught": sum(r["caught"] for r in weak),
               "loosening": sum(r["kind"] == "loosening" for r in rows),
               "sound": sum(r["kind"] == "sound" for r in rows), "load_1min": os.getloadavg()[0]}
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(json.dumps({"mutants": rows, "summary": summary}, indent=1) + "\n")
    print(f"weakening mutants caught: {summary['weakening_caught']} / {summary['weakening']}; "
          f"loosening, sound (not required): {summary['loosening']}, {summary['sound']}")
    print(_markdown(rows))
    if summary["weakening_caught"] < summary["weakening"]:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
