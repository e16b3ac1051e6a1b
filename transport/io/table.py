"""Tables as CSV, written atomically: one row per dict, the columns the union of their keys in order."""

from __future__ import annotations

import csv
import io

from .atomic import write_atomic

__all__ = ["write_csv"]


def write_csv(path, rows: list) -> None:
    """Write ``rows`` (dicts) to ``path`` as CSV; a key missing from a row leaves its cell empty."""
    fields = list(dict.fromkeys(k for r in rows for k in r))

    def write(stream):
        text = io.StringIO()
        w = csv.DictWriter(text, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
        stream.write(text.getvalue().encode())

    write_atomic(path, write)
