"""Writing an output file whole or not at all.

A writer fills a temporary file next to the target, which then replaces the
target in one step: an error half-way leaves nothing behind and an older
file untouched.

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "out.txt")
>>> write_atomically(path, lambda temp: open(temp, "w").write("done"))
>>> open(path).read()
'done'
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from topo.errors import UsageError

__all__ = ["write_atomically", "check_folder"]


def check_folder(path: str | os.PathLike, option: str) -> Path:
    """The target ``path``; a UsageError when its folder does not exist."""
    target = Path(path)
    folder = target.resolve().parent
    if not folder.is_dir():
        raise UsageError(f"{option} {path}: the folder {folder} does not exist")
    if target.is_dir():
        raise UsageError(f"{option} {path}: is a folder")
    return target


def write_atomically(path: str | os.PathLike, write: Callable[[str], object], option: str = "--out") -> None:
    """Call ``write(temp_path)``, then move the temporary file onto ``path``.

    Raises
    ------
    UsageError
        When the file cannot be written (status 2, nothing left behind).
    """
    target = check_folder(path, option)
    handle, temp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.resolve().parent)
    os.close(handle)
    try:
        write(temp)
        os.chmod(temp, 0o644)
        os.replace(temp, target)
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write: {exc.strerror or exc}") from None
    finally:
        if os.path.exists(temp):
            os.unlink(temp)
