"""Names of a package imported on first use (PEP 562), so that importing the package (for its
config section or its snapshot fields) loads no Numba or PETSc."""
import importlib


def lazy_exports(package: str, exports: dict):
    """``(__getattr__, __dir__, __all__)`` for ``package`` whose name -> submodule map is
    ``exports``: each name is imported from its submodule on first access and then cached."""
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name):
        if name in exports:
            value = getattr(importlib.import_module(f".{exports[name]}", package), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    names = list(exports)

    def __dir__():
        return sorted(list(namespace) + names)

    return __getattr__, __dir__, names
