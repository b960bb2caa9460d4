"""What a campaign is: its flights with their settings, its lidar files, its report settings.

A campaign comes from a folder (every flight log and lidar file found under it) or from a
YAML file that lists them with per-flight overrides::

    name: Site A, summer 2024
    folder: data              # where relative paths point; default: the YAML file's folder
    setup: ground             # campaign defaults for every flight ...
    system: ek30              # preset name or system file
    rate: 20                  # filter rate [Hz]; default: the log's fastest ground stream
    site: {name: Site A, x_axis_azimuth_deg: 90}
    lidar: [lidar/*.sta]      # default: every lidar file found under the folder
    report: {coverage: 0.8, band: 10, title: Site A, speed_bin_width: 2, min_windows: 18}
    flights:                  # default: every flight log found under the folder
      - flights/*.mcap        # a path or glob
      - log: special/2024-06-14.mcap
        setup: airborne       # ... and per-flight overrides
        system: kitepower-v3
        site: {x_axis_azimuth_deg: 95}
        lidar: [lidar/other.sta]   # explicit lidar files: no pairing by time
      - log: broken/2024-06-20.mcap
        skip: kite damaged, log incomplete

Precedence: a per-flight key wins over a command-line option (``--setup``, ``--system``,
``--rate``), which wins over the file's top-level key, which wins over the default.
Unknown keys are an error. Angles are in degrees where the key says so (``_deg``).
"""

from __future__ import annotations

import dataclasses
import math
import os
import posixpath
import re
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..exceptions import ConfigurationError
from . import storage

__all__ = [
    "Campaign",
    "FlightSpec",
    "ReportSettings",
    "discover",
    "load_campaign",
]

#: Folder names never searched for inputs (caches; hidden folders and folders holding a
#: ``campaign.json``, i.e. a campaign's output, are skipped too).
SKIP_DIRS: frozenset[str] = frozenset({"__pycache__", "node_modules"})
#: Suffixes a flight log may have; a file with one of them that no reader recognises is a
#: flight that fails (and is reported), not a file that is silently ignored.
LOG_SUFFIXES: tuple[str, ...] = (".mcap", ".csv")
#: Bytes sniffed to detect a file's format. [bytes]
SNIFF_BYTES: int = 65536
SETUPS: tuple[str, ...] = ("auto", "ground", "airborne", "gps")
WINCH_MODES: tuple[str, ...] = ("auto", "torque", "reel-speed")

_TOP_KEYS = {"name", "folder", "setup", "system", "rate", "smooth", "winch_mode", "format",
             "site", "lidar", "report", "flights"}
_FLIGHT_KEYS = {"log", "name", "setup", "system", "rate", "smooth", "winch_mode", "format",
                "site", "lidar", "skip"}
_SITE_KEYS = {"name", "latitude", "longitude", "elevation", "x_axis_azimuth_deg",
              "anemometer_height"}
#: Version of the per-flight tables a worker stores (an Assessment since report v2); part
#: of every flight's content key, so results stored in an older layout are recomputed.
ASSESSMENT_TABLES: int = 2
_REPORT_KEYS = {"coverage", "band", "height_offset", "lidar_format", "title",
                "speed_bin_width", "min_windows", "heights"}


@dataclass(frozen=True)
class FlightSpec:
    """One flight of a campaign and the settings it is estimated with.

    Parameters
    ----------
    name : str
        Unique name, also the partition ``flight=<name>`` of the results dataset.
    log : str
        Path or fsspec URL of the log (file, or folder of Kitepower cycle CSVs).
    setup : {"auto", "ground", "airborne", "gps"}
        Sensor setup; ``auto`` (default): the richest the log has sensors for (as
        :func:`kitewind.estimate`).
    system : str, optional
        System preset name or path/URL of a system file; default the log's own.
    site : dict
        Site fields replacing the log's (``name``, ``latitude`` and ``longitude`` [deg],
        ``elevation`` [m], ``x_axis_azimuth`` [rad], ``anemometer_height`` [m]).
    rate : float, optional
        Filter rate. [Hz]
    smooth : bool
        Run the RTS smoother.
    winch_mode : {"auto", "torque", "reel-speed"}
        Winch model of the estimator.
    log_format : str, optional
        Force the log format (see ``kitewind.data_formats.FORMATS``).
    lidar : tuple of str, optional
        Lidar files given explicitly for this flight; ``None`` pairs by time overlap.
    skip : str, optional
        Reason the flight is excluded (status ``skipped``, never estimated).
    """

    name: str
    log: str
    setup: str = "auto"
    system: str | None = None
    site: dict[str, Any] = field(default_factory=dict)
    rate: float | None = None
    smooth: bool = True
    winch_mode: str = "auto"
    log_format: str | None = None
    lidar: tuple[str, ...] | None = None
    skip: str | None = None

    def settings(self) -> dict[str, Any]:
        """The settings that change the estimate (JSON-able; part of the content key)."""
        return {"setup": self.setup, "system": self.system, "site": dict(self.site),
                "rate": self.rate, "smooth": self.smooth, "winch_mode": self.winch_mode,
                "format": self.log_format}


