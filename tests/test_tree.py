"""Tests of the Morton ordering, the binary radix tree, the neighbour-candidate walk and the
density / smoothing-length pass, each against a brute-force O(N^2) numpy reference.

Small particle numbers (a few hundred to 2000) keep the references cheap.  Positions are a
uniform background plus a Gaussian blob (clustered: h varies by a factor of several), in an
open domain or a periodic box (minimum image).
"""
import math

import numpy as np
import pytest

from starsph.density import density_pass
from starsph.tree.groups import Gas, KernelArgs
from starsph.kernels import KERNELS, kernel_info
from starsph.kernels.shapes import evaluate_pieces
from starsph.tree import build_tree, collect_candidates, morton_order, update_node_h
from starsph.tree.morton import morton_keys

BOX = 1.0


def make_positions(rng, n, clustered=True, periodic=False, blob_fraction=0.4):
    """Uniform background in [0, BOX)^3 plus (if clustered) a Gaussian blob."""
    nblob = int(blob_fraction * n) if clustered else 0
    xyz = np.empty((3, n))
    xyz[:, : n - nblob] = rng.random((3, n - nblob)) * BOX
    xyz[:, n - nblob:] = (np.array([0.3, 0.6, 0.45])[:, None] * BOX
                          + 0.06 * BOX * rng.standard_normal((3, nblob)))
    if periodic:
        xyz = np.mod(xyz, BOX)
    return np.ascontiguousarray(xyz)


def separations(xyz, period):
    """dx[d, i, j] = x_i - x_j (minimum image on periodic axes, same arithmetic as min_image)."""
    dx = xyz[:, :, None] - xyz[:, None, :]
    for d in range(3):
        p = period[d]
        if p > 0.0:
            dx[d] = np.where(dx[d] > 0.5 * p, dx[d] - p, np.where(dx[d] < -0.5 * p, dx[d] + p, dx[d]))
    return dx


def sort_and_build(xyz, h, m, leaf_size, periodic):
    lo, hi = ((np.zeros(3), np.full(3, BOX)) if periodic else (None, None))
    perm, keys = morton_order(xyz, lo, hi)
    xyz = np.ascontiguousarray(xyz[:, perm])
    h, m = h[perm].copy(), m[perm].copy()
    return perm, keys, xyz, h, m, build_tree(keys, xyz, h, m, leaf_size)


def reference_keys(xyz, lo, extent):
    """Morton keys by explicit bit interleaving (x in bit 0, y in bit 1, z in bit 2)."""
    c = np.clip(((xyz - np.asarray(lo)[:, None]) * (2097152.0 / extent)).astype(np.int64), 0, 2097151)
    keys = np.zeros(xyz.shape[1], dtype=np.uint64)
    for bit in range(21):
        for d in range(3):
            keys |= (((c[d] >> bit) & 1).astype(np.uint64) << np.uint64(3 * bit + d))
    return keys


def variable_h(rng, xyz, period, k=32, hcap=None):
    """h ~ half the distance to the k-th neighbour, scattered by +-30% (brute force)."""
    dx = separations(xyz, period)
    r = np.sqrt(np.sum(dx * dx, axis=0))
    h = 0.5 * np.sort(r, axis=1)[:, k] * rng.uniform(0.7, 1.3, xyz.shape[1])
    return np.minimum(h, hcap) if hcap else h


# ----------------------------------------------------------------------------------------------
# Morton order and tree structure
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("periodic", [False, True])
def test_morton_order(periodic):
    rng = np.random.default_rng(1)
    xyz = make_positions(rng, 2000, periodic=periodic)
    lo, hi = ((np.zeros(3), np.full(3, BOX)) if periodic else (None, None))
    perm, keys = morton_order(xyz, lo, hi)
    assert np.array_equal(np.sort(perm), np.arange(xyz.shape[1]))
    assert np.all(keys[1:] >= keys[:-1])
    if lo is None:
        lo, hi = xyz.min(axis=1), xyz.max(axis=1)
    extent = float(np.max(hi - lo)) * (1.0 + 1e-12)
    ref = reference_keys(xyz, lo, extent)
    assert np.array_equal(morton_keys(xyz, np.asarray(lo, float), extent), ref)
    assert np.array_equal(keys, ref[perm])
    # the top three key bits are the octant of the domain cube (x -> bit 60, y -> 61, z -> 62)
    mid = np.asarray(lo, float)[:, None] + 0.5 * extent
    octant = ((xyz >= mid) * np.array([[1], [2], [4]])).sum(axis=0)
    assert np.array_equal((keys >> np.uint64(60)).astype(np.int64), octant[perm])


