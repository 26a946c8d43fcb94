"""The batch YAML: jobs with per-job overrides over batch-wide defaults.

Example::

    output: out/line-100          # optional, relative to the current folder; the CLI's -o wins
    defaults: {planner: layered-connect, seed: 0, autopilot: ardupilot, standoff: 5.0}
    jobs:
      - site: ../sites/line-220kv.yaml            # a whole site
      - site: ../sites/line-100.yaml              # or a slice of a line's towers
        towers: 1-40                              # 1-based, inclusive
        name: line-100-part1
        seed: 3
        sorties: auto                             # battery-sized sorties (docs/sorties.md)

Site paths are relative to the batch file; ``output`` is relative to the folder the
command runs in, like ``-o`` (so a batch file in the repository does not write into it).
"""

from __future__ import annotations

import os
import re
from collections import Counter
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from gcs_planner.config import load_site
from gcs_planner.config.schema import Where, parse_value, read_yaml, reject_unknown
from gcs_planner.errors import ConfigError
from gcs_planner.escape import has_unsafe
from gcs_planner.input_file import check_input_file
from gcs_planner.outdir import MARKER, check_job_name
from gcs_planner.config.planner_section import choose_planner

OVERRIDES = {"planner": str, "seed": int, "autopilot": str, "standoff": float, "fly_sim": bool,
              "report": bool, "speedup": float, "sorties": str}
#: the range-table rule of each override (gcs_planner.config.rules), when not BatchJob.<key>
OVERRIDE_RULES = {"standoff": "InspectionParams.standoff"}
_NAME_RE = re.compile(r"^[A-Za-z0-9._-]+$")
#: longest job name (a folder name; the file systems' limit is 255 bytes, and names are
#: shown in tables and progress lines)
MAX_NAME_CHARS = 100
#: names the batch folder's own files take: a job of that name would be overwritten
#: by them (or overwrite them)
RESERVED_NAMES = frozenset({"index.html", "summary.csv", "summary.json", "plotly.min.js", MARKER})


@dataclass(frozen=True)
class BatchJob:
    """One job: a site file, optionally a slice of its towers, and its overrides."""

    name: str
    site: str  #: absolute path of the site YAML
    towers: tuple[int, int] | None = None  #: 1-based inclusive slice of the towers
    planner: str | None = None  #: None: the site's own planner
    seed: int = 0
    autopilot: str = "ardupilot"
    standoff: float | None = None  #: m; None: the site's own
    fly_sim: bool = False  #: also fly the mission on the built-in simulated vehicle
    report: bool = True  #: write report.html into the job's folder
    speedup: float = 30.0  #: simulated-vehicle speed-up for ``fly_sim``
    sorties: str = "off"  #: "auto": split into battery-sized sorties (plan --sorties)
    #: ``batch --vehicle``: a vehicle profile, read on the client (a cluster needs no shared disk)
    vehicle: Any = None
    wind: Any = None  #: ``batch --wind``: a WindSpec over each site's


@dataclass(frozen=True)
class BatchSpec:
    """A validated batch file."""

    source: str
    jobs: tuple[BatchJob, ...]
    output: str | None = None  #: as written: relative to the current folder


def load_batch(path: str | Path) -> BatchSpec:
    """Read and validate a batch YAML file (ConfigError names file and key)."""
    path = Path(path)
    src = str(path)
    raw = read_yaml(path)  # the input guard, duplicate keys refused, PyYAML errors in one line
    if not isinstance(raw, dict):
        raise ConfigError(src, None, "expected a mapping with a 'jobs' list")
    _check_keys(src, "", raw, {"jobs", "defaults", "output"})
    defaults_raw = raw.get("defaults") or {}
    if isinstance(defaults_raw, dict):  # a typo here applied nothing to every job, silently
        _check_keys(src, "defaults", defaults_raw, set(OVERRIDES))
    defaults = _overrides(src, "defaults", defaults_raw)
    jobs_raw = raw.get("jobs")
    if not isinstance(jobs_raw, list) or not jobs_raw:
        raise ConfigError(src, "jobs", "expected a non-empty list of jobs")
    resolved: dict[str, Path] = {}  # 40 000 jobs of one site: one realpath
    jobs = tuple(_job(src, path.parent, i, j, defaults, resolved) for i, j in enumerate(jobs_raw))
    _check_unique_names(src, jobs)
    output = raw.get("output")
    if output is not None and not isinstance(output, str):
        raise ConfigError(src, "output", "expected a folder path string")
    return BatchSpec(source=src, jobs=jobs, output=output or None)


