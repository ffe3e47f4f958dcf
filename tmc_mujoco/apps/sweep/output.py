"""Writing the rows: CSV or Parquet by the file's suffix, atomically, the file created before the first case runs."""

from __future__ import annotations

from pathlib import Path

from ...errors import InvalidParameter, TmcError
from .case import COLUMNS
from .scheduler import SweepResult, run_sweep
from .spec import SweepSpec, spec_inputs

PARQUET_NEEDS = "writing Parquet needs pandas and pyarrow: pip install 'tmc_mujoco[sweep]'"


def output_format(path: Path | str, name: str = "path") -> str:
    """``"csv"`` or ``"parquet"`` from the suffix of ``path``.

    Args:
        path: the results file.
        name: what the error message calls it (the command line passes its flag).

    Raises:
        InvalidParameter: the suffix is neither ``.csv`` nor ``.parquet`` (``.pq``).
    """
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in (".parquet", ".pq"):
        return "parquet"
    raise InvalidParameter(f"{name} must end in .csv or .parquet, got {str(path)!r}")


def require_parquet() -> None:
    """:class:`TmcError` naming the extra unless pandas and pyarrow import."""
    try:
        import pandas  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError:
        raise TmcError(PARQUET_NEEDS) from None


def write_rows(rows: list[dict], path: Path | str, fmt: str | None = None) -> Path:
    """Per-case rows to ``.csv`` or ``.parquet`` (by suffix, or ``fmt``), atomically."""
    from ...atomic import atomic_path

    fmt = fmt or output_format(path)
    with atomic_path(path) as tmp:
        write_rows_to(rows, tmp, fmt)
    return Path(path)


def write_rows_to(rows: list[dict], tmp: Path, fmt: str) -> None:
    """Rows to ``tmp`` as ``fmt`` (``csv`` or ``parquet``), columns :data:`~.case.COLUMNS`; CSV floats round-trip."""
    try:
        import pandas as pd
    except ImportError:
        pd = None
    if pd is not None:
        df = pd.DataFrame(rows, columns=list(COLUMNS))
        if fmt == "csv":
            df.to_csv(tmp, index=False, float_format="%.17g")
        else:
            df.to_parquet(tmp, index=False)
    elif fmt == "csv":
        import csv

        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(COLUMNS))
            w.writeheader()
            w.writerows({k: ("" if v is None else repr(v) if isinstance(v, float) else v)
                         for k, v in r.items()} for r in rows)
    else:
        raise TmcError(PARQUET_NEEDS)


def sweep_to_file(spec: SweepSpec, out: Path | str, *, workers: int | None = None, scheduler: str | None = None,
                  progress: bool = True, case_timeout: float | None = None,
                  oversubscribe: bool = False) -> SweepResult:
    """Run every case of ``spec`` and write the rows to ``out``.

    ``out`` is created (as a temporary file beside it) before the first case runs, so an output that cannot be
    written fails first; it is renamed into place when every case is done. The arguments are :func:`run_sweep`'s.

    Raises:
        InvalidParameter: ``out`` is neither ``.csv`` nor ``.parquet``, or ends in a separator.
        OutputConflict: ``out`` is the SPEC, its base scenario or their model.
        TmcError: Parquet asked for without pandas and pyarrow.
        OSError: ``out`` cannot be written.
    """
    from ...atomic import atomic_path, check_outputs

    check_outputs({"out": out}, spec_inputs(spec))
    fmt = output_format(out, name="out")
    if fmt == "parquet":
        require_parquet()
    with atomic_path(out) as tmp:
        res = run_sweep(spec, workers=workers, scheduler=scheduler, progress=progress, case_timeout=case_timeout,
                        oversubscribe=oversubscribe)
        write_rows_to(res.rows, tmp, fmt)
    return res
