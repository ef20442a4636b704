"""The compiled kernels' first compilation: announced once per process, and listed for a warm-up.

numba compiles a kernel the first time it is called with a new signature and caches the
machine code beside the module (or under ``NUMBA_CACHE_DIR``); later processes load it in
milliseconds. On a fresh install the first calls therefore compile: about a minute in all for
a first :func:`~prehensile.analyse` on two cores. :func:`announce_compilation`, called by every
kernel module when it is imported, makes that visible: the first time in a process that numba
compiles (rather than loads) a prehensile kernel, one message goes to the ``prehensile``
logger at WARNING level, which Python prints on stderr when logging is not configured.
``prehensile compile`` does the whole compilation ahead, in parallel processes.

numba's event API (``numba.core.event``) reports a compilation, not a cache load, so a warm
process stays silent.
"""

from __future__ import annotations

import functools
import logging
from typing import Any

from numba.core import event

__all__ = ["COMPILING_MESSAGE", "LOGGER", "announce_compilation", "is_kernel"]

#: The logger the notice goes to (``logging.getLogger("prehensile")``).
LOGGER = logging.getLogger("prehensile")
#: The notice, logged once per process at the first compilation of a prehensile kernel.
COMPILING_MESSAGE = (
    "prehensile: compiling numerical kernels for this machine (once: numba caches them; "
    "about a minute on a fresh install, or run `prehensile compile` ahead)"
)
_KERNEL_PREFIX = "prehensile.numerics."


def is_kernel(dispatcher: Any) -> bool:
    """Whether a numba dispatcher is one of prehensile's compiled kernels."""
    module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
    return module.startswith(_KERNEL_PREFIX) and module.endswith("_kernel")


class _Notice(event.Listener):
    """Logs :data:`COMPILING_MESSAGE` at the first compilation of a kernel, then nothing."""

    def __init__(self) -> None:
        self.announced = False

    def on_start(self, ev: event.Event) -> None:
        if not self.announced and is_kernel(ev.data.get("dispatcher")):
            self.announced = True
            LOGGER.warning(COMPILING_MESSAGE)

    def on_end(self, ev: event.Event) -> None:
        pass


@functools.cache
def announce_compilation() -> None:
    """Make the first compilation of a kernel in this process log its notice (idempotent)."""
    event.register("numba:compile", _Notice())
