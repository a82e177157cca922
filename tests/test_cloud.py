"""The collapsing-cloud problem end to end: sinks form, mass is conserved through formation and
accretion, bad cloud and sink parameters get clear errors."""
import re

import astropy.units as u
import numpy as np
import pytest

from starsph import driver, load_snapshot
from starsph.config import (DENSITY, ConfigError, config_from_text, default_config,
                            resolved_yaml, to_code)
from starsph.io.evfile import read_ev
from starsph.io.snapshot import find_snapshots, read_snapshot


def cloud_config(*overrides):
    return config_from_text(resolved_yaml(default_config("cloud")), overrides=overrides)


@pytest.fixture(scope="module")
def cloud_run(tmp_path_factory):
    """The default cloud (the README's main job: magnetised, mu = 5, in a medium, individual
    steps), which forms sinks at 0.106 and 0.113 Myr; stopped at 0.114 Myr rather than 0.12
    (the steps after formation are short and CI time is precious).  Snapshots at 0, 0.05,
    0.1 and 0.114 Myr; the log records are kept for the tests."""
    import logging

    class Keep(logging.Handler):
        def __init__(self):
            super().__init__(logging.INFO)
            self.messages = []

        def emit(self, record):
            self.messages.append(record.getMessage())

    out = tmp_path_factory.mktemp("cloud")
    cfg = cloud_config("time.t_end=0.114 Myr", "time.dt_output=0.05 Myr")
    logger, keep = logging.getLogger("starsph"), Keep()
    level = logger.level
    logger.setLevel(logging.INFO)
    logger.addHandler(keep)
    try:
        driver.run(cfg, out, progress=False)
    finally:
        logger.removeHandler(keep)
        logger.setLevel(level)
    return cfg, out, keep.messages


def test_cloud_forms_two_sinks_and_conserves_mass(cloud_run):
    cfg, out, messages = cloud_run
    last = read_snapshot(find_snapshots(out, cfg.name)[-1])
    assert last.sinks is not None and last.sinks.n == 2          # as the README says
    ev = read_ev(out / f"{cfg.name}01.ev")
    assert ev["nsink"][-1] == last.sinks.n and ev["nsink"][0] == 0
    total = np.sum(last.particles.m) + np.sum(last.sinks.m)
    first = read_snapshot(find_snapshots(out, cfg.name)[0])
    assert total == pytest.approx(np.sum(first.particles.m), rel=1e-13)
    assert ev["msink"][-1] == pytest.approx(np.sum(last.sinks.m), rel=1e-12)
    # every sink started from gas just above the creation density, after 1.2 t_ff
    rho_crit = cfg.sinks.rho_crit.to_value("g/cm3")
    formed = [re.search(r"t = ([0-9.e+-]+) Myr: sink \d+ formed from \d+ particles .* at rho = "
                        r"([0-9.e+-]+) g/cm3", m) for m in messages]
    formed = [(float(f.group(1)), float(f.group(2))) for f in formed if f]
    assert len(formed) == 2
    for t_myr, rho in formed:
        assert 0.1 < t_myr < 0.114 and rho_crit < rho < 1.5 * rho_crit, (t_myr, rho)
    assert np.allclose(sorted(last.sinks.t_form * last.units.utime / 3.15576e13),
                       [t for t, _ in formed], rtol=1e-4)


def test_main_job_conserves_linear_momentum(cloud_run):
    """|sum m v| / sum m|v| at 0.1 Myr, before any sink: 1.7e-4 measured (Phantom's jet
    collapse, 1.1e5 particles: 1.6e-4).  It was 2.6e-2 while the Borve correction's net
    force drove the centre of mass."""
    cfg, out, _ = cloud_run
    snap = read_snapshot(find_snapshots(out, cfg.name)[2])
    assert snap.time * snap.units.utime / 3.15576e13 == pytest.approx(0.1, rel=1e-9)
    p = snap.particles
    ratio = np.linalg.norm(np.sum(p.m * p.vxyz, axis=1)) / np.sum(p.m * np.linalg.norm(p.vxyz, axis=0))
    assert ratio < 5e-4, ratio


def test_cloud_report_and_sink_log(cloud_run):
    cfg, out, _ = cloud_run
    assert (out / f"{cfg.name}_column_density.png").stat().st_size > 10_000
    from starsph.sinks import read_sink_log
    log = read_sink_log(out / f"{cfg.name}_sinks.txt")
    assert len(log["time"]) >= 1 and np.all(log["m"] > 0)
    snap = load_snapshot(find_snapshots(out, cfg.name)[-1])
    assert len(snap.sinks["m"]) >= 1 and snap.quantity("temperature").unit == "K"
    assert np.all(snap["temperature"] >= 9.99)          # 10 K gas, warmer once compressed


