"""Campaign files: YAML -> a validated :class:`Campaign` and its list of :class:`Trial`.

Format (every key but ``kind`` is optional; the README has the full reference)::

    description: one line, shown by --list
    differs_from_paper: how this campaign differs from the paper's experiment
    kind: plan                      # a trial kind of quad_campaign.trials.KINDS
    settings:                       # fixed parameters of every trial
      map: default
      gains: {kp_xy: 4.0}           # a nested group is the same as gains.kp_xy: 4.0
    factors:                        # crossed in a full grid, in this order
      algorithm: [pso, ga]          # a list of values
      n_subswarms: {start: 2, stop: 8, step: 1}     # a range, stop included
      w_max: {linspace: [0.6, 0.9, 4]}              # n evenly spaced values, ends included
      map: {map_split: test}        # the map specs of a quad_planner.maps split
      budget:                       # cases: labelled parameter sets (the column holds the label)
        cases:
          paper: {}
          equal: {population_size: 180}
      inertia:                      # zip: parameters that advance together (one grid axis)
        zip: {w_min: [0.1, 0.2], w_max: [0.7, 0.8]}
        labels: [low, mid]          # optional; default "w_min=0.1, w_max=0.7", ...
    seeds: {count: 10, base: 0}     # or just 10
    metrics: [cost, length]         # what summary.md aggregates (default: every scalar metric)
    tables: [...]; ratios: [...]; tests: [...]; figures: [...]   (see results.py, figures.py)

Seeds. Trial ``seed_index`` i gets the seed ``base + i`` whatever its other parameters, so every
factor level sees the same random streams (common random numbers: differences between levels
are not blurred by different draws). A trial whose kind says the seed cannot matter (a
noise-free flight) runs for seed index 0 only.

Every error is a :class:`CampaignError` naming the file, the key (``factors.n_subswarms``) and
what is allowed; a campaign is refused before any trial runs, including parameters that the
trial kind's own validation rejects (each grid point is built, e.g. its optimiser config).
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from .trials import KINDS, ParamError, code_version, get_kind, inputs_digest

__all__ = ["CampaignError", "Campaign", "Trial", "Factor", "load_campaign", "campaign_from_dict",
           "campaigns_dir", "available_campaigns", "resolve_campaign", "BOOKKEEPING_COLUMNS"]

TOP_KEYS = ("name", "description", "differs_from_paper", "kind", "settings", "factors", "seeds",
            "metrics", "tables", "ratios", "tests", "figures")

#: Columns of every results row besides the factors, parameters and metrics.
BOOKKEEPING_COLUMNS = ("trial", "trial_key", "kind", "point", "seed_index", "seed", "status", "error",
                       "attempts", "failed_attempts", "wall_time", "node_id", "code_version")

#: Upper bound on the trials of one campaign (a typo such as a step of 0.0001 is refused).
MAX_TRIALS = 1_000_000


class CampaignError(ValueError):
    """A campaign file is invalid: ``source`` (file), ``key`` (dotted path), ``message``."""

    def __init__(self, source: str, key: str, message: str) -> None:
        super().__init__(f"{source}: {key}: {message}" if key else f"{source}: {message}")
        self.source = source
        self.key = key
        self.message = message


@dataclass(frozen=True)
class Factor:
    """One axis of the grid: ``levels`` of parameter mappings with their ``labels``.

    ``parameters``: the parameter names the factor sets. For a plain factor the name is the
    parameter and the labels are the values themselves.
    """

    name: str
    labels: tuple
    levels: tuple          # tuple of dicts {parameter: value}
    parameters: tuple
    form: str = "values"   # values (list or range), cases or zip

    @property
    def plain(self) -> bool:
        return self.form == "values"


@dataclass(frozen=True)
class KindGroup:
    """The trial kinds a campaign uses (one, or several when a factor sets ``kind``)."""

    kinds: tuple

    @property
    def name(self) -> str:
        return "+".join(k.name for k in self.kinds)

    @property
    def metrics(self) -> tuple:
        return tuple(dict.fromkeys(m for k in self.kinds for m in k.metrics))

    @property
    def num_cpus(self) -> float:
        return max(k.num_cpus for k in self.kinds)

    def knows_metric(self, name: str) -> bool:
        return any(k.knows_metric(name) for k in self.kinds)


@dataclass(frozen=True)
class Trial:
    """One trial: parameters, seed and the key ``--resume`` matches on.

    ``trial``: index in the campaign (grid order, then seed); ``point``: grid point index;
    ``labels``: ``{factor: label}``; ``key``: hash of kind, parameters, seed, code version and
    the files the trial reads (16 hex digits).
    """

    trial: int
    point: int
    seed_index: int
    seed: int
    params: dict
    labels: dict
    key: str
    kind: str = ""


@dataclass
class Campaign:
    """A validated campaign (see the module docstring)."""

    name: str
    kind: KindGroup
    source: str
    description: str = ""
    differs_from_paper: str = ""
    settings: dict = field(default_factory=dict)
    factors: tuple = ()
    seed_count: int = 1
    seed_base: int = 0
    metrics: tuple = ()
    tables: tuple = ()
    ratios: tuple = ()
    tests: tuple = ()
    figures: tuple = ()
    _points: list = field(default_factory=list, repr=False)

    def with_seeds(self, count: int) -> "Campaign":
        """The same campaign with ``count`` seeds (``--seeds``)."""
        if int(count) < 1:
            raise CampaignError(self.source, "seeds", f"--seeds must be >= 1, got {count}")
        return Campaign(**{**self.__dict__, "seed_count": int(count)})

    @property
    def factor_names(self) -> tuple:
        return tuple(f.name for f in self.factors)

    @property
    def parameter_names(self) -> tuple:
        names = list(self.settings)
        for f in self.factors:
            names += [p for p in f.parameters if p not in names and p != "kind"]
        return tuple(dict.fromkeys(names))

    def points(self) -> list[tuple[str, dict, dict]]:
        """(kind, params, labels) of every grid point, in grid order."""
        return list(self._points)

    def trials(self) -> list[Trial]:
        """Every trial, in campaign order (grid point, then seed index)."""
        out = []
        for point, (kind_name, params, labels) in enumerate(self._points):
            kind = get_kind(kind_name)
            version = code_version(kind_name)
            n = self.seed_count if kind.stochastic(params) else 1
            digest = inputs_digest(kind_name, params)
            for i in range(n):
                seed = self.seed_base + i
                key = trial_key(kind_name, params, seed, version, digest)
                out.append(Trial(trial=len(out), point=point, seed_index=i, seed=seed,
                                 params=params, labels=labels, key=key, kind=kind_name))
        return out


def canonical(value: Any) -> str:
    """Canonical JSON of parameters (sorted keys, tuples as lists): what the trial key hashes."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=_json_default)


