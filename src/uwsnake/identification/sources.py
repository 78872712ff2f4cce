"""Any log of a robot as a :class:`MeasuredLog`: a run directory, a CSV, an MCAP, a rosbag2.

:func:`read_log` tells the kinds apart by what the path is (docs/identification.md,
"Input") and hands it to its reader; every reader ends in
:func:`~uwsnake.identification.data.checked_log`, so every log meets the same checks, and
every problem is a :class:`~uwsnake.identification.data.LogError` of one line naming the
file.
"""

from __future__ import annotations

import os
from pathlib import Path

from uwsnake.identification.data import LogError, MeasuredLog, load_log
from uwsnake.identification.rosbag import is_ros_log
from uwsnake.identification.roslog import load_ros_log
from uwsnake.identification.tables import ColumnMap, load_csv_log
from uwsnake.params import SnakeParams

__all__ = ["is_run_directory", "read_log"]


def is_run_directory(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a run directory of uwsnake (or its ``timeseries.csv``).

    Parameters
    ----------
    path : str or PathLike
        A file or directory (need not exist).

    Returns
    -------
    bool
        A directory, or a ``timeseries.csv``, with a ``summary.json`` beside it.
    """
    path = Path(path)
    directory = path.parent if path.name == "timeseries.csv" else path
    return (
        directory.is_dir()
        and (directory / "summary.json").is_file()
        and (path.is_dir() or path.name == "timeseries.csv")
    )


def read_log(
    path: str | os.PathLike,
    *,
    params: SnakeParams | None = None,
    columns: ColumnMap | None = None,
    joint_topic: str | None = None,
    pose_topic: str | None = None,
    min_duration: float = 2.0,
) -> MeasuredLog:
    """Read and check the log at ``path``, whatever wrote it.

    Parameters
    ----------
    path : str or PathLike
        A run directory of uwsnake (or its ``timeseries.csv``), any other CSV file, an
        ``.mcap`` or ``.db3`` file, or a rosbag2 directory.
    params : SnakeParams, optional
        The robot, for a log that does not record it (a CSV, a ROS 2 log; keyword-only, as
        the rest). A run directory records its own.
    columns : ColumnMap, optional
        The columns of a CSV log (default uwsnake's names).
    joint_topic, pose_topic : str, optional
        The topics of a ROS 2 log.
    min_duration : float
        Shortest log accepted [s].

    Returns
    -------
    MeasuredLog
        The log's channels, checked (:func:`~uwsnake.identification.data.checked_log`).

    Raises
    ------
    LogError
        One line naming the file and the problem.
    ImportError
        A ROS 2 log without the optional packages (``pip install 'uwsnake[ros]'``).
    """
    path = Path(path)
    ros = is_ros_log(path)
    for option, value in (("joint_topic", joint_topic), ("pose_topic", pose_topic)):
        if value is not None and not ros:
            raise LogError(
                f"{path}: {option}={value!r} is for a ROS 2 log, and this is not one; valid: "
                "an .mcap or .db3 file or a rosbag2 directory (metadata.yaml)"
            )
    if ros:
        return load_ros_log(
            path,
            params=params,
            joint_topic=joint_topic,
            pose_topic=pose_topic,
            min_duration=min_duration,
        )
    if columns is None and is_run_directory(path):
        return load_log(path, min_duration=min_duration)
    if path.is_file() and path.suffix.lower() in (".csv", ".txt"):
        if params is None:
            raise LogError(
                f"{path}: a CSV log does not record the robot (geometry, mass); give it "
                "(uwsnake identify --base SCENARIO)"
            )
        return load_csv_log(path, params=params, columns=columns, min_duration=min_duration)
    if not path.exists():
        raise LogError(f"{path}: no such file or directory")
    raise LogError(
        f"{path}: not a log; valid: a run directory (summary.json), a .csv file, an .mcap or "
        ".db3 file, or a rosbag2 directory (metadata.yaml)"
    )
