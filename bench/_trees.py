"""Checkouts of other commits for benchmarks that time several versions in one session."""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

__all__ = ["ROOT", "checkout"]

ROOT = Path(__file__).resolve().parents[1]


def checkout(ref: str) -> Path:
    """A detached worktree of ``ref`` under the temporary directory (made once, then reused);
    ``HEAD`` is this tree itself."""
    if ref == "HEAD":
        return ROOT
    path = Path(tempfile.gettempdir()) / f"teamgames-bench-{ref}"
    if not (path / "teamgames").exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(path), ref],
                       check=True, capture_output=True)
    return path
