"""JSON for summaries and metadata."""

from __future__ import annotations

import json

import numpy as np


def json_dumps(obj) -> str:
    """JSON with NumPy types converted (used for summaries and metadata)."""

    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
        raise TypeError(f"not JSON serializable: {type(o)}")

    return json.dumps(obj, default=default, indent=2, sort_keys=False)
