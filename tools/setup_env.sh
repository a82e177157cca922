#!/usr/bin/env bash
# Create (or reuse) the project's virtual environment with everything starsph needs:
# numpy/numba/h5py/astropy/..., the MPI stack (mpich wheel + mpi4py) and PETSc/petsc4py
# built from source against that MPI.  The first run takes ~25 min (PETSc compiles);
# later runs reuse the environment, or pip's wheel cache if the venv was deleted.
#
#   bash tools/setup_env.sh            # creates ./.venv (override with STARSPH_VENV=path)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${STARSPH_VENV:-$root/.venv}"
stamp="$venv/.starsph-installed"
want="$(cat "$root/pyproject.toml" "$root/tools/setup_env.sh" | sha256sum | cut -d' ' -f1)"

if [[ -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
    exit 0                                    # already installed from these very files
fi

# PETSc's configure needs an installed BLAS/LAPACK; fetching one needs network access at build
# time (PETSc installation docs, petsc.org/release/install/; docs/design.md, Environment notes).
if ! ldconfig -p | grep -q 'liblapack\.so '; then
    if [[ $(id -u) -eq 0 ]]; then
        echo "[setup] installing Debian's liblapack-dev (BLAS/LAPACK for PETSc)"
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq liblapack-dev
    else
        echo "[setup] PETSc needs BLAS/LAPACK: run 'sudo apt-get install liblapack-dev' and retry" >&2
        exit 1
    fi
fi

python3 -m venv "$venv"
export PATH="$venv/bin:$PATH"                 # the mpich wheel's mpicc must be found by PETSc
pip_install() { python -m pip install --disable-pip-version-check -q "$@"; }
pip_install --upgrade pip setuptools wheel
echo "[setup] MPI stack (mpich, mpi4py)"
pip_install "numpy>=1.26,<3" "cython>=3" "mpich==5.0.2" "mpi4py==4.1.2"
if ! python -c "import petsc4py" 2>/dev/null; then
    echo "[setup] PETSc + petsc4py (from source the first time: ~25 min; cached afterwards)"
    export PETSC_CONFIGURE_OPTIONS="--with-x=0"
    pip_install "petsc==3.26.1" "petsc4py==3.26.1"
fi
echo "[setup] starsph and its test dependencies"
pip_install -e "$root[test]"
echo "$want" > "$stamp"
echo "[setup] environment ready: $venv"
