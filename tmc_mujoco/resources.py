"""Where the bundled models and scenarios are, installed or in a checkout."""

from __future__ import annotations

from pathlib import Path

_PKG = Path(__file__).resolve().parent


def _dir(name: str) -> Path:
    installed = _PKG / name  # wheel / plain install: models/ and scenarios/ are copied into the package
    if installed.is_dir():
        return installed
    return _PKG.parent / name  # source checkout and editable install


def models_dir() -> Path:
    return _dir("models")


def scenarios_dir() -> Path:
    return _dir("scenarios")


def sweeps_dir() -> Path:
    return _dir("sweeps")


def bundled_scenarios() -> dict[str, Path]:
    """Scenario name (file stem) -> path."""
    return {p.stem: p for p in sorted(scenarios_dir().glob("*.toml"))}
