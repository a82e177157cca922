# Price & Bate (2009, MNRAS 398, 33): the Price & Bate (2008) sweep over the mass-to-flux ratio
# (mu = infinity, 20, 10, 5, 3 times critical) repeated with radiation, each member with and
# without it: the barotropic EOS, or the ideal gas with implicit two-temperature flux-limited
# diffusion (docs/radiation.md, "The cloud with radiation").
#
#   starsph campaign expand campaigns/price_bate_2009.yaml
#
# The cloud, the medium and the sinks are those of price_bate_2008.yaml.  With radiation: the
# ideal gas at 10 K (problem.temperature, mu = 2.381), gamma = 5/3 (eos.gamma; 1.4 compares
# directly with the barotropic law's 7/5 above 1e-14 g/cm3), Bell & Lin (1994) opacities, the
# medium as the radiation boundary (E held at a (10 K)^4, its gas held at the 300 K of its
# pressure balance), radiation.dt_exchange 0.1 (the gas energy changes by at most ~10 % per
# update at the exchange rate; the default 0.01 made the 2000-particle test cloud take 20 yr
# steps) and Picard tolerance 1e-6.  Not in these runs: the radiation pressure lambda E (its
# force and its work on the radiation, `radiation.radiation_force`, off by default until its
# energy budget closes in the cloud; docs/radiation.md), and Price & Bate's realistic sink
# treatment.  Cost: the radiation members add the implicit update once per
# block (docs/radiation.md gives its cost per step); the estimate of price_bate_2008.yaml holds
# for the barotropic members.
campaign: price_bate_2009
description: >-
  Price & Bate (2009): the 50 Msun turbulent cloud at mu = infinity, 20, 10, 5, 3, each with the
  barotropic EOS and with the ideal gas and implicit flux-limited diffusion.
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
    - problem.mass_to_flux: [null, 20, 10, 5, 3]
      mhd.enabled: [false, true, true, true, true]
    - radiation.enabled: [false, true]
      eos.type: [barotropic, adiabatic]
      radiation.boundary.type: [none, medium]
      radiation.dt_exchange: [0.01, 0.1]
      radiation.nonlinear.rtol: [1.0e-8, 1.0e-6]
labels:
  radiation.enabled: rad
