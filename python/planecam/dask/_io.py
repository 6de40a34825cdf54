"""Observations to and from a Parquet dataset: one file per match, read back one partition per
match with the match as the index (known divisions)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Union

import pandas as pd

from .._errors import InvalidInputError
from ._layout import COLUMNS, STRING_COLUMNS, check_frame

if TYPE_CHECKING:
    import dask.dataframe as dd
    import pyarrow as pa

PathLike = Union[str, "os.PathLike[str]"]

MATCH_KEY = b"planecam.match"
"""The key of the file's Parquet metadata that names its match."""
FILE_PATTERN = "part-{:06d}.parquet"


def _schema() -> pa.Schema:
    import pyarrow as pa

    types = {"str": pa.string(), "int64": pa.int64(), "float64": pa.float64()}
    return pa.schema([(name, types[t]) for name, t in COLUMNS.items()])


def write_observations(frames: pd.DataFrame, path: PathLike) -> list[Path]:
    """Write the observations `frames` (pandas, the layout of :mod:`planecam.dask`) as a Parquet
    dataset in the directory `path`: one file per match (``part-000000.parquet``, ... in the
    order of the sorted match names), its rows sorted by frame (stably: the rows of a frame
    keep their order), the match's name in the file's metadata. Returns the files.

    Raises :class:`InvalidInputError` for a bad layout (naming the column), or when `path`
    already holds files of a dataset (``part-*.parquet``)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    df = check_frame(frames)
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    if any(out.glob("part-*.parquet")):
        raise InvalidInputError(f"{out} already holds a dataset (part-*.parquet)", "path")
    schema = _schema()
    df = df[list(COLUMNS)]
    files = []
    for i, (match, group) in enumerate(df.groupby("match", sort=True)):
        group = group.sort_values("frame", kind="stable")
        table = pa.Table.from_pandas(group, schema=schema, preserve_index=False)
        table = table.replace_schema_metadata({MATCH_KEY: str(match).encode()})
        file = out / FILE_PATTERN.format(i)
        pq.write_table(table, file)
        files.append(file)
    return files


def _to_pandas(table: pa.Table) -> pd.DataFrame:
    import pyarrow as pa

    dtype = pd.StringDtype("pyarrow")
    df = table.to_pandas(types_mapper={pa.string(): dtype, pa.large_string(): dtype}.get)
    return df


def _read_match(file: str) -> pd.DataFrame:
    import pyarrow.parquet as pq

    df = _to_pandas(pq.read_table(file, schema=_schema()))
    return df.set_index("match")


def read_observations(path: PathLike) -> dd.DataFrame:
    """The observations of the Parquet dataset at `path` as a Dask DataFrame.

    A dataset written by :func:`write_observations` comes back one partition per match with
    ``match`` as the index and known divisions, so :func:`estimate_frames` runs on it without
    a shuffle. Any other Parquet dataset of the layout (a directory or a file) is read with
    :func:`dask.dataframe.read_parquet`; :func:`estimate_frames` then shuffles it by match."""
    import dask.dataframe as dd
    import pyarrow.parquet as pq

    root = Path(path)
    files = sorted(root.glob("part-*.parquet")) if root.is_dir() else []
    matches: list[str] = []
    for file in files:
        meta = pq.read_schema(file).metadata or {}
        if MATCH_KEY not in meta:
            break
        matches.append(meta[MATCH_KEY].decode())
    if not files or len(matches) < len(files) or matches != sorted(set(matches)):
        ddf = dd.read_parquet(str(root))
        ddf = ddf.astype({c: pd.StringDtype("pyarrow") for c in STRING_COLUMNS})
        return ddf
    meta_df = _read_match_meta()
    return dd.from_map(
        _read_match,
        [str(f) for f in files],
        meta=meta_df,
        divisions=[*matches, matches[-1]],
        label="read-observations",
        enforce_metadata=False,
    )


def _read_match_meta() -> pd.DataFrame:
    empty = _schema().empty_table()
    return _to_pandas(empty).set_index("match")
