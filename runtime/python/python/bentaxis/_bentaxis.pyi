"""The extension module: the runtime library. Each function takes the command
line's flags (``bentaxis/__init__.py`` writes them from keyword arguments)."""

from typing import Optional, Union

import numpy as np

Table = dict[str, Union[np.ndarray, list[str]]]
RawRun = dict[str, Union[str, Table, None, list[str]]]

def params(path: Optional[str] = None) -> str:
    """The parameter set as the JSON ``bentaxis params`` prints."""

def kinematics(args: list[str]) -> str:
    """The motion ``bentaxis kinematics ARGS`` samples, as its JSON."""

def simulate(args: list[str], out: Optional[str] = None) -> RawRun:
    """One run of ``bentaxis simulate ARGS``, in memory or also written into ``out``."""

def simulate_many(points: list[list[str]]) -> list[Union[RawRun, str]]:
    """Runs of several operating points on every core; a failed point's message in
    its place."""
