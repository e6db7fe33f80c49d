"""``teamgames verify prop1|prop2|prop3|pou|all``: the paper's claims, proven and cross-checked.

Runs the symbolic proofs, builds the proposition's game, solves it with the correlated and the
decentralized solvers, compares every number with the closed forms and prints each claim's status.
Exit 0 when the toolkit's numbers agree with its proofs (a false claim of the paper is a finding,
not an error), 1 when they disagree, 2 on bad input.
"""

from __future__ import annotations

import argparse
from typing import Any

from ._common import (
    add_format_option,
    emit,
    format_table,
    native_stdout_to_stderr,
    nonnegative_int,
    parse_fraction_arg,
    positive_float,
    positive_int,
)

__all__ = ["add_parser", "run", "render_text"]


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "verify", help="prove and cross-check the paper's propositions and bounds",
        description="Prove the paper's Propositions 1-3 and the normal-form bound symbolically, check "
                    "the closed forms against the solvers and report each claim's status.")
    p.add_argument("proposition", choices=("prop1", "prop2", "prop3", "pou", "all"),
                   help="which claims to verify")
    p.add_argument("--m", type=positive_int, default=2, help="actions per agent (default 2)")
    p.add_argument("--n", type=positive_int, default=3,
                   help="agents counting the adversary, >= 2 (default 3)")
    p.add_argument("--k", type=positive_int, default=3, help="chain length for prop2/prop3 (default 3)")
    p.add_argument("--gamma", type=parse_fraction_arg, default=None,
                   help="discount in [0, 1), e.g. 9/10; default: prove for all gamma, check numerics "
                        "on gamma in {1/2, 9/10}")
    p.add_argument("--dec-time", type=positive_float, default=3.5,
                   help="time budget in seconds for the decentralized solves in total; each stops as soon as its "
                        "interval is certified (default 3.5)")
    p.add_argument("--samples", type=positive_int, default=5, help="random games for prop3/pou (default 5)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the random games (default 0)")
    add_format_option(p)
    p.set_defaults(run=run)





def _num(x: Any, exact: Any) -> str:
    if x is None:
        return "undefined (0/0)"
    return f"{x:.10g}" + (f"  (= {exact})" if exact is not None else "")


def _render_one(rep: dict[str, Any]) -> str:
    p = rep["params"]
    lines = [f"== {rep['proposition']}: {rep.get('game', '')}  (m={p['m']}, n={p['n']}, k={p['k']}, "
             f"gamma={p['gamma_exact']}{'' if p['gamma_given'] else ' [default]'})"]
    lines.append(f"E_cor = {_num(rep['e_cor'], rep['e_cor_exact'])}")
    lines.append(f"E_dec = {_num(rep['e_dec'], rep['e_dec_exact'])}")
    lines.append(f"ratio = {_num(rep['ratio'], rep['ratio_exact'])}")
    cf = rep.get("closed_forms")
    if cf:
        lines.append("closed forms: E_cor = " + cf["E_cor"] + "; E_dec = " + cf["E_dec"] + "; ratio = " + cf["ratio"])
        lines.append(f"ratio > m^(n-2) exactly for: {cf['strict_gap_set'] or 'no gamma'}"
                     + (f"  (sup {cf['strict_gap_sup']:.10g})" if cf["strict_gap_sup"] is not None else ""))
        lines.append(f"the paper's bound proves it only for: {cf['paper_bound_proves_gap_set'] or 'no gamma'}")
    if rep.get("numerics"):
        rows = []
        for r in rep["numerics"]:
            cs = r["correlated_solver"]
            ds = r.get("decentralized_solver")
            rows.append([r["gamma_exact"], f"{r['e_cor']:.8g}", f"[{cs['lower']:.8g}, {cs['upper']:.8g}]",
                         f"{r['e_dec']:.8g}",
                         "-" if ds is None else
                         f"[{ds['lower']:.8g}, {ds['upper_with_correlated_cap']:.8g}] {ds['status']}",
                         "-" if r["ratio"] is None else f"{r['ratio']:.8g}"])
        lines.append(format_table(rows, ["gamma", "E_cor", "correlated solver", "E_dec",
                                         "decentralized solver", "ratio"]))
    if rep.get("finite_signal"):
        rows = [[f["levels"], f["best_value_exact"], f"{f['rounding']['value']:.8g}",
                 f"{f['rounding']['loss_bound']:.4g}"] for f in rep["finite_signal"]]
        lines.append("finite signal (K equally likely levels):")
        lines.append(format_table(rows, ["K", "best value (floor(K/m)/K)", "rounded x* value", "loss bound"]))
        ob = rep["observed_signal"]
        lines.append(f"adversary observing z: pure max-min value {ob['pure_maxmin_exact']}")
    if rep.get("search"):
        s = rep["search"]
        w = s["worst"] or {}
        lines.append(f"normal-form search: {s['samples']} random nonnegative games, team {s['team_actions']}, "
                     f"worst certified ratio >= {w.get('ratio_at_least', float('nan')):.6g} "
                     f"(bound {s['factor']})")
        neg = rep["negative_payoffs"]
        lines.append(f"payoffs of both signs (agreement game - {neg['shift']}): v_cor = {neg['v_cor']}, "
                     f"v_dec = {neg['v_dec']}: bound {'fails' if neg['bound_fails'] else 'holds'}")
    rows = [[c["claim"], c["status"], c["condition"] or "-",
             "-" if c["gamma_bound"] is None else f"{c['gamma_bound']:.6g}",
             "-" if c["holds_at_gamma"] is None else ("yes" if c["holds_at_gamma"] else "no")]
            for c in rep["claims"]]
    lines.append(format_table(rows, ["claim", "status", "condition", "gamma_bound", "at gamma"]))
    n_ok = sum(c["ok"] for c in rep["checks"])
    lines.append(f"checks: {n_ok}/{len(rep['checks'])} agree")
    for c in rep["checks"]:
        if not c["ok"]:
            lines.append(f"  DISAGREES: {c['check']} {c.get('detail', '')}")
    return "\n".join(lines)


def render_text(rep: dict[str, Any]) -> str:
    """The readable report."""
    parts = rep["parts"].values() if rep["proposition"] == "all" else [rep]
    out = [_render_one(r) for r in parts]
    verdict = ("verdict: the toolkit's numbers agree with its proofs; the claims' statuses above are "
               "the findings" if rep["consistent"] else
               "verdict: INCONSISTENT - the toolkit's numbers disagree with its proofs")
    out.append(verdict + f"  ({rep['seconds']:.2f} s)")
    return "\n\n".join(out)


def run(args: argparse.Namespace) -> int:
    from ..verify import verify_report

    with native_stdout_to_stderr():
        rep = verify_report(args.proposition, m=args.m, n=args.n, k=args.k, gamma=args.gamma,
                            dec_time=args.dec_time, seed=args.seed, samples=args.samples)
    data = {key: val for key, val in rep.items() if key != "parts"} if args.format == "json" else rep
    if args.format == "json" and rep["proposition"] == "all":
        data["parts"] = {k: {kk: vv for kk, vv in v.items() if kk != "proofs"} for k, v in rep["parts"].items()}
    emit(args, data, lambda: render_text(rep))
    return 0 if rep["consistent"] else 1
