"""Reading TOML files: one-line errors for a missing, unreadable or malformed file."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from ..atomic import protect
from ..errors import InputError

MAX_FILE_BYTES = 1_000_000  # a problem or solver file is a few kB
MAX_NESTING = 10  # tables and arrays within each other


def read_text(path: Path) -> str:
    if not path.is_file():
        raise InputError(str(path), None, "problem file not found" if not path.is_dir() else "is a directory, not a problem file")
    if path.stat().st_size > MAX_FILE_BYTES:
        raise InputError(str(path), None, f"is {path.stat().st_size:,} bytes: a problem or solver file is at most {MAX_FILE_BYTES:,}")
    protect(path)  # no output of this run may replace it
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(str(path), None, "not a UTF-8 text file") from None
    except OSError as err:
        raise InputError(str(path), None, f"cannot read the file ({err.strerror})") from None


def parse_toml(text: str, source: str) -> dict:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(*_syntax_error(str(err), text, source)) from None
    except RecursionError:
        data = None
    if data is None or depth(data) > MAX_NESTING:
        raise InputError(source, None, f"tables or arrays nested more than {MAX_NESTING} deep")
    return data


def depth(value, limit: int = MAX_NESTING + 1) -> int:
    """How deep tables and arrays nest in a parsed TOML value (counting stops past ``limit``)."""
    if limit <= 0 or not isinstance(value, (dict, list)):
        return 0
    children = value.values() if isinstance(value, dict) else value
    return 1 + max((depth(v, limit - 1) for v in children), default=0)


def _syntax_error(msg: str, text: str, source: str) -> tuple[str, None, str]:
    """tomllib's message -> (``file:line``, None, a plainer message with a hint where one helps)."""
    lines = text.splitlines()
    where = re.search(r"\s*\(at line (\d+), column (\d+)\)$", msg)
    if where:
        line_no, col = int(where[1]), int(where[2])
        msg, at = msg[: where.start()], f" (column {col})"
    elif msg.endswith("(at end of document)"):
        line_no, col = len(lines), None
        msg, at = msg.removesuffix(" (at end of document)"), " (at the end of the file)"
    else:
        return source, None, f"TOML syntax error: {msg}"
    # ('costs',) -> [costs]
    msg = re.sub(r"\(((?:'[^']*',?\s*)+)\)", lambda m: "[" + ".".join(re.findall(r"'([^']*)'", m[1])) + "]", msg)
    hint = ""
    if msg == "Cannot overwrite a value":
        hint = ": a key is given twice"
    elif msg == "Invalid value" and col is not None and 0 < line_no <= len(lines):
        rest = lines[line_no - 1][col - 1 :].strip()
        if not rest or rest.startswith("#"):
            hint = ": the key has no value"
        elif rest[0].isalpha() and rest.split()[0] not in ("true", "false", "nan", "inf"):
            hint = ": a string needs quotes"
    return f"{source}:{line_no}", None, f"TOML syntax error: {msg}{hint}{at}"


def read_toml(path: Path) -> dict:
    return parse_toml(read_text(path), str(path))