def test_underdense_cloud_gas_stays_at_the_cloud_temperature(cloud_run):
    """Price & Bate (2008) keep all cloud gas isothermal: the medium's warm branch ends at
    rho_cloud/7.5 (contrast 30), below anything the turbulent cloud reaches, so after the
    turbulence has made regions at a fifth of the mean density every cloud particle is at
    10 K (the old pressure plateau up to rho_cloud left a third of them at 10-50 K)."""
    cfg, out, _ = cloud_run
    snap = read_snapshot(find_snapshots(out, cfg.name)[1])            # 0.05 Myr
    p = snap.particles
    rho_c = cfg.problem.density(snap.units)
    cloud = p.iorig < cfg.problem.n                                    # the cloud comes first
    assert np.count_nonzero(cloud) > 7000                             # no sink has formed yet
    assert p.rho[cloud].min() < 0.3 * rho_c                           # underdense regions exist
    assert np.all(np.abs(p.temperature[cloud] - 10.0) < 1e-4)        # float32 on disk
    medium = ~cloud & (p.rho < 1.5 * rho_c / cfg.problem.medium.density_contrast)
    assert np.median(p.temperature[medium]) == pytest.approx(300.0, rel=1e-4)


@pytest.mark.parametrize("override, message", [
    (("sinks.r_acc=1 au",), "below the resolution"),
    (("sinks.rho_crit=1e-22 g/cm3",), "below the cloud's mean density"),
    (("problem.mass_to_flux=-3", "mhd.enabled=true"), "mass_to_flux must be a positive"),
    (("mhd.enabled=false",), "mhd.enabled is false"),
    (("eos.rho_breaks=[1e-14 g/cm3, 1e-16 g/cm3]", "eos.gammas=[1.4, 1.1]"), "must increase"),
    (("gravity.enabled=false",), "self-gravitating"),
])
def test_bad_cloud_input_names_the_key(override, message):
    with pytest.raises(ConfigError, match=message):
        cloud_config(*override)


COLD_CLOUD = ("problem.n=2000", "problem.turbulence=null", "sinks.r_acc=100 au",
              "time.dt_output=0.01 Myr", "time.t_end=0.1 Myr")


@pytest.fixture(scope="module")
def cold_cloud(tmp_path_factory):
    """The README cloud's configuration (individual steps, MHD, self-gravity, sinks, the
    periodic medium), made cold (no turbulence) and small (2000 particles) so that a central
    sink forms near 0.0815 Myr; snapshots every 0.01 Myr to 0.1 Myr."""
    cfg = cloud_config(*COLD_CLOUD)
    assert cfg.time.individual and cfg.mhd.enabled and cfg.problem.medium is not None
    ref = tmp_path_factory.mktemp("cold_cloud")
    driver.run(cfg, ref, progress=False)
    return ref


def test_restart_of_the_main_job_is_bitwise_identical(cold_cloud, tmp_path):
    """The cold cloud restarted from its 0.08 Myr snapshot (no sink yet) and from its 0.09 Myr
    snapshot (one sink) gives the uninterrupted run's snapshots bit for bit, sinks included,
    and the same .ev file and sink log."""
    import shutil
    ref = cold_cloud
    snaps = find_snapshots(ref, "cloud")
    nsinks = [getattr(read_snapshot(path).sinks, "n", 0) for path in snaps]
    assert nsinks[8] == 0 and nsinks[9] == 1
    for stop, until in ((8, "0.09 Myr"), (9, "0.1 Myr")):
        run_dir = tmp_path / f"stopped_{stop}"
        shutil.copytree(ref, run_dir)
        for later in find_snapshots(run_dir, "cloud")[stop + 1:]:
            later.unlink()                                       # as if it had stopped there
        driver.restart(run_dir, overrides=[f"time.t_end={until}"])
        last = find_snapshots(run_dir, "cloud")[-1]
        a, b = read_snapshot(last), read_snapshot(ref / last.name)
        assert (a.time, a.step, a.dt_next) == (b.time, b.step, b.dt_next), last.name
        for field in a.particles.fields:
            if field.restart:
                assert np.array_equal(getattr(a.particles, field.name),
                                      getattr(b.particles, field.name)), (last.name, field.name)
        sa, sb = a.sinks.to_snapshot_dict(), b.sinks.to_snapshot_dict()
        assert sa.keys() == sb.keys()
        for key in sa:
            assert np.array_equal(sa[key], sb[key]), (last.name, key)
        if until == "0.1 Myr":
            for name in ("cloud01.ev", "cloud_sinks.txt"):
                assert (run_dir / name).read_text() == (ref / name).read_text(), name


def momentum_ratio(snap):
    """|sum m v| / sum m |v| over gas and sinks."""
    p, s = snap.particles, snap.sinks
    mom = np.sum(p.m * p.vxyz, axis=1)
    scale = np.sum(p.m * np.linalg.norm(p.vxyz, axis=0))
    if s is not None and s.n:
        mom = mom + np.sum(s.m * s.vxyz, axis=1)
        scale += np.sum(s.m * np.linalg.norm(s.vxyz, axis=0))
    return np.linalg.norm(mom) / scale


