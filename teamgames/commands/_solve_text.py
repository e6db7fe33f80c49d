"""The text report of ``teamgames solve``: the answer first, the per-state tables after it.

The report opens with the game and its discount, then one row per quantity (``E_cor``, ``E_dec``
and, for both, ``E_cor - E_dec`` and ``E_cor / E_dec``) with the point value, the certified
interval, the solver's status and whether the value is proven exactly; then the exact values
(decimals marked exact, see :mod:`teamgames.commands._text`), the solvers' work, and the per-state
tables (listed for games of at most :data:`PER_STATE_LIMIT` states unless asked otherwise).
Every line fits :data:`~teamgames.commands._text.WIDTH` columns.
"""

from __future__ import annotations

from typing import Any

from ._common import format_table
from ._result_view import NOT_ATTEMPTED, PROVEN, converged_of, proof_of
from ._text import PER_STATE_LIMIT, WIDTH, exact_text, fit, interval_text, value_text, wrap

__all__ = ["PER_STATE_LIMIT", "solve_text"]

_NAMES = {"correlated": "E_cor", "decentralized": "E_dec"}
_PROOF_WORDS = {PROVEN: "yes", "not_proven": "no", NOT_ATTEMPTED: "not tried"}


def _game_lines(game: Any) -> list[str]:
    from ..errors import printable
    from ..numerics import fraction_str

    ex = game.exact
    discount = fraction_str(ex.discount) if ex is not None else f"{float(game.discount):.10g}"
    note = " (the game surely ends: undiscounted)" if float(game.discount) == 1 else ""
    shape = (f"{game.n_states} state{'s' if game.n_states != 1 else ''}, a team of {game.n_members} (actions "
             f"{list(game.team_actions)}) against an adversary with {game.adversary_actions} actions")
    return [fit(f"game      {printable(game.name)}", WIDTH), *wrap(shape, indent="          "),
            f"discount  {discount}{note}"]


def _row(name: str, value: float, lo: float, hi: float, status: str, proof: str) -> list[str]:
    return [name, value_text(value, lo, hi), interval_text(lo, hi), status, proof]


def _combined_proof(a: str, b: str) -> str:
    if a == PROVEN and b == PROVEN:
        return PROVEN
    return NOT_ATTEMPTED if NOT_ATTEMPTED in (a, b) and "not_proven" not in (a, b) else "not_proven"


def _exact_lines(results: dict[str, Any], extra: dict[str, dict[str, Any]]) -> list[str]:
    """One sentence per quantity whose exact check was tried, in one wording."""
    from fractions import Fraction

    lines: list[str] = []
    for eq, res in results.items():
        name, proof = _NAMES[eq], proof_of(res)
        if proof == PROVEN:
            lines += wrap(f"{name} = {exact_text(res.exact)}: proven, the lower and upper bounds meet "
                          "in exact rational arithmetic", indent="  ")
        elif proof == "not_proven":
            text = f"{name}: not proven exactly (the bounds do not meet in exact rational arithmetic)"
            if res.lower_exact is not None:
                text += (f"; the team policy's exact worst-case value {exact_text(res.lower_exact)} "
                         "is a proven lower bound")
            lines += wrap(text, indent="  ")
    for label, d in extra.items():
        if d.get("proven") and d.get("exact") is not None:
            lines += wrap(f"{label} = {exact_text(Fraction(d['exact']))}: proven", indent="  ")
    if lines:
        lines = ["exact check (the rationals are in --format json):", *lines]
    return lines


def _work_lines(results: dict[str, Any]) -> list[str]:
    rows = [[_NAMES[eq], f"{res.method} / {res.backend}", str(res.iterations), f"{res.seconds:.3f}"]
            for eq, res in results.items()]
    return [format_table(rows, ["solver", "method / backend", "iterations", "seconds"])]


def _state_table(res: Any, game: Any, limit: int | None) -> list[str]:
    proven = res.exact_values is not None
    per_state = res.exact_values if proven else res.lower_exact_values
    n = game.n_states if limit is None else min(game.n_states, limit)
    rows = []
    for s in range(n):
        lo, hi = float(res.values_lower[s]), float(res.values_upper[s])
        row = [game.states[s], value_text(float(res.values[s]), lo, hi), interval_text(lo, hi)]
        if per_state is not None:
            row.append(exact_text(per_state[s]))
        rows.append(row)
    header = ["state", "value", "certified interval"]
    if per_state is not None:
        header.append("exact" if proven else "exact lower bound")
    lines = [f"{_NAMES[res.equilibrium]} per state:", format_table(rows, header)]
    if n < game.n_states:
        lines.append(f"... {game.n_states - n} more states (--per-state lists them all)")
    return lines


def solve_text(game: Any, results: dict[str, Any], *, ratio: dict[str, Any] | None = None,
               difference: dict[str, Any] | None = None, per_state: bool | None = None) -> str:
    """The text report of one or both equilibria.

    Parameters
    ----------
    game
        The solved game.
    results
        ``{"correlated": SolveResult, "decentralized": SolveResult}`` (either or both).
    ratio, difference
        With both equilibria: the dicts of :func:`teamgames.commands.solve.ratio_interval` and
        :func:`teamgames.commands.solve.difference_interval`.
    per_state
        True: list every state; False: no per-state tables; None: list them for games of at most
        :data:`PER_STATE_LIMIT` states, else say how to get them.
    """
    rows = [_row(_NAMES[eq], res.value, res.lower, res.upper,
                 str(res.status) + ("" if converged_of(res) else " (tolerance not reached)"),
                 _PROOF_WORDS[proof_of(res)]) for eq, res in results.items()]
    extra: dict[str, dict[str, Any]] = {}
    notes: list[str] = []
    if difference is not None and ratio is not None:
        cor, dec = results["correlated"], results["decentralized"]
        both = _PROOF_WORDS[_combined_proof(proof_of(cor), proof_of(dec))]
        rows.append(_row("E_cor - E_dec", difference["value"], difference["lower"], difference["upper"],
                         "", both))
        extra["E_cor - E_dec"] = difference
        if ratio["lower"] is not None:
            value = ratio["value"] if ratio["value"] is not None else ratio["lower"]
            rows.append(_row("E_cor / E_dec", value, ratio["lower"], ratio["upper"], "", both))
            extra["E_cor / E_dec"] = ratio
        else:
            notes += wrap(f"E_cor / E_dec: no certified interval ({ratio['reason']}); the difference "
                          "above is certified")
    lines = _game_lines(game) + [""]
    lines.append(format_table(rows, ["quantity", "value", "certified interval", "status", "proven"]))
    lines += notes
    exact = _exact_lines(results, extra)
    if exact:
        lines += ["", *exact]
    lines += ["", *_work_lines(results)]
    show = per_state if per_state is not None else game.n_states <= PER_STATE_LIMIT
    for res in results.values():
        if show:
            lines += ["", *_state_table(res, game, None)]
    if not show and per_state is None:
        lines += ["", f"per-state values: {game.n_states} states; --per-state lists them "
                      "(or --format json)"]
    return "\n".join(lines)