def _check_keys(src: str, where: str, raw: dict, allowed: set[str]) -> None:
    reject_unknown(raw, sorted(allowed), Where(src, where))


def _check_unique_names(src: str, jobs: tuple[BatchJob, ...]) -> None:
    """One folder per job: names unique, also ignoring case (one folder on macOS and
    Windows). Counted once, not per job (40 000 jobs took 35 s of list.count)."""
    counts = Counter(j.name.lower() for j in jobs)
    dupes = sorted({j.name for j in jobs if counts[j.name.lower()] > 1})
    if dupes:
        shown = ", ".join(dupes[:10]) + (f" and {len(dupes) - 10} more" if len(dupes) > 10 else "")
        raise ConfigError(src, "jobs", f"job names must be unique (ignoring case); repeated: {shown}")


def _overrides(src: str, where: str, raw: Any) -> dict[str, Any]:
    """Validate a mapping of per-job overrides (also used for ``defaults``).

    Values go through the site schema's parser and range table (NaN, inf, negative
    seeds, a standoff out of range are refused the same way in every file kind).
    """
    if not isinstance(raw, dict):
        raise ConfigError(src, where, "expected a mapping")
    out: dict[str, Any] = {}
    for key, value in raw.items():
        if key not in OVERRIDES:
            continue
        kind = OVERRIDES[key]
        out[key] = parse_value(kind, value, Where(src, f"{where}.{key}"), OVERRIDE_RULES.get(key, f"BatchJob.{key}"))
    if "planner" in out:
        choose_planner(out["planner"], None, Where(src, f"{where}.planner"))
    if "sorties" in out and out["sorties"] not in ("auto", "off"):
        raise ConfigError(src, f"{where}.sorties", f"expected auto or off, got {out['sorties']!r}")
    return out


def _job(src: str, base: Path, i: int, raw: Any, defaults: dict[str, Any],
         resolved: dict[str, Path] | None = None) -> BatchJob:
    where = f"jobs[{i}]"
    if not isinstance(raw, dict):
        raise ConfigError(src, where, "expected a mapping with a 'site' key")
    _check_keys(src, where, raw, {"site", "line", "towers", "name"} | set(OVERRIDES))
    site = raw.get("site", raw.get("line"))
    if not isinstance(site, str) or not site.strip() or has_unsafe(site):  # a NUL: ValueError in realpath
        raise ConfigError(src, f"{where}.site", f"expected the path of a site YAML file, got {site!r:.60}")
    resolved = {} if resolved is None else resolved
    site_path = resolved.get(site)
    if site_path is None:
        site_path = resolved[site] = (base / site).resolve()
    towers = _slice(src, f"{where}.towers", raw.get("towers"))
    name = raw["name"] if "name" in raw else site_path.stem + (f"-t{towers[0]}-{towers[1]}" if towers else "")
    check_job_name(src, f"{where}.name", name)
    if not _NAME_RE.match(name) or len(name) > MAX_NAME_CHARS:
        raise ConfigError(src, f"{where}.name", f"expected a folder-safe name of at most {MAX_NAME_CHARS} "
                          f"letters, digits, . _ - (got {len(name)} characters)"
                          if len(name) > MAX_NAME_CHARS and _NAME_RE.match(name) else
                          "expected a folder-safe name (letters, digits, . _ -)")
    if name.lower() in RESERVED_NAMES or name.startswith("-"):
        raise ConfigError(src, f"{where}.name", f"{name!r} is taken by the batch folder's own files "
                          f"({', '.join(sorted(RESERVED_NAMES))}) or starts with '-', expected another name")
    values = {**defaults, **_overrides(src, where, raw)}
    return BatchJob(name=name, site=str(site_path), towers=towers, **values)


