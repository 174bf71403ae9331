"""Element geometry: kernels against numpy references, exact volume, mesh bookkeeping."""

import numpy as np
import pytest

from gels import reference
from gels import Gel
from gels.mesh import box_mesh
from tests.conftest import distorted_positions


def _gel_at(pos, mesh):
    gel = Gel(mesh)
    gel.node_positions = np.ascontiguousarray(pos)
    gel.update_geometry()
    return gel


def _kernel_geometry(pos, mesh):
    gel = _gel_at(pos, mesh)
    return gel.face_area_vectors, gel.element_volume, gel.element_centroid


def test_geometry_kernel_matches_numpy_reference_on_distorted_mesh(small_mesh):
    pos = distorted_positions(small_mesh, 0.3, seed=1) * 1.7 + 3.0
    a, v, c = _kernel_geometry(pos, small_mesh)
    ra, rv, rc = reference.element_geometry(pos, small_mesh.element_nodes)
    # Same arithmetic in a different order: round-off only.
    np.testing.assert_allclose(a, ra, rtol=1e-12, atol=1e-12 * np.abs(ra).max())
    np.testing.assert_allclose(v, rv, rtol=1e-12)
    np.testing.assert_allclose(c, rc, rtol=1e-12)


def test_face_area_volume_equals_gauss_integral_of_jacobian(small_mesh):
    for seed in range(3):
        pos = distorted_positions(small_mesh, 0.35, seed=seed)
        _, v, _ = _kernel_geometry(pos, small_mesh)
        gauss = reference.gauss_volume(pos, small_mesh.element_nodes)
        # 2x2x2 Gauss is exact for det J of a trilinear map (degree 2 per variable),
        # and the face formula is exact too: agreement to round-off.
        np.testing.assert_allclose(v, gauss, rtol=1e-13)
        assert np.ptp(v) > 0.1  # the elements really are distorted


def test_face_areas_of_each_element_close_the_surface(small_mesh):
    pos = distorted_positions(small_mesh, 0.3, seed=4)
    a, _, _ = _kernel_geometry(pos, small_mesh)
    np.testing.assert_allclose(a.sum(axis=1), 0.0, atol=1e-14)


def test_reference_cube_has_unit_volume_and_unit_outward_areas():
    mesh = box_mesh((2, 2, 2))
    a, v, c = _kernel_geometry(mesh.reference_positions.copy(), mesh)
    assert v[0] == pytest.approx(1.0, abs=1e-15)
    expected = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]])
    np.testing.assert_array_equal(a[0], expected)
    np.testing.assert_array_equal(c[0], [0.5, 0.5, 0.5])


def test_corner_jacobian_kernel_matches_reference_and_detects_inversion(small_mesh):
    pos = distorted_positions(small_mesh, 0.25, seed=2)
    out = _gel_at(pos, small_mesh).element_min_jacobian
    np.testing.assert_allclose(out, reference.min_corner_jacobian(pos, small_mesh.element_nodes),
                               rtol=1e-12)
    assert (out > 0).all()
    # Push one node through its element: that element (and only its neighbours) invert.
    pos[small_mesh.element_nodes[0, 7]] = pos[small_mesh.element_nodes[0, 0]] - 0.2
    out = _gel_at(pos, small_mesh).element_min_jacobian
    assert out[0] <= 0


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_corner_jacobian_that_is_not_finite_reports_nan_for_its_elements_only(small_mesh, bad):
    """The block pass takes the minimum as a select and flags what is not finite apart
    (gels.element_block.min_corner_jacobians): a NaN or infinite node gives NaN, which
    the inversion check stops, in exactly the elements that hold the node."""
    pos = distorted_positions(small_mesh, 0.1, seed=3)
    node = small_mesh.element_nodes[-1, 3]  # in the last, partial block of elements
    pos[node, 1] = bad
    out = _gel_at(pos, small_mesh).element_min_jacobian
    holds = (small_mesh.element_nodes == node).any(axis=1)
    assert np.isnan(out[holds]).all()
    assert (out[~holds] > 0).all()


def test_mesh_counts_and_incidence_of_a_box():
    mesh = box_mesh((4, 3, 5))
    assert mesh.n_nodes == 60 and mesh.n_elements == 3 * 2 * 4
    # every node's incident elements list it at the stated local index
    for n in range(mesh.n_nodes):
        s0, s1 = mesh.node_element_start[n], mesh.node_element_start[n + 1]
        for m, l in zip(mesh.node_element[s0:s1], mesh.node_element_local[s0:s1]):
            assert mesh.element_nodes[m, l] == n
    # surface faces of a box: 2 (3*2 + 2*4 + 3*4) = 52
    assert mesh.surface_faces.shape == (52, 2)
    assert mesh.bottom_nodes.size == 12


def test_masked_mesh_drops_unused_nodes_and_marks_inner_surface():
    mask = np.ones((3, 3, 3), dtype=bool)
    mask[1, 1, :] = False  # a square tube along z
    mesh = box_mesh((4, 4, 4), mask)
    assert mesh.n_elements == 24
    assert mesh.n_nodes == 64  # every lattice node still belongs to some element
    # 8 + 8 caps, 4 x 3 x 3 outer sides, 4 x 3 inner sides of the hole
    assert mesh.surface_faces.shape[0] == 16 + 36 + 12
    single = np.zeros((2, 1, 1), dtype=bool)
    single[1, 0, 0] = True
    one = box_mesh((3, 2, 2), single)
    assert one.n_nodes == 8 and one.surface_faces.shape[0] == 6
    np.testing.assert_array_equal(one.reference_positions.min(axis=0), [1, 0, 0])
