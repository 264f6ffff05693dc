"""Exercise tests and the student self-check (``check("q1")``).

The exercise convention (see ``docs/exercises.md``): a solution notebook in ``solutions/`` holds
each answer between ``### BEGIN SOLUTION`` and ``### END SOLUTION``; its tests sit in code
cells tagged ``tests`` (visible, shipped to students) or ``hidden-tests`` (instructor only).
A test is a function of one argument, the notebook namespace ``ns``; it fetches the student's
answer by name (``ns["skew"]``) and calls it with the test's own inputs::

    @test("q1", points=2, hint="A skew matrix satisfies S.T == -S.")
    def test_skew_is_antisymmetric(ns):
        S = ns["skew"]([1.0, 2.0, 3.0])
        assert np.allclose(S, -S.T), f"skew([1,2,3]) is not antisymmetric:\n{S}"

Arguments and return values are plain data (numbers, strings, lists, dicts, numpy arrays,
pandas objects) so that the batch grader can call the student's code across a process
boundary.
"""
from __future__ import annotations

import dataclasses
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["test", "check", "TestSpec", "TestOutcome", "CheckResult", "registered", "run_tests"]

TestFunc = Callable[[Mapping[str, Any]], Any]


@dataclasses.dataclass(frozen=True)
class TestSpec:
    """One registered exercise test."""

    question: str
    name: str
    points: float
    func: TestFunc
    hint: str = ""


@dataclasses.dataclass(frozen=True)
class TestOutcome:
    """The result of running one test: status is ``pass``, ``fail`` or ``error``."""

    question: str
    name: str
    points: float
    earned: float
    status: str
    message: str = ""
    hint: str = ""


@dataclasses.dataclass
class CheckResult:
    """All outcomes of one ``check`` call; ``earned``/``possible`` sum their points."""

    question: str
    outcomes: list[TestOutcome]

    @property
    def earned(self) -> float:
        return sum(o.earned for o in self.outcomes)

    @property
    def possible(self) -> float:
        return sum(o.points for o in self.outcomes)

    @property
    def passed(self) -> bool:
        return bool(self.outcomes) and all(o.status == "pass" for o in self.outcomes)

    def __repr__(self) -> str:  # what a notebook cell shows
        return self.report()

    def report(self) -> str:
        if not self.outcomes:
            return f"{self.question}: no tests are registered for this question (run the tests cell above first)"
        head = f"{self.question}: {_fmt(self.earned)}/{_fmt(self.possible)} points"
        lines = [head + ("  - all tests pass" if self.passed else "")]
        for o in self.outcomes:
            mark = "PASS" if o.status == "pass" else o.status.upper()
            line = f"  [{mark}] {o.name} ({_fmt(o.earned)}/{_fmt(o.points)})"
            if o.status != "pass" and o.message:
                line += ": " + o.message.strip().replace("\n", "\n         ")
            lines.append(line)
            if o.status != "pass" and o.hint:
                lines.append(f"         hint: {o.hint}")
        return "\n".join(lines)


def _fmt(x: float) -> str:
    return f"{x:g}"


_REGISTRY: dict[tuple[str, str], TestSpec] = {}


def test(question: str, *, points: float = 1.0, hint: str = "") -> Callable[[TestFunc], TestFunc]:
    """Register the decorated function as a test of ``question`` worth ``points``.

    Re-running the defining cell replaces the test of the same name (no duplicates).
    """
    if not isinstance(question, str) or not question:
        raise ValueError("test(question): question must be a non-empty string such as 'q1'")
    if points < 0:
        raise ValueError(f"test({question!r}): points must be >= 0, got {points}")

    def deco(func: TestFunc) -> TestFunc:
        spec = TestSpec(question, func.__name__, float(points), func, hint)
        _REGISTRY[(question, func.__name__)] = spec
        return func

    return deco


def registered(question: str | None = None) -> list[TestSpec]:
    """The registered tests, of one question or of all, in registration order."""
    return [s for s in _REGISTRY.values() if question is None or s.question == question]


class _Timeout(Exception):
    pass


def _run_one(spec: TestSpec, ns: Mapping[str, Any], timeout_s: float | None) -> TestOutcome:
    use_alarm = timeout_s is not None and threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer")
    old = None
    if use_alarm:
        def _alarm(signum, frame):  # noqa: ARG001
            raise _Timeout()
        old = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        spec.func(ns)
        return TestOutcome(spec.question, spec.name, spec.points, spec.points, "pass", hint=spec.hint)
    except _Timeout:
        return TestOutcome(spec.question, spec.name, spec.points, 0.0, "error",
                           f"did not finish within {timeout_s:g} s", spec.hint)
    except AssertionError as exc:
        msg = str(exc) or _last_line(exc)
        return TestOutcome(spec.question, spec.name, spec.points, 0.0, "fail", msg, spec.hint)
    except KeyError as exc:
        return TestOutcome(spec.question, spec.name, spec.points, 0.0, "error",
                           f"name {exc} is not defined: run the cell that defines it", spec.hint)
    except NotImplementedError:
        return TestOutcome(spec.question, spec.name, spec.points, 0.0, "error",
                           "not answered yet (the cell still raises NotImplementedError)", spec.hint)
    except Exception as exc:  # the student's code raised: report, never crash the notebook
        return TestOutcome(spec.question, spec.name, spec.points, 0.0, "error",
                           f"{type(exc).__name__}: {exc}", spec.hint)
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)


def _last_line(exc: BaseException) -> str:
    tb = traceback.format_exception_only(type(exc), exc)
    return tb[-1].strip() if tb else type(exc).__name__


def run_tests(specs: list[TestSpec], ns: Mapping[str, Any], *, timeout_s: float | None = 30.0) -> list[TestOutcome]:
    """Run ``specs`` against namespace ``ns``; never raises for a failing or crashing answer."""
    return [_run_one(s, ns, timeout_s) for s in specs]


def check(question: str, *, timeout_s: float = 30.0, namespace: Mapping[str, Any] | None = None) -> CheckResult:
    """Run the registered tests of ``question`` against the caller's namespace and report.

    Parameters
    ----------
    question : str
        The question id, e.g. ``"q1"``.
    timeout_s : float, s
        Wall-clock limit per test.
    namespace : mapping, optional
        Where to look up answers; default: the globals of the calling notebook.
    """
    ns = namespace if namespace is not None else sys._getframe(1).f_globals
    result = CheckResult(question, run_tests(registered(question), ns, timeout_s=timeout_s))
    return result
