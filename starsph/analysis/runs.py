"""Runs and campaigns as the analysis sees them: folders, swept parameters, units, t_ff.

A *run folder* holds one run ``NAME``: ``NAME_00000.h5 ...``, ``NAME01.ev``,
``NAME_sinks.txt`` and usually ``NAME.yaml``.  A *campaign folder* holds ``campaign.yaml``,
``members.csv`` (a column ``name``, then one column per swept dotted key such as
``problem.mass_to_flux``, values written as YAML scalars) and one run folder ``DIR/NAME/``
per member.  Every run's free-fall time t_ff = sqrt(3 pi / (32 G rho)) comes from the mean
density of the cloud in its own configuration (the resolved YAML stored in its snapshots),
rho = 3 M / (4 pi R^3) (Price & Bate 2008, MNRAS 385, 1820, section 2).
"""
from __future__ import annotations

import csv
import logging
import math
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import yaml

from .. import constants
from ..io.snapshot import SNAPSHOT_SUFFIX, SnapshotError, find_snapshots, load_snapshot

log = logging.getLogger("starsph.analysis")

MYR = 1e6 * constants.year
#: short labels of swept keys in figure labels (anything else shows its last dotted part)
PARAM_LABELS = {
    "problem.mass_to_flux": r"$\mu$",
    "problem.turbulence.seed": "seed",
    "problem.turbulence.virial_ratio": r"$\alpha_{\rm vir}$",
    "problem.turbulence.rms_mach": r"$\mathcal{M}$",
    "problem.mass": r"$M$",
    "problem.radius": r"$R$",
    "problem.n": r"$N$",
    "mhd.enabled": "MHD",
}
#: value shown for a null of these keys (a null mass-to-flux ratio is no field: mu = infinity)
NULL_LABELS = {"problem.mass_to_flux": r"$\infty$"}


class AnalysisError(ValueError):
    """Bad input to the analysis (a folder, a time, a filter); the message names the fix."""


@dataclass(frozen=True)
class SnapshotInfo:
    path: Path
    index: int
    time: float                  # code units


def _lookup(data, dotted: str):
    node = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


@dataclass
class Run:
    """One run: its folder, name, swept parameters (empty outside a campaign) and snapshots."""

    name: str
    directory: Path
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        self.directory = Path(self.directory)

    # -- files
    @cached_property
    def snapshots(self) -> list[SnapshotInfo]:
        """Snapshots sorted by number, with their times (read from each file's header)."""
        out = []
        for path in find_snapshots(self.directory, self.name):
            try:
                snap = load_snapshot(path)
            except SnapshotError as exc:
                log.warning("skipping unreadable snapshot: %s", exc)
                continue
            out.append(SnapshotInfo(path, int(path.stem.rsplit("_", 1)[1]), float(snap.time)))
        if not out:
            raise AnalysisError(f"{self.directory}: no readable snapshots {self.name}_NNNNN"
                                f"{SNAPSHOT_SUFFIX} of run {self.name!r}; run it first "
                                f"('starsph run ... --out {self.directory}')")
        return out

    @property
    def sink_log(self) -> Path:
        return self.directory / f"{self.name}_sinks.txt"

    @property
    def ev_file(self) -> Path:
        return self.directory / f"{self.name}01.ev"

    # -- configuration and units
    @cached_property
    def first(self):
        return load_snapshot(self.snapshots[0].path)

    @property
    def units(self):
        return self.first.units

    @cached_property
    def config(self) -> dict:
        """The run's resolved configuration (stored in its snapshots; else ``NAME.yaml``)."""
        text = self.first.config_yaml
        if not text.strip():
            yaml_path = self.directory / f"{self.name}.yaml"
            text = yaml_path.read_text() if yaml_path.is_file() else ""
        try:
            data = yaml.safe_load(text) if text.strip() else {}
        except yaml.YAMLError as exc:
            raise AnalysisError(f"{self.snapshots[0].path}: cannot read the stored "
                                f"configuration ({exc})") from None
        return data if isinstance(data, dict) else {}

    def _code(self, key, dims):
        from ..config import parse_quantity, to_code
        value = _lookup(self.config, key)
        if value is None:
            return None
        try:
            return to_code(parse_quantity(value, dims, positive=True), self.units, dims)
        except ValueError as exc:
            raise AnalysisError(f"run {self.name}: bad {key} = {value!r} in its configuration "
                                f"({exc})") from None

    @cached_property
    def cloud_mass(self) -> float:
        """M_cloud in code units: ``problem.mass``, else the total mass of the first snapshot."""
        from ..config import MASS
        mass = self._code("problem.mass", MASS)
        if mass is not None:
            return mass
        snap = self.first
        return float(np.sum(snap["m"])) + float(np.sum(snap.sinks.get("m", 0.0)))

    @cached_property
    def cloud_radius(self) -> float | None:
        from ..config import LENGTH
        return self._code("problem.radius", LENGTH)

    @cached_property
    def t_ff(self) -> float | None:
        """Free-fall time of the cloud's mean density, code units (None without a radius)."""
        from ..ics.sphere import free_fall_time
        if self.cloud_radius is None:
            return None
        return free_fall_time(3.0 * self.cloud_mass / (4.0 * math.pi * self.cloud_radius**3))

    @property
    def t_ff_myr(self) -> float | None:
        return None if self.t_ff is None else self.t_ff * self.units.utime / MYR

    def myr(self, t_code):
        return np.asarray(t_code) * self.units.utime / MYR

    def in_tff(self, t_code):
        return None if self.t_ff is None else np.asarray(t_code) / self.t_ff

    # -- labels
    @property
    def label(self) -> str:
        """The swept parameters as 'mu = 5, seed = 2' (the run name outside a campaign)."""
        if not self.params:
            return self.name
        return ", ".join(param_label(k, v) for k, v in self.params.items())

    # -- times
    def snapshot_at(self, spec: "TimeSpec") -> SnapshotInfo:
        """The snapshot nearest to the time ``spec``; an error if it lies past the end."""
        t = spec.code_time(self)
        snaps = self.snapshots
        times = np.array([s.time for s in snaps])
        if spec.last:
            return snaps[-1]
        half_gap = 0.5 * (times[-1] - times[-2]) if len(times) > 1 else 0.0
        if t > times[-1] + max(half_gap, 1e-9 * abs(times[-1])):
            last = snaps[-1]
            raise AnalysisError(
                f"time {spec} is past the end of run {self.name}: its last snapshot "
                f"{last.path.name} is at {self.describe_time(last.time)}; ask for an earlier "
                f"time or 'last'")
        return snaps[int(np.argmin(np.abs(times - t)))]

    def describe_time(self, t_code: float) -> str:
        text = f"{self.myr(t_code):.4g} Myr"
        if self.t_ff is not None:
            text = f"{t_code / self.t_ff:.3g} t_ff = " + text
        return text


