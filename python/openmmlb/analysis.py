"""Reference formulas for rigid fibres in simple shear (Jeffery orbits) and for sphere arrays, and
the analysis of fibre trajectories (orientation, period, orbit class).

Jeffery (1922): an axisymmetric body of equivalent aspect ratio r_e in the flow u_y = lambda x
turns in the flow-gradient plane with the angle phi of its axis from the gradient direction x
obeying  dphi/dt = lambda (r_e^2 cos^2 phi + sin^2 phi)/(r_e^2 + 1),  solved by
tan phi = r_e tan(lambda t r_e/(r_e^2 + 1) + c), with the period T = 2 pi (r_e + 1/r_e)/lambda.
Cox (1971) gives the equivalent aspect ratio of a slender cylinder, r_e = 1.24 r/sqrt(ln r).
"""

import math

import numpy as np
from . import _deprecated


def coxAspectRatio(r):
    """Cox's equivalent aspect ratio of a cylinder of aspect ratio r: 1.24 r/sqrt(ln r)."""
    return 1.24 * r / math.sqrt(math.log(r))


def jefferyPeriod(r_e):
    """Jeffery's period in units of 1/lambda: T lambda = 2 pi (r_e + 1/r_e)."""
    return 2 * math.pi * (r_e + 1 / r_e)


def aspectRatioFromPeriod(period):
    """The r_e (>= 1) whose Jeffery period is T lambda = period."""
    q = period / (2 * math.pi)
    if q < 2:
        raise ValueError("aspectRatioFromPeriod: T lambda = %r is below Jeffery's minimum 4 pi" % (period,))
    return (q + math.sqrt(q * q - 4)) / 2


def jefferyAngle(phi0, strain, r_e):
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


def hasimotoFactor(x):
    """Hasimoto's (1959) drag factor of a simple cubic array of spheres, radius/period x:
    F = 6 pi eta a U/H(x), H(x) = 1 - 2.837 x + 4.19 x^3 - 27.4 x^6."""
    return 1 - 2.837 * x + 4.19 * x ** 3 - 27.4 * x ** 6


def hydrodynamicRadius(force, viscosity, velocity, period):
    """The a_h that solves F = 6 pi eta a_h U/H(a_h/L) for a fixed sphere in a periodic cubic array,
    with Hasimoto's F and U (docs/method.md): F the driving force per cell (a mean pressure gradient
    times L^3; for a body force on the fluid alone, the drag times L^3 over the fluid's volume), U the
    superficial velocity (volume flux per unit area: the whole cell's mean, the sphere's interior at
    rest). eta = rho nu with rho = 1 here, lattice units."""
    from scipy.optimize import brentq

    target = force / (6 * np.pi * viscosity * velocity)
    return brentq(lambda a: a / hasimotoFactor(a / period) - target, 1e-3 * period, period / 4)


# ---- fibre trajectories --------------------------------------------------------------------------
# positions: an array (frames, spheres, 3) of one fibre's sphere centres in nm; times in ps. The flow
# is along y with its gradient along x (the Couette cells of openmmlb.scenes and openmmlb.cases).

def flowGradientAngle(positions):
    """The unwrapped angle (rad) of the end-to-end vector in the flow-gradient plane, from the
    gradient axis x toward the flow y, for each frame (Jeffery's phi)."""
    ends = np.asarray(positions)[:, -1, :] - np.asarray(positions)[:, 0, :]
    return np.unwrap(np.arctan2(ends[:, 1], ends[:, 0]))


def endToEndRatio(positions, diameter):
    """|R_N - R_1|/((N - 1) D) per frame: 1 for a straight fibre."""
    x = np.asarray(positions)
    return np.linalg.norm(x[:, -1] - x[:, 0], axis=1) / ((x.shape[1] - 1) * diameter)


def curvatureSigns(frame):
    """The signs of the bending of each interior joint in the plane the fibre mostly lies in (+1, -1
    or 0 for a straight joint), for one frame (spheres, 3)."""
    x = np.asarray(frame, dtype=float)
    centred = x - x.mean(axis=0)
    normal = np.linalg.svd(centred)[2][2]  # the normal of the best-fitting plane
    bonds = np.diff(x, axis=0)
    turn = np.cross(bonds[:-1], bonds[1:]) @ normal
    scale = np.linalg.norm(bonds[:-1], axis=1) * np.linalg.norm(bonds[1:], axis=1)
    return np.where(np.abs(turn) > 1e-3 * scale, np.sign(turn), 0).astype(int)


def displacementCrossings(times, positions):
    """The times (linear interpolation) at which the displacement of the last sphere relative to the
    centre sphere along the gradient axis x passes zero: each time the fibre lies along the flow,
    every half period (the paper's definition of the period)."""
    x = np.asarray(positions)
    t = np.asarray(times, dtype=float)
    d = x[:, -1, 0] - x[:, x.shape[1] // 2, 0]
    cross = np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]
    return t[cross] - d[cross] * (t[cross + 1] - t[cross]) / (d[cross + 1] - d[cross])