@dataclass(frozen=True)
class ReportSettings:
    """Settings of the pooled comparison and the campaign report.

    Parameters
    ----------
    coverage : float
        Minimum share of a ten-minute window with converged estimates. [-]
    band : float
        Half-width of the height band around each lidar height. [m]
    height_offset : float
        Added to every lidar file's heights (installation offset). [m]
    lidar_format : str, optional
        Force the lidar format (see ``kitewind.data_formats.LIDAR_FORMATS``).
    title : str, optional
        Report title; default from the campaign name.
    speed_bin_width : float
        Width of the lidar wind-speed bins of the KPI-by-speed table. [m/s]
    min_windows : int
        Valid ten-minute windows (of all flights) an RP18 grade needs; fewer give
        "insufficient data" (``kitewind report --min-windows``).
    heights : tuple of float, optional
        Analysis heights of a campaign without lidar files (with them: the lidar's);
        default: a grid over each flight's swept range. [m]
    """

    coverage: float = 0.8
    band: float = 10.0
    height_offset: float = 0.0
    lidar_format: str | None = None
    title: str | None = None
    speed_bin_width: float = 2.0
    min_windows: int = 18
    heights: tuple[float, ...] | None = None

    def comparison_settings(self):  # noqa: ANN201 - reports type, imported lazily
        """The :class:`~kitewind.reports.comparison.ComparisonSettings` of each flight."""
        from ..reports.comparison import ComparisonSettings

        return ComparisonSettings(coverage_threshold=self.coverage, height_band=self.band,
                                  min_windows=self.min_windows, heights=self.heights)

    def key_settings(self) -> dict[str, Any]:
        """What changes a flight's stored assessment (part of the content key)."""
        return {"coverage": self.coverage, "band": self.band,
                "height_offset": self.height_offset, "lidar_format": self.lidar_format,
                "heights": list(self.heights) if self.heights else None,
                "tables": ASSESSMENT_TABLES}

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Campaign:
    """Flights, lidar files and report settings of one campaign.

    Attributes
    ----------
    name : str
        Campaign name (report title default).
    source : str
        The folder or YAML file the campaign was read from.
    root : str
        Folder relative paths were resolved against.
    flights : tuple of FlightSpec
    lidar : tuple of str
        Lidar files (paths or URLs) to pair with flights by time.
    ignored : tuple of str
        Files found under the folder that are neither a flight log nor a lidar file.
    report : ReportSettings
    """

    name: str
    source: str
    root: str
    flights: tuple[FlightSpec, ...]
    lidar: tuple[str, ...] = ()
    ignored: tuple[str, ...] = ()
    report: ReportSettings = field(default_factory=ReportSettings)


# ----------------------------------------------------------------------------------------
# detection of what a file is


def _head(fs: Any, path: str) -> bytes:
    with fs.open(path, "rb") as handle:
        return handle.read(SNIFF_BYTES)


def _classify_local(path: Path) -> tuple[bool, bool]:
    """(is a flight log, is a lidar file) of a local file."""
    from ..data_formats import detect_format, detect_lidar_format
    from ..exceptions import KitewindError

    lidar_kind = detect_lidar_format(path)
    try:
        detect_format(path)
        log = True
    except KitewindError:
        log = path.suffix.lower() in LOG_SUFFIXES and lidar_kind is None
    return log, lidar_kind is not None


