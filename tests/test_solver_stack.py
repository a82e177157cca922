"""The MPI and PETSc stack that radiation and domain decomposition build on, installed by the
project's own set-up: mpi4py on the mpich wheel under ``mpiexec -n 2``, and a petsc4py Krylov
solve checked against the exact solution of the discrete Poisson problem."""
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

MPIEXEC = Path(sys.executable).parent / "mpiexec"

POISSON = textwrap.dedent("""
    import sys
    import numpy as np
    import petsc4py
    petsc4py.init([])
    from petsc4py import PETSc
    n = 200
    A = PETSc.Mat().createAIJ([n, n], nnz=3, comm=PETSc.COMM_WORLD)
    lo, hi = A.getOwnershipRange()
    for i in range(lo, hi):                  # -u'' = f on a uniform grid, Dirichlet ends
        A.setValue(i, i, 2.0)
        if i > 0:
            A.setValue(i, i - 1, -1.0)
        if i < n - 1:
            A.setValue(i, i + 1, -1.0)
    A.assemble()
    x_exact = A.createVecLeft()
    x_exact.setValues(range(lo, hi), np.sin(np.pi * np.arange(lo, hi) / n) ** 2)
    x_exact.assemble()
    b = A.createVecLeft()
    A.mult(x_exact, b)
    ksp = PETSc.KSP().create(comm=PETSc.COMM_WORLD)
    ksp.setOperators(A)
    ksp.setType("cg")
    ksp.getPC().setType("jacobi")
    ksp.setTolerances(rtol=1e-12, atol=0.0, max_it=2000)
    x = A.createVecRight()
    ksp.solve(b, x)
    x.axpy(-1.0, x_exact)
    err = x.norm(PETSc.NormType.INFINITY)
    if PETSc.COMM_WORLD.getRank() == 0:
        print(f"size={PETSc.COMM_WORLD.getSize()} reason={ksp.getConvergedReason()} "
              f"its={ksp.getIterationNumber()} err={err:.3e}")
""")


def run_parallel(code, nproc=2):
    return subprocess.run([str(MPIEXEC), "-n", str(nproc), sys.executable, "-c", code],
                          capture_output=True, text=True, timeout=300)


def test_mpi4py_allreduce_on_two_ranks():
    code = ("from mpi4py import MPI\n"
            "import numpy as np\n"
            "c = MPI.COMM_WORLD\n"
            "tot = c.allreduce(np.arange(10.0)[c.rank::c.size].sum())\n"
            "seen = c.gather((c.rank, c.size, float(tot)))\n"
            "if c.rank == 0:\n"
            "    print(seen)\n")
    res = run_parallel(code)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[(0, 2, 45.0), (1, 2, 45.0)]"    # one writer: no interleaving


def _parse(stdout):
    fields = dict(item.split("=") for item in stdout.splitlines()[0].split())
    return int(fields["size"]), int(fields["reason"]), float(fields["err"])


def test_petsc_krylov_solve_serial():
    res = subprocess.run([sys.executable, "-c", POISSON], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    size, reason, err = _parse(res.stdout)
    assert size == 1 and reason > 0 and err < 1e-8


def test_petsc_krylov_solve_distributed():
    res = run_parallel(POISSON)
    assert res.returncode == 0, res.stderr
    size, reason, err = _parse(res.stdout)
    assert size == 2 and reason > 0 and err < 1e-8
    assert np.isfinite(err)
