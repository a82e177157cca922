"""Campaign files: a base run, overrides for every member and sweep axes, expanded into members.

A campaign YAML has the keys

``campaign``     the campaign's name (letters, digits, ``_`` and ``-``; default: the file stem)
``description``  free text
``base``         a problem or set-up name (``cloud``, ``boss_bodenheimer``) or the path of a run
                 YAML (relative to the campaign file)
``set``          ``{dotted.key: value}`` applied to every member (values as in ``--set``, with
                 units where the key is a physical quantity)
``sweep``        ``{dotted.key: [values]}`` axes, combined as a product in file order (the last
                 axis varies fastest); ``zip: {key: [...], key: [...]}`` (or a list of such
                 mappings) is one axis whose keys vary together
``member_name``  a name template such as ``"mu_{mu}_seed_{seed}"``; fields are labels or dotted
                 keys of swept keys; default: ``<label>_<value>`` of every axis (a zip group by
                 its first key), joined by ``_``
``labels``       ``{dotted.key: label}`` for names (defaults: the last component of the key;
                 ``problem.mass_to_flux`` is ``mu``, its ``null`` is ``inf``)
``threads``      Numba threads per member (``NUMBA_NUM_THREADS`` and ``--threads`` win)

Every member is validated by the run's pydantic models before anything runs; any problem is
one :class:`CampaignError` naming the key.
"""
from __future__ import annotations

import copy
import difflib
import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..config import (PROBLEMS, SETUPS, TIME, ConfigError, RunConfig, config_from_text,
                      default_config, parse_yaml, resolved_yaml, to_code)

NAME_RE = re.compile(r"^[A-Za-z0-9_-]+$")
TOP_KEYS = ("campaign", "description", "base", "set", "sweep", "member_name", "labels", "threads")
# Short labels and the text of a null value in member names, for keys swept in the papers.
KNOWN_LABELS = {
    "problem.mass_to_flux": ("mu", "inf"),        # null = no field = mu infinite
    "problem.turbulence.seed": ("seed", "none"),
    "problem.turbulence.rms_mach": ("mach", "none"),
    "problem.turbulence.virial_ratio": ("alpha", "none"),
}


class CampaignError(ConfigError):
    """An invalid campaign file or campaign folder; ``str(exc)`` is the message for users."""


@dataclass
class Member:
    """One run of a campaign: its name, swept values (as written) and validated config."""

    name: str
    parameters: dict                 # dotted key -> value as written in the campaign file
    config: RunConfig
    particles: int = 0               # estimated particle number
    t_end_s: float = 0.0             # t_end in seconds

    @property
    def cost(self) -> float:
        """The scheduling estimate N * t_end * w (particle seconds), w the relative cost of a
        particle update with this member's physics (:func:`update_weight`)."""
        return float(self.particles) * self.t_end_s * update_weight(self.config)

    @property
    def resolved_yaml(self) -> str:
        return resolved_yaml(self.config)


@dataclass
class Campaign:
    """An expanded campaign: the file's contents and its validated members, in order."""

    name: str
    source: str
    base: str
    base_source: str
    overrides: dict
    sweep: dict
    swept_keys: list
    members: list = field(default_factory=list)
    description: str = ""
    member_name: str | None = None
    labels: dict = field(default_factory=dict)
    threads: int | None = None
    cli_overrides: tuple = ()

    def member(self, name: str) -> Member:
        for m in self.members:
            if m.name == name:
                return m
        raise CampaignError(f"campaign {self.name!r} has no member {name!r}; its members are: "
                            f"{', '.join(m.name for m in self.members)}")

    def record(self) -> dict:
        """The expanded campaign as written to ``DIR/campaign.yaml``."""
        return {
            "format": "starsph-campaign-1",
            "campaign": self.name,
            "description": self.description,
            "source": self.source,
            "base": self.base,
            "base_source": self.base_source,
            "set": self.overrides,
            "command_line_set": list(self.cli_overrides),
            "sweep": self.sweep,
            "member_name": self.member_name,
            "labels": self.labels,
            "threads": self.threads,
            "swept_keys": list(self.swept_keys),
            "members": [{"name": m.name, "parameters": m.parameters, "particles": m.particles,
                         "t_end_s": m.t_end_s, "cost": m.cost} for m in self.members],
        }