def classify(url: str) -> tuple[bool, bool]:
    """Whether the file at ``url`` is a flight log and whether it is a lidar file.

    A file can be both (a flight-log CSV carrying WINDCUBE columns). A file with a log
    suffix (``.mcap``, ``.csv``) that no reader recognises counts as a flight log, so that
    a broken log is reported as a failed flight rather than silently ignored.
    """
    fs, path = storage._url_to_fs(url)
    if storage._is_local_fs(fs):
        return _classify_local(Path(path))
    suffix = posixpath.splitext(path)[1]
    with tempfile.TemporaryDirectory(prefix="kitewind-sniff-") as tmp:
        local = Path(tmp) / f"head{suffix}"
        local.write_bytes(_head(fs, path))
        return _classify_local(local)


def _kitepower_folder(fs: Any, path: str, files: list[str]) -> bool:
    from ..data_formats.kitepower import looks_like_kitepower

    csvs = [f for f in files if f.lower().endswith(".csv")]
    hits = 0
    for name in csvs:
        first = _head(fs, posixpath.join(path, name)).split(b"\n", 1)[0]
        if looks_like_kitepower(first.decode("utf-8", errors="replace")):
            hits += 1
            if hits >= 2:
                return True
    return False


def discover(folder: str | os.PathLike[str], *, exclude: tuple[str, ...] = ()
             ) -> tuple[list[str], list[str], list[str]]:
    """Flight logs, lidar files and ignored files under ``folder`` (recursively, sorted).

    A folder holding two or more Kitepower cycle CSVs is one flight. Hidden files and
    folders, ``__pycache__`` and the campaign's own output folders are not searched.

    Parameters
    ----------
    folder : path or URL
    exclude : tuple of str
        Locations (canonical URLs) not to search, e.g. the campaign's output folder.

    Raises
    ------
    FileNotFoundError
        If ``folder`` does not exist.
    ConfigurationError
        If it is not a folder.
    """
    url = storage.canonical(folder)
    fs, root = storage._url_to_fs(url)
    if not fs.exists(root):
        raise FileNotFoundError(2, "No such file or directory", url)
    if not fs.isdir(root):
        raise ConfigurationError(f"{url}: not a folder or a campaign YAML file")
    excluded = {storage._url_to_fs(e)[1].rstrip("/") for e in exclude}
    logs: list[str] = []
    lidar: list[str] = []
    ignored: list[str] = []

    def walk(path: str) -> None:
        entries = sorted(fs.ls(path, detail=True), key=lambda e: e["name"])
        files = [posixpath.basename(e["name"].rstrip("/")) for e in entries
                 if e["type"] != "directory"]
        dirs = [e["name"].rstrip("/") for e in entries if e["type"] == "directory"]
        if path != root and _kitepower_folder(fs, path, files):
            logs.append(_to_url(fs, path))
            return
        for name in files:
            if name.startswith("."):
                continue
            full = posixpath.join(path, name)
            u = _to_url(fs, full)
            is_log, is_lidar = classify(u)
            if is_log:
                logs.append(u)
            if is_lidar:
                lidar.append(u)
            if not (is_log or is_lidar):
                ignored.append(u)
        for d in dirs:
            base = posixpath.basename(d)
            if base.startswith(".") or base in SKIP_DIRS or d in excluded:
                continue
            if fs.exists(posixpath.join(d, "campaign.json")):  # another campaign's output
                continue
            walk(d)

    walk(root)
    return logs, lidar, ignored


def _to_url(fs: Any, path: str) -> str:
    if storage._is_local_fs(fs):
        return os.path.abspath(path)
    return fs.unstrip_protocol(path)


# ----------------------------------------------------------------------------------------
# names


def _sanitise(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-.") or "flight"


def flight_names(logs: list[str], root: str) -> list[str]:
    """Unique, file-system-safe names: the log's stem, with its folders when stems repeat."""
    rel = [storage.relative(u, root) for u in logs]
    stems = [_sanitise(posixpath.splitext(posixpath.basename(r.rstrip("/")))[0]) for r in rel]
    names = []
    for r, stem in zip(rel, stems, strict=True):
        if stems.count(stem) > 1:
            stem = _sanitise(posixpath.splitext(r)[0].replace("/", "_"))
        names.append(stem)
    seen: dict[str, int] = {}
    out = []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}-{seen[n]}")
    return out


