"""Regenerate the stored expected outputs (run from the repository root; only when a change of output is intended).

    python tests/golden/regen.py
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from golden_cases import CASES, produce, sweep_case_table  # noqa: E402

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    for name in CASES:
        (HERE / f"{name}.txt").write_text(produce(name))
        print("wrote", name)
    (HERE / "sweep_case3.txt").write_text(sweep_case_table())
