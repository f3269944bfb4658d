"""
``reproduction_numbers.json``: the numbers table and every section's data, as JSON.

The file holds the settings of the run, the total seconds, every row of the numbers table
(where, quantity, paper, ours, verdict, why) and, per section, its seconds, its data and the
names of its figures. numpy values become plain JSON; NaN and infinities become null.
"""

import json
import math
from pathlib import Path

import numpy as np

OMITTED = ('chart_object',)
"""Data keys kept for the markdown only (objects, not numbers)."""


def jsonable(value):
    """Return ``value`` as plain JSON data (dicts, lists, floats, ints, bools, str, None)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items() if k not in OMITTED}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, (np.integer, int)) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    return value if isinstance(value, (str, type(None))) else str(value)


def all_rows(sections):
    """Return all table rows of the sections, in order."""
    return [r for s in sections for r in s.rows]


def write_numbers(out, sections, total, settings):
    """Write ``<out>/reproduction_numbers.json``; return its path."""
    numbers = {'settings': jsonable({k: v for k, v in settings.__dict__.items()
                                     if k != 'executor'}), 'total_seconds': total,
               'rows': [r.__dict__ for r in all_rows(sections)],
               'sections': {s.name: {'seconds': s.seconds, 'data': jsonable(s.data),
                                     'figures': [Path(p).name for p in s.figures]}
                            for s in sections}}
    path = Path(out) / 'reproduction_numbers.json'
    path.write_text(json.dumps(numbers, indent=1))
    return path
