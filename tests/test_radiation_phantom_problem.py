"""Phantom's implicit radiation test problem (tools/rad_phantom_compare.py, docs/radiation_phantom.md)
on starsph's update at Phantom's resolution, psep 1/32 (1536 particles).

The update, with the defaults a run's radiation section builds (CG/ICC, inexact Picard), is
checked against an independent solve of the same backward-Euler equations (SciPy CG to 1e-13 on
the pure-diffusion matrix) and its spatial operator against the continuum decay rate; the
lattice against the structure of Phantom's close-packed set-up."""
import importlib.util
import math
import pathlib

import numpy as np
import pytest

TOOL = pathlib.Path(__file__).resolve().parents[1] / "tools" / "rad_phantom_compare.py"
spec = importlib.util.spec_from_file_location("rad_phantom_compare", TOOL)
tool = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tool)


@pytest.fixture(scope="module")
def problem():
    fld, _ = tool.default_update()
    return tool.particles(32), fld


def test_the_lattice_is_phantoms_close_packed_one():
    """set_unifdis('closepacked'), periodic: nx = 32 rows of spacing 1/32 along x, ny even and
    nz a multiple of 3 (32 x 8 x 6), every particle at least 0.79 psep from the others (the
    stretched y and z spacings: 0.025 and 0.0333 against the ideal 0.0271 and 0.0255)."""
    xyz = tool.closepacked(1.0 / 32)
    assert xyz.shape[1] == 32 * 8 * 6
    box = tool.BOX_HI - tool.BOX_LO
    d = xyz[:, :, None] - xyz[:, None, :]
    d -= box[:, None, None] * np.round(d / box[:, None, None])
    r = np.sqrt(np.sum(d * d, axis=0)) + np.eye(xyz.shape[1])
    assert r.min() > 0.79 / 32


def test_the_phantom_form_of_the_operator_without_grad_h_is_starsphs(problem):
    """The numpy kernel-gradient weights of the Phantom form, with Omega = 1, are the pair
    weights of starsph's ImplicitFLD (the two operators differ only by the grad-h factors)."""
    p, fld = problem
    q = dict(p, omega=np.ones_like(p["omega"]))
    a = tool.pair_coupling(p, fld)
    b = tool.pair_coupling(q, fld, phantom_form=True)
    assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(a))


@pytest.mark.parametrize("dtfac", [8.0, 64.0])
def test_the_update_is_backward_euler_on_its_operator(problem, dtfac):
    """At dt D / psep^2 = 8.3 (8 steps) and 66 (1 step) the mode's amplitude after the
    default update equals that of the independent backward-Euler solve to 1e-10 (measured:
    5e-14; the Picard tolerance is 1e-8 of E, the mode 1e-2 to 1e-1 of it)."""
    p, fld = problem
    r = tool.run(32, dtfac, 64.0, fld, p)
    ref = tool.references(p, fld, r["dt"], r["nsteps"])
    assert abs(r["steps"][-1]["amplitude"] / ref["be_own"] - 1.0) < 1e-10
    assert r["diffusion_number"] > 8.0


def test_the_spatial_operator_decays_the_mode_near_the_continuum_rate(problem):
    """The SPH operator's decay rate of sin(2 pi x), its Rayleigh quotient, is k^2 (1 + e)
    with 0 < e < 0.03 at psep 1/32 (measured e = 0.021), so at small steps the amplitude
    follows exp(-D k^2 t): after 64 steps of dt D / psep^2 = 1.04 (D k^2 t = 2.6) it is within
    1 % of it (measured 0.2 %: the 2 % faster spatial decay, 5 % over this time, offsets
    backward Euler's lag, also 5 %, as the comparison with both references shows)."""
    p, fld = problem
    k2 = tool.effective_k2(p, tool.pair_coupling(p, fld)) / (2.0 * math.pi) ** 2
    assert 0.0 < k2 - 1.0 < 0.03
    r = tool.run(32, 1.0, 64.0, fld, p)
    ref = tool.references(p, fld, r["dt"], r["nsteps"])
    amp = r["steps"][-1]["amplitude"]
    assert abs(amp / ref["analytic"] - 1.0) < 1e-2
    assert amp / ref["be_continuum"] - 1.0 < -0.03      # the spatial error, not the time error
    assert abs(amp / ref["be_own"] - 1.0) < 1e-10
