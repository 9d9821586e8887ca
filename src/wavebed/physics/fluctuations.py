"""How grains see the turbulence that the column's closure resolves only in the mean: a velocity
fluctuation u′ = (u′, 0, w′) each grain adds to the mean u_f it reads, one model per name.

Every model takes the fluctuation's variance from the closure's Reynolds stress, σ² = ν_t |∂u/∂z|
(u*² in a log layer, where the shear stress is uniform), and they differ in its memory, which sets
the eddy diffusivity D = σ² T a tracer gets (Taylor 1921):

- ``"random_walk"``: Maurin et al. (2015, Phys. Rev. E 92, 043306) after Gosman & Ioannides (1983):
  a Gaussian draw held for the eddy time T_e = 0.33/|∂u/∂z|, then redrawn. A velocity held
  constant for T_e and then forgotten gives D = σ² T_e/2 = 0.165 ν_t: a sixth of the closure's
  momentum diffusivity. A suspension then settles about six times too far (Rouse's exponent six
  times too large).
- ``"langevin"``: an Ornstein–Uhlenbeck process of the normalised fluctuation ω = u′/σ (Wilson,
  Legg & Thomson 1983, Boundary-Layer Meteorol. 27, 163), with the Lagrangian time scale
  T_L = ν_t/σ² = 1/|∂u/∂z| (κz/u* in a log layer). D = σ² T_L = ν_t: the closure's own eddy
  diffusivity (a turbulent Schmidt number of 1, as Rouse assumed). A grain at rest sees the
  local Eulerian statistics, mean zero and variance σ². In turbulence whose σ varies with height,
  a tracer drifts towards smaller σ at T_L σ ∂σ/∂z.
- ``"langevin_well_mixed"``: the same with Thomson's (1987, J. Fluid Mech. 180, 529) well-mixed
  drift ∂σ/∂z on ω of the vertical component, so that tracers spread uniformly stay uniform in
  any σ(z) (the unique such model in one dimension for Gaussian turbulence). The drift is a
  fluid particle's; a grain at rest sees it too, as a mean w′ = T_L σ ∂σ/∂z. At the top of a bed,
  where σ rises from the damped bed to u* over a grain or two, that is an upward w′ of about
  κ u*. Use it for suspensions over a fixed floor, not over a mobile bed.

Each model draws from a stream keyed by the grain's global id and the exchange count, so runs
repeat, restart and spread over ranks to the bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import warp as wp

from wavebed.registry import Registry

f64 = wp.float64

NONE, RANDOM_WALK, LANGEVIN, LANGEVIN_WELL_MIXED = 0, 1, 2, 3
"""The column kernels' code of each model."""

EDDY_TIME = 0.33
"""The random walk's eddy time in units of 1/|∂u/∂z| (Maurin et al. 2015)."""

LONGEST_EDDY = 1.0
"""The random walk holds a draw at most this long [s], so that one drawn while the flow spins up
does not outlast it."""

SHORTEST_SHEAR = 1.0e-6
"""|∂u/∂z| [1/s] below which the shear counts as this (a still column: no memory to divide by 0)."""


@dataclass(frozen=True)
class FluctuationModel:
    """A way grains see turbulent fluctuations: its kernel code, what it is, the eddy diffusivity
    D/ν_t a tracer gets from it in homogeneous turbulence, and what to know using it over a mobile bed."""

    code: int
    description: str
    diffusivity_ratio: float
    caveat: str = ""  # what a user of this model over a mobile bed should know


fluctuation_models: Registry[FluctuationModel] = Registry("velocity-fluctuation model")
fluctuation_models.register("none")(FluctuationModel(NONE, "grains see the mean flow only", 0.0))
fluctuation_models.register("random_walk")(FluctuationModel(
    RANDOM_WALK, "discrete random walk: a Gaussian u' of variance nu_t |du/dz| held for 0.33/|du/dz| (Maurin et al. 2015)", EDDY_TIME / 2))
fluctuation_models.register("langevin")(FluctuationModel(
    LANGEVIN, "Ornstein-Uhlenbeck process of u'/sigma with memory nu_t/sigma^2 (Wilson, Legg & Thomson 1983): D = nu_t", 1.0))
fluctuation_models.register("langevin_well_mixed")(FluctuationModel(
    LANGEVIN_WELL_MIXED, "the Langevin model with Thomson's (1987) well-mixed drift on w': for suspensions over a fixed floor", 1.0,
    "Thomson's drift belongs to a fluid particle: a grain resting on the bed sees it as an upward w' of about kappa u*, "
    "which lifts grains the drift-free \"langevin\" leaves (0.15 mm sand in the tunnel: 31 % above 5 d at the crest against 17 %)"))


@wp.func
def random_walk_hold(shear: f64) -> f64:
    """How long [s] the random walk holds a draw: T_e = 0.33/|∂u/∂z|, at most 1 s (Maurin et al. 2015)."""
    return wp.min(f64(EDDY_TIME) / wp.max(shear, f64(SHORTEST_SHEAR)), f64(LONGEST_EDDY))


@wp.func
def langevin_memory(shear: f64) -> f64:
    """T_L = ν_t/σ² = 1/|∂u/∂z| [s] for σ² = ν_t |∂u/∂z|: the memory that makes D = σ² T_L = ν_t."""
    return f64(1.0) / wp.max(shear, f64(SHORTEST_SHEAR))


@wp.func
def ornstein_uhlenbeck(previous: f64, drift: f64, memory: f64, interval: f64, normal: f64) -> f64:
    """ω(t + Δt) of dω = (−ω/T + a) dt + √(2/T) dW, exactly for a constant drift a [1/s]:
    ω' = e^{−Δt/T} ω + (1 − e^{−Δt/T}) a T + √(1 − e^{−2Δt/T}) ξ, ξ a standard normal draw.
    ω is dimensionless (u′/σ); T and Δt in s. Its stationary law is N(aT, 1)."""
    decay = wp.exp(-interval / memory)
    return decay * previous + (f64(1.0) - decay) * drift * memory + wp.sqrt(wp.max(f64(1.0) - decay * decay, f64(0.0))) * normal
