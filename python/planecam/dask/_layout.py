"""The Parquet layout of observations and of the per-frame camera table, and their checks.

Only pandas and numpy here: the serial path needs no Dask.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from .._errors import InvalidInputError, InvalidTypeError

KINDS = ("point", "line", "circle", "off_plane")
"""The values of the ``kind`` column."""

STRING_COLUMNS = ("match", "element", "kind")
INTEGER_COLUMNS = ("frame", "image_width", "image_height")
FLOAT_COLUMNS = ("x", "y", "x2", "y2", "z", "z2", "radius", "u", "v")

COLUMNS: dict[str, str] = {
    "match": "str",
    "frame": "int64",
    "element": "str",
    "kind": "str",
    "x": "float64",
    "y": "float64",
    "x2": "float64",
    "y2": "float64",
    "z": "float64",
    "z2": "float64",
    "radius": "float64",
    "u": "float64",
    "v": "float64",
    "image_width": "int64",
    "image_height": "int64",
}
"""The observation columns, in order, and their dtypes (``str``: any pandas string dtype or
object of Python strings)."""

RESULT_FLOAT_COLUMNS = (
    "f",
    "alpha",
    "cx",
    "cy",
    "k1",
    "k2",
    "k3",
    "p1",
    "p2",
    "rx",
    "ry",
    "rz",
    "tx",
    "ty",
    "tz",
    "cx_m",
    "cy_m",
    "cz_m",
    "f_std",
    "reprojection_error",
)
RESULT_COLUMNS = (
    "match",
    "frame",
    "status",
    "message",
    *RESULT_FLOAT_COLUMNS,
    "iterations",
    "converged",
)
"""The per-frame camera table's columns, in order."""

STRING_DTYPE = pd.StringDtype()
"""The dtype of the table's string columns (pandas' nullable string), the same in the serial and
the Dask result."""


def result_meta() -> pd.DataFrame:
    """The empty per-frame camera table with its dtypes (Dask's ``meta``)."""
    cols: dict[str, Any] = {
        "match": pd.Series([], dtype=STRING_DTYPE),
        "frame": pd.Series([], dtype=np.int64),
        "status": pd.Series([], dtype=STRING_DTYPE),
        "message": pd.Series([], dtype=STRING_DTYPE),
    }
    for c in RESULT_FLOAT_COLUMNS:
        cols[c] = pd.Series([], dtype=np.float64)
    cols["iterations"] = pd.Series([], dtype="Int64")
    cols["converged"] = pd.Series([], dtype="boolean")
    return pd.DataFrame(cols)


def _is_string(dtype: Any, values: pd.Series | None) -> bool:
    if isinstance(dtype, pd.StringDtype):
        return True
    if pd.api.types.is_object_dtype(dtype):
        # Object columns of Dask's meta are empty: only the values of a pandas frame are read.
        return values is None or bool(values.map(lambda s: isinstance(s, str)).all())
    return False


def check_layout(dtypes: pd.Series, frame: pd.DataFrame | None = None) -> None:
    """Raise :class:`InvalidInputError` (``argument`` the column's name) unless `dtypes` (a
    frame's ``.dtypes``, ``match`` possibly as the index) has every column of :data:`COLUMNS`
    with its kind of dtype; `frame` gives the values of object columns to check."""
    for name, want in COLUMNS.items():
        if name not in dtypes.index:
            raise InvalidInputError(
                f"the observations have no column {name!r} ({want}); the layout's columns are "
                + ", ".join(COLUMNS),
                name,
            )
        dtype = dtypes[name]
        values = None if frame is None else frame[name]
        if name in STRING_COLUMNS:
            ok = _is_string(dtype, values)
        elif name in INTEGER_COLUMNS:
            ok = pd.api.types.is_integer_dtype(dtype) and not pd.api.types.is_bool_dtype(dtype)
            ok = ok and not isinstance(dtype, pd.api.extensions.ExtensionDtype)
        else:
            ok = pd.api.types.is_float_dtype(dtype) and dtype == np.float64
        if not ok:
            raise InvalidTypeError(f"column {name!r} must be {want}, got dtype {dtype}", name)


def dtypes_of(df: pd.DataFrame) -> pd.Series:
    """The dtypes of `df` with a ``match`` index counted as a column."""
    dtypes = df.dtypes
    if df.index.name == "match" and "match" not in df.columns:
        dtypes = pd.concat([pd.Series({"match": df.index.dtype}), dtypes])
    return dtypes


def with_match_column(df: pd.DataFrame) -> pd.DataFrame:
    """`df` with a ``match`` index moved back to a column."""
    if df.index.name == "match" and "match" not in df.columns:
        return df.reset_index()
    return df


def check_frame(df: pd.DataFrame) -> pd.DataFrame:
    """`df`'s layout checked (values of object columns included); ``match`` as a column."""
    df = with_match_column(df)
    check_layout(df.dtypes, df)
    return df