def param_label(key: str, value) -> str:
    name = PARAM_LABELS.get(key, key.rsplit(".", 1)[-1])
    if value is None:
        shown = NULL_LABELS.get(key, "none")
    elif isinstance(value, bool):
        shown = "on" if value else "off"
    elif isinstance(value, float):
        shown = f"{value:g}"
    else:
        shown = str(value)
    return f"{name} = {shown}"


# ------------------------------------------------------------------------------------ times
_TIME_RE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z_]*)\s*$")
_TIME_UNITS = {"myr": MYR, "kyr": 1e3 * constants.year, "yr": constants.year, "s": 1.0}


@dataclass(frozen=True)
class TimeSpec:
    """A requested time: in t_ff (a bare number or 'tff'), in Myr/kyr/yr/s, or 'last'."""

    value: float = math.nan
    unit: str = "tff"
    text: str = "last"

    @property
    def last(self) -> bool:
        return self.unit == "last"

    @classmethod
    def parse(cls, text) -> "TimeSpec":
        text = str(text).strip()
        if text.lower() in ("last", "end"):
            return cls(math.nan, "last", "last")
        match = _TIME_RE.match(text)
        unit = match.group(2).lower() if match else ""
        if not match or unit not in ("", "tff", "t_ff", *_TIME_UNITS):
            raise AnalysisError(f"bad time {text!r}: give a number of free-fall times "
                                f"(1.2 or 1.2tff), a time with a unit (0.1Myr, 80kyr) or 'last'")
        value = float(match.group(1))
        if not (math.isfinite(value) and value >= 0):
            raise AnalysisError(f"bad time {text!r}: times must be finite and >= 0")
        return cls(value, "tff" if unit in ("", "tff", "t_ff") else unit, text)

    def code_time(self, run: Run) -> float:
        if self.last:
            return run.snapshots[-1].time
        if self.unit == "tff":
            if run.t_ff is None:
                raise AnalysisError(f"run {run.name} has no cloud radius in its configuration, "
                                    f"so times in t_ff are undefined: give {self.text} in Myr")
            return self.value * run.t_ff
        return self.value * _TIME_UNITS[self.unit] / run.units.utime

    def __str__(self) -> str:
        if self.last:
            return "last"
        shown = {"tff": "t_ff", "myr": "Myr"}.get(self.unit, self.unit)
        return f"{self.value:g} {shown}"


