"""Chunks, the sweep's unit of work: neighbouring points of warm-start chains, solved in order by
one worker, and sized from the measured solve time so that each task runs about 1.5 s.

A chunk holds one or more *segments*; a segment is a run of consecutive points of one chain,
with the chain's warm-start history before it. A chain that does not fit in a chunk is split:
its next segment is handed out only when the chunk before it is back (with the history it ends
on), so a point is solved exactly as in a serial run, whatever the chunking. The points of a
resumed run that are already done travel as *known* items: they are not solved again, but they
move the chain's history on just as their solve did.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from ...errors import InputError
from .grid import Chain

TARGET_S = 1.5  # a chunk's solve time aimed at (the tasks run 0.5-2 s; Dask's overhead per chunk is ~30 ms loaded)
MAX_CHUNK = 100_000  # points per chunk given by hand (far beyond any second of work)
FIRST_CHUNK = 16  # points of the first chunks, before any solve is timed (at most one chain)


@dataclass(frozen=True)
class Item:
    point: int
    values: tuple[tuple[str, float], ...]  # the varied keys' values (the row's columns)
    rebuild: tuple[tuple[str, float], ...]  # overrides that need their own problem
    params: tuple[tuple[str, float], ...]  # NLP parameter changes
    known: tuple[bool, tuple[float, ...]] | None  # (success, optimum) of a point already done, or None


@dataclass(frozen=True)
class Segment:
    formulation: str
    history: tuple  # the chain's (last key's value, optimum) of its last <= 2 points before this run
    items: tuple[Item, ...]


@dataclass(frozen=True)
class Chunk:
    token: str  # the sweep: workers key their Sizers by it
    index: int
    last: str  # the last varied key, along which chains run
    segments: tuple[Segment, ...]

    @property
    def solves(self) -> int:
        return sum(it.known is None for s in self.segments for it in s.items)


@dataclass(frozen=True)
class ChunkResult:
    index: int
    rows: list[dict]  # one per solved item, in order
    histories: tuple  # each segment's chain history after its last item
    solve_s: float  # the worker's time in solves (Sizer builds and each NLP's first solve excluded)
    timed: int | None = None  # the solves solve_s holds (None: every row's)


def checked_chunk(chunk) -> int | None:
    """``chunk``: points per chunk (an int, or its text), or None (or ``'auto'``) to size chunks
    from the solve time."""
    if chunk is None or chunk == "auto":
        return None
    if isinstance(chunk, str) and chunk.strip().isdigit():
        chunk = int(chunk)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= MAX_CHUNK:
        raise InputError("--chunk", None, f"must be a whole number of points from 1 to {MAX_CHUNK:,}, or auto; "
                                          f"got {chunk!r}")
    return chunk


class Planner:
    """Hands out chunks, chain by chain in grid order, and takes their results back.

    ``make_item(point, formulation)`` builds an :class:`Item`; ``size`` fixes the points per
    chunk (None: measured). ``workers`` is the number of chunks run at once: near the end of a
    sweep the chunks shrink so that every worker keeps something to do.
    """

    def __init__(self, token: str, last: str, chains: list[Chain], make_item, pending, size: int | None, workers: int):
        self.token, self.last, self.make_item, self.pending = token, last, make_item, pending
        self.size, self.workers = size, max(1, workers)
        self.ready = deque(c for c in chains if self._has_work(c))
        self.left = sum(pending(i, c.formulation) for c in self.ready for i in c.points)
        self.waiting: dict[int, list[Chain | None]] = {}  # chunk index -> its segments' chains (split ones)
        self.count, self.solved, self.solve_s = 0, 0, 0.0
        self.first = min(FIRST_CHUNK, max((len(c.points) for c in chains), default=1))  # until timed

    def _has_work(self, c: Chain) -> bool:
        return any(self.pending(i, c.formulation) for i in c.points[c.pos:])

    def points_per_chunk(self) -> int:
        if self.size is not None:
            return self.size
        if self.solved == 0:
            n = self.first
        else:
            n = max(1, round(TARGET_S * self.solved / max(self.solve_s, 1e-9)))
        return max(1, min(n, math.ceil(self.left / self.workers)))  # the last chunks: shared out

    def next_chunk(self) -> Chunk | None:
        """The next chunk, or None when every chain left waits for a chunk in flight."""
        target, solves = self.points_per_chunk(), 0
        segments, split = [], []
        while self.ready and solves < target:
            c = self.ready.popleft()
            items = []
            while c.pos < len(c.points) and solves < target:
                items.append(self.make_item(c.points[c.pos], c.formulation))
                c.pos += 1
                solves += items[-1].known is None
            segments.append(Segment(c.formulation, c.history, tuple(items)))
            split.append(c if self._has_work(c) else None)
        if not segments:
            return None
        chunk = Chunk(self.token, self.count, self.last, tuple(segments))
        self.waiting[chunk.index] = split
        self.count += 1
        self.left -= solves
        return chunk

    def finished(self, result: ChunkResult) -> None:
        """A chunk is back: its split chains go on first (depth first, while Sizers are warm)."""
        self.solved += len(result.rows) if result.timed is None else result.timed
        self.solve_s += result.solve_s
        for c, history in reversed(list(zip(self.waiting.pop(result.index), result.histories))):
            if c is not None:
                c.history = history
                self.ready.appendleft(c)

    @property
    def busy(self) -> bool:
        return bool(self.ready or self.waiting)
