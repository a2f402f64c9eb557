"""The start-up phase of a ``riskroute`` process: the cyclic garbage collector paused, then the
start-up's objects frozen (docs/benchmarks.md, "Start-up", third pass).

Importing pydantic, the config's section classes, the pipeline and the engine and validating
the config create ≈ 1.5·10⁵ objects that live as long as the process, and next to no garbage
(≈ 10³ objects in cycles). With the collector running, its young generations scan each of them
as they are made and every later collection of the oldest one scans them all again:
≈ 0.08 s CPU of a ``run`` or a ``check --validate-only``, a third of the floor (the A/B in
docs/benchmarks.md). In a
process started by the ``riskroute`` command (the console script or ``python -m riskroute``),
:func:`begin` pauses the collector while a command imports its modules and loads its first
config (``run``: until the config is loaded; ``check --validate-only``: until the first config
is validated); :func:`end` then moves everything made so far to the permanent generation
(:func:`gc.freeze`), which collections skip, and lets the collector run as before for the rest
of the command: the work's garbage is collected as it always was; the start-up's few cycles
stay (bounded: one config's loading). In-process callers of :data:`riskroute.cli.main`
(``CliRunner`` in tests, an application embedding the CLI) are left alone: their collector is
never touched.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator

_state = {"process": False, "paused": False}


def process_entry() -> None:
    """Mark this process as started by the ``riskroute`` command (:func:`begin` acts once)."""
    _state["process"] = True


def begin() -> None:
    """Pause the collector, once per process marked by :func:`process_entry` (else nothing)."""
    if _state["process"] and gc.isenabled():
        _state["process"] = False
        _state["paused"] = True
        gc.disable()


def end() -> None:
    """End the pause that :func:`begin` started: freeze what exists, collect as usual again.
    Does nothing without a pause (so it may be called more than once)."""
    if _state["paused"]:
        _state["paused"] = False
        gc.freeze()
        gc.enable()


@contextlib.contextmanager
def phase() -> Iterator[None]:
    """:func:`begin` for the block, :func:`end` after it (also when it raises)."""
    begin()
    try:
        yield
    finally:
        end()
