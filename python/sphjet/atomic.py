"""Files written whole or not at all: every file the Python side writes into a run folder, a
sweep folder or a validation folder goes through :func:`atomic_write`, so a reader (or a run
killed half-way) never meets a half-written file."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable


def atomic_write(path: str | os.PathLike, data: str | bytes | Callable[[Path], object]) -> Path:
    """Write ``path`` whole or not at all: into a hidden temporary file in the same folder
    (``.NAME.PID.tmpSUFFIX``: the same suffix, for writers that read the format from it, such
    as matplotlib and numpy), then renamed over ``path`` (atomic within one file system).

    ``data`` is text (written as UTF-8), bytes, or a callable ``write(tmp)`` that writes the
    file at the path it is given. If writing fails, the temporary file is removed, ``path``
    is left as it was, and the error is raised. Returns ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp{path.suffix}")
    try:
        if isinstance(data, str):
            tmp.write_text(data, encoding="utf-8")
        elif isinstance(data, (bytes, bytearray, memoryview)):
            tmp.write_bytes(data)
        elif callable(data):
            data(tmp)
        else:
            raise TypeError(f"data: expected str, bytes or a callable write(path), got {type(data).__name__}")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
