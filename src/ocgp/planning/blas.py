"""One BLAS thread for a planning decision.

A decision is many small linear-algebra calls (GP predictions of a few hundred points). With
OpenBLAS's default of one thread per core, each call splits its work across threads that then
wait on the cores the other processes hold: on a busy machine a decision measured 132 ms
median with the default threads against 15.8 ms with one (issue 12). :func:`one_blas_thread`
limits every loaded BLAS to one thread for the duration of a ``with`` block (threadpoolctl)
and restores the previous limits afterwards. A single thread also gives the same sums in the
same order whatever the machine's core count, as ``tests/behaviour_check.py`` runs.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from typing import Any

from threadpoolctl import ThreadpoolController

__all__ = ["one_blas_thread"]

_controller: ThreadpoolController | None = None


def one_blas_thread() -> AbstractContextManager[Any]:
    """A context manager that limits BLAS to one thread inside its block.

    The controller that finds the BLAS libraries is built once, at the first call (about a
    millisecond); each block then costs some 30 microseconds.
    """
    global _controller
    if _controller is None:
        _controller = ThreadpoolController()
    limit: AbstractContextManager[Any] = _controller.limit(limits=1, user_api="blas")
    return limit
