"""The skeleton: CLI entry point, short-run flag, and the exercise self-check."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from mfmlab import short_run
from mfmlab.cli import main
from mfmlab.grading import check
from mfmlab.grading import test as exercise_test


def test_cli_help_lists_commands(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "mfmlab" in capsys.readouterr().out


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "mfmlab.cli", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("mfmlab ")


def test_short_run_flag(monkeypatch):
    monkeypatch.setenv("MFMLAB_SHORT", "1")
    assert short_run()
    monkeypatch.setenv("MFMLAB_SHORT", "0")
    assert not short_run()


def test_check_scores_a_function_with_the_tests_own_inputs():
    @exercise_test("zz_demo", points=2, hint="square each entry")
    def test_square(ns):
        x = np.array([1.0, -2.0, 3.5])
        assert np.allclose(ns["square"](x), x**2), "square(x) != x**2"

    good = check("zz_demo", namespace={"square": lambda x: np.asarray(x) ** 2})
    assert good.earned == 2 and good.passed
    hard_coded = check("zz_demo", namespace={"square": lambda x: np.array([1.0, 4.0, 9.0])})
    assert hard_coded.earned == 0 and "square(x)" in hard_coded.report()

    def unanswered(x):
        raise NotImplementedError

    missing = check("zz_demo", namespace={"square": unanswered})
    assert missing.earned == 0 and "not answered yet" in missing.report()
    assert check("zz_demo", namespace={}).outcomes[0].status == "error"