def check_tree(tree, keys, xyz, h, m, leaf_size):
    n = xyz.shape[1]
    start, end, right, skip = tree.start, tree.end, tree.right, tree.skip
    nnode = tree.nnode
    assert start[0] == 0 and end[0] == n
    assert np.all(end > start)
    internal = np.flatnonzero(right >= 0)
    leaves = np.flatnonzero(right < 0)
    assert np.array_equal(tree.leaves, leaves)
    assert len(leaves) == len(internal) + 1                      # a full binary tree
    # children partition the parent: left = node + 1, right starts where the left ends
    for i in internal:
        lc, rc = i + 1, right[i]
        assert rc > lc and rc < nnode
        assert start[lc] == start[i] and end[rc] == end[i]
        assert end[lc] == start[rc]
        assert rc == skip[lc]                                    # depth first: right after left subtree
        assert end[i] - start[i] > leaf_size                     # only nodes above leaf_size split
        # the split is a spatial bisection at the highest differing Morton bit
        d = int(keys[start[i]] ^ keys[end[i] - 1])
        if d:
            bit = np.uint64(1 << (d.bit_length() - 1))
            assert np.all(keys[start[lc]:end[lc]] & bit == 0)
            assert np.all(keys[start[rc]:end[rc]] & bit == bit)
        else:                                                    # identical keys: split by count
            assert end[lc] - start[lc] == (end[i] - start[i]) // 2
    # skip = node + subtree size, with sizes counted independently from the child links
    size = np.ones(nnode, np.int64)
    for i in internal[::-1]:
        size[i] = 1 + size[i + 1] + size[right[i]]
    assert np.array_equal(skip, np.arange(nnode) + size)
    assert skip[0] == nnode
    # every particle in exactly one leaf; leaves in particle order; leaf sizes <= leaf_size
    owner = np.zeros(n, np.int64)
    for leaf in leaves:
        owner[start[leaf]:end[leaf]] += 1
    assert np.all(owner == 1)
    assert np.all(start[leaves][1:] == end[leaves][:-1])
    assert np.all(end[leaves] - start[leaves] <= leaf_size)
    # node moments against numpy
    for i in range(nnode):
        s, e = start[i], end[i]
        assert np.array_equal(tree.bmin[:, i], xyz[:, s:e].min(axis=1))
        assert np.array_equal(tree.bmax[:, i], xyz[:, s:e].max(axis=1))
        assert tree.hmax[i] == h[s:e].max()
        mt = m[s:e].sum()
        assert tree.mass[i] == pytest.approx(mt, rel=1e-13)
        com = (m[s:e] * xyz[:, s:e]).sum(axis=1) / mt
        assert np.allclose(tree.com[:, i], com, rtol=0, atol=1e-13 * BOX)


@pytest.mark.parametrize("leaf_size", [1, 8, 16])
@pytest.mark.parametrize("periodic", [False, True])
def test_tree_invariants(periodic, leaf_size):
    rng = np.random.default_rng(2 + leaf_size)
    n = 600 if leaf_size == 1 else 2000
    xyz = make_positions(rng, n, periodic=periodic)
    xyz[:, :40] = xyz[:, [40]]                 # 40 coincident particles: identical Morton keys
    h = rng.uniform(0.01, 0.05, n)
    m = rng.uniform(0.5, 1.5, n) / n
    _, keys, xyz, h, m, tree = sort_and_build(xyz, h, m, leaf_size, periodic)
    check_tree(tree, keys, xyz, h, m, leaf_size)
    # refreshing hmax after h changes
    h2 = h * rng.uniform(0.5, 2.0, n)
    update_node_h(tree, h2)
    for i in range(tree.nnode):
        assert tree.hmax[i] == h2[tree.start[i]:tree.end[i]].max()


