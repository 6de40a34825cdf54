"""Observations to and from a Parquet dataset: one file per match, read back one partition per
match with the match as the index (known divisions). Paths are local or any fsspec URL
(``s3://...``, ``gcs://...``) that the client and every worker can reach."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Union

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


def _filesystem(path: PathLike) -> tuple[Any, str]:
    import fsspec

    fs, root = fsspec.core.url_to_fs(os.fspath(path))
    return fs, str(root).rstrip("/")


def write_observations(frames: pd.DataFrame, path: PathLike) -> list[str]:
    """Write the observations `frames` (pandas, the layout of :mod:`planecam.dask`) as a Parquet
    dataset in the directory `path` (local, or an fsspec URL): one file per match
    (``part-000000.parquet``, ... in the order of the sorted match names), its rows sorted by
    frame (stably: the rows of a frame keep their order), the match's name in the file's
    metadata. Returns the files' paths.

    Raises :class:`InvalidInputError` for a bad layout (naming the column), or when `path`
    already holds files of a dataset (``part-*.parquet``)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    df = check_frame(frames)[list(COLUMNS)]
    fs, root = _filesystem(path)
    if fs.glob(f"{root}/part-*.parquet"):
        raise InvalidInputError(f"{path} already holds a dataset (part-*.parquet)", "path")
    fs.makedirs(root, exist_ok=True)
    schema = _schema()
    files = []
    for i, (match, group) in enumerate(df.groupby("match", sort=True)):
        group = group.sort_values("frame", kind="stable")
        table = pa.Table.from_pandas(group, schema=schema, preserve_index=False)
        table = table.replace_schema_metadata({MATCH_KEY: str(match).encode()})
        file = f"{root}/{FILE_PATTERN.format(i)}"
        with fs.open(file, "wb") as f:
            pq.write_table(table, f)
        files.append(file)
    return files


def _to_pandas(table: pa.Table) -> pd.DataFrame:
    import pyarrow as pa

    dtype = pd.StringDtype("pyarrow")
    return table.to_pandas(types_mapper={pa.string(): dtype, pa.large_string(): dtype}.get)


def _read_match(file: str, fs: Any) -> pd.DataFrame:
    """One file of :func:`write_observations` as a pandas frame indexed by match (a task)."""
    import pyarrow.parquet as pq

    with fs.open(file, "rb") as f:
        table = pq.read_table(f, schema=_schema())
    return _to_pandas(table).set_index("match")


def _match_of(file: str, fs: Any) -> str | None:
    import pyarrow.parquet as pq

    with fs.open(file, "rb") as f:
        meta = pq.read_schema(f).metadata or {}
    name = meta.get(MATCH_KEY)
    return None if name is None else bytes(name).decode()


def read_observations(path: PathLike) -> dd.DataFrame:
    """The observations of the Parquet dataset at `path` (local, or an fsspec URL every worker
    can read) as a Dask DataFrame.

    A dataset written by :func:`write_observations` comes back one partition per match with
    ``match`` as the index and known divisions, so :func:`estimate_frames` runs on it without
    a shuffle (the client reads each file's footer to learn its match). Any other Parquet
    dataset of the layout (a directory or a file) is read with
    :func:`dask.dataframe.read_parquet`; :func:`estimate_frames` then shuffles it by match."""
    import dask.dataframe as dd

    fs, root = _filesystem(path)
    files = sorted(fs.glob(f"{root}/part-*.parquet")) if fs.isdir(root) else []
    matches = [_match_of(f, fs) for f in files]
    names = [m for m in matches if m is not None]
    if not files or len(names) < len(files) or names != sorted(set(names)):
        ddf = dd.read_parquet(os.fspath(path))
        return ddf.astype({c: pd.StringDtype("pyarrow") for c in STRING_COLUMNS})
    return dd.from_map(
        _read_match,
        files,
        args=(fs,),
        meta=_to_pandas(_schema().empty_table()).set_index("match"),
        divisions=[*names, names[-1]],
        label="read-observations",
        enforce_metadata=False,
    )
