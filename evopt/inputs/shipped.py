"""The shipped problem files and solver configurations, found inside the installed package.

They live once, in the repository's top-level ``problems/`` and ``solvers/`` folders, which the
build maps into the package as ``evopt.data.problems`` and ``evopt.data.solvers``; so a wheel
carries them and a name works wherever evopt is installed: ``evopt solve renault_zoe``,
``evopt.load_problem("renault_zoe")``, ``--solver direct_ipopt``. A path still works; a bare
shipped name always means the shipped file, even where the working directory holds a file or
folder of that name (a warning says it is not read; ``./NAME`` reads it).
"""

from __future__ import annotations

import warnings
from difflib import get_close_matches
from importlib import resources
from pathlib import Path

from ..atomic import short
from ..errors import EvoptWarning, InputError

PROBLEM_DIR = Path(str(resources.files("evopt.data.problems")))
SOLVER_DIR = Path(str(resources.files("evopt.data.solvers")))


def shipped_problems() -> list[str]:
    """Names of the shipped problem files (without ``.toml``)."""
    return sorted(p.stem for p in PROBLEM_DIR.glob("*.toml"))


def shipped_solvers() -> list[str]:
    """Names of the shipped solver configurations (without ``.toml``)."""
    return sorted(p.stem for p in SOLVER_DIR.glob("*.toml"))


def first_sentence(text: str) -> str:
    """The first sentence of a file's opening comment lines (which may span several lines)."""
    words: list[str] = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        words += line.lstrip("#").split()
        ends = [i for i, w in enumerate(words) if w.endswith(".")]
        if ends:
            return " ".join(words[:ends[0] + 1])
    return " ".join(words)


def _is_name(text: str) -> bool:
    return bool(text) and "/" not in text and "\\" not in text and not text.endswith(".toml")


def _locate(given: str | Path, folder: Path, names: list[str], what: str) -> Path:
    """The precedence: a path (with a folder separator, or ending in .toml) is always that path;
    a bare shipped name is always the shipped file, and a file or folder of that name in the
    working directory is not read (a warning says so: give ``./NAME`` to read it); any other
    bare name is a path."""
    path = Path(given)
    try:
        exists = path.exists()
    except OSError as err:  # a name the system cannot hold (too long)
        raise InputError(short(given), None, f"{what} not found ({err.strerror})") from None
    if not _is_name(str(given)):
        return path
    if str(given) in names:
        if exists:
            warnings.warn(f"'{given}' is the shipped {what} {folder / given}.toml; ./{given} in this folder is not read"
                          f" (give ./{given} to read it)", EvoptWarning, stacklevel=3)
        return folder / f"{given}.toml"
    if exists:
        return path
    near = get_close_matches(str(given), names, n=1)
    hint = f" (did you mean '{near[0]}'?)" if near else ""
    raise InputError(short(given), None, f"{what} not found: not a file, nor a shipped name ({', '.join(names)}){hint}")


def problem_file(given: str | Path) -> Path:
    """A problem file's path: ``given`` itself, or the shipped problem of that name."""
    return _locate(given, PROBLEM_DIR, shipped_problems(), "problem file")


def solver_file(given: str | Path) -> Path:
    """A solver configuration's path: ``given`` itself, or the shipped configuration of that name."""
    return _locate(given, SOLVER_DIR, shipped_solvers(), "solver file")
