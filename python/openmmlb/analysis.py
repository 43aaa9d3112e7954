"""Reference formulas for rigid fibres in simple shear (Jeffery orbits) and for sphere arrays.

Jeffery (1922): an axisymmetric body of equivalent aspect ratio r_e in the flow u_y = lambda x
turns in the flow-gradient plane with the angle phi of its axis from the gradient direction x
obeying  dphi/dt = lambda (r_e^2 cos^2 phi + sin^2 phi)/(r_e^2 + 1),  solved by
tan phi = r_e tan(lambda t r_e/(r_e^2 + 1) + c), with the period T = 2 pi (r_e + 1/r_e)/lambda.
Cox (1971) gives the equivalent aspect ratio of a slender cylinder, r_e = 1.24 r/sqrt(ln r).
"""

import math

import numpy as np


def cox_aspect_ratio(r):
    """Cox's equivalent aspect ratio of a cylinder of aspect ratio r: 1.24 r/sqrt(ln r)."""
    return 1.24 * r / math.sqrt(math.log(r))


def jeffery_period(r_e):
    """Jeffery's period in units of 1/lambda: T lambda = 2 pi (r_e + 1/r_e)."""
    return 2 * math.pi * (r_e + 1 / r_e)


def aspect_ratio_from_period(period):
    """The r_e (>= 1) whose Jeffery period is T lambda = period."""
    q = period / (2 * math.pi)
    if q < 2:
        raise ValueError("aspect_ratio_from_period: T lambda = %r is below Jeffery's minimum 4 pi" % (period,))
    return (q + math.sqrt(q * q - 4)) / 2


def jeffery_angle(phi0, strain, r_e):
    """The unwrapped angle phi (rad, from the gradient axis toward the flow) of a Jeffery orbit that
    starts at phi0 after the strain lambda t."""
    omega = r_e / (r_e * r_e + 1)
    # tan phi = r_e tan(psi): psi advances uniformly at omega per unit strain, in step with phi
    # (both pass the multiples of pi/2 together), so unwrap psi the same way as phi.
    turns = math.floor(phi0 / math.pi + 0.5)
    psi0 = math.atan(math.tan(phi0) / r_e) + turns * math.pi
    psi = psi0 + omega * strain
    k = math.floor(psi / math.pi + 0.5)
    return math.atan(r_e * math.tan(psi - k * math.pi)) + k * math.pi


def hasimoto_factor(x):
    """Hasimoto's (1959) drag factor of a simple cubic array of spheres, radius/period x:
    F = 6 pi eta a U/H(x), H(x) = 1 - 2.837 x + 4.19 x^3 - 27.4 x^6."""
    return 1 - 2.837 * x + 4.19 * x ** 3 - 27.4 * x ** 6


def hydrodynamic_radius(force, viscosity, velocity, period):
    """The a_h that solves F = 6 pi eta a_h U/H(a_h/L) (a fixed sphere in a periodic cubic array,
    U the mean fluid velocity; eta = rho nu with rho = 1 here, lattice units)."""
    from scipy.optimize import brentq

    target = force / (6 * np.pi * viscosity * velocity)
    return brentq(lambda a: a / hasimoto_factor(a / period) - target, 1e-3 * period, period / 4)
