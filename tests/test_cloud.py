"""The collapsing-cloud problem end to end: sinks form, mass is conserved through formation and
accretion, bad cloud and sink parameters get clear errors."""
import numpy as np
import pytest

from starsph import driver, load_snapshot
from starsph.config import ConfigError, config_from_text, default_config, resolved_yaml
from starsph.io.evfile import read_ev
from starsph.io.snapshot import find_snapshots, read_snapshot


# The default cloud is magnetised, in a medium, on individual steps; these make it the
# hydrodynamic cloud in vacuum on global steps, whose numbers the tests below measured.
HYDRO = ("mhd.enabled=false", "problem.mass_to_flux=null", "problem.medium=null",
         "time.individual=false", "time.dt_max=null")


def cloud_config(*overrides):
    return config_from_text(resolved_yaml(default_config("cloud")), overrides=overrides)


@pytest.fixture(scope="module")
def cloud_run(tmp_path_factory):
    """The default cloud (the README's main job: magnetised, mu = 5, in a medium, individual
    steps), which forms sinks at 0.108 and 0.111 Myr; stopped at 0.114 Myr rather than 0.12
    (the steps after formation are short and CI time is precious)."""
    out = tmp_path_factory.mktemp("cloud")
    cfg = cloud_config("time.t_end=0.114 Myr", "time.dt_output=0.038 Myr")
    driver.run(cfg, out, progress=False)
    return cfg, out


def test_cloud_forms_sinks_and_conserves_mass(cloud_run):
    cfg, out = cloud_run
    last = read_snapshot(find_snapshots(out, cfg.name)[-1])
    assert last.sinks is not None and last.sinks.n >= 1
    ev = read_ev(out / f"{cfg.name}01.ev")
    assert ev["nsink"][-1] == last.sinks.n and ev["nsink"][0] == 0
    total = np.sum(last.particles.m) + np.sum(last.sinks.m)
    first = read_snapshot(find_snapshots(out, cfg.name)[0])
    assert total == pytest.approx(np.sum(first.particles.m), rel=1e-13)
    assert ev["msink"][-1] == pytest.approx(np.sum(last.sinks.m), rel=1e-12)
    # every sink started at the density threshold, in a collapsing region
    rho_crit = cfg.sinks.rho_crit
    assert last.particles.rho.max() * last.units.udens < 1e3 * rho_crit.to_value("g/cm3")


def test_cloud_report_and_sink_log(cloud_run):
    cfg, out = cloud_run
    assert (out / f"{cfg.name}_column_density.png").stat().st_size > 10_000
    from starsph.sinks import read_sink_log
    log = read_sink_log(out / f"{cfg.name}_sinks.txt")
    assert len(log["time"]) >= 1 and np.all(log["m"] > 0)
    snap = load_snapshot(find_snapshots(out, cfg.name)[-1])
    assert len(snap.sinks["m"]) >= 1 and snap.quantity("temperature").unit == "K"
    assert np.all(snap["temperature"] >= 9.99)          # 10 K gas, warmer once compressed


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


def test_restart_with_sinks_is_bitwise_identical(tmp_path):
    """A cold (turbulence-free) 2000-particle cloud forms a central sink between 0.08 and
    0.09 Myr; stopping at 0.09 Myr (a sink present) and restarting gives the uninterrupted
    run's 0.1 Myr snapshot bit for bit, sinks included, and the same sink log."""
    common = (*HYDRO, "problem.n=2000", "problem.turbulence=null", "sinks.r_acc=100 au",
              "time.dt_output=0.01 Myr")
    ref, out = tmp_path / "ref", tmp_path / "stopped"
    driver.run(cloud_config(*common, "time.t_end=0.1 Myr"), ref, progress=False)
    driver.run(cloud_config(*common, "time.t_end=0.09 Myr"), out, progress=False)
    assert read_snapshot(find_snapshots(out, "cloud")[-1]).sinks.n == 1
    driver.restart(out, overrides=["time.t_end=0.1 Myr"])
    a = read_snapshot(find_snapshots(out, "cloud")[-1])
    b = read_snapshot(find_snapshots(ref, "cloud")[-1])
    assert (a.time, a.step) == (b.time, b.step)
    for field in a.particles.fields:
        if field.restart:
            assert np.array_equal(getattr(a.particles, field.name),
                                  getattr(b.particles, field.name)), field.name
    sa, sb = a.sinks.to_snapshot_dict(), b.sinks.to_snapshot_dict()
    assert sa.keys() == sb.keys()
    for key in sa:
        assert np.array_equal(sa[key], sb[key]), key
    assert (out / "cloud_sinks.txt").read_text() == (ref / "cloud_sinks.txt").read_text()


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
    assert np.count_nonzero(r > radius) / 2000 == pytest.approx(vol / (30 * 4.1888 * radius**3),
                                                                rel=0.01)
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
