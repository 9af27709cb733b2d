"""Drive cycles: the shipped standard traces and a validated loader for a user's own CSV."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import InputError

KMH_TO_MS = 1.0 / 3.6
_DATA = "evopt.data.cycles"


@dataclass(frozen=True, eq=False)
class Cycle:
    """A speed trace. ``grade`` is rise over run at each sample (zero on the standard cycles)."""

    name: str
    time_s: np.ndarray
    speed_ms: np.ndarray
    grade: np.ndarray
    source: str = ""

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_km(self) -> float:
        # eq. 16, trapezoid rule (design.md section 1)
        return float(np.trapezoid(self.speed_ms, self.time_s)) / 1000.0

    @property
    def max_speed_kmh(self) -> float:
        return float(self.speed_ms.max()) / KMH_TO_MS

    @property
    def n_samples(self) -> int:
        return int(self.time_s.size)

    def repeated(self, times: int) -> "Cycle":
        """The cycle driven ``times`` times back to back (used for scaling checks)."""
        period_s = self.duration_s + (self.time_s[1] - self.time_s[0])
        time_s = np.concatenate([self.time_s + i * period_s for i in range(times)])
        speed_ms, grade = np.tile(self.speed_ms, times), np.tile(self.grade, times)
        return Cycle(f"{self.name}x{times}", time_s, speed_ms, grade, self.source)


def shipped_cycles() -> list[str]:
    """Names of the cycles shipped with evopt."""
    files = resources.files(_DATA).iterdir()
    return sorted(f.name[:-4] for f in files if f.name.endswith(".csv"))


def load_shipped(name: str) -> Cycle:
    names = shipped_cycles()
    if name not in names:
        from difflib import get_close_matches

        near = get_close_matches(name, names, n=1)
        hint = f" (did you mean '{near[0]}'?)" if near else f" (shipped: {', '.join(names)})"
        raise InputError("cycle", "name", f"unknown shipped cycle '{name}'{hint}")
    text = resources.files(_DATA).joinpath(f"{name}.csv").read_text()
    return parse_cycle_csv(text, source_name=f"{name}.csv", name=name)


def load_cycle_file(path: str | Path) -> Cycle:
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), None, "cycle file not found")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(str(path), None, f"cannot read cycle file ({err})") from None
    return parse_cycle_csv(text, source_name=str(path), name=path.stem)


def parse_cycle_csv(text: str, source_name: str, name: str) -> Cycle:
    """Parse ``time_s,speed_kmh[,grade]`` rows after optional ``#`` comment lines."""
    comments = [ln[1:].strip() for ln in text.splitlines() if ln.startswith("#")]
    body = [(i + 1, ln) for i, ln in enumerate(text.splitlines()) if ln.strip() and not ln.startswith("#")]
    if not body:
        raise InputError(source_name, None, "empty cycle file: expected a header 'time_s,speed_kmh'")
    header_line, header = body[0]
    columns = [c.strip() for c in next(csv.reader(io.StringIO(header)))]
    for required in ("time_s", "speed_kmh"):
        if required not in columns:
            raise InputError(
                f"{source_name}:{header_line}", required,
                f"missing column (header is '{header.strip()}'; expected time_s,speed_kmh[,grade])",
            )
    unknown = [c for c in columns if c not in ("time_s", "speed_kmh", "grade")]
    if unknown:
        raise InputError(f"{source_name}:{header_line}", unknown[0], "unknown column (allowed: time_s, speed_kmh, grade)")
    idx = {c: columns.index(c) for c in columns}
    rows: dict[str, list[float]] = {c: [] for c in columns}
    for line_no, line in body[1:]:
        cells = [c.strip() for c in line.split(",")]
        if len(cells) != len(columns):
            raise InputError(f"{source_name}:{line_no}", None, f"expected {len(columns)} values, found {len(cells)}")
        for col, i in idx.items():
            try:
                value = float(cells[i])
            except ValueError:
                raise InputError(f"{source_name}:{line_no}", col, f"not a number: '{cells[i]}'") from None
            if not math.isfinite(value):
                raise InputError(f"{source_name}:{line_no}", col, f"non-finite value: '{cells[i]}'")
            rows[col].append(value)
    time_s = np.asarray(rows["time_s"])
    speed_kmh = np.asarray(rows["speed_kmh"])
    if time_s.size < 2:
        raise InputError(source_name, None, f"a cycle needs at least 2 samples, found {time_s.size}")
    if np.any(speed_kmh < 0):
        k = int(np.argmax(speed_kmh < 0))
        raise InputError(f"{source_name}:{body[k + 1][0]}", "speed_kmh", f"negative speed {speed_kmh[k]}")
    if np.any(np.diff(time_s) <= 0):
        k = int(np.argmax(np.diff(time_s) <= 0)) + 1
        raise InputError(f"{source_name}:{body[k + 1][0]}", "time_s", "time is not strictly increasing")
    grade = np.asarray(rows["grade"]) if "grade" in rows else np.zeros_like(time_s)
    source = comments[0] if comments else source_name
    return Cycle(name, time_s, speed_kmh * KMH_TO_MS, grade, source)
