"""Every kernel compiles for CUDA ahead of time, with or without a GPU, so the GPU path cannot rot."""


import pytest
import warp as wp

from wavebed.dem import kernels
from wavebed.dem.stepping import force_kernel, kick_drift_kernel
from wavebed.physics.contact import ContactLaw
from wavebed.dem.motion import motions
from wavebed.physics.closures import closures
from wavebed.physics.contact import contact_laws, rolling_models
from wavebed.physics.drag import drag_laws
from wavebed.physics.porosity import porosity_schemes
from wavebed.physics.walls import side_wall_laws
from wavebed.fluid import column_kernels, grid_kernels, in_bed_kernels, in_bed_pressure  # noqa: F401 (the kernel modules register their samplings)
from wavebed.fluid.exchange import exchange_kernel, samplings

ARCH = 80  # A100/H100 class; PTX from it runs on newer GPUs too


def compile_for_cuda(module, tmp_path):
    paths = wp.compile_aot_module(module, arch=ARCH, module_dir=tmp_path)
    assert paths and all(p.exists() and p.stat().st_size > 0 for p in paths)


def test_dem_kernels_compile_for_cuda(tmp_path):
    compile_for_cuda(kernels.build_neighbor_list.module, tmp_path)


@pytest.mark.parametrize(
    "normal, damping, tangential",
    contact_laws(),
)
def test_force_kernel_of_every_contact_law_compiles_for_cuda(tmp_path, normal, damping, tangential):
    for ordered in (False, True):
        law = ContactLaw(1.0, 1.0, 0.0, 0.0, 0.5, normal=normal, damping=damping, tangential=tangential, youngs_modulus=1e6, heaviest=(1.0e-5, 2.0e-3))
        compile_for_cuda(force_kernel(law, ordered=ordered).module, tmp_path)


@pytest.mark.parametrize("motion", motions.names())
def test_force_and_integration_kernels_of_every_motion_compile_for_cuda(tmp_path, motion):
    for ordered in (False, True):
        compile_for_cuda(force_kernel(ContactLaw(1.0, 1.0, 0.0, 0.0, 0.5), motion, ordered).module, tmp_path)
    compile_for_cuda(kick_drift_kernel(motion).module, tmp_path)


@pytest.mark.parametrize("motion", motions.names())
@pytest.mark.parametrize("rolling", rolling_models.names())
def test_force_kernel_of_every_rolling_model_compiles_for_cuda(tmp_path, motion, rolling):
    for ordered in (False, True):
        compile_for_cuda(force_kernel(ContactLaw(1.0, 1.0, 0.0, 0.0, 0.5, rolling_friction=0.1, rolling=rolling), motion, ordered).module, tmp_path)


def test_in_bed_kernels_and_pressure_solvers_compile_for_cuda(tmp_path):
    compile_for_cuda(in_bed_kernels.predict.module, tmp_path)
    compile_for_cuda(in_bed_pressure.solve_pressure.module, tmp_path)


@pytest.mark.parametrize("name", porosity_schemes.names())
def test_porosity_kernel_of_every_scheme_compiles_for_cuda(tmp_path, name):
    from wavebed.fluid.in_bed import _porosity_kernel

    compile_for_cuda(_porosity_kernel(name).module, tmp_path)


def test_column_kernels_compile_for_cuda(tmp_path):
    compile_for_cuda(column_kernels.finish_porosity.module, tmp_path)


@pytest.mark.parametrize("closure", closures.names())
def test_column_step_of_every_closure_compiles_for_cuda(tmp_path, closure):
    from wavebed.fluid.column import step_kernel

    compile_for_cuda(step_kernel(closure).module, tmp_path)


@pytest.mark.parametrize("law", side_wall_laws.names())
def test_column_step_of_every_side_wall_law_compiles_for_cuda(tmp_path, law):
    from wavebed.fluid.column import step_kernel

    compile_for_cuda(step_kernel("mixing_length", law).module, tmp_path)


def test_grid_kernels_and_pressure_solver_compile_for_cuda(tmp_path):
    from wavebed.fluid import grid_pressure

    compile_for_cuda(grid_kernels.finish_porosity.module, tmp_path)
    compile_for_cuda(grid_pressure.update_and_precondition.module, tmp_path)


@pytest.mark.parametrize("closure", closures.names())
def test_grid_predictor_of_every_closure_compiles_for_cuda(tmp_path, closure):
    from wavebed.fluid.grid import predict_kernel

    compile_for_cuda(predict_kernel(closure).module, tmp_path)


def test_the_shared_porosity_deposit_compiles_for_cuda(tmp_path):
    from wavebed.fluid import slabs

    compile_for_cuda(slabs.deposit_solid.module, tmp_path)


@pytest.mark.parametrize("sampling", samplings.names())
@pytest.mark.parametrize("name", drag_laws.names())
def test_the_exchange_of_every_drag_law_on_every_discretisation_compiles_for_cuda(tmp_path, name, sampling):
    compile_for_cuda(exchange_kernel(name, samplings[sampling]).module, tmp_path)


def test_exact_sums_and_the_ghost_exchange_compile_for_cuda(tmp_path):
    from wavebed.fluid import exact_sums, slabs
    from wavebed.parallel import grains

    for module in (exact_sums.resolve_scalars.module, slabs.deposit_solid.module, grains.pack_ghosts.module):
        compile_for_cuda(module, tmp_path)
