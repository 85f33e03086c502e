"""Writing files so that a crash or a kill mid-write never leaves a truncated one behind.

Every writer here puts the bytes in a temporary file in the target's folder, flushes them
to disk and then renames it over the target with :func:`os.replace` (atomic on POSIX and
Windows): a reader sees the old file or the new one, never half of one.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import IO, Any, Callable


def write_atomically(path: str | Path, write: Callable[[IO[bytes]], Any]) -> Path:
    """Call ``write(f)`` on a binary file object, then move the result to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_bytes(path: str | Path, data: bytes) -> Path:
    return write_atomically(path, lambda f: f.write(data))


def write_text(path: str | Path, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def replace_between(text: str, markers: tuple[str, str], body: str, name: str) -> str:
    """``text`` with what lies between the two markers replaced by ``body``; ``ValueError``
    naming the markers and ``name`` (the file, for the message) if ``text`` lacks them."""
    if markers[0] not in text or markers[1] not in text:
        raise ValueError(f"{name} has no {markers[0]} ... {markers[1]} markers to put the table between")
    start, end = text.index(markers[0]) + len(markers[0]), text.index(markers[1])
    return text[:start] + "\n" + body + text[end:]


def write_json(path: str | Path, obj: Any) -> Path:
    return write_text(path, json.dumps(obj, indent=1, default=str) + "\n")


def copy_file(source: str | Path, target: str | Path) -> Path:
    with open(source, "rb") as src:
        return write_atomically(target, lambda f: shutil.copyfileobj(src, f))