# ----------------------------------------------------------------------------------------
# YAML


def _check(keys: set[str], allowed: set[str], where: str) -> None:
    bad = sorted(keys - allowed)
    if bad:
        raise ConfigurationError(f"{where}: unknown key(s) {bad}; known: {sorted(allowed)}")


def _number(value: Any, where: str, *, positive: bool = False) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{where}: expected a number, got {value!r}") from None
    if not math.isfinite(out) or (positive and out <= 0):
        raise ConfigurationError(f"{where}: expected a {'positive' if positive else 'finite'} "
                                 f"number, got {value!r}")
    return out


def _site(data: Any, where: str) -> dict[str, Any]:
    """Site overrides in SI units and radians (Site field names)."""
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigurationError(f"{where}: site must be a mapping")
    _check(set(data), _SITE_KEYS, where)
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key == "name":
            out["name"] = str(value)
        elif key == "x_axis_azimuth_deg":
            out["x_axis_azimuth"] = math.radians(_number(value, f"{where}.{key}"))
        elif key == "anemometer_height" and value is None:
            out[key] = None
        else:
            out[key] = _number(value, f"{where}.{key}")
    return out


def _choice(value: Any, choices: tuple[str, ...], where: str) -> str:
    if value not in choices:
        raise ConfigurationError(f"{where}: {value!r} is not one of {', '.join(choices)}")
    return str(value)


def _resolve(fs: Any, root: str, text: str) -> list[str]:
    """Paths/URLs of ``text`` (relative to ``root``; globs expanded, sorted)."""
    if "://" in text:
        fs2, path = storage._url_to_fs(text)
    else:
        fs2 = fs
        path = text if posixpath.isabs(text) or os.path.isabs(text) else posixpath.join(
            root, text)
    if any(c in path for c in "*?["):
        hits = sorted(fs2.glob(path))
        return [_to_url(fs2, h) for h in hits]
    return [_to_url(fs2, path)]


def _system(value: Any, fs: Any, root: str, where: str) -> str | None:
    from ..data_formats.systems import list_presets

    if value is None:
        return None
    text = str(value)
    if text in list_presets():
        return text
    hits = _resolve(fs, root, text)
    if len(hits) != 1 or not storage._url_to_fs(hits[0])[0].exists(
            storage._url_to_fs(hits[0])[1]):
        raise ConfigurationError(f"{where}: no system preset or file {text!r}; presets: "
                                 f"{', '.join(list_presets())}")
    return hits[0]


def _options(data: Mapping[str, Any], where: str, fs: Any, root: str) -> dict[str, Any]:
    """Estimator options present in a mapping, checked."""
    out: dict[str, Any] = {}
    if "setup" in data:
        out["setup"] = _choice(data["setup"], SETUPS, f"{where}: setup")
    if "system" in data:
        out["system"] = _system(data["system"], fs, root, f"{where}: system")
    if "rate" in data:
        out["rate"] = None if data["rate"] is None else _number(data["rate"], f"{where}: rate",
                                                                positive=True)
    if "smooth" in data:
        if not isinstance(data["smooth"], bool):
            raise ConfigurationError(f"{where}: smooth must be true or false")
        out["smooth"] = data["smooth"]
    if "winch_mode" in data:
        out["winch_mode"] = _choice(data["winch_mode"], WINCH_MODES, f"{where}: winch_mode")
    if "format" in data:
        from ..data_formats import FORMATS

        out["log_format"] = None if data["format"] is None else _choice(
            data["format"], FORMATS, f"{where}: format")
    return out


