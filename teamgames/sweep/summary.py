"""The summary of a sweep: its rows grouped by game family and size, with the spread of the ratios."""

from __future__ import annotations

import math
import statistics
from typing import Any, Mapping, Sequence

from .config import SOLVERS

__all__ = ["summarize_sweep"]


def _group(row: Mapping[str, Any]) -> str:
    if row["kind"] == "family":
        if row.get("m") is not None:  # prop1 has no k (its CSV cell is empty)
            k = row.get("k")
            return f"{row['family']} m={row['m']} n={row['n']}" + ("" if k is None else f" k={k}")
        # other families: their parameters are in the task id; the discount varies within a group
        return " ".join(p for p in str(row["task_id"]).split(":") if not p.startswith("gamma="))
    if row["kind"] in ("game", "openspiel", "tree"):
        return f"game {row['game']}"
    if row["kind"] == "random":
        return (f"random S={row['states']} team={row['team_actions']} adv={row['adversary_actions']}"
                + (f" succ={row['successors']}" if row.get("successors") else ""))
    return f"verify {row['claim']} m={row['m']} n={row['n']}" + (f" k={row['k']}" if row.get("k") else "")


def summarize_sweep(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Group a sweep's rows (from :func:`read_sweep`) by game family and size.

    Returns
    -------
    list of dict
        One dict per group, in first-seen order, with ``group``, ``tasks``, ``errors``,
        ``ratio_min``, ``ratio_median``, ``ratio_max`` (over rows with a finite ratio; None if none),
        ``certified`` (rows whose solvers all reached ``optimal``), ``verified`` (verify rows whose
        numbers agree with the proofs) and ``mean_seconds``.
    """
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(_group(r), []).append(r)
    out = []
    for name, rs in groups.items():
        ratios = [r["ratio"] for r in rs if r.get("ratio") is not None and math.isfinite(r["ratio"])]
        secs = [r["seconds"] for r in rs if r.get("seconds") is not None]
        certified = sum(
            1 for r in rs if r["kind"] != "verify" and not r.get("error")
            and all(r.get(f"{p}_status") in ("", None, "optimal") for p in SOLVERS.values())
            and any(r.get(f"{p}_status") for p in SOLVERS.values()))
        out.append({
            "group": name,
            "tasks": len(rs),
            "errors": sum(1 for r in rs if r.get("error")),
            "ratio_min": min(ratios) if ratios else None,
            "ratio_median": statistics.median(ratios) if ratios else None,
            "ratio_max": max(ratios) if ratios else None,
            "certified": certified,
            "verified": sum(1 for r in rs if r["kind"] == "verify" and r.get("verify_status") == "consistent"),
            "mean_seconds": statistics.fmean(secs) if secs else None,
        })
    return out