def test_individual_steps_match_global_steps_through_sink_formation(cold_cloud, tmp_path):
    """The cold cloud (MHD, gravity, barotropic, sinks: the campaigns' physics) on global
    steps: the sink forms at the same time (measured 1.3e-5 apart, relative), holds the same
    mass at 0.09 Myr (1559 and 1560 particles), rho_max agrees within 0.2 % before the sink
    (0.08 Myr), and after it the mass of gas denser than 1e-17 g/cm3 agrees within 0.5 %
    (0.09 Myr).  After the sink, rho_max itself is that of the few particles at the accretion
    radius and jumps by up to a factor 2 from step to step as they are accreted (7.5e6 to
    1.5e7 code units over the global run's last 0.0005 code times), so it is not compared at
    one instant.  Linear momentum after the sink forms: 9.0e-5
    of its scale on global steps, 2.6e-3 on individual steps at 0.09 Myr.  The latter is the
    block steps' integration error in the gas self-gravity and pressure of the accreting
    gas, not a bookkeeping gap: halving C_force and C_cour halves it, accreting only
    particles whose step ends does not change it, and so does not the settling of the
    prepaid kicks of accreted gas."""
    cfg = cloud_config(*COLD_CLOUD, "time.individual=false", "time.t_end=0.09 Myr")
    driver.run(cfg, tmp_path, progress=False)
    glob = [read_snapshot(p) for p in find_snapshots(tmp_path, "cloud")[8:10]]
    ind = [read_snapshot(p) for p in find_snapshots(cold_cloud, "cloud")[8:10]]
    nsink = [getattr(snap.sinks, "n", 0) for snap in glob + ind]
    assert nsink == [0, 1, 0, 1]
    assert glob[1].sinks.t_form[0] == pytest.approx(ind[1].sinks.t_form[0], rel=1e-3)
    assert glob[1].sinks.m[0] == pytest.approx(ind[1].sinks.m[0], rel=1e-2)
    assert glob[0].particles.rho.max() == pytest.approx(ind[0].particles.rho.max(), rel=0.01)
    units = cloud_config(*COLD_CLOUD).units.code_units()
    dense = to_code(1e-17 * u.g / u.cm**3, units, DENSITY)
    mass = [np.sum(s.particles.m[s.particles.rho > dense]) for s in (glob[1], ind[1])]
    assert mass[0] == pytest.approx(mass[1], rel=0.02)
    assert momentum_ratio(glob[1]) < 5e-4
    assert momentum_ratio(ind[1]) < 5e-3


def test_cloud_in_a_medium_starts_in_pressure_equilibrium():
    """problem.medium: a 30:1 medium in a periodic cube of side 4R, at rest, threaded by the
    cloud's field; the EOS gets a 300 K warm branch (10 K x 30), so after the first density
    evaluation the medium's pressure matches the cloud's (median, within 10%)."""
    from starsph.driver import new_simulation
    cfg = cloud_config("problem.n=2000", "problem.medium={density_contrast: 30}",
                       "mhd.enabled=true", "problem.mass_to_flux=5")
    assert cfg.eos.warm_medium is None                  # derived, so it follows the cloud
    rho_medium = cfg.problem.density(cfg.units.code_units()) / 30
    assert cfg.barotropic_table().temperature(np.array([0.5 * rho_medium]))[0] == \
        pytest.approx(300.0, rel=1e-9)
    sim = new_simulation(cfg)
    st = sim.state
    radius = cfg.problem.radius.to_value("pc")                      # code length is 1 pc
    # the lattice medium is 6 cells across at n = 2000: its box is 4R to half a cell
    assert np.allclose(st.box.size, 4 * radius, rtol=0.08) and all(st.box.periodic)
    sim.initialise()
    p = st.particles
    r = np.sqrt(np.sum(p.xyz**2, axis=0))
    cloud, medium = r < 0.7 * radius, r > 1.3 * radius
    vol = np.prod(st.box.size) - 4.0 / 3.0 * np.pi * radius**3
    # the medium's particles (after the 2000 of the cloud) hold its volume at rho_0 / 30
    assert (p.n - 2000) / 2000 == pytest.approx(vol / (30 * 4.1888 * radius**3), rel=0.01)
    assert np.all(p.vxyz[:, r > 1.05 * radius] == 0.0)
    assert np.all(np.abs(p.vxyz[:, cloud]).sum(axis=0) > 0.0)
    assert np.ptp(p.Bxyz[2]) < 1e-12 * np.abs(p.Bxyz[2]).max()         # one uniform field
    assert np.median(p.rho[cloud]) / np.median(p.rho[medium]) == pytest.approx(30, rel=0.1)
    assert np.median(p.pressure[medium]) == pytest.approx(np.median(p.pressure[cloud]),
                                                          rel=0.1)
    assert np.median(p.temperature[medium]) == pytest.approx(300.0, rel=0.1)


def test_isothermal_medium_is_refused():
    with pytest.raises(ConfigError, match="isothermal medium"):
        cloud_config("problem.medium={density_contrast: 30}", "eos.type=isothermal",
                     "eos.cs=0.2 km/s", "eos.preset=phantom_ieos8")
