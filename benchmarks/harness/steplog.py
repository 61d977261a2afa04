"""A run's step log as CSV text: the bytes of pandas' ``log.to_csv(index=False,
float_format="%.9g")`` in about a third of pandas' time, and its gzip file.

pandas formats each value through formatters of its own; this formats each column with the
``%`` operator pandas applies (NaN as the empty field) and hands the rows to :mod:`csv`, the
writer pandas itself uses, with the same dialect (minimal quoting, ``\\n`` lines). A column of
a type it does not know sends the whole log through pandas, so the text is pandas' in every
case (tests/test_steplog.py checks both on frames with NaN, inf, -0, ints, bools and quoted
strings, and on real logs).
"""

from __future__ import annotations

import csv
import gzip
import io
import math

import numpy as np
import pandas as pd

__all__ = ["FLOAT_FORMAT", "GZIP_LEVEL", "step_log_csv", "step_log_gzip"]

#: The step logs' float format -- 9 significant digits (a float32-exact value stays exact).
FLOAT_FORMAT = "%.9g"
#: zlib's own default -- level 9 (gzip's) took 0.2 s of a 1676-step log for 1 % less size.
GZIP_LEVEL = 6


def _strings(column: pd.Series) -> list[str] | None:
    """The column's fields as pandas writes them, or None for a type this does not know."""
    values = column.to_numpy()
    kind = values.dtype.kind
    if kind == "f":
        out = list(map(FLOAT_FORMAT.__mod__, values.tolist()))
        for i in np.flatnonzero(np.isnan(values)).tolist():
            out[i] = ""  # pandas' na_rep
        return out
    if kind in "iu":
        return [str(v) for v in values.tolist()]
    if kind == "b":
        return ["True" if v else "False" for v in values.tolist()]
    if kind != "O":
        return None
    out = []
    for v in values.tolist():
        if v is None or (type(v) is float and math.isnan(v)):
            out.append("")
        elif type(v) is str:
            out.append(v)
        elif type(v) is bool:
            out.append("True" if v else "False")
        else:
            return None  # e.g. a float among strings: pandas formats it, not this
    return out


def step_log_csv(log: pd.DataFrame) -> bytes:
    """``log`` as pandas' ``to_csv(index=False, float_format="%.9g")`` writes it (UTF-8)."""
    columns = [_strings(log[name]) for name in log.columns] if log.columns.is_unique else [None]
    if any(c is None for c in columns) or not all(isinstance(n, str) for n in log.columns):
        return log.to_csv(index=False, float_format=FLOAT_FORMAT).encode()
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(log.columns)
    writer.writerows(zip(*columns, strict=True))
    return buffer.getvalue().encode()


def step_log_gzip(log: pd.DataFrame) -> bytes:
    """:func:`step_log_csv`'s text gzipped, with no time stamp (the same log, the same
    bytes)."""
    return gzip.compress(step_log_csv(log), compresslevel=GZIP_LEVEL, mtime=0)
