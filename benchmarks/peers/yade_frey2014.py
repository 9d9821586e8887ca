"""Yade's side of ``column_vs_yade.py``: Frey's (2014) experiment 6 with Yade's HydroForceEngine
(3D DEM coupled to its 1DV volume-averaged fluid with a mixing length and the side-wall friction),
set up as Maurin et al. (2015) did, at the length and duration the caller asks. Run by Yade:

    WAVEBED_YADE_OUT=out.json WAVEBED_YADE_LENGTH=100 WAVEBED_YADE_TIME=2 yade -n -j1 -x benchmarks/peers/yade_frey2014.py

Writes a JSON file: the wall time of the coupled phase and the simulated time it covered, the
transport rate q = ∫ φ u dz = Σ V_p u_p/(L W) [m²/s] averaged over the second half, and
HydroForceEngine's own time-averaged solid-fraction and bead-velocity profiles, and its last fluid velocity profile. Not part of the wavebed package (it needs Yade's Python).
"""

import json
import math
import os
import random
import time

import numpy as np
from yade import pack

OUT = os.environ["WAVEBED_YADE_OUT"]
LENGTH_D = float(os.environ.get("WAVEBED_YADE_LENGTH", "100"))
COUPLED_TIME = float(os.environ.get("WAVEBED_YADE_TIME", "2"))
DT = os.environ.get("WAVEBED_YADE_DT", "pwave:0.8")  # seconds, or "pwave:F": F × Yade's PWaveTimeStep()

d = 6.0e-3
rho_s, rho_f, nu = 2500.0, 1000.0, 1.0e-6
slope = 0.1
width = 6.5e-3
flow_height = 5.3e-2
layers = 7.08
phi_max = 0.51
cells = 301
dz = flow_height / (cells - 1)
fluid_period, fluid_dt = 1.0e-2, 1.0e-5  # Maurin et al.'s fluid resolution every 10 ms at 10 µs

length = LENGTH_D * d
height = 5.0 * flow_height
ground = height / 4.0
gravity = Vector3(9.81 * math.sin(slope), 0.0, -9.81 * math.cos(slope))
stiffness = 1.9e4  # the same k_n as wavebed's frey2014 preset
material = O.materials.append(
    ViscElMat(en=0.5, et=0.0, young=stiffness / d, poisson=0.5, density=rho_s, frictionAngle=math.atan(0.4))
)

O.periodic = True
O.cell.setBox(length, width + 2 * d, height)
centre_y = d + width / 2.0
O.bodies.append([
    box(center=(length / 2.0, centre_y, ground), extents=(200, 200, 0), fixed=True, material=material),
    box(center=(length / 2.0, d, height / 2.0), extents=(2000, 0, 10 * height), fixed=True, material=material),
    box(center=(length / 2.0, width + d, height / 2.0), extents=(2000, 0, 10 * height), fixed=True, material=material),
])
random.seed(1)
for i in range(int(LENGTH_D)):
    # fixed beads at random heights in steps of d/12, as in the experiment
    offset = random.randrange(0, 12) / 12.0 * d
    O.bodies.append(sphere((i * d, centre_y, ground - 11 * d / 24.0 + offset), d / 2.0, fixed=True, material=material))
cloud = pack.SpherePack()
cloud.makeCloud(minCorner=(0, centre_y, ground + d), maxCorner=(length, centre_y, ground + 2 * flow_height), rMean=d / 2.0,
                rRelFuzz=0.0, num=int(layers * LENGTH_D))
cloud.toSimulation(material=material)
mobile = [b.id for b in O.bodies if isinstance(b.shape, Sphere) and b.dynamic]

state = {"started": None, "start_time": None, "q": [], "phi": None, "u": None, "samples": 0}
deposition = math.sqrt(2.0 * flow_height / abs(gravity[2]))


def activate():
    if O.time < deposition:
        return
    newton.damping = 0.0
    starter.dead = True
    hydro.dead = False
    fluid.dead = False
    sampler.dead = False
    hydro.ReynoldStresses = np.ones(cells) * 1e-4
    hydro.turbulentFluctuation()
    hydro.averageProfile()
    hydro.fluidResolution(fluid_dt, fluid_dt)
    state["started"], state["start_time"] = time.time(), O.time


def solve_fluid():
    hydro.averageProfile()
    hydro.fluidResolution(fluid_period, fluid_dt)


def sample():
    hydro.averageProfile()
    # vPart is what averageProfile fills (vxPart is an input left at zero)
    phi, u = np.array(hydro.phiPart), np.array([v[0] for v in hydro.vPart])
    if O.time - state["start_time"] >= 0.5 * COUPLED_TIME:
        # q = ∫ φ u dz = Σ V_p u_p /(L W), from the beads themselves
        volume = math.pi / 6.0 * d**3
        state["q"].append(sum(volume * O.bodies[i].state.vel[0] for i in mobile) / (length * width))
        state["phi"] = phi if state["phi"] is None else state["phi"] + phi
        state["u"] = phi * u if state["u"] is None else state["u"] + phi * u
        state["samples"] += 1
    if O.time - state["start_time"] >= COUPLED_TIME:
        wall = time.time() - state["started"]
        samples = max(state["samples"], 1)
        phi_mean = state["phi"] / samples
        velocity = np.where(phi_mean > 0, state["u"] / samples / np.where(phi_mean > 0, phi_mean, 1.0), 0.0)
        with open(OUT, "w") as handle:
            json.dump({
                "wall_s": wall, "simulated_s": O.time - state["start_time"], "grains": len(mobile), "dt": O.dt,
                "transport": float(np.mean(state["q"])) if state["q"] else 0.0,
                "z_over_d": list(np.arange(cells) * dz / d), "solid_fraction": list(phi_mean),
                "particle_velocity": list(velocity), "fluid_velocity": list(np.array(hydro.vxFluid)),
            }, handle)
        O.pause()


O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], allowBiggerThanPeriod=True),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [Ip2_ViscElMat_ViscElMat_ViscElPhys()], [Law2_ScGeom_ViscElPhys_Basic()]),
    HydroForceEngine(
        densFluid=rho_f, viscoDyn=nu * rho_f, zRef=ground, gravity=gravity, deltaZ=dz, expoRZ=3.1, lift=False, nCell=cells,
        vCell=length * width * dz, radiusPart=d / 2.0, ids=mobile, dead=True, fluidWallFriction=True, channelWidth=width,
        phiMax=phi_max, iturbu=1, ilm=2, iusl=1, irheolf=0, label="hydro",
    ),
    PyRunner(command="solve_fluid()", virtPeriod=fluid_period, dead=True, label="fluid"),
    PyRunner(command="sample()", virtPeriod=0.05, dead=True, label="sampler"),
    PyRunner(command="activate()", virtPeriod=0.01, label="starter"),
    NewtonIntegrator(damping=0.2, gravity=gravity, label="newton"),
]
O.dt = float(DT.split(":")[1]) * PWaveTimeStep() if DT.startswith("pwave:") else float(DT)
hydro.initialization()
O.run()
O.wait()
