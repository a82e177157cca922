"""The Boss & Bodenheimer (1979) rotating cloud with an m = 2 perturbation of amplitude 0.5
(the standard test of Bate & Burkert 1997 and of Phantom, GANDALF and sphNG): the cloud
collapses into a bar whose two ends fragment into a binary near 1.25 free-fall times."""
import math

import numpy as np
import pytest

from starsph import driver
from starsph.config import config_from_text, default_config, resolved_yaml
from starsph.io.snapshot import find_snapshots, read_snapshot
from starsph.sinks import read_sink_log

RHO_0 = 1.989e33 / (4.0 / 3.0 * math.pi * 3.2e16**3)          # g/cm^3
T_FF = math.sqrt(3.0 * math.pi / (32.0 * 6.674e-8 * RHO_0)) / 3.15576e13   # Myr: 0.0176


def test_boss_bodenheimer_cloud_fragments_into_a_binary(tmp_path):
    """5000 particles, individual timesteps, to 1.31 t_ff.  Measured: two sinks form 0.0005 t_ff
    apart at 1.271 t_ff from 70 and 76 particles; at 0.0225 Myr they are 0.64 R apart with
    0.0306 and 0.0310 Msun, point symmetric about the rotation axis (|x_1 + x_2| = 0.0008
    |x_1 - x_2|), orbiting in the cloud's sense."""
    cfg = config_from_text(resolved_yaml(default_config("boss_bodenheimer")),
                           overrides=("time.t_end=0.023 Myr", "time.dt_output=0.023 Myr"))
    driver.run(cfg, tmp_path, progress=False)
    snap = read_snapshot(find_snapshots(tmp_path, cfg.name)[-1])
    units, sinks = snap.units, snap.sinks
    assert sinks is not None and sinks.n == 2, "the bar's two ends, and nothing else, form sinks"
    t_form = sinks.t_form * units.utime / 3.15576e13 / T_FF
    assert np.all((1.15 < t_form) & (t_form < 1.35)) and abs(t_form[1] - t_form[0]) < 0.02
    x, v, m = sinks.xyz, sinks.vxyz, sinks.m
    sep = np.linalg.norm(x[:, 0] - x[:, 1])
    radius = 3.2e16 / units.udist
    assert 0.3 * radius < sep < 0.8 * radius
    assert np.linalg.norm(x[:, 0] + x[:, 1]) < 0.05 * sep                # point symmetric
    assert np.cross(x[:, 0] - x[:, 1], v[:, 0] - v[:, 1])[2] > 0      # Omega is along +z
    assert abs(m[0] - m[1]) < 0.1 * m.mean()
    log = read_sink_log(tmp_path / f"{cfg.name}_sinks.txt")
    assert sorted(set(log["id"].tolist())) == sorted(sinks.id.tolist())
