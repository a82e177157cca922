# Price & Bate (2008, MNRAS 385, 1820): the turbulent 50 Msun cloud of Bate, Bonnell & Bromm
# (2003) swept over the mass-to-flux ratio, mu = infinity, 20, 10, 5 and 3 times critical.
#
#   starsph campaign expand campaigns/price_bate_2008.yaml
#   starsph campaign batch campaigns/price_bate_2008.yaml --nodes 5 --ranks-per-node 1 \
#       --threads 64 --time 48:00:00 --out runs/price_bate_2008        # then: sbatch ...
#
# The cloud: 50 Msun, diameter 0.375 pc (R = 0.1875 pc, rho = 1.2e-19 g/cm3, t_ff = 1.9e5 yr),
# 10 K (mu_gas = 2.46), a k^-4 solenoidal velocity field at rms Mach 6.4 (E_kin = |E_grav|),
# a uniform field along z set by mu (B0 = 9.7, 19.4, 38.9, 64.8 uG for mu = 20, 10, 5, 3),
# the barotropic EOS of Price & Bate (P ~ rho^7/5 above 1e-14 g/cm3), sinks created above
# 1e-10 g/cm3 with r_acc = 5 au, run to 1.5 t_ff = 0.285 Myr.  As in every starsph cloud the
# sphere sits in a 30 times less dense medium filling a periodic cube of side 4 R (Price & Bate
# 2007), which holds the field lines; gravity is isolated.
#
# Resolution: 1.0e6 cloud particles (~4.8e5 more in the medium), a particle mass of 5e-5 Msun,
# so the 1 Msun mean thermal Jeans mass holds 2e4 particles and the minimum resolvable mass
# (~100 particles, Bate & Burkert 1997) is 0.005 Msun.  Bate, Bonnell & Bromm (2003) used
# 3.5e6; give --set problem.n=3500000 for that (3.5^(4/3) = 5.3 times the cost).
# Cost (campaigns/README.md): an estimated 1e3-1e4 core-hours per member, most of it after
# the first sinks form, and 27 GB of snapshots per member: a cluster job.
campaign: price_bate_2008
description: >-
  Price & Bate (2008): the BBB03 50 Msun turbulent cloud at mu = infinity, 20, 10, 5, 3
  (1e6 cloud particles, barotropic EOS, sinks at 1e-10 g/cm3 with r_acc = 5 au, to 1.5 t_ff).
base: cloud
set:
  problem.mass: 50 Msun
  problem.radius: 0.1875 pc
  problem.n: 1000000
  problem.turbulence.virial_ratio: null
  problem.turbulence.rms_mach: 6.4
  problem.turbulence.power_index: -4.0
  problem.turbulence.seed: 42
  eos.preset: price_bate_2008
  sinks.rho_crit: 1e-10 g/cm3
  sinks.r_acc: 5 au
  time.t_end: 0.285 Myr
  time.dt_output: 0.005 Myr
  time.dt_max: 0.0005 Myr
sweep:
  zip:
    problem.mass_to_flux: [null, 20, 10, 5, 3]
    mhd.enabled: [false, true, true, true, true]