def _slice(src: str, key: str, raw: Any) -> tuple[int, int] | None:
    """Parse ``"1-40"``, ``[1, 40]`` or ``7`` into a 1-based inclusive range."""
    if raw is None:
        return None
    if isinstance(raw, int) and not isinstance(raw, bool):
        lo = hi = raw
    elif isinstance(raw, str) and re.fullmatch(r"\s*\d+\s*-\s*\d+\s*", raw):
        lo, hi = (int(v) for v in raw.split("-"))
    elif isinstance(raw, list) and len(raw) == 2 and all(isinstance(v, int) for v in raw):
        lo, hi = raw
    else:
        raise ConfigError(src, key, f"expected a tower range like '1-40', got {raw!r}")
    if lo < 1 or hi < lo:
        raise ConfigError(src, key, f"expected 1 <= first <= last, got {lo}-{hi}")
    return (lo, hi)


def check_sites(spec: BatchSpec) -> None:
    """Every job's site is a readable, valid site whose towers hold the job's slice.

    Bad input is exit 2 before anything is written (a missing site, a folder, a FIFO,
    the batch file itself, a slice past the line's end ended as failed jobs, exit 3,
    with summary files written). Each site is loaded once, however many jobs share it.
    """
    towers: dict[str, int] = {}
    batch_file = os.path.realpath(spec.source)
    for i, job in enumerate(spec.jobs):
        where = f"jobs[{i}].site"
        if job.site not in towers:
            if os.path.realpath(job.site) == batch_file:
                raise ConfigError(spec.source, where, "is the batch file itself, expected a site file")
            check_input_file(job.site, lambda reason, w=where, s=job.site: ConfigError(
                spec.source, w, f"{s}: {reason}"))
            try:
                towers[job.site] = len(load_site(job.site).towers)
            except ConfigError as exc:
                raise ConfigError(spec.source, where, str(exc)) from None
        if job.towers is not None and job.towers[1] > towers[job.site]:
            raise ConfigError(spec.source, f"jobs[{i}].towers",
                              f"slice {job.towers[0]}-{job.towers[1]} is past the last tower of "
                              f"{Path(job.site).name} ({towers[job.site]})")


def job_fields() -> tuple[str, ...]:
    """Names of the BatchJob fields (for summaries)."""
    return tuple(f.name for f in fields(BatchJob))


def with_overrides(spec: BatchSpec, **values: Any) -> BatchSpec:
    """The spec with the given job fields set on every job (CLI flags over the file)."""
    return replace(spec, jobs=tuple(replace(j, **values) for j in spec.jobs)) if values else spec


@dataclass(frozen=True)
class JobResult:
    """The outcome of one job, as the summary reports it."""

    name: str
    status: str  #: "ok", "failed" or "skipped" (already complete)
    site: str
    towers: int = 0
    viewpoints: int = 0
    dropped: int = 0
    legs: int = 0
    length_m: float = 0.0
    flight_time_s: float = 0.0
    min_clearance_m: float | None = None
    min_clearance_to: str = ""  #: what the lowest clearance is to: "ground", "tower steel", ...
    warnings: str = ""  #: the plan's capacity, battery and dropped-photo warnings, "; " between
    planning_time_s: float = 0.0
    flight: str = ""  #: "", or the simulated flight's outcome with --fly-sim
    cross_track_rms_m: float | None = None
    photos_taken: int | None = None
    sorties: str = ""  #: ``sorties: auto``: "N sorties, worst margin M%" (sorties.csv has each)
    photos_planned: int | None = None  #: with --fly-sim: photos the flown mission planned
    flown_s: float | None = None  #: with --fly-sim: the flight's duration (vehicle time)
    #: the plan's photos judged: "usable N / M, GSD a-b mm/px, K occluded" (summary.json)
    photo_quality: str = ""
    photos_usable: int | None = None  #: with --fly-sim: photos judged usable as flown
    error: str = ""
    files: dict[str, bytes] = field(default_factory=dict, repr=False, compare=False)

    def summary_row(self) -> dict:
        """The summary fields (no file contents)."""
        row = asdict(self)
        row.pop("files")
        return row