def test_tree_single_particle_and_empty():
    xyz = np.array([[0.1], [0.2], [0.3]])
    perm, keys = morton_order(xyz)
    tree = build_tree(keys, xyz, np.array([0.1]), np.array([1.0]), 16)
    assert tree.nnode == 1 and tree.skip[0] == 1 and tree.right[0] == -1
    assert np.array_equal(tree.leaves, [0]) and tree.mass[0] == 1.0
    with pytest.raises(ValueError, match="no particles"):
        build_tree(np.zeros(0, np.uint64), np.zeros((3, 0)), np.zeros(0), np.zeros(0), 16)


# ----------------------------------------------------------------------------------------------
# neighbour candidates against brute force
# ----------------------------------------------------------------------------------------------

def box_gap2(lo, hi, pts, period):
    """Squared distance of points (3, M) to the box [lo, hi] (minimum image on periodic axes)."""
    g2 = np.zeros(pts.shape[1])
    for d in range(3):
        if period[d] > 0.0:
            c = np.abs(0.5 * (lo[d] + hi[d]) - pts[d]) % period[d]
            c = np.where(c > 0.5 * period[d], period[d] - c, c)
            g = np.maximum(c - 0.5 * (hi[d] - lo[d]), 0.0)
        else:
            g = np.maximum(np.maximum(lo[d] - pts[d], pts[d] - hi[d]), 0.0)
        g2 += g * g
    return g2


@pytest.mark.parametrize("clustered", [False, True])
@pytest.mark.parametrize("periodic", [False, True])
def test_candidates_contain_all_neighbours(periodic, clustered):
    radkern = 2.0
    rng = np.random.default_rng(10 + 2 * periodic + clustered)
    n = 1500
    period = np.full(3, BOX) if periodic else np.zeros(3)
    xyz = make_positions(rng, n, clustered=clustered, periodic=periodic)
    h = variable_h(rng, xyz, period, hcap=0.24 * BOX if periodic else None)
    m = np.full(n, 1.0 / n)
    _, _, xyz, h, m, tree = sort_and_build(xyz, h, m, 16, periodic)
    dx = separations(xyz, period)
    r2 = np.sum(dx * dx, axis=0)
    gather = r2 < (radkern * h[:, None]) ** 2                   # |x_i - x_j| < R h_i
    scatter = r2 < (radkern * h[None, :]) ** 2                  # |x_i - x_j| < R h_j
    buf = np.empty(8, np.int64)                                 # small: exercises the growth
    ntot = {False: 0, True: 0}
    nneed = {False: 0, True: 0}
    for leaf in tree.leaves:
        s, e = tree.start[leaf], tree.end[leaf]
        radius = radkern * h[s:e].max()
        lo, hi = tree.bmin[:, leaf], tree.bmax[:, leaf]
        for symmetric in (False, True):
            buf, count = collect_candidates(leaf, radius, symmetric, radkern, tree.start, tree.end,
                                            tree.right, tree.skip, tree.bmin, tree.bmax, tree.hmax,
                                            xyz, h, period, buf)
            cand = buf[:count]
            assert np.all((cand >= 0) & (cand < n))
            assert np.unique(cand).size == count, "a candidate was returned twice"
            got = np.zeros(n, bool)
            got[cand] = True
            need = gather[s:e].any(axis=0)
            if symmetric:
                need |= scatter[s:e].any(axis=0)
            missing = np.flatnonzero(need & ~got)
            assert missing.size == 0, f"leaf {leaf} (symmetric={symmetric}) misses {missing[:10]}"
            # and exactly the particles that the box-distance criterion admits (no extras)
            g2 = box_gap2(lo, hi, xyz, period)
            admit = g2 < radius**2
            if symmetric:
                admit |= g2 < (radkern * h) ** 2
            assert np.array_equal(got, admit)
            ntot[symmetric] += count
            nneed[symmetric] += int(need.sum())
    # the walk should not be wildly conservative (candidates per needed neighbour)
    assert ntot[False] < 4 * nneed[False]


# ----------------------------------------------------------------------------------------------
# density and smoothing length against brute force
# ----------------------------------------------------------------------------------------------