def parse_times(texts) -> list[TimeSpec]:
    """TimeSpecs from strings, each of which may hold a comma-separated list."""
    out = []
    for text in texts:
        out += [TimeSpec.parse(t) for t in str(text).split(",") if t.strip()]
    return out


# ------------------------------------------------------------------------------------ inputs
def _scalar(text: str):
    text = text.strip()
    if text == "":
        return None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def _run_names(directory: Path) -> list[str]:
    pattern = re.compile(rf"^(.+)_\d{{5,}}{re.escape(SNAPSHOT_SUFFIX)}$")
    return sorted({m.group(1) for p in directory.iterdir()
                   if (m := pattern.match(p.name)) and not p.name.startswith(".")})


def read_members(directory) -> list[tuple[str, dict]]:
    """(name, {dotted key: value}) for every row of ``DIR/members.csv``."""
    path = Path(directory) / "members.csv"
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            columns = reader.fieldnames or []
            rows = list(reader)
    except OSError as exc:
        raise AnalysisError(f"{path}: cannot read the campaign's member list ({exc})") from None
    if "name" not in columns:
        raise AnalysisError(f"{path}: no column 'name' (columns: {', '.join(columns) or 'none'})")
    out = []
    for k, row in enumerate(rows, start=2):
        name = (row.get("name") or "").strip()
        if not name or "/" in name or name.startswith("."):
            raise AnalysisError(f"{path}, line {k}: bad member name {name!r}")
        out.append((name, {c: _scalar(row[c] or "") for c in columns if c != "name"}))
    return out


def _matches(value, wanted) -> bool:
    if value is None or wanted is None:
        return value is None and wanted is None
    if isinstance(value, (int, float)) and isinstance(wanted, (int, float)) \
            and not isinstance(value, bool):
        return math.isclose(float(value), float(wanted), rel_tol=1e-9, abs_tol=0.0)
    return str(value) == str(wanted)


def parse_filters(texts) -> list[tuple[str, object]]:
    out = []
    for text in texts:
        key, sep, value = str(text).partition("=")
        if not sep or not key.strip():
            raise AnalysisError(f"bad filter {text!r}: expected KEY=VALUE, "
                                f"e.g. problem.mass_to_flux=5")
        out.append((key.strip(), _scalar(value)))
    return out


def find_runs(path, select=(), name: str | None = None) -> list[Run]:
    """The runs of a run folder or a campaign folder (members filtered by ``select``:
    ``KEY=VALUE`` strings on the columns of members.csv).

    Members without snapshots are skipped with a warning; an error names the input when
    nothing is left to analyse."""
    directory = Path(path)
    if not directory.is_dir():
        raise AnalysisError(f"{directory}: no such folder; give a run folder (with "
                            f"NAME_00000.h5 ...) or a campaign folder (with members.csv)")
    filters = parse_filters(select)
    if (directory / "members.csv").is_file():
        members = read_members(directory)
        if not members:
            raise AnalysisError(f"{directory / 'members.csv'} lists no members")
        columns = list(members[0][1])
        for key, _ in filters:
            if key not in columns and key != "name":
                raise AnalysisError(f"--select {key}: not a column of "
                                    f"{directory / 'members.csv'} (columns: name, "
                                    f"{', '.join(columns)})")
        runs, missing = [], []
        for member, params in members:
            values = {"name": member, **params}
            if not all(_matches(values[k], v) for k, v in filters):
                continue
            run = Run(member, directory / member, params)
            if not (run.directory.is_dir() and find_snapshots(run.directory, member)):
                missing.append(member)
                continue
            runs.append(run)
        if missing:
            log.warning("%s: skipping member(s) without snapshots (not run yet?): %s",
                        directory, ", ".join(missing))
        if not runs:
            what = "match the filters" if filters and not missing else "have snapshots"
            raise AnalysisError(f"{directory}: no campaign member to analyse (none "
                                f"{what}); run the campaign first or change --select")
        return runs
    if filters:
        raise AnalysisError(f"--select needs a campaign folder (with members.csv); "
                            f"{directory} is a run folder")
    names = _run_names(directory)
    if name is not None:
        if name not in names:
            raise AnalysisError(f"{directory}: no snapshots {name}_NNNNN{SNAPSHOT_SUFFIX} "
                                f"(runs here: {', '.join(names) or 'none'})")
        names = [name]
    if not names:
        raise AnalysisError(f"{directory}: no snapshots (NAME_00000{SNAPSHOT_SUFFIX} ...) and "
                            f"no members.csv: give a run folder or a campaign folder")
    if len(names) > 1:
        raise AnalysisError(f"{directory} holds several runs ({', '.join(names)}); choose "
                            f"one with --name")
    return [Run(names[0], directory)]


def default_output_dir(path) -> Path:
    return Path(path) / "analysis"
