"""Atomic writes: a temporary file beside the target, then a rename (transport's own copy:
transport does not import roughfrac outside its CLI).

The temporary file gets mode 0o666 minus the umask, as ``open`` would give; it is
removed if writing or the rename fails, so the target holds either the complete new
content or what it held before.
"""

from __future__ import annotations

import os
import secrets
from contextlib import contextmanager
from pathlib import Path

__all__ = ["write_atomic", "atomic_path"]


def _scratch(path: Path, suffix: str) -> Path:
    if not path.parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: directory {path.parent} does not exist")
    return path.parent / f".{path.name}.{secrets.token_hex(8)}{suffix}"


def write_atomic(path, write) -> None:
    """Call ``write(stream)`` on a temporary binary file beside ``path``, then rename it onto ``path``."""
    path = Path(path)
    tmp = _scratch(path, ".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    try:
        with os.fdopen(fd, "wb") as stream:
            write(stream)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise


@contextmanager
def atomic_path(path, suffix: str = ".tmp"):
    """A temporary path beside ``path`` for writers that take a file name (meshio); renamed onto
    ``path`` when the block ends without an error, removed otherwise.

    ``suffix`` keeps the extension a writer may look at (e.g. ``".vtu"``).
    """
    path = Path(path)
    tmp = _scratch(path, suffix)
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise
