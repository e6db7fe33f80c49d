"""The executable proofs in proofs/ run, prove every step, and work as scripts."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@pytest.mark.parametrize("name,kwargs", [
    ("prop1", {"m": 2, "n": 3}), ("prop1", {"m": 3, "n": 2}),
    ("prop2", {"m": 3, "n": 4, "k": 5}), ("prop2", {"m": 2, "n": 3, "k": 1}),
    ("prop3", {"m": 2, "n": 3, "k": 2}), ("prop3", {"m": 3, "n": 3, "k": 1}),
    ("pou", {"max_m": 3, "max_n": 4}),
])
def test_every_step_is_proven(name: str, kwargs: dict) -> None:
    mod = importlib.import_module(f"proofs.{name}")
    proofs = mod.prove(**kwargs)
    assert proofs and all(p.ok for p in proofs), [s for p in proofs for s in p.steps if not s.ok]
    assert all(p.steps for p in proofs)


def test_main_prints_and_returns_zero(capsys: pytest.CaptureFixture[str]) -> None:
    from proofs import prop1

    assert prop1.main(["--m", "2", "--n", "4"]) == 0
    out = capsys.readouterr().out
    assert "ALL PROVEN" in out and "FAIL" not in out


@pytest.mark.slow  # an interpreter start; main() and prop2's proofs run in process above
def test_runs_as_a_module() -> None:
    res = subprocess.run([sys.executable, "-m", "proofs.prop2", "--m", "3", "--n", "4", "--k", "5"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "ALL PROVEN" in res.stdout


def test_a_failing_step_is_reported(capsys: pytest.CaptureFixture[str]) -> None:
    import proofs
    from teamgames.audit import Proof, ProofStep

    bad = Proof("broken", "a false statement", (ProofStep("1 = 2", "exact-rational", "1 - 2 != 0", False),))
    assert proofs.run_proofs(("ratio",), [bad]) == 1
    assert "SOME STEP FAILED" in capsys.readouterr().out
