"""A new contact sub-model, turbulence closure or free-stream law is one file and one registration.

Each test writes such a file, as a user's own module would be, imports it before wavebed reads a
case (in a fresh interpreter, so that the registries of this one stay as they are), and uses the
new law through a case and the models. What the new law computes is checked against its own
closed form: that is what shows the file alone was enough."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def run_with(tmp_path, plugin: str, script: str) -> str:
    """Run ``script`` in a fresh interpreter that first imports ``plugin`` (a file of its own)."""
    (tmp_path / "plugin.py").write_text(textwrap.dedent(plugin))
    result = subprocess.run([sys.executable, "-c", "import plugin\n" + textwrap.dedent(script)], cwd=tmp_path,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout


CONTACT_PLUGIN = '''
    """A viscous slip tangential law, F_t = -eta_s v_t (no spring, no Coulomb limit), with its own
    key contact.slip_damping; and a stub that needs Hertz's normal law."""
    from typing import Annotated, Any

    import warp as wp
    from pydantic import Field

    from wavebed import units
    from wavebed.physics.contact import ContactParameters, Parameter, SubModel, normal_models, tangential_models
    from wavebed.quantities import SIUnit, quantity

    f64 = wp.float64


    @wp.func
    def viscous_slip(xi: Any, v_t: Any, n: Any, normal_force: f64, delta: f64, p: ContactParameters, r_eff: f64, m_eff: f64, dt: f64):
        return -p.tangential_damping * v_t, xi * f64(0.0)


    def fill(p, law):
        p.tangential_damping = law.slip_damping


    SLIP = Parameter(Annotated[float, quantity(units.DAMPING), Field(ge=0, le=1), SIUnit("kg/s")], 1.0e-3, "eta_s of viscous_slip.")
    tangential_models.register("viscous_slip")(SubModel(viscous_slip, "F_t = -eta_s v_t", {"slip_damping": SLIP}, fill))
    normal_models.register("hertz_only_stub")(SubModel(normal_models["hooke"].function, "a stub that needs the Hertzian dashpot",
                                                       {}, normal_models["hooke"].fill, requires={"damping": ("hertz",)}))
'''


def test_a_contact_sub_model_in_a_file_of_its_own_declares_its_key_and_runs(tmp_path):
    """The slip law's key is in [contact] with its unit, refused under another law; the stub's
    requirement is refused. A sphere sliding on a wall (the wall's law is the grains'), at rest
    on its normal spring: the slip s = v + rω decays as ds/dt = -(1 + mr²/I) η s/m = -(7/2) η s/m,
    and v = v₀ [1 − (2/7)(1 − e^{−7ηt/2m})] as it comes to roll (a sphere's I = 2mr²/5). Asked:
    within 0.1 % after 0.2 s, when the slip has fallen to about half (η = 0.01 g/s)."""
    out = run_with(tmp_path, CONTACT_PLUGIN, '''
        import math
        import numpy as np
        from wavebed.config import ContactConfig, case_from_dict
        from wavebed.dem.bodies import Box, ParticleSet, Wall
        from wavebed.dem.model import GranularModel
        from wavebed.errors import CaseFileError
        from wavebed.physics.contact import ContactLaw

        section = ContactConfig(tangential="viscous_slip", slip_damping="0.01 g/s")
        assert section.slip_damping == 1.0e-5
        for bad, says in ({"tangential": "history", "slip_damping": "2 g/s"}, "is not read by"), ({"normal": "hertz_only_stub"}, "needs damping 'hertz'"):
            try:
                case_from_dict({"contact": bad})
            except CaseFileError as error:
                assert says in str(error), error
            else:
                raise AssertionError(f"{bad} was accepted")
        law = ContactLaw.of(section)
        d, rho = 2e-3, 2650.0
        m = rho * math.pi * d**3 / 6
        resting = 0.5 * d - m * 9.81 / law.normal_stiffness  # on its spring's equilibrium overlap
        grain = ParticleSet(position=[[0.05, 0.0, resting]], diameter=[d], density=rho, fixed=[False], velocity=[[0.01, 0.0, 0.0]])
        model = GranularModel(grain, law, Box(0.2, True, [Wall((0, 0, 0), (0, 0, 1))]), gravity=(0.0, 0.0, -9.81), skin=0.2 * d)
        dt, steps = 1e-5, 20000
        model.compute_forces(dt)
        model.step(dt, steps)
        v = model.velocities()[0, 0]
        expected = 0.01 * (1.0 - 2.0 / 7.0 * (1.0 - math.exp(-3.5 * 1.0e-5 * steps * dt / m)))
        print(v, expected)
        assert abs(v / expected - 1.0) < 1e-3, (v, expected)
    ''')
    assert out.strip()


CLOSURE_PLUGIN = '''
    """A closure of a uniform eddy viscosity, nu_t = 10 nu, with the viscous floor."""
    import warp as wp

    from wavebed.physics.closures import Closure, ClosureParameters, Column, closures, viscous_floor

    f64 = wp.float64


    @wp.func
    def tenfold(column: Column, parameters: ClosureParameters, dt: f64):
        for f in range(column.nz + 1):
            column.nu_t[f] = f64(10.0) * parameters.viscosity
        column.status[1] = viscous_floor(column, parameters)


    closures.register("tenfold")(Closure(tenfold, "nu_t = 10 nu everywhere"))
