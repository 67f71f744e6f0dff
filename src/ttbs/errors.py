"""Exceptions of ttbs.

``CaseError`` is bad input: the command line prints its one-line message and exits 2.
``SolverError`` is a failure while solving (a diverging run): exit 1, with what to change.
"""

from __future__ import annotations


class TTBSError(Exception):
    """Base class of all ttbs errors."""


class CaseError(TTBSError, ValueError):
    """A case that does not validate: names the key and what is wrong.

    Parameters
    ----------
    key
        Dotted key of the offending entry (``"train.vehicles[0].mass"``), or a file name.
    message
        What is wrong, in a few words.
    """

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = message
        shown = key if len(key) <= 120 else f"{key[:100]}... ({len(key)} characters)"
        text = (message if len(message) <= 1000
                else f"{message[:960]}... ({len(message)} characters)")
        super().__init__(f"{shown}: {text}" if key else text)

    def __reduce__(self) -> tuple[type, tuple[str, str]]:  # pickled across Dask workers
        return (type(self), (self.key, self.message))


class SolverError(TTBSError, RuntimeError):
    """A failure while solving; the message says what to change."""


class Interrupted(KeyboardInterrupt):
    """A run stopped by a signal (SIGINT, SIGTERM, SIGHUP): nothing half-written is left;
    the command line exits ``128 + signum`` (130 for SIGINT, 143 for SIGTERM)."""

    def __init__(self, signum: int) -> None:
        import signal

        self.signum = int(signum)
        try:
            name = signal.Signals(self.signum).name
        except ValueError:
            name = f"signal {self.signum}"
        self.name = name
        super().__init__(f"interrupted by {name}")

    def __reduce__(self) -> tuple[type, tuple[int]]:
        return (type(self), (self.signum,))


def interrupt_in(exc: BaseException) -> KeyboardInterrupt | None:
    """The :class:`KeyboardInterrupt` (a signal, :class:`Interrupted`) behind ``exc``, if any.

    A signal that arrives while a compiled kernel runs is acted on as the kernel returns: its
    handler raises inside numba's dispatcher, which then reports a ``SystemError`` ("returned
    a result with an exception set") with the interrupt as its cause, and the chain can be
    several of them deep."""
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return e
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return None