# ----------------------------------------------------------------------------- reading
def load_campaign(path, cli_overrides=()) -> Campaign:
    """Read and expand the campaign file ``path``; ``cli_overrides`` are ``key=value`` strings
    applied to every member after the file's ``set``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CampaignError(f"{path}: no such campaign file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CampaignError(f"{path}: cannot read the campaign file ({exc})") from None
    return campaign_from_text(text, source=str(path.resolve()), base_dir=path.resolve().parent,
                              default_name=path.stem, cli_overrides=cli_overrides)


def campaign_from_text(text, source="<string>", base_dir=None, default_name="campaign",
                       cli_overrides=()) -> Campaign:
    """As :func:`load_campaign`, from YAML text."""
    try:
        data = parse_yaml(text, source)           # refuses a key given twice, naming lines
    except ConfigError as exc:
        raise CampaignError(str(exc)) from None
    if not isinstance(data, dict):
        raise CampaignError(f"{source}: a campaign file is a mapping with the keys "
                            f"{', '.join(TOP_KEYS)}")
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise CampaignError(f"{source}: {unknown[0]}: unknown campaign key; allowed keys: "
                            f"{', '.join(TOP_KEYS)}{_suggest(unknown[0], TOP_KEYS)}")
    name = data.get("campaign", default_name)
    if not isinstance(name, str) or not NAME_RE.match(name):
        raise CampaignError(f"{source}: campaign: the name {name!r} may hold only letters, "
                            "digits, _ and - (it names the output folder's records)")
    if "base" not in data:
        raise CampaignError(f"{source}: base: required key is missing; give a problem name "
                            f"({', '.join(PROBLEMS)}) or the path of a run YAML")
    base_data, base_source = _base(data["base"], source, base_dir)
    overrides = _mapping(data.get("set"), "set", source)
    for item in cli_overrides:
        key, value = _parse_cli_override(item)
        overrides[key] = value
    for key in overrides:
        _check_key(key, f"set.{key}", source)
    axes = _axes(data.get("sweep"), source)
    swept = [k for axis in axes for k in axis]
    for key in swept:
        if key in overrides:
            from_cli = any(_parse_cli_override(i)[0] == key for i in cli_overrides)
            where = "--set" if from_cli else "set"
            raise CampaignError(f"{source}: {where} {key}: this key is swept (sweep.{key}); set "
                                "it in one place only")
    labels = _labels(data.get("labels"), swept, source)
    template = data.get("member_name")
    if template is not None and not isinstance(template, str):
        raise CampaignError(f"{source}: member_name must be a string template such as "
                            "'mu_{mu}_seed_{seed}'")
    threads = data.get("threads")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise CampaignError(f"{source}: threads must be a whole number >= 1 (got {threads!r})")
    campaign = Campaign(name=name, source=source, base=str(data["base"]), base_source=base_source,
                        overrides=overrides, sweep=data.get("sweep") or {}, swept_keys=swept,
                        description=str(data.get("description") or ""), member_name=template,
                        labels=labels, threads=threads, cli_overrides=tuple(cli_overrides))
    campaign.members = _expand(campaign, base_data, axes, source)
    return campaign


def _suggest(word, choices) -> str:
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1)
    return f" (did you mean {close[0]}?)" if close else ""


def _base(base, source, base_dir):
    """The base run as a dict (before the campaign's overrides) and where it came from."""
    if not isinstance(base, str) or not base.strip():
        raise CampaignError(f"{source}: base must be a problem name ({', '.join(PROBLEMS)}) or "
                            "the path of a run YAML")
    if base in PROBLEMS or base in SETUPS:
        return default_config(base).model_dump(mode="json"), f"problem {base}"
    path = Path(base).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if not path.is_file():
        hint = _suggest(base, (*PROBLEMS, *SETUPS))
        raise CampaignError(f"{source}: base: {base!r} is neither a problem or set-up name "
                            f"({', '.join((*PROBLEMS, *SETUPS))}){hint} nor a run YAML file "
                            f"(no file {path})")
    from ..config import load_config
    load_config(path)                                  # its own errors name the file
    return parse_yaml(path.read_text(encoding="utf-8"), str(path)) or {}, str(path.resolve())


def _mapping(value, what, source) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise CampaignError(f"{source}: {what} must be a mapping of dotted keys to values, e.g. "
                            f"{what}: {{time.t_end: 0.1 Myr}}")
    return {str(k): v for k, v in value.items()}


def _parse_cli_override(item):
    key, sep, raw = str(item).partition("=")
    if not sep or not key.strip() or not all(p.strip() for p in key.split(".")):
        raise CampaignError(f"--set {item!r}: expected dotted.key=value, e.g. time.t_end=0.1")
    try:
        return key.strip(), (yaml.safe_load(raw) if raw.strip() else None)
    except yaml.YAMLError:
        raise CampaignError(f"--set {item!r}: the value {raw!r} is not valid YAML") from None


def _check_key(key, where, source):
    parts = key.split(".")
    if not all(p.strip() for p in parts) or key != key.strip():
        raise CampaignError(f"{source}: {where}: {key!r} is not a dotted key such as "
                            "problem.mass_to_flux")
    if key == "name":
        raise CampaignError(f"{source}: {where}: the run name of each member is its member "
                            "name; choose it with member_name")


def _axes(sweep, source) -> list[dict]:
    """The sweep as a list of axes, each {key: [values]} (one key, or a zip group)."""
    if sweep is None:
        return []
    if not isinstance(sweep, dict):
        raise CampaignError(f"{source}: sweep must be a mapping of dotted keys to lists of "
                            "values (and optional zip groups)")
    axes, seen = [], {}
    for key, values in sweep.items():
        if key == "zip":
            groups = values if isinstance(values, list) else [values]
            for g, group in enumerate(groups):
                where = "sweep.zip" if not isinstance(values, list) else f"sweep.zip[{g}]"
                if not isinstance(group, dict) or not group:
                    raise CampaignError(f"{source}: {where} must be a non-empty mapping of dotted "
                                        "keys to lists of equal length")
                axis = {}
                for k, v in group.items():
                    axis[str(k)] = _axis_values(v, f"{where}.{k}", source)
                lengths = {k: len(v) for k, v in axis.items()}
                if len(set(lengths.values())) > 1:
                    raise CampaignError(f"{source}: {where}: the keys of a zip group vary "
                                        "together, so their lists need the same length; got "
                                        + ", ".join(f"{k}: {n}" for k, n in lengths.items()))
                axes.append(axis)
        else:
            axes.append({str(key): _axis_values(values, f"sweep.{key}", source)})
    for axis in axes:
        for key in axis:
            _check_key(key, f"sweep.{key}", source)
            if key in seen:
                raise CampaignError(f"{source}: sweep.{key}: the key is swept twice; sweep each "
                                    "key in one axis (use a zip group for keys that vary "
                                    "together)")
            seen[key] = True
    return axes


def _axis_values(values, where, source) -> list:
    if not isinstance(values, list):
        raise CampaignError(f"{source}: {where}: a sweep axis is a list of values (got "
                            f"{values!r}); put a single value under set:")
    if not values:
        raise CampaignError(f"{source}: {where}: empty axis; give at least one value")
    return values


def _labels(labels, swept, source) -> dict:
    out = {}
    for key in swept:
        out[key] = KNOWN_LABELS.get(key, (key.rsplit(".", 1)[-1], "none"))[0]
    given = _mapping(labels, "labels", source)
    for key, label in given.items():
        if key not in swept:
            raise CampaignError(f"{source}: labels.{key}: not a swept key; swept keys: "
                                f"{', '.join(swept) or 'none'}{_suggest(key, swept)}")
        if not isinstance(label, str) or not NAME_RE.match(label):
            raise CampaignError(f"{source}: labels.{key}: a label may hold only letters, digits, "
                                f"_ and - (got {label!r})")
        out[key] = label
    return out


# ----------------------------------------------------------------------------- expansion
def _set_dotted(data: dict, key: str, value, where: str, source: str) -> None:
    node = data
    parts = key.split(".")
    for i, part in enumerate(parts[:-1]):
        if node.get(part) is None:
            node[part] = {}
        node = node[part]
        if not isinstance(node, dict):
            raise CampaignError(f"{source}: {where}: {'.'.join(parts[:i + 1])} is a value, not a "
                                f"section, so {key} cannot be set")
    node[parts[-1]] = copy.deepcopy(value)


def value_text(value) -> str:
    """A value as written in YAML (``null``, ``true``, ``10``, ``0.1 Myr``), for tables."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, str)):
        return str(value)
    return yaml.safe_dump(value, default_flow_style=True, width=10**6).strip()


def _slug(value, null_text="none") -> str:
    """A value as a piece of a member name: 0.5 -> 0p5, '0.1 Myr' -> 0p1Myr, null -> none."""
    if value is None:
        text = null_text
    elif isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = str(int(value)) if value.is_integer() and abs(value) < 1e15 else repr(value)
    elif isinstance(value, dict):
        text = "_".join(f"{k}_{_slug(v)}" for k, v in value.items())
    elif isinstance(value, list):
        text = "_".join(_slug(v) for v in value)
    else:
        text = str(value)
    text = text.replace(".", "p").replace("+", "").replace(" ", "")
    return re.sub(r"[^A-Za-z0-9_-]", "", text)


def _member_name(campaign: Campaign, axes, values: dict) -> str:
    template = campaign.member_name
    if template is None:
        if not axes:
            return campaign.name
        parts = []
        for axis in axes:
            key = next(iter(axis))
            parts.append(f"{campaign.labels[key]}_"
                         f"{_slug(values[key], KNOWN_LABELS.get(key, ('', 'none'))[1])}")
        return "_".join(parts)
    fields = {"campaign": campaign.name}
    for key in campaign.swept_keys:
        text = _slug(values[key], KNOWN_LABELS.get(key, ("", "none"))[1])
        fields[key] = text
        fields[campaign.labels[key]] = text

    def substitute(match):
        word = match.group(1).strip()
        if word not in fields:
            raise CampaignError(f"{campaign.source}: member_name: unknown field {{{word}}}; "
                                f"fields: {', '.join('{' + f + '}' for f in fields)}"
                                f"{_suggest(word, fields)}")
        return fields[word]

    return re.sub(r"\{([^{}]*)\}", substitute, template)


def _expand(campaign: Campaign, base: dict, axes, source) -> list[Member]:
    combos = itertools.product(*[range(len(next(iter(a.values())))) for a in axes])
    members, by_name = [], {}
    for combo in combos:
        values = {}
        for axis, index in zip(axes, combo):
            for key, vals in axis.items():
                values[key] = vals[index]
        name = _member_name(campaign, axes, values)
        if not NAME_RE.match(name):
            raise CampaignError(f"{source}: member_name: the member name {name!r} (from "
                                f"{_describe(values)}) may hold only letters, digits, _ and -")
        if name in by_name:
            raise CampaignError(
                f"{source}: two members have the name {name!r}: {_describe(by_name[name])} and "
                f"{_describe(values)}; set member_name to a template that holds every swept "
                f"key, e.g. {_example_template(campaign)!r}")
        by_name[name] = values
        data = copy.deepcopy(base)
        for key, value in campaign.overrides.items():
            _set_dotted(data, key, value, f"set.{key}", source)
        for key, value in values.items():
            _set_dotted(data, key, value, f"sweep.{key}", source)
        data["name"] = name
        text = yaml.safe_dump(data, sort_keys=False)
        where = f"{source}: member {name}" + (f" ({_describe(values)})" if values else "")
        try:
            cfg = config_from_text(text, source=where)
        except ConfigError as exc:
            raise CampaignError(str(exc)) from None
        cfg.output.progress = False
        members.append(Member(name, dict(values), cfg, estimate_particles(cfg),
                              t_end_seconds(cfg)))
    if not members:
        raise CampaignError(f"{source}: the campaign has no members")
    return members


def _describe(values: dict) -> str:
    return ", ".join(f"{k}={value_text(v)}" for k, v in values.items()) or "no swept keys"


def _example_template(campaign: Campaign) -> str:
    return "_".join(f"{campaign.labels[k]}_{{{campaign.labels[k]}}}" for k in campaign.swept_keys)


# ----------------------------------------------------------------------------- cost estimate
def update_weight(cfg) -> float:
    """Relative cost of one particle update: 1 for hydrodynamics, times 1.4 with SPMHD and 2.1
    with self-gravity (the README's benchmark: sedov 1.03e5, orszag_tang 7.2e4, cloud 4.9e4
    updates/s per core).  It only orders members, so that with equal N and t_end the MHD
    members start first."""
    if cfg is None:
        return 1.0
    return (1.4 if cfg.mhd.enabled else 1.0) * (2.1 if cfg.gravity.enabled else 1.0)


def t_end_seconds(cfg) -> float:
    units = cfg.units.code_units()
    return to_code(cfg.time.t_end, units, TIME) * units.utime


def estimate_particles(cfg) -> int:
    """The particle number of ``cfg``'s initial conditions, estimated without building them."""
    p = cfg.problem
    if p.type == "cloud":
        n = p.n
        if p.medium is not None:       # box of side b radii minus the sphere, at 1/contrast
            volume_ratio = p.medium.box_side ** 3 / (4.0 / 3.0 * math.pi) - 1.0
            n += p.n * volume_ratio / p.medium.density_contrast
        return int(round(n))
    if hasattr(p, "n"):
        return int(p.n)
    res = int(getattr(p, "resolution", 32))
    if hasattr(p, "width") and hasattr(p, "left"):           # shock tubes (shock_tube.py)
        ppc = 4.0 if p.lattice == "close_packed" else 1.0
        ratio = p.left.rho / p.right.rho
        width = p.width * ppc ** (1.0 / 3.0) / res * ratio ** (1.0 / 3.0)
        n_left = 0.5 * p.length * width * width * res ** 3
        return int(round(n_left * (1.0 + 1.0 / ratio)))
    if hasattr(p, "layers"):                                 # thin periodic slabs
        return res * res * int(p.layers) // 4
    return res ** 3


# ----------------------------------------------------------------------------- a campaign folder
def recorded_campaign(root) -> Campaign:
    """The campaign recorded in ``root/campaign.yaml``, members' configs read from their
    ``NAME/NAME.yaml`` (for ``starsph campaign status``)."""
    from .layout import config_path, read_campaign_record
    root = Path(root)
    record = read_campaign_record(root)
    if record is None or "members" not in record:
        raise CampaignError(f"{root}: no campaign here (no readable campaign.yaml); give the "
                            "--out folder of a 'starsph campaign run'")
    camp = Campaign(name=str(record.get("campaign")), source=str(record.get("source")),
                    base=str(record.get("base")), base_source=str(record.get("base_source")),
                    overrides=record.get("set") or {}, sweep=record.get("sweep") or {},
                    swept_keys=list(record.get("swept_keys") or []),
                    description=str(record.get("description") or ""),
                    labels=record.get("labels") or {}, threads=record.get("threads"))
    for entry in record["members"]:
        name = entry["name"]
        try:
            cfg = config_from_text(config_path(root, name).read_text(encoding="utf-8"),
                                   source=str(config_path(root, name)))
        except (OSError, ConfigError):
            cfg = None
        camp.members.append(Member(name, entry.get("parameters") or {}, cfg,
                                   int(entry.get("particles") or 0),
                                   float(entry.get("t_end_s") or 0.0)))
    return camp
