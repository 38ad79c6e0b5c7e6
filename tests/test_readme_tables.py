"""README's validation table is what ``skidsteer validate`` prints today.

README quotes the table of its main command; a change of the physics or the numerics that
moves a figure must move README with it, or this test fails. The table is parsed from
README.md itself: the block of rows under the header line that ``validate.format_table``
writes, compared cell for cell with the table computed now (every variant, the P3-AT
preset, the same code path as the CLI's ``validate``).
"""

from pathlib import Path

import pytest

import skidsteer as ss
from skidsteer import validate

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


def test_readme_validation_table_is_validates_output():
    # the MuJoCo column reads "not run" without the optional backend (README's test command
    # installs it: pip install ".[test,mujoco,dask]")
    pytest.importorskip("mujoco")
    now = validate.format_table(validate.validation_rows(ss.pioneer3at())).splitlines()
    header = now[0]
    readme = _table_block((ROOT / "README.md").read_text(encoding="utf-8"), header)
    rows_now = [line for line in now if line.startswith("|")]
    assert len(readme) == len(rows_now) > 2
    for got, want in zip(readme, rows_now):
        assert got == want, f"README row differs from validate's output:\n{got}\n{want}"