'''


def test_a_closure_in_a_file_of_its_own_steps_the_water_column(tmp_path):
    """A column under a sine free stream with ν_t = 10 ν is Stokes' second problem at ν_e = 11 ν
    (Schlichting, Boundary-Layer Theory, §5.3): u = U₀[sin ωt − e^{−z/δ} sin(ωt − z/δ)],
    δ = √(2ν_e/ω). Asked: the first harmonic's amplitude within 1 % of U₀ at every height."""
    out = run_with(tmp_path, CLOSURE_PLUGIN, '''
        import math
        import numpy as np
        from wavebed.config import case_from_dict
        from wavebed.fluid.column import ColumnModel, ColumnSettings, stretched_faces
        from wavebed.physics.forcing import oscillation

        assert case_from_dict({"coupling": {"fluid": "column"}, "column": {"closure": "tenfold"}}).column.closure == "tenfold"
        period, velocity, nu = 2.0, 0.1, 1.0e-6
        omega = 2.0 * math.pi / period
        delta = math.sqrt(2.0 * 11.0 * nu / omega)
        model = ColumnModel(ColumnSettings(faces=tuple(stretched_faces(15.0 * delta, delta / 30.0)), area=1.0, closure="tenfold"),
                            oscillation("sine", period, velocity))
        steps = 1000
        dt = period / steps
        end = model.run(dt, 3 * steps)
        times, profiles = [], []
        for n in range(steps // 10):
            end = model.run(dt, 10, end)
            times.append(end)
            profiles.append(model.velocity())
        times, profiles, z = np.array(times), np.array(profiles), model.centres
        basis = np.stack([np.sin(omega * times), np.cos(omega * times)], axis=1)
        exact = velocity * (np.sin(omega * times)[:, None] - np.exp(-z / delta) * np.sin(omega * times[:, None] - z / delta))
        fitted = np.linalg.lstsq(basis, profiles, rcond=None)[0]
        expected = np.linalg.lstsq(basis, exact, rcond=None)[0]
        error = np.max(np.abs(np.hypot(*fitted) - np.hypot(*expected)))
        print(error / velocity)
        assert error < 0.01 * velocity, error
    ''')
    assert out.strip()


FORCING_PLUGIN = '''
    """A triangular free stream, U = U1 (2/pi) arcsin(sin theta), reading the sine's keys."""
    import numpy as np

    from wavebed.physics.forcing import FreeStreamLaw, free_stream_laws


    def triangle(theta, amplitude, **_):
        return amplitude * 2.0 / np.pi * np.arcsin(np.sin(theta))


    free_stream_laws.register("triangle")(FreeStreamLaw(triangle, ("velocity_amplitude", "period")))
'''


def test_a_free_stream_law_in_a_file_of_its_own_drives_a_tunnel_case(tmp_path):
    """A tunnel case with the triangular free stream: its keys are the sine's (a second harmonic
    is refused), its largest |U∞| is U₁, and its acceleration is ±4 U₁/T away from the corners,
    to 1e-6 (the table's fourth-order differences)."""
    out = run_with(tmp_path, FORCING_PLUGIN, '''
        import numpy as np
        from wavebed.build.forcing import forcing_of, free_stream_amplitude
        from wavebed.config import case_from_dict
        from wavebed.errors import CaseFileError

        keys = {"kind": "tunnel", "free_stream": "triangle", "velocity_amplitude": "0.4 m/s", "period": "4 s"}
        case = case_from_dict({"coupling": {"fluid": "column"}, "forcing": keys})
        try:
            case_from_dict({"coupling": {"fluid": "column"}, "forcing": {**keys, "second_harmonic": "0.05 m/s"}})
        except CaseFileError as error:
            assert "not read by forcing.free_stream = 'triangle'" in str(error), error
        else:
            raise AssertionError("a second harmonic was accepted")
        assert abs(free_stream_amplitude(case) - 0.4) < 1e-12
        forcing = forcing_of(case)
        t = np.linspace(0.2, 0.8, 50)  # inside the first rising quarter-period
        slope = forcing.acceleration_at(t)
        print(slope.min(), slope.max())
        assert np.allclose(slope, 4 * 0.4 / 4.0, rtol=1e-6), slope
    ''')
    assert out.strip()