def run_density(kernel, xyz, vxyz, axyz, m, h0, periodic, tol=1e-4, leaf_size=16):
    info = kernel_info(kernel)
    period = np.full(3, BOX) if periodic else np.zeros(3)
    hmax_allowed = 0.4999 * BOX / info.radkern if periodic else math.inf
    perm, keys, xyz, h, m, tree = sort_and_build(xyz, h0, m, leaf_size, periodic)
    vxyz, axyz = np.ascontiguousarray(vxyz[:, perm]), np.ascontiguousarray(axyz[:, perm])
    n = xyz.shape[1]
    rho, omega, divv, ddivvdt = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    curlv = np.zeros((3, n))
    nneigh = np.zeros(n, np.int64)
    gas = Gas.of(xyz=xyz, vxyz=vxyz, axyz=axyz, m=m, h=h, rho=rho, omega=omega, divv=divv,
                 curlv=curlv)
    nfail = density_pass(KernelArgs.of(info), info.hfact, tol, hmax_allowed, tree, gas, period,
                         np.ones(xyz.shape[1], bool), ddivvdt, nneigh)
    return dict(nfail=nfail, xyz=xyz, vxyz=vxyz, axyz=axyz, m=m, h=h, rho=rho, omega=omega,
                divv=divv, curlv=curlv, ddivvdt=ddivvdt, nneigh=nneigh, period=period)


def brute_force_density(kernel, res):
    """rho, Omega, neighbour count and velocity gradients at the returned h, by O(N^2) sums."""
    info = kernel_info(kernel)
    xyz, h, m = res["xyz"], res["h"], res["m"]
    dx = separations(xyz, res["period"])
    r2 = np.sum(dx * dx, axis=0)
    r = np.sqrt(r2)
    q = r / h[:, None]
    inside = r2 < (info.radkern * h[:, None]) ** 2
    f = np.where(inside, evaluate_pieces(info, q), 0.0)
    df = np.where(inside, evaluate_pieces(info, q, derivative=1), 0.0)
    c3 = info.cnorm / h**3
    rho_sum = c3 * (f @ m)
    dwdh = -(info.cnorm / h[:, None] ** 4) * (3.0 * f + q * df)          # dW/dh at fixed r
    rho = res["rho"]
    omega = 1.0 + h / (3.0 * rho) * (dwdh @ m)
    # grad_a W_ab = C f'(q)/h^4 (x_a - x_b)/r
    with np.errstate(invalid="ignore", divide="ignore"):
        fr = np.where(r > 0.0, df / r, 0.0) * (info.cnorm / h[:, None] ** 4) * m[None, :]
    grad = np.empty((3, 3, xyz.shape[1]))                   # grad[k, l] = d v_k / d x_l
    v, a = res["vxyz"], res["axyz"]
    dva = 0.0
    for k in range(3):
        dv = v[k][None, :] - v[k][:, None]
        dva = dva + np.sum((a[k][None, :] - a[k][:, None]) * fr * dx[k], axis=1)
        for l in range(3):
            grad[k, l] = np.sum(dv * fr * dx[l], axis=1)
    inv = 1.0 / (omega * rho)
    grad *= inv
    divv = grad[0, 0] + grad[1, 1] + grad[2, 2]
    curlv = np.array([grad[2, 1] - grad[1, 2], grad[0, 2] - grad[2, 0], grad[1, 0] - grad[0, 1]])
    ddivvdt = dva * inv - np.einsum("kli,lki->i", grad, grad)
    return dict(rho_sum=rho_sum, omega=omega, nneigh=inside.sum(axis=1), divv=divv, curlv=curlv,
                ddivvdt=ddivvdt)


def density_setup(rng, n, periodic, kernel):
    info = kernel_info(kernel)
    xyz = make_positions(rng, n, clustered=True, periodic=periodic)
    m = rng.uniform(0.5, 1.5, n) / n                         # unequal masses: m_i vs m_j matters
    hmean = info.hfact * (BOX**3 / n) ** (1.0 / 3.0)
    h0 = hmean * rng.uniform(0.6, 1.6, n)                   # deliberately poor initial guesses
    vxyz = rng.standard_normal((3, n)) + np.array([[0.3, -1.0, 0.2], [0.5, 0.1, -0.4],
                                                   [-0.2, 0.7, 0.1]]) @ xyz
    axyz = rng.standard_normal((3, n))
    return xyz, vxyz, axyz, m, h0


