"""Reading, overriding and writing run configurations as YAML."""
from __future__ import annotations

import difflib
import textwrap
import typing
from pathlib import Path

import yaml
from pydantic import BaseModel, ValidationError

from .quantity import QuantitySpec, format_quantity, kind_example, kind_name


class ConfigError(Exception):
    """An invalid configuration; ``str(exc)`` is the message meant for users."""


# ----------------------------------------------------------------------------- reading
class DuplicateKeyError(yaml.YAMLError):
    """A mapping in the YAML text names the same key twice."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the last
    silently, so a config with two ``name:`` lines would run with the second)."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            if not isinstance(key, typing.Hashable):
                continue                               # the base class reports these
            if key in seen:
                raise DuplicateKeyError(f"key {key!r} appears twice in one mapping, at lines "
                                        f"{seen[key]} and {line}: keep one of them")
            seen[key] = line
        return super().construct_mapping(node, deep)


def load_config(path, overrides=()):
    """Read, override (``dotted.key=value`` strings) and validate a YAML run configuration."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such config file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read the config file ({exc})") from None
    return config_from_text(text, source=str(path), overrides=overrides)


def parse_yaml(text, source="<string>"):
    """YAML text as Python data (safe loader); a syntax error or a key given twice in one
    mapping raises :class:`ConfigError` naming ``source`` and the line."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except DuplicateKeyError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        mark, ctx = getattr(exc, "problem_mark", None), getattr(exc, "context_mark", None)
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = getattr(exc, "problem", None) or str(exc)
        if getattr(exc, "context", None):
            what += f" ({exc.context}" + (f" at line {ctx.line + 1})" if ctx else ")")
        raise ConfigError(f"{source}{where}: invalid YAML: {what}") from None


def config_from_text(text, source="<string>", overrides=()):
    """As :func:`load_config`, from YAML text (``source`` names it in messages)."""
    from .schema import RunConfig

    data = parse_yaml(text, source)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: the top level must be a mapping of keys, "
                          f"not a {type(data).__name__}")
    for item in overrides:
        apply_override(data, item)
    try:
        return RunConfig.model_validate(data)
    except ValidationError as exc:
        lines = [_format_error(err) for err in exc.errors()]
        raise ConfigError(f"{source}: invalid configuration ({len(lines)} problem"
                          f"{'s' if len(lines) > 1 else ''}):\n  " + "\n  ".join(lines)) from None


#: What a restart may change of the sections every run has: when to stop, what to write,
#: threads, tolerances and run guards.  Each physics adds its own (its declaration's
#: ``restart_keys``, :func:`restart_keys`); everything else (the problem, the kernel, the
#: physics) is fixed by the snapshot.
RESTART_KEYS = ("time.t_end", "time.dt_output", "time.dt_max", "time.max_steps",
                "time.dt_min_fraction", "numerics.threads", "numerics.tol_h",
                "numerics.max_energy_error", "output.ev_every", "output.progress")


def restart_keys() -> tuple:
    """:data:`RESTART_KEYS` and the keys the declared physics let a restart change."""
    from ..physics_registry import declarations
    return RESTART_KEYS + tuple(f"{d.name}.{key}" for d in declarations()
                                for key in d.restart_keys)


def restart_config(text, source="<snapshot>", overrides=()):
    """The config stored in a snapshot with restart ``overrides`` applied; an override of any
    key outside :func:`restart_keys` is refused, naming the key."""
    from .schema import _changed_keys

    stored = config_from_text(text, source=source)
    cfg = config_from_text(text, source=source, overrides=overrides)
    changed = [k.lstrip(".") for k in _changed_keys(cfg.model_dump(mode="json"),
                                                     stored.model_dump(mode="json"), "")]
    allowed = restart_keys()
    refused = [k for k in changed if k not in allowed]
    if refused:
        raise ConfigError(f"--restart cannot change {refused[0]}: a restart continues the run in "
                          f"its snapshot; it may change only {', '.join(allowed)}. "
                          "Start a new run (starsph run FILE --set ...) to change the rest")
    return cfg


def apply_override(data: dict, item: str) -> None:
    """Apply one ``dotted.key=value`` override (value read as YAML) to a nested dict in place."""
    key, sep, raw = item.partition("=")
    parts = key.strip().split(".")
    if not sep or not all(p.strip() for p in parts):
        raise ConfigError(f"bad override {item!r}: expected dotted.key=value, e.g. time.t_end=0.1")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        raise ConfigError(f"bad override {item!r}: the value {raw!r} is not valid YAML") from None
    node = data
    for i, part in enumerate(parts[:-1]):
        part = part.strip()
        if node.get(part) is None:
            node[part] = {}
        node = node[part]
        if not isinstance(node, dict):
            raise ConfigError(f"bad override {item!r}: {'.'.join(parts[:i + 1])} is not a mapping")
    node[parts[-1].strip()] = value


def _model_target(annotation):
    """The model class (or tag -> class dict for a tagged union) behind an annotation."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    models = [a for a in typing.get_args(annotation) if isinstance(a, type) and issubclass(a, BaseModel)]
    if len(models) == 1:
        return models[0]
    if models and all("type" in m.model_fields for m in models):
        return {m.model_fields["type"].default: m for m in models}
    return None


def _walk(loc):
    """Dotted path of a pydantic error location (union tags dropped) and the model at it."""
    from .schema import RunConfig

    target, parts = RunConfig, []
    for item in loc:
        if isinstance(target, dict) and item in target:    # discriminated-union tag
            target = target[item]
            continue
        parts.append(f"[{item}]" if isinstance(item, int) else str(item))
        field = target.model_fields.get(item) if isinstance(target, type) else None
        target = _model_target(field.annotation) if field else None
    return ".".join(parts).replace(".[", "["), target


