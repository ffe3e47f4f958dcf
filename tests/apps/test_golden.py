"""Outputs of the bundled runs are exactly the stored ones (timings and absolute paths left out): a refactor that
changes a number, a key or a table fails here. Regenerate with tests/golden/regen.py only for intended changes."""

from pathlib import Path

import pytest
from golden_cases import CASES, produce, sweep_case_table

GOLDEN = Path(__file__).parent / "golden"


@pytest.mark.parametrize("name", sorted(CASES))
def test_output_is_the_stored_one(name):
    assert produce(name) == (GOLDEN / f"{name}.txt").read_text()


def test_sweep_case_table_is_the_stored_one():
    assert sweep_case_table() == (GOLDEN / "sweep_case3.txt").read_text()
