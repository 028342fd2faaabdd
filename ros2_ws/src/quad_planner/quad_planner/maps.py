"""One way to name a map everywhere: :func:`resolve_map`, and the named splits of :func:`list_maps`.

A map *spec* is a string, one of

* a bundled map name (``default``, ``baffles``, ... : the ``config/maps/*.yaml`` stems);
* ``generated/<split>/<i>``: the ``i``-th generated map (0-based) of a split in
  ``config/map_splits.yaml``, drawn with that file's generator settings and the
  split's ``first_seed + i``;
* ``gen:<seed>``: a map drawn with the generator defaults (:class:`~quad_planner.mapgen.MapGenConfig`)
  and that seed;
* a path to a scenario YAML file (the schema of :func:`~quad_planner.problem.problem_from_dict`).

The planner node's ``map`` parameter, the mission scenarios and the benchmarks all
take these specs.  Splits: ``train`` holds the only maps any algorithm setting may
be tuned on, ``test`` the held-out maps results are reported on (see the YAML).
"""
from __future__ import annotations

import functools
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import yaml

from .mapgen import MapGenConfig, config_from_dict, generate
from .problem import BestKnown, PlanningProblem, ScenarioError, available_maps, load_map, load_scenario, maps_dir

__all__ = ["resolve_map", "list_maps", "available_splits", "load_splits", "splits_path", "Split", "Splits",
           "MAP_SPEC_HELP", "generated_best_known_path", "generated_best_known", "update_generated_best_known"]

#: One-line description of the accepted specs, for parameter descriptions and ``--help``.
MAP_SPEC_HELP = ("bundled map name, generated/<split>/<i> (split maps of config/map_splits.yaml), "
                 "gen:<seed> (generator defaults) or a scenario YAML path")

_GENERATED = re.compile(r"^generated/(?P<split>[^/]+)/(?P<index>-?\d+)$")
_GEN_SEED = re.compile(r"^gen:(?P<seed>-?\d+)$")


@dataclass(frozen=True)
class Split:
    """A named map set: bundled map names plus generated seeds ``first_seed .. first_seed + count - 1``."""

    name: str
    description: str
    bundled: tuple[str, ...]
    first_seed: int
    count: int

    @property
    def seeds(self) -> range:
        return range(self.first_seed, self.first_seed + self.count)

    def specs(self) -> tuple[str, ...]:
        """Map specs of this split: bundled names first, then ``generated/<name>/<i>``."""
        return self.bundled + tuple(f"generated/{self.name}/{i}" for i in range(self.count))


@dataclass(frozen=True)
class Splits:
    """The contents of ``map_splits.yaml``: generator settings and the splits by name."""

    generator: MapGenConfig
    splits: Mapping[str, Split]


def splits_path() -> Path:
    """``config/map_splits.yaml`` beside the bundled maps directory."""
    return maps_dir().parent / "map_splits.yaml"