def _json_default(value):
    if isinstance(value, tuple):
        return list(value)
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    raise TypeError(f"not JSON-serialisable: {value!r}")


def trial_key(kind: str, params: Mapping, seed: int, version: str, digest: str = "") -> str:
    text = canonical({"kind": kind, "params": params, "seed": int(seed), "code": version,
                      "inputs": digest})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# --- bundled campaigns ---------------------------------------------------------------------------
def campaigns_dir() -> Path:
    """Folder of the bundled campaign files: the source tree's ``campaigns/`` beside the package,
    or an installed ``share/quad_campaign/campaigns``."""
    here = Path(__file__).resolve()
    candidates = [here.parents[1] / "campaigns"]
    for parent in here.parents:
        candidates.append(parent / "share" / "quad_campaign" / "campaigns")
    for cand in candidates:
        if cand.is_dir():
            return cand
    raise FileNotFoundError("quad_campaign campaigns folder not found; searched: "
                            + ", ".join(map(str, candidates)))


def available_campaigns() -> dict[str, str]:
    """``{name: one-line description}`` of the bundled campaigns."""
    out = {}
    for path in sorted(campaigns_dir().glob("*.yaml")):
        try:
            with path.open(encoding="utf-8") as fh:
                data = yaml.safe_load(fh) or {}
            out[path.stem] = str(data.get("description", "")).strip().splitlines()[0] if data.get(
                "description") else ""
        except (OSError, yaml.YAMLError) as exc:
            out[path.stem] = f"(unreadable: {exc})"
    return out


