"""Small validation scenes shared by the tests and validation/stability_scan.py (not part of the
installed package): a released sphere, a fibre in shear."""

import math

import numpy as np
import openmm as mm

from openmmlb.analysis import coxAspectRatio, jefferyAngle
from openmmlb.core import LBFluidForce
from openmmlb.fibres import FibreBuilder
from openmmlb.scenes import _sphere_cell, couetteProfile, fluidBox


def released_sphere(platform, diameter, density_ratio, offset=(0, 0, 0), steps=1000, speed=0.01, spin=1e-3, tau=1.0,
                    spacing=1.0, step=1.0, density=1.0):
    """A free sphere of density density_ratio released at U0 = speed along x and Omega0 = spin about z
    in a quiescent periodic box 5 D wide. Returns (|U - U_c|/U0, |Omega|/Omega0, |P - P0|/(M U0)) at the
    end: U_c = P/M is the velocity that fluid and sphere share at rest relative to each other (M the
    total mass), and the total momentum P of fluid plus sphere is conserved (the last number is the
    drift of the centre-of-mass velocity, relative to U0). diameter and offset in nodes, speed in dx/dt,
    spin in 1/dt; spacing (nm), step (ps) and density (amu/nm^3) set the units: the results do not
    depend on them."""
    context, fluid, integrator, box = _sphere_cell(platform, diameter, density_ratio, offset, None, tau,
                                                   spacing=spacing, step=step, density=density)
    speed, spin = speed * spacing / step, spin / step
    context.setVelocities([mm.Vec3(speed, 0, 0)])
    integrator.setAngularVelocities([mm.Vec3(0, 0, spin)])
    mass = context.getSystem().getParticleMass(0)._value

    def momentum():
        v = context.getState(getVelocities=True).getVelocities(asNumpy=True)._value[0]
        p = fluid.getTotalMomentum(context)
        return np.array([p.x, p.y, p.z]) + mass * v, v

    p0, _ = momentum()
    integrator.step(steps)
    p1, v = momentum()
    total = fluid.getTotalMass(context) + mass
    omega = integrator.getAngularVelocities()[0]
    return (float(np.linalg.norm(v - p1 / total)) / speed, math.sqrt(omega.x ** 2 + omega.y ** 2 + omega.z ** 2) / spin,
            float(np.linalg.norm(p1 - p0)) / (total * speed))


def fibre_in_shear(platform, diameter, density_ratio, steps=1500, young_modulus=37.5, shear_modulus=None, rigid=False,
                   wall_speed=0.02, tau=1.0, offset=(0.23, -0.31, 0.17), angle=1.2, spacing=1.0, step=1.0, density=1.0):
    """A 5-sphere fibre (Stokes) in a Couette cell 8 D wide, started in the flow-gradient plane at the
    given angle (rad) from the gradient axis on the Couette profile. Returns a dict: the largest
    bond-length error |d - D|/D seen, the angle turned (rad) and Jeffery's prediction for it with Cox's
    equivalent aspect ratio, r_e = 1.24 r/sqrt(ln r). diameter and offset in nodes, wall_speed in dx/dt,
    the moduli in rho dx^2/dt^2; spacing (nm), step (ps) and density (amu/nm^3) set the units (1, 1, 1:
    lattice units): the results do not depend on them."""
    box = int(round(8 * diameter))
    pressure = density * spacing ** 2 / step ** 2  # the lattice unit of a modulus
    system, fluid, integrator = fluidBox((box, box, box), spacing=spacing, step=step, tau=tau, density=density,
                                          equilibrium=LBFluidForce.Linear, wall_speed=wall_speed * spacing / step)
    builder = FibreBuilder(system, integrator, fluid)
    axis = np.array([math.cos(angle), math.sin(angle), 0.0])
    centre = (np.full(3, box / 2) + np.asarray(offset, dtype=float)) * spacing
    diameter = diameter * spacing
    fibre = builder.addFibre(5, diameter, centre - 2 * diameter * axis, axis, density_ratio * density,
                              young_modulus * pressure, rigid=rigid,
                              shear_modulus=None if shear_modulus is None else shear_modulus * pressure)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, couetteProfile(fluid, wall_speed * spacing / step))
    shear = 2 * wall_speed / (box * step)
    bond_error, turned, previous = 0.0, 0.0, angle
    chunks = 30
    for _ in range(chunks):
        integrator.step(steps // chunks)
        x = context.getState(getPositions=True).getPositions(asNumpy=True)._value[fibre.particles]
        bond_error = max(bond_error, float(np.abs(np.linalg.norm(np.diff(x, axis=0), axis=1) - diameter).max()) / diameter)
        ends = x[-1] - x[0]
        now = math.atan2(ends[1], ends[0])
        turned += (now - previous + math.pi) % (2 * math.pi) - math.pi
        previous = now
    strain = shear * step * (steps // chunks) * chunks
    return dict(bond_error=bond_error, turned=turned, jeffery=jefferyAngle(angle, strain, coxAspectRatio(5)) - angle)