def _format_error(err) -> str:
    from .schema import PROBLEMS

    path, _ = _walk(err["loc"])
    kind, msg, value = err["type"], err["msg"], err.get("input")
    show_value = kind != "missing" and not (kind == "value_error" and isinstance(value, dict))
    if kind == "extra_forbidden":
        parent_path, parent = _walk(err["loc"][:-1])
        allowed = list(parent.model_fields) if isinstance(parent, type) else []
        where = f"in {parent_path}" if parent_path else "at the top level"
        msg = f"unknown key; allowed keys {where}: {', '.join(allowed)}"
        close = difflib.get_close_matches(str(err["loc"][-1]), allowed, n=1)
        if close:
            msg += f" (did you mean {close[0]}?)"
        show_value = False
    elif kind in ("union_tag_invalid", "union_tag_not_found"):
        path = f"{path}.type"
        msg = (f"{'unknown' if kind == 'union_tag_invalid' else 'missing'} problem type; "
               f"known problems: {', '.join(PROBLEMS)}")
        value, show_value = err.get("ctx", {}).get("tag"), kind == "union_tag_invalid"
    elif kind == "missing":
        msg = "required key is missing"
        if path == "problem":
            msg += f"; set problem.type to one of {', '.join(PROBLEMS)}"
    msg = msg.removeprefix("Value error, ")
    if path and (msg.startswith(path + " ") or msg.startswith(path + ".")):
        line = msg
    else:
        line = f"{path}: {msg}" if path else msg
    if show_value:
        shown = repr(value)
        line += f" (got {shown if len(shown) <= 80 else shown[:77] + '...'})"
    return line


# ----------------------------------------------------------------------------- writing
def resolved_yaml(config) -> str:
    """Compact YAML of the fully resolved config (kernel hfact and dt_output filled in)."""
    data = config.model_dump(mode="json")
    data["kernel"]["hfact"] = config.kernel.resolved_hfact
    data["time"]["dt_output"] = format_quantity(config.time.resolved_dt_output)
    return yaml.safe_dump(data, sort_keys=False, width=10**6)


def dump_commented_yaml(config) -> str:
    """A complete YAML of ``config``, every key preceded by a comment, that reads back equal."""
    lines = [
        f"# starsph run configuration '{config.name}' (problem: {config.problem.type}).",
        "# Plain numbers are code units (G = 1, the unit system of `units`); keys marked with a",
        "# physical type also take a string with units, e.g. t_end: 2 Myr, cs: 0.2 km/s.",
        "# Override any key on the command line with --set dotted.key=value.",
    ]
    _emit(config, config.model_dump(mode="json"), 0, lines)
    return "\n".join(lines) + "\n"


def _emit(model, data, depth, lines):
    from .schema import PROBLEM_CLASSES, PROBLEMS

    pad = "  " * depth
    for name, field in type(model).model_fields.items():
        if depth == 0:
            lines.append("")
        is_tag = name == "type" and type(model) in PROBLEM_CLASSES.values()
        comment = _comment(field, name, PROBLEMS if is_tag else None)
        lines.extend(pad + "# " + c.replace("\xa0", " ")
                     for c in textwrap.wrap(comment, max(40, 96 - len(pad)), break_on_hyphens=False))
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            lines.append(f"{pad}{name}:")
            _emit(value, data[name], depth + 1, lines)
        else:
            # vectors and mappings on one line: [x, y, z], {key: value}
            flow = isinstance(data[name], (list, dict))
            text = yaml.safe_dump({name: data[name]}, width=10**6, default_flow_style=flow)
            lines.append(pad + text.rstrip("\n").removeprefix("{").removesuffix("}")
                         if flow else pad + text.rstrip("\n"))


def _comment(field, name, problems=None) -> str:
    text = (field.description or name).rstrip(".")
    annotation = field.annotation
    args = typing.get_args(annotation)
    spec = _find_spec(annotation) or next((m for m in field.metadata if isinstance(m, QuantitySpec)), None)
    extras = []
    if problems:
        extras.append("one of " + ", ".join(problems) + " (each takes its own keys)")
    elif typing.get_origin(annotation) is typing.Literal:
        extras.append("one of " + ", ".join(map(str, args)))
    if spec is not None:
        extras.append(f"{kind_name(spec.dims)}, e.g. '{kind_example(spec.dims)}'"
                      + (", > 0" if spec.positive else ""))
    bounds = _bounds(field.metadata)
    if bounds:
        extras.append(bounds)
    extras = [e.replace(" ", "\xa0") if len(e) < 30 else e for e in extras]   # keep short ones whole
    return text + (f" [{'; '.join(extras)}]" if extras else "") + "."


def _find_spec(annotation):
    for arg in typing.get_args(annotation):
        if isinstance(arg, QuantitySpec):
            return arg
        found = _find_spec(arg)
        if found:
            return found
    return None


def _bounds(metadata) -> str:
    lo = hi = None
    for m in metadata:
        for attr, sym in (("gt", "("), ("ge", "[")):
            if getattr(m, attr, None) is not None:
                lo = (sym, getattr(m, attr))
        for attr, sym in (("lt", ")"), ("le", "]")):
            if getattr(m, attr, None) is not None:
                hi = (sym, getattr(m, attr))
    if lo and hi:
        return f"range {lo[0]}{lo[1]}, {hi[1]}{hi[0]}"
    if lo:
        return f"{'>' if lo[0] == '(' else '>='} {lo[1]}"
    if hi:
        return f"{'<' if hi[0] == ')' else '<='} {hi[1]}"
    return ""
