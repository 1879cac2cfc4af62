"""wmr: slip-compensating motion control for differential-drive robots, from Python.

The same core as the ``wmr`` command line, the FMU and the CAN gateway (one Rust library):

- :func:`simulate` runs one law on a scenario: its figures (the same keys and values as
  ``wmr compare --json``), its status and its time series as NumPy arrays;
- :func:`compare` runs several laws: the document ``wmr compare --json`` prints;
- :func:`load_scenario` reads a scenario file into a plain dict (``base`` resolved) that
  :func:`simulate` accepts, so a notebook edits scenarios without files;
- :class:`Controller` and :class:`Plant` step the law and the robot one control period at a
  time, for a plant or a controller of your own;
- :mod:`wmr.campaign` runs Monte Carlo campaigns, in-process or on a Dask cluster.

Every simulation runs natively with the GIL released.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Optional, Sequence, Union

import numpy as np

from . import _wmr
from ._wmr import (
    LAWS,
    ESTIMATE_FIELDS,
    MEASUREMENT_FIELDS,
    SENSOR_FIELDS,
    TARGET_FIELDS,
    CampaignError,
    ControlError,
    Controller,
    Plant,
    ScenarioError,
)

__all__ = [
    "LAWS",
    "ESTIMATE_FIELDS",
    "MEASUREMENT_FIELDS",
    "SENSOR_FIELDS",
    "TARGET_FIELDS",
    "CampaignError",
    "ControlError",
    "Controller",
    "Plant",
    "ScenarioError",
    "SimulationResult",
    "campaign",
    "compare",
    "load_scenario",
    "simulate",
]

ScenarioLike = Union[None, str, "os.PathLike[str]", Mapping[str, Any]]


def load_scenario(path: Union[str, "os.PathLike[str]"]) -> Dict[str, Any]:
    """Reads a scenario file (TOML) into a plain dict, its ``base`` chain resolved.

    The dict is checked as the simulator checks a file; edit it and hand it to
    :func:`simulate`, :class:`Controller` or :class:`Plant`. Raises :class:`ScenarioError`
    (a ``ValueError``) whose message and ``field`` attribute name the field at fault.
    """
    return _wmr._load_scenario(os.fspath(path))


def _apply_overrides(
    scenario: ScenarioLike, overrides: Optional[Mapping[str, Any]]
) -> ScenarioLike:
    """The scenario as a dict with ``overrides`` (dotted keys: ``"laws.ch4.rho"``) set."""
    if not overrides:
        return scenario
    if scenario is None:
        table = _wmr._builtin_scenario()
    elif isinstance(scenario, Mapping):
        table = copy.deepcopy(dict(scenario))
    else:
        table = load_scenario(scenario)
    for key, value in overrides.items():
        if not isinstance(key, str) or not key:
            raise TypeError(f"`overrides`: keys are dotted field names, got {key!r}")
        node = table
        parts = key.split(".")
        for i, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                err = ScenarioError(
                    f"`{'.'.join(parts[: i + 1])}` is not a table: cannot set `{key}`"
                )
                err.field = key
                err.path = "<overrides>"
                raise err
            node = child
        node[parts[-1]] = value
    return table


@dataclass(frozen=True)
class SimulationResult:
    """One law's run on one scenario.

    Attributes:
        scenario: the scenario's name.
        law: the law's name.
        figures: the law's report as ``wmr compare --json`` prints it (status, figures of
            merit, ablation), the same keys and values bit for bit.
        status: ``"completed"`` or ``"diverged"``.
        divergence: why and when the run diverged (``{"t_s", "reason": {...}}``), or None.
        series: the time series, one float64 NumPy array per column of the simulator's CSV
            (``t_s``, ``x_m``, ``tau_r_nm``, …; NaN where the CSV cell is empty).
    """

    scenario: str
    law: str
    figures: Dict[str, Any]
    series: Dict[str, np.ndarray] = field(repr=False)

    @property
    def status(self) -> str:
        return str(self.figures["status"])

    @property
    def divergence(self) -> Optional[Dict[str, Any]]:
        d = self.figures.get("divergence")
        return dict(d) if d is not None else None

    @property
    def columns(self) -> Sequence[str]:
        """The time series' names, in the CSV's order."""
        return tuple(self.series)

    def __getitem__(self, column: str) -> np.ndarray:
        return self.series[column]

    def to_pandas(self) -> "Any":
        """The time series as a pandas DataFrame, one column per CSV column."""
        import pandas as pd

        return pd.DataFrame(self.series)


def _series(columns: Sequence[Any]) -> Dict[str, np.ndarray]:
    out: Dict[str, np.ndarray] = {}
    for name, data in columns:
        array = np.frombuffer(data, dtype="<f8")
        array.flags.writeable = False
        out[str(name)] = array
    return out


def simulate(
    scenario: ScenarioLike = None,
    law: Optional[str] = None,
    overrides: Optional[Mapping[str, Any]] = None,
) -> SimulationResult:
    """Runs ``law`` on ``scenario`` as ``wmr simulate`` does (plus the ablation run that
    ``wmr compare`` reports), natively with the GIL released.

    Args:
        scenario: a scenario file's path, a dict (from :func:`load_scenario`), or None for
            the built-in circle.
        law: one of :data:`LAWS`; None for the scenario's ``default_law``.
        overrides: fields to set before running, by dotted name
            (``{"laws.ch4.rho": 0.5, "duration_s": 10.0}``).

    Raises:
        ScenarioError: the scenario cannot be run (``field`` names the field at fault).
        ValueError: an unknown law.
    """
    source = _apply_overrides(scenario, overrides)
    laws = None if law is None else [law]
    doc = _wmr._run(source, laws)
    (name,) = doc["laws"].keys()
    return SimulationResult(
        scenario=doc["scenario"],
        law=name,
        figures=doc["laws"][name],
        series=_series(doc["series"][name]),
    )


def compare(
    scenario: ScenarioLike = None,
    laws: Optional[Sequence[str]] = None,
    overrides: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Any]:
    """Runs several laws on one scenario: the document ``wmr compare --json`` prints,
    ``{"scenario": name, "laws": {law: report}}``, bit for bit.

    ``laws`` defaults to all of :data:`LAWS`; ``scenario`` and ``overrides`` as in
    :func:`simulate`.
    """
    if isinstance(laws, str):
        raise TypeError("`laws`: a sequence of law names, not a str")
    source = _apply_overrides(scenario, overrides)
    names = list(LAWS) if laws is None else [str(law) for law in laws]
    doc = _wmr._run(source, names)
    return {"scenario": doc["scenario"], "laws": doc["laws"]}


from . import campaign  # noqa: E402  (wmr.campaign.run, after the names it uses)
