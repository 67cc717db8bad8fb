"""Numeric CSV tables read with errors that name the file, the row and the column, written once
for the readers of trajectory files (``checking.samples``) and of other tools' files
(``interchange``)."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import InputError


def read_rows(path: Path, what: str) -> list[list[str]]:
    """The non-empty rows of a CSV file (the header first); ``what`` names the file in errors
    ("trajectory file", "RealAIGym file").

    Raises:
        InputError: the file does not exist or has no rows.
    """
    if not path.is_file():
        raise InputError(f"{what} '{path}' does not exist")
    with path.open(newline="") as f:
        rows = [row for row in csv.reader(f) if row]
    if not rows:
        raise InputError(f"{what} '{path}' is empty")
    return rows


def numeric_columns(
    rows: list[list[str]], indices: Sequence[int], labels: Sequence[str], path: Path, what: str
) -> np.ndarray:
    """The values of the columns ``indices`` of the rows after the header, one column each
    (``labels``: their names in errors), every one a finite number.

    Raises:
        InputError: a value that is not a number or not finite (naming its row and column), or
            fewer than 2 rows.
    """
    data = np.empty((len(rows) - 1, len(indices)))
    for r, row in enumerate(rows[1:], start=2):
        for c, (i, label) in enumerate(zip(indices, labels, strict=True)):
            try:
                value = float(row[i])
            except (IndexError, ValueError):
                got = row[i] if i < len(row) else "nothing"
                raise InputError(
                    f"{what} '{path}': row {r}, column '{label}': expected a number, got {got!r}"
                ) from None
            if not math.isfinite(value):
                raise InputError(
                    f"{what} '{path}': row {r}, column '{label}': expected a finite number, got {value}"
                )
            data[r - 2, c] = value
    if len(data) < 2:
        raise InputError(f"{what} '{path}': expected at least 2 sample rows, got {len(data)}")
    return data
