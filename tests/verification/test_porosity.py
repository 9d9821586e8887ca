"""Porosity schemes: exact partition of a grain over cells, and known packings."""

import math

import numpy as np
import pytest
import warp as wp

from wavebed.physics.porosity import porosity_schemes

R = 1e-3


def measures(name, centre, dx, dz, width=2e-3, bottom=-1.0):
    scheme = porosity_schemes[name]

    @wp.kernel(module="unique")
    def sample(x0: wp.array(dtype=wp.float64), z0: wp.array(dtype=wp.float64), out: wp.array(dtype=wp.float64)):
        c = wp.tid()
        out[c] = wp.static(scheme.measure)(x0[c], x0[c] + wp.float64(dx), z0[c], z0[c] + wp.float64(dz), wp.float64(bottom), wp.float64(R), wp.float64(width))

    i, k = np.meshgrid(np.arange(-4, 5), np.arange(-4, 5))
    x0 = (i.ravel() * dx - centre[0]).astype(np.float64)
    z0 = (k.ravel() * dz - centre[1]).astype(np.float64)
    out = wp.zeros(len(x0), dtype=wp.float64)
    wp.launch(sample, dim=len(x0), inputs=[wp.array(x0, dtype=wp.float64), wp.array(z0, dtype=wp.float64)], outputs=[out])
    return out.numpy()


TOTAL = {"area": math.pi * R**2, "sphere_in_slab": 4 / 3 * math.pi * R**3, "smoothed": 4 / 3 * math.pi * R**3}


@pytest.mark.parametrize("name", porosity_schemes.names())
@pytest.mark.parametrize("centre", [(0.3e-3, 0.7e-3), (2.4e-3, 1.9e-3), (0.0, 0.0)])
def test_a_grain_is_split_over_cells_without_loss(name, centre):
    parts = measures(name, centre, 2.5e-3, 2.0e-3)
    # exact for area and smoothed; 8-point Gauss for the sphere (≈1e-4)
    assert parts.sum() == pytest.approx(TOTAL[name], rel=2e-4 if name == "sphere_in_slab" else 1e-12)
    assert np.all(parts >= -1e-18)


@pytest.mark.parametrize("name", porosity_schemes.names())
def test_a_hemisphere_on_the_floor_counts_half(name):
    parts = measures(name, (0.3e-3, 0.0), 2.5e-3, 2.0e-3, bottom=0.0)
    assert parts.sum() == pytest.approx(0.5 * TOTAL[name], rel=2e-4 if name == "sphere_in_slab" else 1e-12)


def test_area_of_a_disc_in_one_quadrant_cell_is_exact():
    # a cell whose corner is the disc centre holds exactly a quarter
    parts = measures("area", (0.0, 0.0), 5e-3, 5e-3)
    assert parts.max() == pytest.approx(math.pi * R**2 / 4, rel=1e-13)


def test_a_height_is_located_in_the_cell_that_brackets_it_on_uniform_and_stretched_faces():
    """slabs.locate: the cell k with z_face[k] <= z < z_face[k+1], clamped to 0..nz-1, as numpy's
    searchsorted finds it; heights on the faces, one ulp either side of them, in the uniform cells
    (where locate guesses the cell from the lowest one's height) and in the stretched ones above."""
    from wavebed.fluid.column import stretched_faces
    from wavebed.fluid.slabs import locate

    @wp.kernel(module="unique")
    def located(z_face: wp.array(dtype=wp.float64), z: wp.array(dtype=wp.float64), cell: wp.array(dtype=wp.int32)):
        i = wp.tid()
        cell[i] = locate(z_face, z_face.shape[0] - 1, z[i])

    faces = stretched_faces(0.2, 6e-4, uniform_height=0.05, stretching=1.1)
    assert np.isclose(faces[1] - faces[0], 6e-4) and np.diff(faces)[-1] > 2e-3  # both kinds of cell
    heights = np.concatenate([faces, np.nextafter(faces, -np.inf), np.nextafter(faces, np.inf),
                              np.random.default_rng(3).uniform(-0.01, 0.21, 2000), [-1e300, 1e300]])
    cell = wp.zeros(len(heights), dtype=wp.int32)
    wp.launch(located, dim=len(heights), inputs=[wp.array(faces, dtype=wp.float64), wp.array(heights, dtype=wp.float64)], outputs=[cell])
    expected = np.clip(np.searchsorted(faces, heights, side="right") - 1, 0, len(faces) - 2)
    assert np.array_equal(cell.numpy(), expected)
