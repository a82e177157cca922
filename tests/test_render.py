"""SPH maps (starsph.render.maps, Price 2007 section 3): the projected kernel integrates to one,
a column map conserves mass, a uniform medium gives Sigma = rho L, slices interpolate, and
kernels that reach beyond the image are clipped without changing a pixel."""
import math

import numpy as np
import pytest

from starsph.ics.lattice import lattice
from starsph.kernels.shapes import kernel_info
from starsph.render.maps import column_map, projected_kernel_table, slice_map

KERNELS = ("cubic", "quintic", "wendland_c4")


@pytest.mark.parametrize("kernel", KERNELS)
def test_projected_kernel_is_normalised(kernel):
    """C int_0^R F(q) 2 pi q dq = 1 (the 3D normalisation carried to 2D), and F(R) = 0."""
    info = kernel_info(kernel)
    table = projected_kernel_table(kernel)
    q = np.linspace(0.0, info.radkern, table.size)
    f = table * 2 * math.pi * q
    integral = info.cnorm * np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(q))
    assert integral == pytest.approx(1.0, rel=1e-6)
    assert table[-1] == pytest.approx(0.0, abs=1e-12) and np.all(np.diff(table) <= 1e-15)


@pytest.mark.parametrize("kernel", KERNELS)
def test_column_map_of_one_particle_holds_its_mass(kernel):
    xyz = np.array([[0.013], [-0.021], [0.3]])
    image = column_map(xyz, 2.5, np.array([0.1]), (-0.5, 0.5, -0.5, 0.5), npix=400,
                       kernel=kernel)
    assert image.sum() * (1.0 / 400) ** 2 == pytest.approx(2.5, rel=1e-3)


def test_uniform_cube_has_column_rho_times_depth_and_slice_rho():
    """A cubic lattice of unit density in [-0.5, 0.5)^3: Sigma = 1 through z in the middle of
    the face (edges lose the kernels outside), and a normalised slice of rho gives 1."""
    xyz = lattice("cubic", (-0.5,) * 3, (0.5,) * 3, (24, 24, 24)) + 0.5 / 24
    n = xyz.shape[1]
    m, h = 1.0 / n, np.full(n, 1.2 / 24)
    image = column_map(xyz, m, h, (-0.25, 0.25, -0.25, 0.25), npix=50)
    assert np.mean(image) == pytest.approx(1.0, rel=2e-3)
    assert np.ptp(image) < 0.02
    rho = np.ones(n)
    cut = slice_map(xyz, m, rho, h, rho, (-0.25, 0.25, -0.25, 0.25), npix=50, normalise=True)
    np.testing.assert_allclose(cut, 1.0, rtol=1e-12)


def test_kernels_beyond_the_image_are_clipped_not_changed():
    """Particles with h much larger than the image, centred far outside it, give the same
    pixels as the same window cut from a map that contains them (clipping is exact)."""
    rng = np.random.default_rng(5)
    xyz = rng.uniform(-3, 3, (3, 300))
    h = rng.uniform(0.05, 2.0, 300)
    small = column_map(xyz, 1.0, h, (0.0, 1.0, 0.0, 1.0), npix=40)
    large = column_map(xyz, 1.0, h, (-4.0, 5.0, -4.0, 5.0), npix=360)
    np.testing.assert_allclose(small, large[160:200, 160:200], rtol=1e-12, atol=1e-14)
