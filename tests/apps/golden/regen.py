"""Regenerate the stored expected outputs (run from the repository root; only when a change of output is intended,
and read the diff: the tests compare these files as data with tolerances, so a diff of last digits alone is noise).

    python tests/apps/golden/regen.py
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # tests/, for golden_cases

from golden_cases import CASES, dump, produce, sweep_case_table  # noqa: E402

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    for name in CASES:
        (HERE / f"{name}.json").write_text(dump(produce(name)))
        print("wrote", name)
    (HERE / "sweep_case3.txt").write_text(sweep_case_table())
