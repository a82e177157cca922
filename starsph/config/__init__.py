"""Run configuration: validated pydantic models read from (and written to) commented YAML.

>>> cfg = load_config("sod.yaml", ["time.t_end=0.1"])
>>> units = cfg.units.code_units()
>>> t_end = to_code(cfg.time.t_end, units, TIME)
"""
from .quantity import (DENSITY, ENERGY, FREQUENCY, LENGTH, MASS, PRESSURE, SPECIFIC_ENERGY,
                       TEMPERATURE, TIME, VELOCITY, QuantityType, parse_quantity, to_code)
from .schema import (KERNEL_HFACT, PROBLEM_CLASSES, PROBLEM_DEFAULTS, PROBLEMS,
                     ConductivityConfig, EosConfig, KelvinHelmholtzProblem, KernelConfig,
                     NumericsConfig, OutputConfig, RunConfig, SETUPS, SedovProblem, SodProblem,
                     State,
                     TimeConfig, UniformBoxProblem, UnitsConfig, ViscosityConfig, default_config)
from .yamlio import (RESTART_KEYS, ConfigError, apply_override, config_from_text,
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
    "resolved_yaml", "restart_config", "RESTART_KEYS", "parse_yaml",
]
