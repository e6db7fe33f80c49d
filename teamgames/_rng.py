"""Explicit randomness: every random function takes ``rng`` (a Generator, an int seed, or None)."""

from __future__ import annotations

from typing import Union

import numpy as np

__all__ = ["RngLike", "as_generator"]

RngLike = Union[np.random.Generator, int, None]


def as_generator(rng: RngLike) -> np.random.Generator:
    """Return a :class:`numpy.random.Generator` for ``rng``.

    A Generator is returned as is (so a caller's stream continues), an int seeds a new PCG64
    generator, and None draws fresh entropy.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or (isinstance(rng, (int, np.integer)) and not isinstance(rng, bool)):
        return np.random.default_rng(None if rng is None else int(rng))
    raise TypeError(f"rng: expected a numpy Generator, an int seed or None, got {type(rng).__name__}")
