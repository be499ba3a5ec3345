"""Fixtures shared by the test files."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager

import pytest


class Alarm(Exception):
    """What the :func:`alarm` fixture's SIGALRM handler raises."""


@pytest.fixture
def alarm() -> Iterator[object]:
    """``with alarm(seconds):`` runs its block with a SIGALRM due after ``seconds``, whose handler
    raises :class:`Alarm`, and expects the block to end with that exception (a long call that
    sees signals stops); the timer and the previous handler are restored after it."""
    if not hasattr(signal, "setitimer"):
        pytest.skip("needs POSIX interval timers")

    def handler(signum: int, frame: object) -> None:
        raise Alarm

    @contextmanager
    def armed(seconds: float) -> Iterator[None]:
        previous = signal.signal(signal.SIGALRM, handler)
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            with pytest.raises(Alarm):
                yield
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)

    def arm(seconds: float) -> AbstractContextManager[None]:
        return armed(seconds)

    yield arm
