"""Progress bars on standard error for the commands that take seconds; silent when it is not a terminal."""

from __future__ import annotations

import sys


def bar(total: int | None, desc: str, *, enabled: bool = True, unit: str = "it", stream=None):
    """A tqdm progress bar on ``stream`` (default standard error), or a disabled one that prints nothing.

    Disabled unless ``enabled`` and the stream is a terminal: a log file or a pipe gets no carriage-return noise.
    The bar is removed when it closes (``leave=False``), so the command's own output reads as without it.

    Args:
        total: the number of steps, or None if unknown.
        desc: what is counted, shown before the bar.
        enabled: False for ``--no-progress``.
        unit: the step's unit name.
        stream: the text stream (tests pass their own).
    """
    from tqdm import tqdm

    stream = sys.stderr if stream is None else stream
    on = enabled and bool(getattr(stream, "isatty", lambda: False)())
    return tqdm(total=total, desc=desc, unit=unit, file=stream, disable=not on, leave=False, dynamic_ncols=True)
