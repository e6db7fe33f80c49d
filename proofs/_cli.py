"""Argument parsing shared by the proof scripts."""

from __future__ import annotations

import argparse
from typing import Sequence

__all__ = ["parse"]


def parse(description: str, argv: Sequence[str] | None, *, k: bool = False) -> argparse.Namespace:
    """``--m --n [--k]`` for the specialized steps (defaults m=2, n=3, k=3)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--m", type=int, default=2)
    p.add_argument("--n", type=int, default=3)
    if k:
        p.add_argument("--k", type=int, default=3)
    return p.parse_args(list(argv) if argv is not None else None)
