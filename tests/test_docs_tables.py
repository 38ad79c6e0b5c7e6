"""docs/validation.md's validation table is what ``skidsteer validate`` prints today.

The page quotes the table of the main command; a change of the physics or the numerics that
moves a figure must move the page with it, or this test fails. The table is parsed from
the page itself: the block of rows under the header line that ``validate.format_table``
writes, compared cell for cell with the table computed now (every variant, the P3-AT
preset, the same code path as the CLI's ``validate``).
"""

from pathlib import Path

import pytest

import skidsteer as ss
from skidsteer.workflows import validate

ROOT = Path(__file__).resolve().parents[1]


def _table_block(text: str, header: str) -> list[str]:
    lines = text.splitlines()
    i = lines.index(header)
    block = []
    for line in lines[i:]:
        if not line.startswith("|"):
            break
        block.append(line)
    return block


def test_the_validation_table_is_validates_output():
    # the MuJoCo column reads "not run" without the optional backend (README's test command
    # installs it: pip install ".[test,mujoco,dask]")
    pytest.importorskip("mujoco")
    now = validate.format_table(validate.validation_rows(ss.pioneer3at())).splitlines()
    header = now[0]
    page = _table_block((ROOT / "docs" / "validation.md").read_text(encoding="utf-8"), header)
    rows_now = [line for line in now if line.startswith("|")]
    assert len(page) == len(rows_now) > 2
    for got, want in zip(page, rows_now):
        assert got == want, f"docs/validation.md row differs from validate's output:\n{got}\n{want}"