def _int(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{where}: expected an integer, got {value!r}")
    return value


def load_splits(path: str | os.PathLike | None = None) -> Splits:
    """Read and check a splits file (default :func:`splits_path`).

    Raises ``ValueError`` naming the field for schema errors, unknown bundled
    maps, overlapping seed ranges, or a bundled map in two splits.
    """
    path = Path(path) if path is not None else splits_path()
    with path.open("r", encoding="utf-8") as fh:
        try:
            data = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ValueError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, Mapping) or not isinstance(data.get("splits"), Mapping):
        raise ValueError(f"{path}: expected a mapping with 'splits' (and optionally 'generator')")
    unknown = sorted(set(data) - {"generator", "splits"})
    if unknown:
        raise ValueError(f"{path}: unknown key {unknown[0]!r}; valid keys: generator, splits")
    try:
        generator = config_from_dict(data.get("generator"))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: generator: {exc}") from None
    bundled_names = set(available_maps())
    splits = {}
    for name, body in data["splits"].items():
        where = f"{path}: splits.{name}"
        if not isinstance(body, Mapping):
            raise ValueError(f"{where}: expected a mapping")
        extra = sorted(set(body) - {"description", "bundled", "generated"})
        if extra:
            raise ValueError(f"{where}: unknown key {extra[0]!r}; valid keys: bundled, description, generated")
        bundled = tuple(str(b) for b in (body.get("bundled") or ()))
        missing = [b for b in bundled if b not in bundled_names]
        if missing:
            raise ValueError(f"{where}.bundled: unknown map {missing[0]!r}; valid maps: {', '.join(sorted(bundled_names))}")
        gen = body.get("generated") or {"first_seed": 0, "count": 0}
        if not isinstance(gen, Mapping) or set(gen) != {"first_seed", "count"}:
            raise ValueError(f"{where}.generated: expected {{first_seed: <int>, count: <int>}}, got {gen!r}")
        count = _int(gen["count"], f"{where}.generated.count")
        if count < 0:
            raise ValueError(f"{where}.generated.count: must be >= 0, got {count}")
        splits[str(name)] = Split(str(name), str(body.get("description", "")), bundled,
                                  _int(gen["first_seed"], f"{where}.generated.first_seed"), count)
    names = sorted(splits)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            sa, sb = splits[a].seeds, splits[b].seeds
            if len(sa) and len(sb) and sa.start < sb.stop and sb.start < sa.stop:
                raise ValueError(f"{path}: seed ranges of splits {a!r} ({sa.start}-{sa.stop - 1}) and {b!r} "
                                 f"({sb.start}-{sb.stop - 1}) overlap")
            shared = sorted(set(splits[a].bundled) & set(splits[b].bundled))
            if shared:
                raise ValueError(f"{path}: bundled map {shared[0]!r} is in both splits {a!r} and {b!r}")
    return Splits(generator, splits)


@functools.lru_cache(maxsize=1)
def _default_splits() -> Splits:
    return load_splits()


def available_splits() -> tuple[str, ...]:
    """Names of the splits in ``map_splits.yaml``."""
    return tuple(sorted(_default_splits().splits))


def _split(name: str) -> Split:
    splits = _default_splits().splits
    if name not in splits:
        raise ValueError(f"unknown map split {name!r}; valid splits: {', '.join(sorted(splits))}")
    return splits[name]


def list_maps(split: str) -> tuple[str, ...]:
    """Map specs of a split (bundled names first, then ``generated/<split>/<i>``), for :func:`resolve_map`."""
    return _split(split).specs()


def generated_best_known_path() -> Path:
    """``config/best_known_generated.yaml``: best-known solutions of generated split maps, keyed by spec."""
    return maps_dir().parent / "best_known_generated.yaml"


@functools.lru_cache(maxsize=1)
def _generated_best_known_cached() -> dict:
    return generated_best_known()


