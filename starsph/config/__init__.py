"""Run configuration: validated pydantic models read from (and written to) commented YAML.

>>> cfg = load_config("sod.yaml", ["time.t_end=0.1"])
>>> units = cfg.units.code_units()
>>> t_end = to_code(cfg.time.t_end, units, TIME)
"""
from .quantity import (DENSITY, ENERGY, FREQUENCY, LENGTH, MASS, PRESSURE, SPECIFIC_ENERGY,
                       TEMPERATURE, TIME, VELOCITY, QuantityType, parse_quantity, to_code)
from .yamlio import (RESTART_KEYS, restart_keys, ConfigError, apply_override, config_from_text,
                     dump_commented_yaml, load_config, parse_yaml, resolved_yaml,
                     restart_config)

__all__ = [
    "LENGTH", "MASS", "TIME", "VELOCITY", "DENSITY", "SPECIFIC_ENERGY", "PRESSURE", "ENERGY",
    "FREQUENCY", "TEMPERATURE", "QuantityType", "parse_quantity", "to_code",
    "KERNEL_HFACT", "PROBLEM_CLASSES", "PROBLEM_DEFAULTS", "PROBLEMS", "SETUPS", "RunConfig",
    "UnitsConfig",
    "KernelConfig", "EosConfig", "ViscosityConfig", "ConductivityConfig", "TimeConfig",
    "NumericsConfig", "OutputConfig", "State", "SodProblem", "SedovProblem",
    "KelvinHelmholtzProblem", "UniformBoxProblem", "default_config",
    "ConfigError", "load_config", "config_from_text", "apply_override", "dump_commented_yaml",
    "resolved_yaml", "restart_config", "RESTART_KEYS", "restart_keys", "parse_yaml",
]

# The names of .schema are imported on first use (PEP 562): the problems' and the physics'
# config modules import .base, and loading .schema (which assembles the run's model from
# them) only when it is asked for lets any of them be imported first.
_SCHEMA_NAMES = {"KERNEL_HFACT", "PROBLEM_CLASSES", "PROBLEM_DEFAULTS", "PROBLEMS", "SETUPS",
                 "RunConfig", "UnitsConfig", "KernelConfig", "EosConfig", "ViscosityConfig",
                 "ConductivityConfig", "TimeConfig", "NumericsConfig", "OutputConfig", "State",
                 "SodProblem", "SedovProblem", "KelvinHelmholtzProblem", "UniformBoxProblem",
                 "default_config"}


def __getattr__(name):
    if name in _SCHEMA_NAMES:
        from . import schema
        value = getattr(schema, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
