"""bentaxis: noise-source analysis of bent-axis piston pumps, from Python.

The forces a pump's moving parts put on its case, in time and frequency, from the
same runtime as the ``bentaxis`` command line. Every keyword argument is the command
line's flag of the same name (``speed_rpm`` is ``--speed-rpm``), takes what the flag
takes (a number, or an expression string such as ``"1500 + 2000*t"``; ``True`` and
``False`` for the on/off switches) and is refused with the flag's message, as a
``ValueError``. Runs release the GIL.

>>> import bentaxis
>>> run = bentaxis.simulate(speed_rpm=1500, yoke_deg=30, friction=False)
>>> run.summary["mean_flow_lpm"]                       # doctest: +SKIP
132.1
>>> run.timeseries["f_thrust_a3_n"]                    # a numpy array per column
"""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, Optional

import numpy as np

from . import _bentaxis

__all__ = ["Run", "SweepError", "params", "kinematics", "simulate", "sweep"]


def _flags(kwargs: dict) -> list:
    """The command line's flags for keyword arguments, in the order given."""
    args = []
    for key, value in kwargs.items():
        if value is None:
            continue
        flag = "--" + key.replace("_", "-")
        if isinstance(value, bool):
            text = "on" if value else "off"
        elif isinstance(value, float):
            text = repr(value)  # the shortest text that reads back to the same float
        elif isinstance(value, os.PathLike):
            text = os.fspath(value)
        else:
            text = str(value)
        args += [flag, text]
    return args


def _lists_to_arrays(value: Any) -> Any:
    """JSON's lists of numbers as numpy arrays, nested structure kept."""
    if isinstance(value, dict):
        return {k: _lists_to_arrays(v) for k, v in value.items()}
    if isinstance(value, list):
        if value and all(isinstance(x, (int, float)) for x in value):
            return np.asarray(value, dtype=float)
        if value and all(isinstance(x, list) for x in value):
            try:
                return np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                pass
        return [_lists_to_arrays(x) for x in value]
    return value


class Run:
    """One simulated run, as ``bentaxis simulate`` writes it.

    Attributes:
        summary: the dict ``summary.json`` holds.
        timeseries: column name -> numpy array, the columns of ``timeseries.csv``
            (time, the coordinates, every output with its SI unit suffix).
        harmonics: the columns of ``harmonics.csv`` (channel, order, frequency_hz,
            amplitude, phase_rad), one row per column and shaft order.
        contributions: the columns of ``contributions.csv`` (each case channel's
            orders split by source), or None if the run did not split them.
        chosen: what the study chose where it was not told (the run's length and
            rate), one line each.
    """

    def __init__(self, raw: dict):
        self.summary: dict = json.loads(raw["summary"])
        self.timeseries: dict = dict(raw["timeseries"])
        self.harmonics: dict = dict(raw["harmonics"])
        self.contributions: Optional[dict] = (
            None if raw["contributions"] is None else dict(raw["contributions"])
        )
        self.chosen: list = list(raw["chosen"])

    def to_pandas(self):
        """The time series as a pandas DataFrame, indexed by time (pandas needed)."""
        import pandas

        frame = pandas.DataFrame(self.timeseries)
        return frame.set_index("time_s") if "time_s" in frame else frame

    def harmonic(self, channel: str, order: int) -> float:
        """The amplitude of one channel's shaft order (0 is the mean)."""
        for c, k, a in zip(
            self.harmonics["channel"], self.harmonics["order"], self.harmonics["amplitude"]
        ):
            if c == channel and k == order:
                return float(a)
        raise KeyError(f"no order {order} of {channel!r} in the run's harmonics")

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"<bentaxis.Run {s.get('duration_s')} s at {s.get('rate_hz')} samples/s, "
            f"{len(self.timeseries)} columns>"
        )


class SweepError(ValueError):
    """Operating points of a sweep failed; ``runs`` holds every point's Run, or
    None where it failed, in the grid's order."""

    def __init__(self, message: str, runs: list):
        super().__init__(message)
        self.runs = runs


def params(path: Optional[os.PathLike] = None) -> dict:
    """The parameter set of a parameter file, the reference pump's if None: each
    parameter's value in SI by name, as ``bentaxis params`` prints it; members' own
    values, if any, under ``"member"`` as ``{K: {name: value}}``."""
    raw = json.loads(_bentaxis.params(None if path is None else os.fspath(path)))
    out = {name: entry["value"] for name, entry in raw.items()}
    members: dict = {}
    for name, entry in raw.items():
        for k, v in entry.get("members", {}).items():
            members.setdefault(int(k), {})[name] = v
    if members:
        out["member"] = members
    return out


def kinematics(**kwargs) -> dict:
    """The motion of every part along a driven trajectory, as ``bentaxis kinematics
    --format json`` writes it, its series as numpy arrays. Takes that command's
    flags: ``speed_rpm``, ``yoke_deg``, ``duration``, ``rate``, ``params``,
    ``scenario``."""
    return _lists_to_arrays(json.loads(_bentaxis.kinematics(_flags(kwargs))))


def simulate(out: Optional[os.PathLike] = None, **kwargs) -> Run:
    """One run, as ``bentaxis simulate`` makes it, with its flags as keyword
    arguments (``speed_rpm``, ``yoke_deg``, ``duration``, ``rate``, ``params``,
    ``friction``, ``contributions``, ``method``, ``rtol``, ``start``, ``window``,
    ``skip_revolutions``, ``discharge_pa``, ``suction_pa``, ``leakage``,
    ``torque_nm``, ``drive_inertia``, ``yoke_control``, ``scenario``, ...). With
    ``out``, the run directory is written as the command line writes it (``plots``,
    ``report`` and ``format`` then apply); without, nothing is written."""
    raw = _bentaxis.simulate(_flags(kwargs), None if out is None else os.fspath(out))
    return Run(raw)


def _simulate_flags(args: list) -> Run:
    """One run from the command line's flags: what a cluster's worker runs."""
    return Run(_bentaxis.simulate(args, None))


def sweep(
    speed_rpm: Iterable[float],
    yoke_deg: Iterable[float],
    client=None,
    **kwargs,
) -> list:
    """One run per operating point, every combination of ``speed_rpm`` and
    ``yoke_deg``, speeds outermost (the grid ``bentaxis sweep`` runs), each as
    :func:`simulate` makes it with the other keyword arguments. Locally the points
    run on every core; with ``client``, a ``dask.distributed.Client``, they run on
    its cluster's workers, and the runs are the same.

    Raises:
        SweepError: points failed; its ``runs`` holds the others.
    """
    points = [(s, y) for s in speed_rpm for y in yoke_deg]
    if not points:
        raise ValueError("a sweep needs at least one speed and one yoke angle")
    flags = [_flags({**kwargs, "speed_rpm": float(s), "yoke_deg": float(y)}) for s, y in points]
    if client is None:
        raws = _bentaxis.simulate_many(flags)
        results = [r if isinstance(r, str) else Run(r) for r in raws]
    else:
        futures = client.map(_simulate_flags, flags, pure=False)
        results = []
        for f in futures:
            try:
                results.append(f.result())
            except ValueError as e:
                results.append(str(e))
    failed = [
        f"{s} rpm, {y}°: {r}" for (s, y), r in zip(points, results) if isinstance(r, str)
    ]
    runs = [None if isinstance(r, str) else r for r in results]
    if failed:
        raise SweepError(
            f"{len(failed)} of {len(points)} operating points failed:\n  " + "\n  ".join(failed),
            runs,
        )
    return runs
