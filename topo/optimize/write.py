"""Writing the best design of a search as a mechanism file."""

from __future__ import annotations

import os
from pathlib import Path

from topo.errors import UsageError
from topo.gaitfile import write_text_atomic
from topo.loader import load_text

__all__ = ["check_target", "write_design"]


def check_target(out: str | os.PathLike[str]) -> None:
    """Refuse an ``--out`` that cannot be written, before a search spends its time."""
    path = Path(out)
    if path.is_dir():
        raise UsageError(f"--out {out}: is a folder")
    if not path.parent.is_dir():
        raise UsageError(f"--out {out}: the folder {path.parent} does not exist")
    if path.exists() and not os.access(path, os.W_OK):
        raise UsageError(f"--out {out}: the file is read-only")


def write_design(out: str | os.PathLike[str], text: str, source: str) -> Path:
    """Check that ``text`` loads, then write it to ``out`` atomically."""
    load_text(text, source)
    return write_text_atomic(Path(out), text)