def resolve_campaign(spec: str | os.PathLike) -> Path:
    """Path of a campaign: an existing file, or the name of a bundled one."""
    path = Path(spec)
    if path.is_file():
        return path
    if path.suffix in (".yaml", ".yml") or os.sep in str(spec):
        raise CampaignError(str(spec), "", "campaign file not found")
    cand = campaigns_dir() / f"{spec}.yaml"
    if cand.is_file():
        return cand
    raise CampaignError(str(spec), "", f"no such campaign file, and no bundled campaign of that name; "
                                       f"bundled: {', '.join(available_campaigns())}")


def load_campaign(spec: str | os.PathLike, seeds: int | None = None) -> Campaign:
    """Read and validate a campaign (a path or a bundled name); ``seeds`` overrides the count."""
    path = resolve_campaign(spec)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CampaignError(source, "", f"cannot read: {exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise CampaignError(source, "", f"not valid YAML: {exc}") from None
    return campaign_from_dict(data, source=source, name=path.stem, base_dir=str(path.parent),
                              seeds=seeds)


# --- parsing ---------------------------------------------------------------------------------------
#: Parameter groups that a campaign may write nested (``gains: {kp_xy: 1}``).
GROUPS = ("gains", "vehicle", "spiral", "noise", "step", "hover", "path")


def _flatten(mapping: Mapping, source: str, where: str) -> dict:
    """Nested parameter groups as dotted keys (``gains: {kp_xy: 1}`` -> ``gains.kp_xy``); other
    values (``path.plan``, ``pulses``) stay whole."""
    out = {}
    for key, value in mapping.items():
        if not isinstance(key, str):
            raise CampaignError(source, f"{where}.{key}", "parameter names must be strings")
        if isinstance(value, Mapping) and key in GROUPS:
            for sub, v in value.items():
                out[f"{key}.{sub}"] = v
        else:
            out[key] = value
    return out


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _range_values(spec: Mapping, source: str, where: str) -> list:
    if "linspace" in spec:
        extra = sorted(set(spec) - {"linspace"})
        if extra:
            raise CampaignError(source, where, f"unknown key(s) {extra} beside linspace")
        ls = spec["linspace"]
        if not (isinstance(ls, list) and len(ls) == 3 and all(_is_number(v) for v in ls)
                and float(ls[2]).is_integer()):
            raise CampaignError(source, f"{where}.linspace", f"expected [start, stop, count], got {ls!r}")
        a, b, n = float(ls[0]), float(ls[1]), int(ls[2])
        if n < 1:
            raise CampaignError(source, f"{where}.linspace", f"count must be >= 1, got {n}")
        if n == 1:
            return [a]
        return [round(a + (b - a) * k / (n - 1), 12) for k in range(n)]
    keys = set(spec)
    if not keys <= {"start", "stop", "step"} or not {"start", "stop"} <= keys:
        raise CampaignError(source, where, "a range is {start, stop, step} (stop included, step "
                                           "default 1) or {linspace: [start, stop, count]}; got "
                                           f"keys {sorted(keys)}")
    start, stop, step = spec["start"], spec["stop"], spec.get("step", 1)
    for k, v in (("start", start), ("stop", stop), ("step", step)):
        if not _is_number(v) or not math.isfinite(float(v)):
            raise CampaignError(source, f"{where}.{k}", f"expected a finite number, got {v!r}")
    if step == 0:
        raise CampaignError(source, f"{where}.step", "must not be 0")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count < 1:
        raise CampaignError(source, where, f"empty range: start {start}, stop {stop}, step {step}")
    if count > MAX_TRIALS:
        raise CampaignError(source, where, f"{count} values; at most {MAX_TRIALS}")
    integer = all(isinstance(v, int) for v in (start, stop, step))
    return [start + k * step if integer else round(start + k * step, 12) for k in range(count)]


def _label(value) -> str:
    if isinstance(value, float) and value.is_integer():
        return repr(value)
    return str(value) if not isinstance(value, (list, dict)) else json.dumps(value)


def _parse_factor(name: str, spec, source: str) -> Factor:
    where = f"factors.{name}"
    if isinstance(spec, list):
        if not spec:
            raise CampaignError(source, where, "empty list: a factor needs at least one value")
        return Factor(name, tuple(spec), tuple({name: v} for v in spec), (name,))
    if isinstance(spec, Mapping) and ("linspace" in spec or "start" in spec or "stop" in spec):
        values = _range_values(spec, source, where)
        return Factor(name, tuple(values), tuple({name: v} for v in values), (name,))
    if isinstance(spec, Mapping) and "map_split" in spec:
        extra = sorted(set(spec) - {"map_split"})
        if extra:
            raise CampaignError(source, where, f"unknown key(s) {extra} beside map_split")
        from quad_planner.maps import available_splits, list_maps

        split = str(spec["map_split"])
        if split not in available_splits():
            raise CampaignError(source, f"{where}.map_split", f"unknown split {split!r}; valid: "
                                                              f"{', '.join(available_splits())}")
        values = list(list_maps(split))
        return Factor(name, tuple(values), tuple({name: v} for v in values), (name,))
    if isinstance(spec, Mapping) and "cases" in spec:
        extra = sorted(set(spec) - {"cases"})
        if extra:
            raise CampaignError(source, where, f"unknown key(s) {extra} beside cases")
        cases = spec["cases"]
        if not isinstance(cases, Mapping) or not cases:
            raise CampaignError(source, f"{where}.cases", "expected a non-empty mapping {label: {parameter: value}}")
        labels, levels = [], []
        for label, params in cases.items():
            if params is None:
                params = {}
            if not isinstance(params, Mapping):
                raise CampaignError(source, f"{where}.cases.{label}", f"expected a mapping of parameters, got {params!r}")
            labels.append(str(label))
            levels.append(_flatten(params, source, f"{where}.cases.{label}"))
        parameters = tuple(dict.fromkeys(k for lv in levels for k in lv))
        return Factor(name, tuple(labels), tuple(levels), parameters, form="cases")
    if isinstance(spec, Mapping) and "zip" in spec:
        extra = sorted(set(spec) - {"zip", "labels"})
        if extra:
            raise CampaignError(source, where, f"unknown key(s) {extra} beside zip and labels")
        members = spec["zip"]
        if not isinstance(members, Mapping) or not members:
            raise CampaignError(source, f"{where}.zip", "expected a mapping {parameter: [values]}")
        lists = {}
        for k, v in members.items():
            if isinstance(v, Mapping):
                v = _range_values(v, source, f"{where}.zip.{k}")
            if not isinstance(v, list):
                raise CampaignError(source, f"{where}.zip.{k}", f"expected a list or range, got {v!r}")
            lists[k] = v
        lengths = {len(v) for v in lists.values()}
        if len(lengths) != 1:
            raise CampaignError(source, f"{where}.zip", "zipped lists must have equal lengths, got "
                                + ", ".join(f"{k}: {len(v)}" for k, v in lists.items()))
        n = lengths.pop()
        if n == 0:
            raise CampaignError(source, f"{where}.zip", "empty lists: a factor needs at least one level")
        levels = [{k: lists[k][i] for k in lists} for i in range(n)]
        labels = spec.get("labels")
        if labels is None:
            labels = [", ".join(f"{k}={_label(v)}" for k, v in lv.items()) for lv in levels]
        elif not isinstance(labels, list) or len(labels) != n:
            raise CampaignError(source, f"{where}.labels", f"expected a list of {n} labels, got {labels!r}")
        return Factor(name, tuple(str(x) for x in labels), tuple(levels), tuple(lists), form="zip")
    raise CampaignError(source, where, "a factor is a list of values, a range {start, stop, step}, "
                                       "{linspace: [start, stop, count]}, {cases: {label: {..}}} or "
                                       "{zip: {parameter: [..]}, labels: [..]}; got " + repr(spec))


def _parse_seeds(spec, source: str) -> tuple[int, int]:
    if spec is None:
        return 1, 0
    if isinstance(spec, int) and not isinstance(spec, bool):
        count, base = spec, 0
    elif isinstance(spec, Mapping):
        extra = sorted(set(spec) - {"count", "base"})
        if extra:
            raise CampaignError(source, "seeds", f"unknown key(s) {extra}; allowed: count, base")
        count, base = spec.get("count", 1), spec.get("base", 0)
    else:
        raise CampaignError(source, "seeds", f"expected a count or {{count, base}}, got {spec!r}")
    for k, v in (("count", count), ("base", base)):
        if not isinstance(v, int) or isinstance(v, bool):
            raise CampaignError(source, f"seeds.{k}", f"expected a whole number, got {v!r}")
    if count < 1:
        raise CampaignError(source, "seeds.count", f"must be >= 1, got {count}")
    if base < 0:
        raise CampaignError(source, "seeds.base", f"must be >= 0, got {base}")
    return count, base


def _absolute_paths(params: dict, base_dir: str | None) -> dict:
    """Relative map / scenario file paths and a mission's ``mcap_dir`` are relative to the
    campaign file (a Ray worker's working folder is not the caller's)."""
    if base_dir is None:
        return params
    out = dict(params)
    for key in ("map", "scenario"):
        v = out.get(key)
        if isinstance(v, str) and v.endswith((".yaml", ".yml")) and not os.path.isabs(v):
            out[key] = os.path.normpath(os.path.join(base_dir, v))
    v = out.get("mcap_dir")
    if isinstance(v, str) and v and not os.path.isabs(v):
        out["mcap_dir"] = os.path.normpath(os.path.join(base_dir, v))
    if isinstance(out.get("path.plan"), Mapping):
        out["path.plan"] = _absolute_paths(dict(out["path.plan"]), base_dir)
    return out


def campaign_from_dict(data: Any, source: str = "<campaign>", name: str | None = None,
                       base_dir: str | None = None, seeds: int | None = None) -> Campaign:
    """Validate a parsed campaign mapping (see the module docstring); raises CampaignError."""
    from . import results  # the table/ratio/test/figure entries are checked by their users

    if not isinstance(data, Mapping):
        raise CampaignError(source, "", f"expected a mapping at the top, got {type(data).__name__}")
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise CampaignError(source, unknown[0], f"unknown key; allowed: {', '.join(TOP_KEYS)}")
    top_kind = data.get("kind")
    if top_kind is not None and top_kind not in KINDS:
        raise CampaignError(source, "kind", f"unknown trial kind {top_kind!r}; valid: {', '.join(KINDS)}")
    settings = data.get("settings") or {}
    if not isinstance(settings, Mapping):
        raise CampaignError(source, "settings", f"expected a mapping, got {settings!r}")
    settings = _flatten(settings, source, "settings")
    factors_spec = data.get("factors") or {}
    if not isinstance(factors_spec, Mapping):
        raise CampaignError(source, "factors", f"expected a mapping {{name: values}}, got {factors_spec!r}")
    factors = tuple(_parse_factor(str(k), v, source) for k, v in factors_spec.items())
    seen = {}
    for f in factors:
        for p in f.parameters:
            if p in seen:
                raise CampaignError(source, f"factors.{f.name}", f"sets {p!r}, which factor "
                                                                 f"{seen[p]!r} sets too")
            seen[p] = f.name
    count, base = _parse_seeds(data.get("seeds"), source)
    if seeds is not None:
        if int(seeds) < 1:
            raise CampaignError(source, "seeds", f"--seeds must be >= 1, got {seeds}")
        count = int(seeds)

    # A factor may set the kind per grid point (a campaign of several kinds, such as smoke).
    kind_names = [top_kind] if top_kind is not None else []
    for f in factors:
        if "kind" in f.parameters:
            for i, lv in enumerate(f.levels):
                if "kind" in lv and lv["kind"] not in KINDS:
                    raise CampaignError(source, f"factors.{f.name}", f"unknown trial kind {lv['kind']!r} "
                                        f"in level {f.labels[i]}; valid: {', '.join(KINDS)}")
                if "kind" in lv:
                    kind_names.append(lv["kind"])
    if "kind" in settings:
        raise CampaignError(source, "settings.kind", "the kind is a top-level key (or a factor's)")
    if not kind_names:
        raise CampaignError(source, "kind", f"missing; one of {', '.join(KINDS)}")
    kind = KindGroup(tuple(get_kind(k) for k in dict.fromkeys(kind_names)))

    # Names must not collide with the bookkeeping columns or the kinds' metrics.
    for f in factors:
        for n in (f.name,) + tuple(x for x in f.parameters if x != "kind"):
            if n in BOOKKEEPING_COLUMNS or kind.knows_metric(n):
                raise CampaignError(source, f"factors.{f.name}", f"{n!r} is a results column "
                                    "(bookkeeping or metric); choose another name")

    total = 1
    for f in factors:
        total *= len(f.levels)
    if total * count > MAX_TRIALS:
        raise CampaignError(source, "factors", f"{total} grid points x {count} seeds exceeds "
                                               f"{MAX_TRIALS} trials")
    points = []
    checked = {}
    for combo in itertools.product(*[range(len(f.levels)) for f in factors]):
        params = dict(settings)
        labels = {}
        for f, i in zip(factors, combo):
            params.update(f.levels[i])
            labels[f.name] = f.labels[i]
        params = _absolute_paths(params, base_dir)
        point_kind = params.pop("kind", top_kind)
        if point_kind is None:
            raise CampaignError(source, "kind", f"no kind for the grid point {_describe(labels)}: "
                                                "give a top-level kind")
        key = canonical([point_kind, params])
        if key in checked:
            raise CampaignError(source, "factors", f"the grid points {_describe(checked[key])} and "
                                f"{_describe(labels)} have the same parameters: every trial would "
                                "run twice (drop one level)")
        else:
            try:
                get_kind(point_kind).validate(params)
            except ParamError as err:
                where = _where(err.key, settings, factors, labels)
                raise CampaignError(source, where, f"{err.message} (trial kind {point_kind}"
                                    + (f", at {_describe(labels)}" if labels else "") + ")") from None
            checked[key] = labels
        points.append((point_kind, params, labels))
    if not points:
        raise CampaignError(source, "factors", "empty grid: no trial to run")

    metrics = data.get("metrics")
    if metrics is None:
        metrics = ()
    elif not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics):
        raise CampaignError(source, "metrics", f"expected a list of metric names, got {metrics!r}")
    for m in metrics:
        if not kind.knows_metric(m):
            raise CampaignError(source, "metrics", f"unknown metric {m!r} of kind {kind.name}; "
                                                   f"valid: {', '.join(kind.metrics)}")
    camp = Campaign(name=str(data.get("name") or name or "campaign"), kind=kind, source=source,
                    description=str(data.get("description", "")).strip(),
                    differs_from_paper=str(data.get("differs_from_paper", "")).strip(),
                    settings=settings, factors=factors, seed_count=count, seed_base=base,
                    metrics=tuple(metrics), _points=points)
    camp.tables = results.parse_tables(data.get("tables"), camp)
    camp.ratios = results.parse_ratios(data.get("ratios"), camp)
    camp.tests = results.parse_tests(data.get("tests"), camp)
    from . import figures

    camp.figures = figures.parse_figures(data.get("figures"), camp)
    return camp


def _where(param: str, settings: Mapping, factors: tuple, labels: Mapping) -> str:
    """The campaign key a bad trial parameter came from."""
    for f in factors:
        if param in f.parameters:
            if f.form == "cases":
                return f"factors.{f.name}.cases.{labels.get(f.name)}.{param}"
            if f.form == "zip":
                return f"factors.{f.name}.zip.{param}"
            return f"factors.{f.name}"
    if param in settings:
        return f"settings.{param}"
    return param  # a kind default that another parameter made invalid


def _describe(labels: Mapping) -> str:
    return ", ".join(f"{k}={v}" for k, v in labels.items())