TOL_H = 1e-4


def check_density(kernel, res, tol=TOL_H):
    info = kernel_info(kernel)
    assert res["nfail"] == 0
    h, m, rho = res["h"], res["m"], res["rho"]
    assert np.all(np.isfinite(h)) and np.all(h > 0)
    assert np.allclose(rho, m * (info.hfact / h) ** 3, rtol=1e-14, atol=0)
    ref = brute_force_density(kernel, res)
    # |dh|/h < tol at convergence => |sum - rho|/rho < 3 Omega tol (Newton step for F(h))
    rel = np.abs(ref["rho_sum"] - rho) / rho
    assert np.all(rel < 3.0 * tol * ref["omega"] * 1.02), rel.max()
    assert np.allclose(res["omega"], ref["omega"], rtol=1e-10, atol=0)
    assert np.array_equal(res["nneigh"], ref["nneigh"])
    gscale = np.abs(ref["divv"]).max()
    assert np.allclose(res["divv"], ref["divv"], rtol=0, atol=1e-10 * gscale)
    assert np.allclose(res["curlv"], ref["curlv"], rtol=0, atol=1e-10 * gscale)
    assert np.allclose(res["ddivvdt"], ref["ddivvdt"], rtol=0,
                       atol=1e-10 * np.abs(ref["ddivvdt"]).max())
    # sanity: mean neighbour number near the kernel's nominal value
    assert 0.6 * info.neighbours < np.median(res["nneigh"]) < 1.4 * info.neighbours
    return rel.max()


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_density_matches_brute_force(kernel, periodic):
    rng = np.random.default_rng(100 + 7 * KERNELS[kernel].kid + periodic)
    n = 1500
    xyz, vxyz, axyz, m, h0 = density_setup(rng, n, periodic, kernel)
    res = run_density(kernel, xyz, vxyz, axyz, m, h0, periodic, tol=TOL_H)
    check_density(kernel, res)
    # the h range really is wide (blob against background)
    assert res["h"].max() > 3.0 * res["h"].min()


def test_density_tighter_tolerance_converges_further():
    rng = np.random.default_rng(7)
    xyz, vxyz, axyz, m, h0 = density_setup(rng, 800, True, "cubic")
    res = run_density("cubic", xyz, vxyz, axyz, m, h0, True, tol=1e-8)
    assert check_density("cubic", res, tol=1e-8) < 1e-7     # vs ~1e-4 at tol_h = 1e-4


def test_density_independent_of_leaf_size():
    rng = np.random.default_rng(8)
    xyz, vxyz, axyz, m, h0 = density_setup(rng, 800, False, "quintic")
    a = run_density("quintic", xyz, vxyz, axyz, m, h0, False, tol=1e-10, leaf_size=4)
    b = run_density("quintic", xyz, vxyz, axyz, m, h0, False, tol=1e-10, leaf_size=32)
    assert np.array_equal(a["xyz"], b["xyz"])                # same Morton order
    assert np.allclose(a["h"], b["h"], rtol=1e-9)
    assert np.array_equal(a["nneigh"], b["nneigh"])


# ----------------------------------------------------------------------------------------------
# the same through Simulation (wrap, Morton reorder, tree, density), and a box too small
# ----------------------------------------------------------------------------------------------

def _simulation(n, rng, kernel="cubic", seed_positions=None):
    from starsph.integrate.simulation import Simulation
    from starsph.particles import ParticleSet
    from starsph.physics import Physics
    from starsph.state import Box, SimState

    info = kernel_info(kernel)
    xyz = make_positions(rng, n, clustered=True, periodic=False)     # Simulation wraps it
    m = rng.uniform(0.5, 1.5, n) / n
    h0 = info.hfact * (BOX**3 / n) ** (1.0 / 3.0) * rng.uniform(0.7, 1.4, n)
    p = ParticleSet.from_arrays(xyz, m, h0, vxyz=rng.standard_normal((3, n)), u=np.ones(n))
    state = SimState(p, box=Box(np.zeros(3), np.full(3, BOX)))
    phys = Physics(kernel=kernel, hfact=info.hfact, switch=False, tol_h=TOL_H)
    return Simulation(state, phys), xyz, m


