# Quickstart: the small default cloud (`starsph new cloud`) at three mass-to-flux ratios.
#
#   .venv/bin/starsph campaign expand campaigns/quickstart.yaml
#   mpirun -n 2 .venv/bin/starsph campaign run campaigns/quickstart.yaml --out runs/quickstart
#   .venv/bin/starsph campaign status runs/quickstart
#
# The README's main job at mu = infinity, 10 and 3: 5 Msun of 10 K gas in a sphere of
# radius 0.05 pc with 8000 particles (plus ~3700 in the surrounding medium), k^-4 turbulence
# at virial ratio 1, run to 0.12 Myr (1.4 t_ff).  mu = infinity is the hydrodynamic cloud: no
# field and SPMHD off.  Measured on the project's 2-core machine (shared, load 1-3.5), 1
# thread per member, warm Numba cache: 6.9 min with mpirun -n 2, 10.5 min without mpirun;
# mu = inf, 10 and 3 form 6, 5 and 2 sinks.
campaign: quickstart
description: >-
  The small default cloud at mu = infinity, 10 and 3 times critical (a small Price & Bate
  2008 sweep, 8000 cloud particles); every member forms sinks.
base: cloud
threads: 1
set:
  problem.n: 8000
sweep:
  zip:
    problem.mass_to_flux: [null, 10, 3]
    mhd.enabled: [false, true, true]