def generated_best_known(path: str | os.PathLike | None = None) -> dict[str, BestKnown]:
    """``{spec: BestKnown}`` of the generated maps' records (``generated/<split>/<i>``; empty
    if the file does not exist). The records come from ``bench/best_known.py --write``: the
    best plan over the algorithms and seeds of a long-budget search. Raises ValueError on a
    malformed file."""
    path = Path(path) if path is not None else generated_best_known_path()
    if not path.is_file():
        return {}
    with path.open("r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh) or {}
    records = data.get("maps", {}) if isinstance(data, Mapping) else None
    if not isinstance(records, Mapping):
        raise ValueError(f"{path}: expected a mapping with 'maps: {{<spec>: {{cost, length, how}}}}'")
    out = {}
    for spec, body in records.items():
        if not _GENERATED.match(str(spec)):
            raise ValueError(f"{path}: maps.{spec}: not a generated/<split>/<i> spec")
        if not isinstance(body, Mapping) or not {"cost", "length"} <= set(body) <= {"cost", "length", "how"}:
            raise ValueError(f"{path}: maps.{spec}: expected {{cost, length, how}}, got {body!r}")
        out[str(spec)] = BestKnown(float(body["cost"]), float(body["length"]), str(body.get("how", "")))
    return out


def update_generated_best_known(records: Mapping[str, BestKnown],
                                path: str | os.PathLike | None = None) -> tuple[Path, int]:
    """Merge ``records`` into the generated maps' file, keeping an existing record that is at
    least as good (lower cost); returns (path, number of records written)."""
    path = Path(path) if path is not None else generated_best_known_path()
    current = generated_best_known(path)
    changed = 0
    for spec, rec in records.items():
        if spec not in current or rec.cost < current[spec].cost:
            current[spec] = rec
            changed += 1
    text = ("# Best-known solutions of the generated split maps (quad_planner.maps attaches them to\n"
            "# resolve_map('generated/<split>/<i>').best_known): the best plan of a long-budget search\n"
            "# over several algorithms and seeds, written by bench/best_known.py --write (see 'how').\n"
            "# cost: eq. 18 as implemented (1.0 = the straight line's length); length: m, smoothed path.\n")
    ordered = sorted(current, key=lambda k: (k.rsplit("/", 1)[0], int(k.rsplit("/", 1)[1])))
    body = {"maps": {k: {"cost": current[k].cost, "length": current[k].length, "how": current[k].how}
                     for k in ordered}}
    path.write_text(text + yaml.safe_dump(body, sort_keys=False, width=200), encoding="utf-8")
    _generated_best_known_cached.cache_clear()
    _generated.cache_clear()
    return path, changed


@functools.lru_cache(maxsize=256)
def _generated(split: str | None, index_or_seed: int) -> PlanningProblem:
    # Generated maps are pure functions of their spec, and immutable, so one
    # draw per process is enough (a generation costs ~0.3 s).
    if split is None:
        return generate(MapGenConfig(), index_or_seed, name=f"gen:{index_or_seed}")
    sp = _split(split)
    if not 0 <= index_or_seed < sp.count:
        raise ValueError(f"map generated/{split}/{index_or_seed}: index out of range; split {split!r} has "
                         f"generated maps 0..{sp.count - 1}" if sp.count else
                         f"map generated/{split}/{index_or_seed}: split {split!r} has no generated maps")
    name = f"generated/{split}/{index_or_seed}"
    problem = generate(_default_splits().generator, sp.first_seed + index_or_seed, name=name)
    best = _generated_best_known_cached().get(name)
    return problem if best is None else problem.replace(best_known=best)


def _load_map_file(text: str, path: Path) -> PlanningProblem:
    """A scenario YAML path; ValueError saying what the path is when it is no map file."""
    if path.is_dir():
        raise ValueError(f"map file {text!r} is a directory, not a scenario YAML file")
    if not path.exists():
        raise ValueError(f"map file {text!r} not found")
    if not path.is_file():
        raise ValueError(f"map file {text!r} is not a regular file")
    try:
        return load_scenario(path)
    except OSError as exc:
        raise ValueError(f"map file {text!r} is not readable: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ValueError(f"map file {text!r} is not a valid map: not UTF-8 text (expected a scenario YAML "
                         "file)") from None
    except ScenarioError as exc:
        reason = str(exc).removeprefix(f"{path}: ")        # some reasons name the file already
        raise ScenarioError(f"map file {text!r} is not a valid map: {reason}") from None


def resolve_map(spec: str) -> PlanningProblem:
    """The :class:`PlanningProblem` a map spec names (see the module docstring).

    Raises ``ValueError`` (unknown spec, with the valid forms and bundled
    names; a path that is missing, a directory, not readable or not UTF-8 text),
    :class:`~quad_planner.problem.ScenarioError` (``map file '<path>' is not a
    valid map: ...``) / :class:`~quad_planner.problem.PlanningError` for a bad YAML
    file, or :class:`~quad_planner.mapgen.MapGenerationError`.
    """
    text = str(spec).strip()
    if not text:
        raise ValueError(f"empty map spec; expected a {MAP_SPEC_HELP}")
    m = _GEN_SEED.match(text)
    if m:
        return _generated(None, int(m.group("seed")))
    m = _GENERATED.match(text)
    if m:
        return _generated(m.group("split"), int(m.group("index")))
    if text in available_maps():
        return load_map(text)
    path = Path(text).expanduser()
    if path.suffix in (".yaml", ".yml") or os.sep in text:
        return _load_map_file(text, path)
    raise ValueError(f"unknown map {text!r}; expected a {MAP_SPEC_HELP}; bundled maps: "
                     f"{', '.join(available_maps())}; splits: {', '.join(available_splits())}")