def _no_forces(sim, monkeypatch):
    """Stub the force pass (tested elsewhere) so that derivatives() runs tree + density only."""
    import starsph.integrate.stages as stages

    def fake_force_pass(*args, **kwargs):
        sim.timestep.by_name["Courant/force"].dt.fill(1.0)
    monkeypatch.setattr(stages, "force_pass", fake_force_pass)


def test_density_through_simulation(monkeypatch):
    rng = np.random.default_rng(21)
    sim, xyz0, m0 = _simulation(1200, rng)
    _no_forces(sim, monkeypatch)
    sim.derivatives(0.0)
    p = sim.state.particles
    # reorder bookkeeping: iorig follows the particles
    assert np.array_equal(np.sort(p.iorig), np.arange(p.n))
    assert np.array_equal(p.m, m0[p.iorig])
    assert np.allclose(p.xyz, np.mod(xyz0[:, p.iorig], BOX), rtol=0, atol=1e-15)
    res = dict(nfail=0, xyz=p.xyz, vxyz=p.vxyz, axyz=p.axyz, m=p.m, h=p.h, rho=p.rho,
               omega=p.omega, divv=p.divv, curlv=p.curlvxyz, ddivvdt=sim.stages["density"].ddivvdt,
               nneigh=sim.stages["density"].nneigh, period=sim.period)
    check_density("cubic", res)
    for i in range(sim.tree.nnode):                 # hmax refreshed after the h iteration
        assert sim.tree.hmax[i] == p.h[sim.tree.start[i]:sim.tree.end[i]].max()


def test_periodic_box_too_small_for_kernel(monkeypatch):
    from starsph.integrate.simulation import SimulationError

    rng = np.random.default_rng(22)
    sim, _, _ = _simulation(20, rng)     # h ~ 1.2 (1/20)^(1/3) = 0.44 > 0.4999/2
    _no_forces(sim, monkeypatch)
    assert sim.hmax_allowed == pytest.approx(0.4999 * BOX / 2.0)
    with pytest.raises(SimulationError, match=r"failed for \d+ particle.*h would exceed .*"
                                              r"half the\s+periodic box"):
        sim.derivatives(0.0)
    assert np.all(sim.state.particles.h <= sim.hmax_allowed)


@pytest.mark.parametrize("clustered", [False, True])
@pytest.mark.parametrize("periodic", [False, True])
def test_csr_neighbour_lists_match_brute_force(periodic, clustered):
    """Row i of the CSR lists is exactly {j : |x_i - x_j| < R max(h_i, h_j)} (self included,
    minimum image), ascending, so the pair relation is symmetric."""
    from starsph.tree.neighbours import neighbour_lists
    radkern = 2.0
    rng = np.random.default_rng(40 + 2 * periodic + clustered)
    n = 1200
    period = np.full(3, BOX) if periodic else np.zeros(3)
    xyz = make_positions(rng, n, clustered=clustered, periodic=periodic)
    h = variable_h(rng, xyz, period, hcap=0.24 * BOX if periodic else None)
    _, _, xyz, h, _, tree = sort_and_build(xyz, h, np.full(n, 1.0 / n), 16, periodic)
    offsets, nbrs = neighbour_lists(tree, xyz, h, period, radkern)
    dx = separations(xyz, period)
    want = np.sum(dx * dx, axis=0) < (radkern * np.maximum(h[:, None], h[None, :])) ** 2
    assert offsets[0] == 0 and offsets[-1] == nbrs.size == np.count_nonzero(want)
    for i in range(n):
        row = nbrs[offsets[i]:offsets[i + 1]]
        assert np.array_equal(row, np.flatnonzero(want[i])), f"row {i}"