def _report(data: Any, where: str) -> ReportSettings:
    if data is None:
        return ReportSettings()
    if not isinstance(data, Mapping):
        raise ConfigurationError(f"{where}: report must be a mapping")
    _check(set(data), _REPORT_KEYS, where)
    kw: dict[str, Any] = {}
    if "coverage" in data:
        kw["coverage"] = _number(data["coverage"], f"{where}.coverage")
        if not 0 <= kw["coverage"] <= 1:
            raise ConfigurationError(f"{where}.coverage must be in [0, 1]")
    for key in ("band", "speed_bin_width"):
        if key in data:
            kw[key] = _number(data[key], f"{where}.{key}", positive=True)
    if "min_windows" in data:
        value = data["min_windows"]
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ConfigurationError(f"{where}.min_windows must be a whole number >= 1, "
                                     f"got {value!r}")
        kw["min_windows"] = value
    if data.get("heights") is not None:
        values = data["heights"] if isinstance(data["heights"], list) else [data["heights"]]
        kw["heights"] = tuple(sorted(_number(v, f"{where}.heights", positive=True)
                                     for v in values))
    if "height_offset" in data:
        kw["height_offset"] = _number(data["height_offset"], f"{where}.height_offset")
    if "lidar_format" in data and data["lidar_format"] is not None:
        from ..data_formats import LIDAR_FORMATS

        kw["lidar_format"] = _choice(data["lidar_format"], LIDAR_FORMATS,
                                     f"{where}.lidar_format")
    if data.get("title") is not None:
        kw["title"] = str(data["title"])
    return ReportSettings(**kw)


def load_campaign(source: str | os.PathLike[str], *, setup: str | None = None,
                  system: str | None = None, rate: float | None = None,
                  min_windows: int | None = None,
                  exclude: tuple[str, ...] = ()) -> Campaign:
    """Read a campaign from a folder or a YAML file.

    Parameters
    ----------
    source : path or URL
        A folder (every flight log and lidar file under it) or a campaign YAML file.
    setup, system, rate : optional
        Command-line defaults: they replace the YAML file's top-level keys, and per-flight
        keys replace them. ``rate`` [Hz].
    min_windows : int, optional
        Replaces the report's ``min_windows`` (command line ``--min-windows``).
    exclude : tuple of str
        Locations not to search (the output folder when it lies inside ``source``).

    Returns
    -------
    Campaign

    Raises
    ------
    ConfigurationError
        On unknown keys, bad values, a listed file that does not exist or a campaign
        without flights.
    FileNotFoundError
        If ``source`` does not exist.
    """
    url = storage.canonical(source)
    fs, path = storage._url_to_fs(url)
    if not fs.exists(path):
        raise FileNotFoundError(2, "No such file or directory", url)
    cli = {k: v for k, v in (("setup", setup), ("system", system), ("rate", rate))
           if v is not None}
    if cli.get("setup") is not None:
        _choice(cli["setup"], SETUPS, "--setup")
    if min_windows is not None and min_windows < 1:
        raise ConfigurationError(f"--min-windows must be >= 1, got {min_windows}")
    if fs.isdir(path):
        campaign = _from_folder(url, cli, exclude)
    else:
        if not path.lower().endswith((".yaml", ".yml")):
            raise ConfigurationError(f"{url}: give a folder or a campaign .yaml file")
        try:
            data = yaml.safe_load(fs.cat_file(path).decode("utf-8"))
        except (UnicodeDecodeError, yaml.YAMLError) as exc:
            raise ConfigurationError(f"{url}: cannot read campaign file: {exc}") from None
        if not isinstance(data, Mapping):
            raise ConfigurationError(f"{url}: a campaign file holds a mapping")
        campaign = _from_yaml(url, data, cli, exclude)
    if min_windows is not None:
        report = dataclasses.replace(campaign.report, min_windows=int(min_windows))
        campaign = dataclasses.replace(campaign, report=report)
    return campaign


def _from_folder(url: str, cli: dict[str, Any], exclude: tuple[str, ...]) -> Campaign:
    fs, root = storage._url_to_fs(url)
    logs, lidar, ignored = discover(url, exclude=exclude)
    base = _options(cli, "command line", fs, os.getcwd() if storage.is_local(url) else root)
    flights = tuple(FlightSpec(name=n, log=u, **base)
                    for n, u in zip(flight_names(logs, url), logs, strict=True))
    if not flights:
        raise ConfigurationError(f"{url}: no flight log found (looked for MCAP, kitewind CSV "
                                 "and Kitepower CSV files and folders)")
    return Campaign(name=posixpath.basename(root.rstrip("/")) or "campaign", source=url,
                    root=url, flights=flights, lidar=tuple(lidar), ignored=tuple(ignored))


