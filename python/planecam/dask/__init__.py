"""Per-frame cameras of many frames on Dask, from a Parquet dataset of observations.

An optional extra (``pip install planecam[dask]``: Dask's DataFrame, distributed, pyarrow);
``import planecam`` never imports it. The serial reference :func:`estimate_frames_serial` and
:func:`frames_to_observations` need pandas only; Dask and pyarrow are imported when
:func:`estimate_frames`, :func:`read_observations` or :func:`write_observations` run.

>>> import planecam.dask as pcd
>>> from dask.distributed import Client, LocalCluster                 # doctest: +SKIP
>>> client = Client(LocalCluster(n_workers=2, host="127.0.0.1"))      # doctest: +SKIP
>>> pcd.write_observations(pcd.simulate_observations(4, 2000), "obs")  # doctest: +SKIP
>>> cams = pcd.estimate_frames(pcd.read_observations("obs")).compute()  # doctest: +SKIP

The layout of observations
--------------------------
One row per observed pixel:

============== ======= ===================================================================
column         dtype   meaning
============== ======= ===================================================================
match          str     the match (or any sequence of frames); the unit of partitioning
frame          int64   the frame within the match
element        str     a template element's name (``"Side line top"``) or a point's id
kind           str     ``"point"``, ``"line"``, ``"circle"`` or ``"off_plane"``
x, y           float64 point: its plane coordinates; line: the segment's first end;
                       circle: its centre; off_plane: its x, y
x2, y2         float64 line: the segment's second end; NaN otherwise
z, z2          float64 off_plane: its z; line off the plane (a goal post): its ends' z;
                       NaN otherwise (a point may also have z = 0)
radius         float64 circle: its radius; NaN otherwise
u, v           float64 the observed pixel (origin at the centre of the top-left pixel, u
                       right, v down)
image_width,   int64   the image size in pixels, the same on every row of a frame
image_height
============== ======= ===================================================================

``match`` may be the index instead of a column (as :func:`read_observations` gives). A point
is one row; a line or circle is as many rows as pixels observed on it, each repeating the
element's geometry (the same on all of them). Coordinates are in the plane's frame (the pitch:
:func:`planecam.pitch.soccer_pitch`, metres, z = height along x cross y, so z < 0 above
SoccerNet's pitch); x and y and u and v in any consistent unit.

Within a frame the rows are put in a canonical order (kind, element, u, v) before solving, so
the result depends on the set of rows only, not on how they were stored, partitioned or
shuffled. A frame's rows must lie in one partition: :func:`estimate_frames` makes sure every
match does (a dataset from :func:`write_observations` is one file, and one partition, per
match; any other input is shuffled on ``match``).

Lines, circles and points off the plane map to the arguments ``lines=[(segment, pixels)]``,
``circles=[(centre, radius, pixels)]`` and ``off_plane=(X, pixels)`` of
:func:`planecam.estimate`.

The per-frame camera table
--------------------------
One row per frame (:data:`RESULT_COLUMNS`): ``match``, ``frame``; ``status`` (``"ok"`` or the
error's class name, e.g. ``"InvalidInputError"``, ``"DegenerateError"``) and ``message`` (the
error's message, or the estimate's warnings joined by ``"; "``); ``f``, ``alpha``, the
principal point ``cx``, ``cy``, the distortion ``k1``, ``k2``, ``k3``, ``p1``, ``p2``, the
rotation vector ``rx``, ``ry``, ``rz`` and translation ``tx``, ``ty``, ``tz`` (X_cam = R X +
t), the camera centre ``cx_m``, ``cy_m``, ``cz_m`` (-R^T t, in the plane's frame), ``f_std``
(the std of f), ``reprojection_error`` (px RMS), ``iterations`` (Int64) and ``converged``
(boolean); NaN (and <NA>) on a failed row.

The per-shot camera table
-------------------------
:func:`calibrate_shots` (and its serial reference :func:`calibrate_shots_serial`): each
match's frames split into shots by :func:`planecam.split_shots` and each shot solved by
:func:`planecam.calibrate_sequence` (one camera centre, principal point and lens per shot).
One row per frame (:data:`SHOT_RESULT_COLUMNS`): the per-frame table's camera columns, plus
``shot`` (its number within the match) and ``frame_rms``; ``status`` ``"ok"``, ``"flagged"``
(left out of its shot's fit: a cut, a replay, wrong annotations) or the error's class name.
"""

from ._dask import by_match, calibrate_shots, estimate_frames, partitioned_by_match
from ._frames import estimate_frames_serial, estimate_partition, frames_to_observations
from ._io import read_observations, write_observations
from ._layout import COLUMNS, KINDS, RESULT_COLUMNS, check_layout, result_meta
from ._shots import (
    SHOT_RESULT_COLUMNS,
    calibrate_shots_partition,
    calibrate_shots_serial,
    observations_of_frames,
    shot_result_meta,
)
from ._simulate import simulate_observations

__all__ = [
    "COLUMNS",
    "KINDS",
    "RESULT_COLUMNS",
    "SHOT_RESULT_COLUMNS",
    "by_match",
    "calibrate_shots",
    "calibrate_shots_partition",
    "calibrate_shots_serial",
    "check_layout",
    "estimate_frames",
    "estimate_frames_serial",
    "estimate_partition",
    "frames_to_observations",
    "observations_of_frames",
    "partitioned_by_match",
    "read_observations",
    "result_meta",
    "shot_result_meta",
    "simulate_observations",
    "write_observations",
]