def periodFromDisplacement(times, positions, discard=0.5):
    """The full tumbling period by the paper's definition: from the displacement of an end sphere
    relative to the centre sphere along the gradient axis x. It passes zero, alternately up and
    down, each time the fibre lies along the flow, every half period; the period is twice the mean
    spacing of the crossings (linear interpolation) after the first `discard` of the run, and at
    least two full periods (five crossings) are needed.

    Returns (period, number of full periods measured). Raises ValueError if fewer than two."""
    x = np.asarray(positions)
    t = np.asarray(times, dtype=float)
    keep = t >= t[0] + discard * (t[-1] - t[0])
    crossings = displacementCrossings(t[keep], x[keep])
    if len(crossings) < 5:
        raise ValueError("periodFromDisplacement: %d zero crossings after discarding the first %g of the run; "
                         "two full periods need 5 (run longer)" % (len(crossings), discard))
    half = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    return float(2 * half), (len(crossings) - 1) // 2


def jefferyCdf(alpha, r_e):
    """Jeffery's cumulative distribution of the angle alpha (rad, from the flow direction y, folded
    into (-pi/2, pi/2]) over an orbit: C(alpha) = 1/2 + arctan(r_e tan alpha)/pi."""
    return 0.5 + np.arctan(r_e * np.tan(np.asarray(alpha))) / np.pi


def orientationCdfDeviation(positions, r_e):
    """max |C_sim - C_Jeffery| of the angle of the end-to-end vector from the flow direction, over
    equally spaced frames covering whole periods (a Kolmogorov-Smirnov distance)."""
    phi = flowGradientAngle(positions)
    alpha = np.mod(np.pi / 2 - phi + np.pi / 2, np.pi) - np.pi / 2  # from +y, folded into [-pi/2, pi/2)
    alpha = np.sort(alpha)
    empirical = (np.arange(len(alpha)) + 0.5) / len(alpha)
    return float(np.abs(empirical - jefferyCdf(alpha, r_e)).max())


ORBIT_CLASSES = ("rigid", "springy", "snake or S-turn", "complex")


def orbitClass(positions, diameter):
    """The orbit of a flexible fibre over its run, from the end-to-end ratio l and the shape at its
    most bent (docs/cases.md): rigid, l_min > 0.995; springy, 0.9 < l_min <= 0.995, or bent into a
    C (no change of the curvature's sign along it) that straightens again; snake or S-turn,
    0.5 < l_min <= 0.9 with the curvature changing sign once or twice along the fibre; complex,
    anything else, and any fibre that, once bent below l = 0.9, never straightens above it again.
    Returns (class, l_min)."""
    ratio = endToEndRatio(positions, diameter)
    l_min = float(ratio.min())
    if l_min > 0.995:
        return "rigid", l_min
    if l_min > 0.9:
        return "springy", l_min
    bent = int(np.argmin(ratio))
    if not (ratio[bent:] > 0.9).any():
        return "complex", l_min
    signs = [s for s in curvatureSigns(np.asarray(positions)[bent]) if s != 0]
    changes = sum(1 for a, b in zip(signs[:-1], signs[1:]) if a != b)
    if changes == 0:
        return "springy", l_min
    if l_min > 0.5 and changes <= 2:
        return "snake or S-turn", l_min
    return "complex", l_min


# ---- convergence -------------------------------------------------------------------------------

def powerLaw(x, y):
    """The least-squares line through log y against log x: (exponent p, prefactor C) of y = C x^p
    (scipy.stats.linregress on the logarithms). For errors against resolution N, -p is the order of
    convergence; for run time against N, p is the cost exponent."""
    from scipy.stats import linregress

    x, y = np.asarray(x, dtype=float), np.abs(np.asarray(y, dtype=float))
    if len(x) < 2 or np.any(x <= 0) or np.any(y <= 0):
        raise ValueError("powerLaw: needs at least two positive points (x = %r, y = %r)" % (x.tolist(), y.tolist()))
    fit = linregress(np.log(x), np.log(y))
    return float(fit.slope), float(math.exp(fit.intercept))


def extrapolate(resolutions, values, order=None):
    """The limit of values measured at resolutions N, by a least-squares fit of v(N) = v_inf + c N^-p
    (scipy.optimize.curve_fit); with order given, p is fixed to it (needs two points, else three).
    Returns (v_inf, c, p)."""
    from scipy.optimize import curve_fit

    N, v = np.asarray(resolutions, dtype=float), np.asarray(values, dtype=float)
    if order is not None:
        A = np.vstack([np.ones_like(N), N ** -float(order)]).T
        (limit, c), *_ = np.linalg.lstsq(A, v, rcond=None)
        return float(limit), float(c), float(order)
    if len(N) < 3:
        raise ValueError("extrapolate: a free order needs at least three resolutions (got %d)" % len(N))
    guess_c = (v[0] - v[-1]) * N[0] ** 2
    (limit, c, p), _ = curve_fit(lambda n, a, b, q: a + b * n ** -q, N, v, p0=(v[-1], guess_c, 2.0), maxfev=20000)
    return float(limit), float(c), float(p)


_deprecated.functions(globals(), ("cox_aspect_ratio", "jeffery_period", "aspect_ratio_from_period", "jeffery_angle",
                                   "hasimoto_factor", "hydrodynamic_radius", "flow_gradient_angle", "end_to_end_ratio",
                                   "curvature_signs", "period_from_displacement", "jeffery_cdf", "orientation_cdf_deviation",
                                   "orbit_class", "power_law"))
