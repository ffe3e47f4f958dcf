"""Outputs appear whole or not at all: written to a temporary file beside the target, then renamed.

Only regular files are staged. A FIFO, a character device (``/dev/null``, a terminal) or a socket, or a symlink to
one, is a stream, not a file to replace: it is opened once and written in place, never renamed over. A symlink to a
regular file (or a dangling one) is written through: the file it points to is replaced, the link stays.

A temporary file is named ``.NAME.tmc-mujoco-<12 hex>.tmp`` and holds an exclusive ``flock`` from its creation until
it is renamed. Leftovers of a killed writer (SIGKILL leaves no chance to clean up) are removed by the next run that
writes to the same folder, but only files of that name whose lock it takes without waiting and that are older than
:data:`STALE_AFTER`: a live writer anywhere that shares the lock manager (another PID namespace, a container, an
NFS client) holds its lock, and a user's file of any other name is never looked at. The age covers the instant
between creating a temporary and locking it, and file systems whose locks are not shared (NFS mounted ``nolock``).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import re
import stat
import time
import uuid
from pathlib import Path

from .errors import InvalidParameter, OutputConflict

_TAG = "tmc-mujoco"
_TMP = re.compile(rf"^\..+\.{_TAG}-[0-9a-f]{{12}}\.tmp$")
#: Minimum age [s] (since the last write) of an unlocked temporary before it is taken for a killed writer's.
STALE_AFTER = 600.0


def is_stream(path: Path | str) -> bool:
    """True if ``path`` exists and is (or links to) something other than a regular file or a folder."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _try_lock(fd: int) -> bool:
    """Take the exclusive lock of ``fd`` without waiting; False if another holder has it or locks do not work."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:  # EWOULDBLOCK: held; ENOLCK, EOPNOTSUPP...: cannot tell, so not ours to remove
        return False
    return True


def remove_stale_temporaries(folder: Path | str, min_age: float = STALE_AFTER) -> list[Path]:
    """Remove this program's temporary files in ``folder`` that no writer holds (see the module docstring).

    Args:
        folder: where to look (not recursively).
        min_age: seconds since a temporary was last written before it may be removed.

    Returns:
        The paths removed.
    """
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        if not _TMP.match(entry.name):
            continue
        try:
            st = entry.stat(follow_symlinks=False)
            if not stat.S_ISREG(st.st_mode) or now - st.st_mtime < min_age:
                continue
            # Write access: NFS emulates flock with a POSIX write lock. O_NONBLOCK: never wait on a FIFO put there.
            fd = os.open(entry.path, os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
        except OSError:
            continue
        try:
            if _try_lock(fd) and _same_file(os.fstat(fd), os.stat(entry.path, follow_symlinks=False)):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed


def _same_file(a: os.stat_result, b: os.stat_result) -> bool:
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _folder_syntax(path: Path | str) -> bool:
    """True if ``path`` ends in a separator, which names a folder (``Path`` drops it, so look at the text)."""
    text = os.fspath(path)
    return isinstance(text, str) and text.endswith(("/", os.sep))


def check_file_path(path: Path | str, label: str = "output") -> Path:
    """``path`` as a :class:`Path`, refused if it ends in a separator: ``notes.txt/`` names a folder, and an output
    is a file (POSIX says ENOTDIR when ``notes.txt`` is a file; the path would otherwise lose its ``/`` and replace
    it).

    Raises:
        InvalidParameter: naming ``label`` and the path.
    """
    if _folder_syntax(path):
        text = os.fspath(path)
        bare = text.rstrip("/" + os.sep) or text
        found = "is a file" if os.path.isfile(bare) else "is a folder" if os.path.isdir(bare) else "does not exist"
        raise InvalidParameter(f"{label} {text!r}: a trailing '/' names a folder ({bare!r} {found}), an output "
                               f"is a file; give the file's path without the '/'")
    return Path(path)


@contextlib.contextmanager
def atomic_path(path: Path | str):
    """Yield a temporary path in the target's folder; rename it onto ``path`` only if the block succeeds.

    The temporary file is created (and locked) up front, so an output that cannot be written fails before any work
    is done. Errors name ``path``, not the temporary file. A stream (see :func:`is_stream`) is yielded as it is: the
    block must open it once. A symlink is written through to the file it points to, and stays a symlink.
    """
    if _folder_syntax(path):
        raise OSError(errno.ENOTDIR if os.path.isfile(os.fspath(path).rstrip("/" + os.sep)) else errno.EISDIR,
                      "a trailing '/' names a folder, an output is a file", os.fspath(path))
    path = Path(path)
    if is_stream(path):
        yield path
        return
    link = path.is_symlink()
    # The file a link points to is replaced; its folder is not created (nor is any folder a link leads to).
    target = Path(os.path.realpath(path)) if link else path
    tmp = target.parent / f".{target.name}.{_TAG}-{uuid.uuid4().hex[:12]}.tmp"
    created = [] if link else [p for p in (path.parent, *path.parent.parents) if not p.exists()]
    ok = False
    fd = None
    try:
        if not link:
            path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(target.parent)
        if target.is_dir():
            raise IsADirectoryError(21, "Is a directory", str(path))
        # O_EXCL never clobbers anything; mode 0o666 lets the umask apply as for any new file.
        fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_CLOEXEC, 0o666)
        _try_lock(fd)  # held until the rename is done: cleaners elsewhere leave a locked temporary alone
        with contextlib.suppress(FileNotFoundError):
            # A file replaced keeps its permissions: a private (0600) file must not become readable by others.
            os.fchmod(fd, stat.S_IMODE(os.stat(target).st_mode))
    except OSError as exc:
        if fd is not None:
            os.close(fd)
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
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
            # Data on disk before the rename, so a crash cannot leave a renamed but empty file. A writer that
            # replaced the temporary rather than writing into it leaves another file at its name: sync that one.
            if _same_file(os.fstat(fd), os.stat(tmp)):
                os.fsync(fd)
            else:
                with open(tmp, "rb+") as f:
                    os.fsync(f.fileno())
            os.replace(tmp, target)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        ok = True
    finally:
        os.close(fd)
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


def _identity(path: Path) -> tuple:
    """What two paths must share to be the same file: (device, inode) if it exists, else its resolved name."""
    try:
        st = os.stat(path)
        return ("inode", st.st_dev, st.st_ino)
    except OSError:
        return ("name", str(path.resolve()))


def check_outputs(outputs: dict, inputs: dict | None = None) -> None:
    """Refuse, before anything runs, two outputs that are the same file, an output that is one of the inputs (also
    through a symlink, which is written through), or an output path that ends in a separator.

    Args:
        outputs: label (e.g. ``"--summary"``) -> path or None; ``"-"`` (standard output) may appear once.
        inputs: label (e.g. ``"scenario"``) -> path of a file the run reads.

    Raises:
        OutputConflict: naming both labels and the path.
        InvalidParameter: a path ending in a separator (see :func:`check_file_path`).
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
        check_file_path(path, label)
        if is_stream(path):  # /dev/null twice, say: nothing is replaced, nothing is lost
            continue
        key = _identity(Path(path))
        if key in seen:
            other = seen[key]
            is_input = list(seen).index(key) < n_inputs
            what = f"is the {other} it reads" if is_input else f"is also the {other} output"
            raise OutputConflict(f"{label} {str(path)!r} {what}; give a different path")
        seen[key] = label