@pytest.mark.parametrize("periodic", [False, True])
def test_gather_within_matches_brute_force(periodic):
    """gather_within keeps, in candidate order, exactly the candidates j of particle i with
    |x_i - x_j| < R h_i (minimum image), with x_i - x_j and r^2 as the brute-force arithmetic
    gives them (bit for bit), starting from scratch arrays too small to hold them."""
    from starsph.tree.walk import gather_within, pair_scratch
    radkern = 2.0
    rng = np.random.default_rng(50 + periodic)
    n = 1200
    period = np.full(3, BOX) if periodic else np.zeros(3)
    xyz = make_positions(rng, n, clustered=True, periodic=periodic)
    h = variable_h(rng, xyz, period, hcap=0.24 * BOX if periodic else None)
    _, _, xyz, h, _, tree = sort_and_build(xyz, h, np.full(n, 1.0 / n), 16, periodic)
    dx = separations(xyz, period)
    r2 = np.sum(dx * dx, axis=0)
    buf = np.empty(1024, np.int64)
    nwrapped = 0
    for leaf in tree.leaves:
        s, e = tree.start[leaf], tree.end[leaf]
        buf, ncand = collect_candidates(leaf, radkern * h[s:e].max(), False, radkern, tree.start,
                                        tree.end, tree.right, tree.skip, tree.bmin, tree.bmax,
                                        tree.hmax, xyz, h, period, buf)
        cand = buf[:ncand]
        sel, sep = pair_scratch(np.empty(1, np.int64), np.empty((4, 1)), ncand)
        for i in range(s, e):
            rlim2 = (radkern * h[i]) ** 2
            count = gather_within(i, rlim2, buf, ncand, xyz, period, sel, sep)
            want = cand[r2[i, cand] < rlim2]
            assert np.array_equal(sel[:count], want), f"particle {i}"
            assert np.array_equal(sep[:3, :count], dx[:, i, want])
            assert np.array_equal(sep[3, :count], r2[i, want])
            nwrapped += int(np.count_nonzero(np.abs(xyz[:, i, None] - xyz[:, want]) > 0.5 * BOX))
    assert (nwrapped > 0) == periodic            # the periodic case does cross the boundary


def test_take_particles_is_fancy_indexing():
    """The threaded gather that reorders the particle arrays equals numpy's a[..., index]
    exactly, for every dtype and shape the particle arrays have."""
    from starsph.tree.morton import take_particles
    rng = np.random.default_rng(3)
    index = rng.permutation(1000)
    for a in (rng.normal(size=1000), rng.normal(size=(3, 1000)), rng.integers(0, 9, 1000),
              rng.integers(0, 9, (2, 1000)).astype(np.int32), rng.random(1000) < 0.5,
              rng.normal(size=(3, 1000)).astype(np.float32), rng.normal(size=(3, 2000))[:, ::2]):
        got = take_particles(a, index)
        assert got.dtype == a.dtype and got.flags.c_contiguous
        assert np.array_equal(got, a[..., index])
    keep = np.flatnonzero(rng.random(1000) < 0.7)          # removal into sinks: fewer rows
    a = rng.normal(size=(3, 1000))
    assert np.array_equal(take_particles(a, keep), a[:, keep])


def test_the_list_cache_rebuilds_only_for_a_changed_state():
    """ListCache returns the lists of the last state asked for without a rebuild when the
    tree, positions, smoothing lengths, box and kernel radius are the same (also as copies),
    and lists equal to a fresh build when a smoothing length or the kernel radius changed."""
    from starsph.tree.neighbours import ListCache, neighbour_lists
    rng = np.random.default_rng(4)
    n = 800
    xyz = rng.random((3, n))
    period = np.ones(3)
    perm, keys = morton_order(xyz, np.zeros(3), period)
    xyz = np.ascontiguousarray(xyz[:, perm])
    h = np.full(n, 1.2 * n ** (-1 / 3))
    tree = build_tree(keys, xyz, h, np.full(n, 1.0 / n), 16)
    cache = ListCache()
    first = cache.lists(tree, xyz, h, period, 2.0)
    assert cache.lists(tree, xyz.copy(), h.copy(), period, 2.0) is first
    fresh = neighbour_lists(tree, xyz, h, period, 2.0)
    assert all(np.array_equal(a, b) for a, b in zip(first, fresh))
    h2 = h.copy()
    h2[0] *= 1.5
    update_node_h(tree, h2)
    second = cache.lists(tree, xyz, h2, period, 2.0)
    assert second is not first
    assert all(np.array_equal(a, b) for a, b in zip(second, neighbour_lists(tree, xyz, h2,
                                                                            period, 2.0)))
    assert cache.lists(tree, xyz, h2, period, 1.5) is not second        # the kernel radius
