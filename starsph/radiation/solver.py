"""PETSc Krylov solve of a sparse system given as CSR arrays (petsc4py).

The matrix comes from the radiation stage's Numba assembly, rows in tree order with their
columns ascending (the CSR neighbour lists); a global particle id layout is what the MPI
decomposition will distribute.  A solve that does not converge raises
:class:`RadiationSolveError` with the reason PETSc gives (KSPConvergedReason), never a silent
continuation.

:class:`KrylovSolver` holds one sparsity pattern (one update's neighbour lists): the AIJ
matrix is built once on it, sharing its value array with PETSc, and each solve of the Picard
iteration only refreshes the values; with ``reuse_pc`` the preconditioner set up for the
first solve serves the later ones (their matrices differ only by the lagged limiter, opacity
and linearisation), which saves GAMG's set-up, and CG still converges to the solution of the
current matrix; a solve that fails with the kept preconditioner (it can be stale: GAMG's
smoother bound, DIVERGED_INDEFINITE_PC) is redone once with a fresh set-up.  :func:`solve_csr` is the one-shot form.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from petsc4py import PETSc


class RadiationSolveError(RuntimeError):
    """The implicit radiation solve failed (Krylov divergence or nonlinear non-convergence)."""


_REASONS = {getattr(PETSc.KSP.ConvergedReason, k): k for k in dir(PETSc.KSP.ConvergedReason)
            if k.isupper()}
KSP_TYPES = ("cg", "gmres", "fgmres", "bcgs", "minres", "richardson", "preonly")
PC_TYPES = ("gamg", "jacobi", "icc", "ilu", "sor", "bjacobi", "none", "lu", "cholesky")
_PREFIX = itertools.count()


@dataclass(frozen=True)
class KrylovSettings:
    """Krylov method, preconditioner and tolerances (``radiation.solver`` in the YAML).

    ``options``: further PETSc options of this solve as (name, value) pairs without the
    leading dash, e.g. (("pc_gamg_threshold", "0.02"),); ``reuse_pc``: keep the
    preconditioner of the first solve of a :class:`KrylovSolver` for its later solves."""
    ksp_type: str = "cg"
    pc_type: str = "gamg"
    rtol: float = 1e-8
    atol: float = 1e-50
    max_it: int = 500
    options: tuple = ()
    reuse_pc: bool = False

    def __post_init__(self):
        if self.ksp_type not in KSP_TYPES:
            raise ValueError(f"radiation.solver.ksp_type {self.ksp_type!r} is not one of "
                             f"{', '.join(KSP_TYPES)}")
        if self.pc_type not in PC_TYPES:
            raise ValueError(f"radiation.solver.pc_type {self.pc_type!r} is not one of "
                             f"{', '.join(PC_TYPES)}")
        if not (0.0 < self.rtol < 1.0):
            raise ValueError(f"radiation.solver.rtol must lie in (0, 1), got {self.rtol!r}")
        if self.max_it < 0:
            raise ValueError(f"radiation.solver.max_it must be >= 0, got {self.max_it!r}")
        for item in self.options:
            if (not isinstance(item, tuple) or len(item) != 2 or not isinstance(item[0], str)
                    or item[0].startswith("-")):
                raise ValueError(f"radiation.solver.options entry {item!r} is not a PETSc option "
                                 "name (without the leading '-') and its value, e.g. "
                                 "pc_gamg_threshold: 0.02")


@dataclass
class SolveResult:
    x: np.ndarray
    iterations: int
    residual: float          # final (preconditioned) residual norm PETSc reports
    reason: str


class KrylovSolver:
    """PETSc KSP on one CSR pattern (offsets, columns): :meth:`solve` for each set of values
    on it (module docstring).  Call :meth:`close`, or use it as a context manager."""

    def __init__(self, offsets: np.ndarray, columns: np.ndarray,
                 settings: KrylovSettings = KrylovSettings()):
        self.settings = settings
        n = offsets.shape[0] - 1
        self.n = n
        ai = np.ascontiguousarray(offsets, dtype=PETSc.IntType)
        aj = np.ascontiguousarray(columns, dtype=PETSc.IntType)
        self._values = np.zeros(aj.shape[0], dtype=PETSc.ScalarType)   # PETSc reads these
        self._csr = (ai, aj, self._values)
        self.A = PETSc.Mat().createAIJWithArrays((n, n), self._csr, comm=PETSc.COMM_SELF)
        self.A.assemble()
        self.b = PETSc.Vec().createSeq(n, comm=PETSc.COMM_SELF)
        self.x = PETSc.Vec().createSeq(n, comm=PETSc.COMM_SELF)
        self.ksp = PETSc.KSP().create(comm=PETSc.COMM_SELF)
        self.ksp.setOperators(self.A)
        self.ksp.setType(settings.ksp_type)
        self.ksp.getPC().setType(settings.pc_type)
        self.ksp.setTolerances(rtol=settings.rtol, atol=settings.atol, max_it=settings.max_it)
        prefix = f"starsph_rad{next(_PREFIX)}_"
        self.ksp.setOptionsPrefix(prefix)
        # in the options database until close(): the multigrid levels read theirs
        # (mg_levels_*) when the first solve sets the preconditioner up
        self._options = PETSc.Options(prefix)
        for name, value in settings.options:
            self._options[name] = value
        self.ksp.setFromOptions()
        self.solves = 0
        self.retries = 0           # solves redone with a fresh preconditioner (reuse_pc)

    @property
    def values(self) -> np.ndarray:
        """The matrix's value array that PETSc reads: values written into it in place need
        no copy (pass it to :meth:`solve`)."""
        return self._values

    def solve(self, values: np.ndarray, rhs: np.ndarray, x0: np.ndarray | None = None,
              rtol: float | None = None, fresh: bool = False) -> SolveResult:
        """Solve A x = rhs with A's values ``values`` on the pattern, to the settings' rtol or
        ``rtol`` (``fresh``: set the preconditioner up for this matrix even with reuse_pc);
        raises :class:`RadiationSolveError` with PETSc's reason if it does not converge."""
        s = self.settings
        self.ksp.setTolerances(rtol=s.rtol if rtol is None else float(rtol))
        if values is not self._values:
            self._values[:] = values
        self.A.assemble()                      # the values changed: a new matrix state
        self.b.setArray(np.ascontiguousarray(rhs, np.float64))
        if x0 is None:
            self.x.set(0.0)
        else:
            self.x.setArray(np.ascontiguousarray(x0, np.float64))
        self.ksp.setInitialGuessNonzero(x0 is not None)
        reused = s.reuse_pc and self.solves > 0 and not fresh
        self.ksp.getPC().setReusePreconditioner(reused)
        self.ksp.solve(self.b, self.x)
        self.solves += 1
        code = self.ksp.getConvergedReason()
        if code <= 0 and reused:
            # a kept preconditioner can be stale for this matrix (GAMG's Chebyshev smoother
            # keeps the old eigenvalue bound and the V-cycle can turn indefinite): set it up
            # afresh for this matrix, from the same start, and keep that one from here on
            self.retries += 1
            if x0 is None:
                self.x.set(0.0)
            else:
                self.x.setArray(np.ascontiguousarray(x0, np.float64))
            self.ksp.getPC().setReusePreconditioner(False)
            self.ksp.solve(self.b, self.x)
            code = self.ksp.getConvergedReason()
        reason = _REASONS.get(code, str(code))
        result = SolveResult(self.x.getArray().copy(), self.ksp.getIterationNumber(),
                             self.ksp.getResidualNorm(), reason)
        if code <= 0:
            raise RadiationSolveError(
                f"PETSc {s.ksp_type}/{s.pc_type} did not converge: {reason} after "
                f"{result.iterations} iterations (residual {result.residual:.3e}); raise "
                f"radiation.solver.max_it, loosen rtol or choose another ksp_type/pc_type")
        return result

    def close(self) -> None:
        for name, _ in self.settings.options:
            self._options.delValue(name)
        for obj in (self.ksp, self.A, self.b, self.x):
            obj.destroy()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def solve_csr(offsets: np.ndarray, columns: np.ndarray, values: np.ndarray, rhs: np.ndarray,
              settings: KrylovSettings = KrylovSettings(), x0: np.ndarray | None = None
              ) -> SolveResult:
    """Solve A x = rhs for the CSR matrix (offsets, columns, values) with PETSc's KSP."""
    with KrylovSolver(offsets, columns, settings) as solver:
        return solver.solve(values, rhs, x0)
