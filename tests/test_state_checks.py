"""The compiled yes/no checks agree with the Python checks they stand in for."""

import numpy as np
import pytest

import gels
from gels.bz import BZChemistry
from gels.bz_reaction import amounts_state_ok, check_reaction_state
from gels.checks import check_mechanics
from gel_errors import StabilityError
from gels.mesh import surface_triangles
from chemotaxis.contact.geometry import check_no_overlap
from chemotaxis.batch.state_checks import all_finite, mechanics_ok, overlap_free

MESH = gels.box_mesh((4, 4, 4))
TRIS = surface_triangles(MESH)
BOX = (20.0, 20.0, 8.0)


def _raises(fn):
    try:
        fn()
    except StabilityError:
        return True
    return False


def _gel():
    return gels.Gel(MESH, chemistry=BZChemistry(seed=0), stretch=1.266, origin=(1.0, 1.0, 0.0))


def _mechanics_cases():
    """A passing gel, then one broken in each way check_mechanics looks for."""
    yield "fine", lambda g: None
    yield "nan node", lambda g: g.node_positions.__setitem__((5, 1), np.nan)
    yield "inf node", lambda g: g.node_positions.__setitem__((0, 2), np.inf)
    yield "inverted", lambda g: g.node_positions.__setitem__((0, 0), 3.0)
    yield "crushed", lambda g: g.node_positions.__setitem__(
        slice(None), g.node_positions * np.array([1.0, 1.0, 0.05]))
    yield "swollen past phi0", lambda g: None


@pytest.mark.parametrize("name,breaker", list(_mechanics_cases()))
def test_mechanics_ok_says_yes_exactly_when_check_mechanics_passes(name, breaker):
    g = _gel()
    breaker(g)
    g.update_geometry()
    if name == "swollen past phi0":
        g.element_phi[7] = 1.0  # phi must stay below 1
    expected_ok = not _raises(lambda: check_mechanics(g))
    assert mechanics_ok(g.node_positions, g.element_min_jacobian, g.element_phi) == expected_ok
    assert expected_ok == (name == "fine")


def test_amounts_state_ok_says_yes_exactly_when_the_bz_check_passes():
    rng = np.random.default_rng(3)
    n = 50
    vol = rng.uniform(0.5, 2.0, n)
    phi = rng.uniform(0.05, 0.5, n)
    q = 1e-3
    for case in range(40):
        u = rng.uniform(0.0, 0.2, n)
        v = rng.uniform(0.0, 0.2, n)
        i = case % n
        if case % 4 == 1:
            u[i] = -q * (1.0 - phi[i]) ** 2 * rng.uniform(1.0, 2.0)  # at or below the limit
        elif case % 4 == 2:
            v[i] = np.nan
        elif case % 4 == 3:
            u[i] = -0.5 * q * (1.0 - phi[i]) ** 2  # negative but above the limit: fine
        U, W = u * vol, v * vol
        expected_ok = not _raises(lambda: check_reaction_state(U / vol, W / vol, phi, q))
        assert amounts_state_ok(U, W, vol, phi, q) == expected_ok
        assert expected_ok == (case % 4 in (0, 3))


def test_bz_chemistry_state_ok_agrees_with_its_check():
    g = _gel()
    assert g.chemistry.state_ok(g) and not _raises(lambda: g.chemistry.check(g))
    g.chemistry.U[3] = -1.0
    assert not g.chemistry.state_ok(g) and _raises(lambda: g.chemistry.check(g))


def test_all_finite_matches_numpy():
    a = np.random.default_rng(0).standard_normal(1000)
    assert all_finite(a) and np.isfinite(a).all()
    for bad in (np.nan, np.inf, -np.inf):
        b = a.copy()
        b[617] = bad
        assert not all_finite(b) and not np.isfinite(b).all()


def _two_gels(gap):
    width = 3 * 1.266
    pa = np.ascontiguousarray(MESH.reference_positions * 1.266 + [1.0, 1.0, 0.0])
    pb = np.ascontiguousarray(MESH.reference_positions * 1.266 + [1.0 + width + gap, 1.0, 0.0])
    return pa, pb


def _overlap_cases():
    corner = int(np.flatnonzero((MESH.reference_positions == [3, 3, 3]).all(axis=1))[0])
    yield "touching", 0.1, None
    yield "apart", 3.0, None
    yield "poke", 0.1, (0, corner, [0.6, -0.5, -0.5])
    yield "poke back", 0.1, (1, 0, [-0.6, 0.5, 0.5])
    yield "floor", 3.0, (0, 0, [0.0, 0.0, -1e-6])
    yield "floor within tolerance", 3.0, (0, 0, [0.0, 0.0, -1e-10])
    yield "wall x", 3.0, (0, 0, [-1.1, 0.0, 0.0])
    yield "wall y", 3.0, (1, 3, [0.0, 25.0, 0.0])
    yield "ceiling", 3.0, (1, corner, [0.0, 0.0, 9.0])
    yield "nan", 3.0, (1, 2, [np.nan, 0.0, 0.0])
    rng = np.random.default_rng(1)
    for k in range(8):  # random distortions of two close gels, some overlapping
        yield f"random {k}", rng.uniform(-0.3, 0.3), (k % 2, int(rng.integers(MESH.n_nodes)),
                                                      rng.uniform(-0.8, 0.8, 3))


@pytest.mark.parametrize("name,gap,move", list(_overlap_cases()))
def test_overlap_free_says_yes_exactly_when_check_no_overlap_passes(name, gap, move):
    pa, pb = _two_gels(gap)
    if move is not None:
        (pa, pb)[move[0]][move[1]] += move[2]
    expected_ok = not _raises(lambda: check_no_overlap([pa, pb], [TRIS, TRIS], BOX))
    stacked = np.concatenate([pa, pb])
    node_start = np.array([0, pa.shape[0], 2 * pa.shape[0]], dtype=np.int64)
    tris = np.ascontiguousarray(np.concatenate([TRIS, TRIS]), dtype=np.int64)
    tri_start = np.array([0, TRIS.shape[0], 2 * TRIS.shape[0]], dtype=np.int64)
    assert overlap_free(stacked, node_start, tris, tri_start, *BOX, 1e-9) == expected_ok
    if name in ("touching", "apart", "floor within tolerance"):
        assert expected_ok
    elif not name.startswith("random"):
        assert not expected_ok
