"""Progress lines on stderr: one reporter object, created by a command and passed down.

Its clock starts once, when the command creates it; a worker process gets the start time as an
argument (:meth:`Progress.at`), so every line of a run shares one clock. Studies report only
through a reporter they are given; :data:`QUIET` says nothing.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Progress:
    prefix: str = "evopt"
    enabled: bool = True
    started: float = field(default_factory=time.time)  # time.time() of the run's start

    def say(self, text: str) -> None:
        if self.enabled:
            print(f"{self.prefix}: [{time.time() - self.started:5.1f} s] {text}", file=sys.stderr, flush=True)

    def at(self, started: float) -> "Progress":
        """The same reporter on a clock started at ``started`` (in a worker process)."""
        return Progress(self.prefix, self.enabled, started)


QUIET = Progress(enabled=False)
