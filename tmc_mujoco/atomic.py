"""Outputs appear whole or not at all: written to a temporary file beside the target, then renamed."""

from __future__ import annotations

import contextlib
import json
import os
import uuid
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path: Path | str, suffix: str = ".tmp"):
    """Yield a temporary path in the target's folder; rename it onto ``path`` only if the block succeeds.

    The temporary file is created up front, so an output that cannot be written fails before any work is done.
    Errors name ``path``, not the temporary file.
    """
    path = Path(path)
    tmp = path.parent / f".{path.name}.{uuid.uuid4().hex[:12]}{suffix}"
    created = [p for p in (path.parent, *path.parent.parents) if not p.exists()]  # removed again on failure
    ok = False
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.is_dir():
            raise IsADirectoryError(21, "Is a directory", str(path))
        # O_EXCL never clobbers anything; mode 0o666 lets the umask apply as for any new file.
        os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    except OSError as exc:
        _remove_empty(created)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        yield tmp
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        ok = True
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if not ok:
            _remove_empty(created)


def _remove_empty(folders) -> None:
    """Remove the folders an output created, deepest first, where nothing else has appeared in them."""
    for folder in folders:
        with contextlib.suppress(OSError):
            folder.rmdir()


@contextlib.contextmanager
def staged(*paths: Path | str | None):
    """Temporary paths for several outputs (None entries stay None), all created before the block runs and all
    renamed into place only if it succeeds: a run that fails anywhere, or cannot write one of its outputs, leaves
    none of them behind."""
    with contextlib.ExitStack() as stack:
        yield [None if p is None else stack.enter_context(atomic_path(p)) for p in paths]


def json_text(data) -> str:
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def write_text(path: Path | str, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json(path: Path | str, data) -> Path:
    return write_text(path, json_text(data))
