"""The table of scenario ``[options]`` keys in docs/scenarios.md, generated from the options the controllers
declare.

``python scripts/options_table.py`` rewrites the table between that page's ``options:begin``/``options:end``
markers; ``--check`` only exits 1 if the page's table is not the generated one.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

PAGE = Path(__file__).resolve().parent.parent / "docs" / "scenarios.md"
BEGIN, END = "<!-- options:begin -->", "<!-- options:end -->"


def table() -> str:
    """One row per option key: its kind, the controllers that read it, their default, and the key's doc."""
    from tmc_mujoco.control import CONTROLLERS

    rows: dict[str, dict] = {}
    for name, cls in CONTROLLERS.items():
        defaults = cls.option_defaults()
        for key, opt in cls.options.items():
            row = rows.setdefault(key, {"kind": opt.kind, "users": [], "defaults": set(), "docs": []})
            row["users"].append(f"`{name}`")
            row["defaults"].add(repr(defaults[key]).replace("None", "designed"))
            if opt.doc not in row["docs"]:
                row["docs"].append(opt.doc)
    lines = ["| key | kind | controllers | default | meaning |", "|---|---|---|---|---|"]
    for key, row in rows.items():
        default = " / ".join(sorted(row["defaults"])).replace("True", "true").replace("False", "false")
        lines.append(f"| `{key}` | {row['kind']} | {', '.join(row['users'])} | {default} | {'; '.join(row['docs'])} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true", help="exit 1 if the docs' table is not the generated one")
    args = p.parse_args(argv)
    text = PAGE.read_text()
    start, stop = text.index(BEGIN) + len(BEGIN), text.index(END)
    new = f"{text[:start]}\n{table()}\n{text[stop:]}"
    if args.check:
        return 0 if new == text else 1
    PAGE.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