def _from_yaml(url: str, data: Mapping[str, Any], cli: dict[str, Any],
               exclude: tuple[str, ...]) -> Campaign:
    _check(set(data), _TOP_KEYS, url)
    fs, path = storage._url_to_fs(url)
    yaml_dir = posixpath.dirname(path)
    root = yaml_dir
    if data.get("folder") is not None:
        root = _resolve(fs, yaml_dir, str(data["folder"]))[0]
        root = storage._url_to_fs(root)[1]
    root_url = _to_url(fs, root)
    top = _options(data, url, fs, root)
    top.update(_options(cli, "command line", fs, os.getcwd() if storage._is_local_fs(fs)
                        else root))
    site = _site(data.get("site"), f"{url}: site")
    report = _report(data.get("report"), f"{url}: report")
    need_discovery = data.get("flights") is None or data.get("lidar") is None
    found_logs, found_lidar, ignored = (discover(root_url, exclude=exclude)
                                        if need_discovery else ([], [], []))
    # lidar files
    if data.get("lidar") is None:
        lidar = found_lidar
    else:
        items = data["lidar"]
        if not isinstance(items, list):
            raise ConfigurationError(f"{url}: lidar must be a list of paths or globs")
        lidar = []
        for item in items:
            hits = _resolve(fs, root, str(item))
            _must_exist(hits, str(item), f"{url}: lidar")
            lidar.extend(h for h in hits if h not in lidar)
    # flights
    entries: list[tuple[str, dict[str, Any]]] = []
    if data.get("flights") is None:
        entries = [(u, {}) for u in found_logs]
    else:
        items = data["flights"]
        if not isinstance(items, list):
            raise ConfigurationError(f"{url}: flights must be a list")
        for i, item in enumerate(items):
            where = f"{url}: flights[{i}]"
            if isinstance(item, str):
                item = {"log": item}
            if not isinstance(item, Mapping) or "log" not in item:
                raise ConfigurationError(f"{where}: a flight is a path or a mapping with 'log'")
            _check(set(item), _FLIGHT_KEYS, where)
            hits = _resolve(fs, root, str(item["log"]))
            _must_exist(hits, str(item["log"]), where)
            if "name" in item and len(hits) > 1:
                raise ConfigurationError(f"{where}: 'name' given for a glob of {len(hits)} logs")
            entries.extend((h, {**item, "_where": where}) for h in hits)
    unnamed = [u for u, item in entries if "name" not in item]
    auto = iter(flight_names(unnamed, root_url))
    names = [_sanitise(str(item["name"])) if "name" in item else next(auto)
             for _, item in entries]
    flights = []
    for (log, item), name in zip(entries, names, strict=True):
        where = item.pop("_where", url)
        opts = dict(top)
        opts.update(_options(item, where, fs, root))
        fsite = {**site, **_site(item.get("site"), f"{where}: site")}
        explicit = None
        if item.get("lidar") is not None:
            if not isinstance(item["lidar"], list):
                raise ConfigurationError(f"{where}: lidar must be a list of paths or globs")
            explicit_list: list[str] = []
            for entry in item["lidar"]:
                hits = _resolve(fs, root, str(entry))
                _must_exist(hits, str(entry), f"{where}: lidar")
                explicit_list.extend(hits)
            explicit = tuple(explicit_list)
            lidar.extend(h for h in explicit if h not in lidar)
        skip = item.get("skip")
        if skip is True:
            skip = "excluded in the campaign file"
        elif skip in (False, None):
            skip = None
        else:
            skip = str(skip)
        flights.append(FlightSpec(name=name, log=log, site=fsite, lidar=explicit, skip=skip,
                                  **opts))
    if not flights:
        raise ConfigurationError(f"{url}: the campaign has no flights")
    dupes = sorted({f.name for f in flights if [g.name for g in flights].count(f.name) > 1})
    if dupes:
        raise ConfigurationError(f"{url}: flight names not unique: {', '.join(dupes)}")
    name = str(data.get("name") or posixpath.splitext(posixpath.basename(path))[0])
    return Campaign(name=name, source=url, root=root_url, flights=tuple(flights),
                    lidar=tuple(lidar), ignored=tuple(ignored), report=report)


def _must_exist(hits: list[str], text: str, where: str) -> None:
    if not hits:
        raise ConfigurationError(f"{where}: no file matches {text!r}")
    for h in hits:
        fs, p = storage._url_to_fs(h)
        if not fs.exists(p):
            raise ConfigurationError(f"{where}: {h} does not exist")
