"""The per-frame camera table of a Dask DataFrame of observations, by ``map_partitions``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .._errors import InvalidInputError
from .._planecam import DEFAULT_MIN_SHOT_FRAMES
from ._frames import check_options, estimate_partition
from ._layout import check_layout, dtypes_of, result_meta
from ._shots import calibrate_shots_partition, check_shot_options, shot_result_meta

if TYPE_CHECKING:
    import dask.dataframe as dd


def partitioned_by_match(ddf: dd.DataFrame) -> bool:
    """Whether every match of `ddf` lies in one partition: ``match`` is the index and the
    divisions are known and increasing (as :func:`read_observations` gives)."""
    if ddf.index.name != "match" or not ddf.known_divisions:
        return False
    d = list(ddf.divisions)
    return all(a < b for a, b in zip(d[:-2], d[1:-1])) and d[-2] <= d[-1]


def by_match(ddf: dd.DataFrame) -> dd.DataFrame:
    """`ddf` with every match in one partition: as it is when :func:`partitioned_by_match`,
    else shuffled on the ``match`` column (one pass over the data through the network)."""
    if partitioned_by_match(ddf):
        return ddf
    if ddf.index.name == "match" and "match" not in ddf.columns:
        ddf = ddf.reset_index()
    return ddf.shuffle(on="match")


def estimate_frames(ddf: dd.DataFrame, **estimate_options: Any) -> dd.DataFrame:
    """The per-frame camera table of the observations `ddf` (a Dask DataFrame of the layout of
    :mod:`planecam.dask`), lazily: one row per frame, the columns of
    :func:`estimate_frames_serial`, equal to it value for value.

    Each task solves the frames of one partition; a frame's rows must all lie in one partition,
    which holds when every match does (:func:`by_match`: no data moves for a dataset read by
    :func:`read_observations`, else a shuffle on ``match``). `estimate_options` go to every
    :func:`planecam.estimate` call. A frame that fails is a row with its status and NaN, never
    an exception.

    Raises :class:`InvalidInputError` at once (before any task runs) for a missing column or a
    column of the wrong dtype (naming it), and for an option :func:`planecam.estimate` does
    not take or that the observations set."""
    check_layout(dtypes_of(ddf._meta))
    check_options(estimate_options)
    return by_match(ddf).map_partitions(
        estimate_partition,
        dict(estimate_options),
        meta=result_meta(),
        align_dataframes=False,
        enforce_metadata=False,
    )


def calibrate_shots(
    ddf: dd.DataFrame, *, min_frames: int = DEFAULT_MIN_SHOT_FRAMES, **options: Any
) -> dd.DataFrame:
    """The per-shot camera table of the observations `ddf` (a Dask DataFrame of the layout of
    :mod:`planecam.dask`), lazily: each match's frames split into shots and each shot solved
    with its camera centre shared, one row per frame, the columns of
    :func:`calibrate_shots_serial`, equal to it value for value.

    Each task solves the matches of one partition (:func:`by_match` keeps every match whole).
    `min_frames` goes to :func:`planecam.split_shots`, `options` to
    :func:`planecam.calibrate_sequence`. Raises :class:`InvalidInputError` at once for a bad
    layout or an option the table does not take; a frame or a shot that fails is rows with
    their status, never an exception."""
    check_layout(dtypes_of(ddf._meta))
    check_shot_options(options)
    if not isinstance(min_frames, int) or isinstance(min_frames, bool) or min_frames < 1:
        raise InvalidInputError(
            f"min_frames must be an integer >= 1, got {min_frames!r}", "min_frames"
        )
    return by_match(ddf).map_partitions(
        calibrate_shots_partition,
        min_frames,
        dict(options),
        meta=shot_result_meta(),
        align_dataframes=False,
        enforce_metadata=False,
    )
