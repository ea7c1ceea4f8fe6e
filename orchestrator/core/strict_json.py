"""The JSON files of a result: strict JSON, whose every number is finite.

Python's ``json`` writes ``NaN`` and ``Infinity``, which are not JSON (a browser, ``jq`` or
another language refuses the file). Every result's JSON goes through :func:`write_json`: a
non-finite number becomes ``null``, numpy's scalars and arrays Python's numbers and lists.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np


def finite(value):
    """``value`` for strict JSON: numpy numbers as Python's, NaN and infinities as ``None``,
    tuples and arrays as lists, keys as text; other objects (a path) as their text."""
    if isinstance(value, dict):
        return {str(k): finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [finite(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value if value is None or isinstance(value, str) else str(value)


def write_json(path: Path, data, indent: int = 2) -> None:
    """Write ``data`` to ``path`` as strict JSON (:func:`finite`), with a final newline."""
    Path(path).write_text(json.dumps(finite(data), indent=indent, allow_nan=False) + "\n")
