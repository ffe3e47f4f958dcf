"""Outputs appear whole or not at all: written to a temporary file beside the target, then renamed.

Only regular files are staged. A FIFO, a character device (``/dev/null``, a terminal) or a socket, or a symlink to
one, is a stream, not a file to replace: it is written in place and never renamed over. Temporary names carry the
writing process's id, so the leftovers of a process that was killed (SIGKILL leaves no chance to clean up) are
recognised and removed by the next run that writes to the same folder.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import stat
import uuid
from pathlib import Path

from .errors import OutputConflict

_TMP = re.compile(r"^\..+\.(\d+)-[0-9a-f]{12}\.tmp$")


def is_stream(path: Path | str) -> bool:
    """True if ``path`` exists and is (or links to) something other than a regular file or a folder."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def remove_stale_temporaries(folder: Path | str) -> list[Path]:
    """Remove this program's temporary files in ``folder`` whose writing process no longer exists."""
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _TMP.match(entry.name)
        if m and entry.is_file(follow_symlinks=False) and not _alive(int(m.group(1))):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


@contextlib.contextmanager
def atomic_path(path: Path | str, suffix: str = ".tmp"):
    """Yield a temporary path in the target's folder; rename it onto ``path`` only if the block succeeds.

    The temporary file is created up front, so an output that cannot be written fails before any work is done.
    Errors name ``path``, not the temporary file. A stream (see :func:`is_stream`) is yielded as it is.
    """
    path = Path(path)
    if is_stream(path):
        yield path
        return
    tmp = path.parent / f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:12]}{suffix}"
    created = [p for p in (path.parent, *path.parent.parents) if not p.exists()]  # removed again on failure
    ok = False
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(path.parent)
        if path.is_dir():
            raise IsADirectoryError(21, "Is a directory", str(path))
        # O_EXCL never clobbers anything; mode 0o666 lets the umask apply as for any new file.
        os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    except OSError as exc:
        _remove_empty(created)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        try:
            yield tmp
        except OSError as exc:
            if exc.filename is None or str(exc.filename) != str(tmp):
                raise
            # The block failed writing the temporary file (a full disk, say): the error is about path.
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        try:
            # Data on disk before the rename, so a crash cannot leave a renamed but empty file.
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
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


def _identity(path: Path) -> tuple:
    """What two paths must share to be the same file: (device, inode) if it exists, else its resolved name."""
    try:
        st = os.stat(path)
        return ("inode", st.st_dev, st.st_ino)
    except OSError:
        return ("name", str(path.resolve()))


def check_outputs(outputs: dict, inputs: dict | None = None) -> None:
    """Refuse, before anything runs, two outputs that are the same file, or an output that is one of the inputs.

    Args:
        outputs: label (e.g. ``"--summary"``) -> path or None; ``"-"`` (standard output) may appear once.
        inputs: label (e.g. ``"scenario"``) -> path of a file the run reads.

    Raises:
        OutputConflict: naming both labels and the path.
    """
    seen: dict[tuple, str] = {}
    for label, path in (inputs or {}).items():
        if path is not None:
            seen.setdefault(_identity(Path(path)), label)
    n_inputs = len(seen)
    stdout = None
    for label, path in outputs.items():
        if path is None:
            continue
        if str(path) == "-":
            if stdout is not None:
                raise OutputConflict(f"{stdout} and {label} both write to standard output (-); give one a path")
            stdout = label
            continue
        if is_stream(path):  # /dev/null twice, say: nothing is replaced, nothing is lost
            continue
        key = _identity(Path(path))
        if key in seen:
            other = seen[key]
            is_input = list(seen).index(key) < n_inputs
            what = f"is the {other} it reads" if is_input else f"is also the {other} output"
            raise OutputConflict(f"{label} {str(path)!r} {what}; give a different path")
        seen[key] = label
