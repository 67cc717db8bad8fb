"""Every notebook runs top to bottom, and its own asserts check its headline numbers (the README's
figures, with the tolerances of the tests that assert the same figures)."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


# the least number of assert statements in each notebook's code cells: a notebook that prints
# its numbers without asserting them runs "successfully" whatever they are
MIN_ASSERTS = {
    "01_time_optimal_swing_up": 8,
    "02_closed_loop": 9,
    "03_planar_passive_first_joint": 20,
    "04_nmpc": 3,
    "05_brakes_and_obstacles": 12,
    "06_beyond_rigid_chains": 8,
}


def _asserts(nb) -> int:
    return sum(
        line.lstrip().startswith("assert ")
        for c in nb.cells
        if c.cell_type == "code"
        for line in c.source.splitlines()
    )


def test_every_notebook_asserts_its_headline_numbers():
    """Each notebook has at least MIN_ASSERTS[name] assert statements (counted in its code cells,
    exactly: no tolerance), and a notebook with them removed is caught."""
    assert sorted(MIN_ASSERTS) == [p.stem for p in NOTEBOOKS]
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        assert _asserts(nb) >= MIN_ASSERTS[path.stem], (path.stem, _asserts(nb))
        for c in nb.cells:
            if c.cell_type == "code":
                c.source = "\n".join(
                    line for line in c.source.splitlines() if not line.lstrip().startswith("assert ")
                )
        assert _asserts(nb) == 0 < MIN_ASSERTS[path.stem]


@pytest.mark.slow
@pytest.mark.parametrize(
    "path",
    # each notebook its own xdist group (tests/conftest.py): independent kernels, spread over the workers
    [pytest.param(p, marks=pytest.mark.xdist_group(f"notebook-{p.stem}")) for p in NOTEBOOKS],
    ids=[p.stem for p in NOTEBOOKS],
)
def test_notebook_executes(path):
    nb = nbformat.read(path, as_version=4)
    NotebookClient(
        nb, timeout=1200, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    ).execute()
    errors = [
        o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"
    ]
    assert not errors
