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
from openmm import unit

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


# ---- suspension stress ------------------------------------------------------------------------
#
# The stress a suspension adds to the fluid (Batchelor 1970): sigma = -p I + 2 mu E + (1/V) sum S_b over
# its bodies b, S_b the stresslet of body b, the symmetric, traceless first moment of the forces the
# fluid puts on its surface. A body of several spheres (a fibre) has S_b = sum over its spheres s of
# [S_s + sym((R_s - R_b) F_s)] - trace/3, R_b the body's centre, F_s the force on sphere s.

def _traceless(S):
    return S - np.trace(S) / 3.0 * np.eye(3)


def _sphere_particles(fluid):
    return [fluid.getSphereParameters(i)[0] for i in range(fluid.getNumSpheres())]


def bodyStresslet(fluid, context, particles, positions=None):
    """The stresslet (kJ/mol, 3 x 3) of a body made of the spheres of the given particles (a fibre's
    ``Fibre.particles``, or one free sphere's particle): its spheres' stresslets plus the moments of their
    link forces about the body's centre (the mean of the sphere centres), symmetric and traceless.
    positions: the particles' positions (nm, array of shape (n_particles, 3)); default the Context's."""
    return bodyStresslets(fluid, context, [particles], positions)[0]


def bodyStresslets(fluid, context, bodies, positions=None):
    """:func:`bodyStresslet` of each body (lists of particles), from one evaluation of the spheres' stresslets."""
    order = {p: i for i, p in enumerate(_sphere_particles(fluid))}
    missing = [p for particles in bodies for p in particles if p not in order]
    if missing:
        raise ValueError("bodyStresslet: particles %r are not spheres of this LBFluidForce" % (missing,))
    data = np.frombuffer(fluid._stressletBytes(context), dtype=np.float64).reshape(-1, 12)
    if positions is None:
        positions = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    stresslets = []
    for particles in bodies:
        centres = np.array([positions[p] for p in particles], dtype=float)
        centre = centres.mean(axis=0)
        S = np.zeros((3, 3))
        for p, R in zip(particles, centres):
            row = data[order[p]]
            F = row[9:]
            arm = R - centre
            S += row[:9].reshape(3, 3) + 0.5 * (np.outer(arm, F) + np.outer(F, arm))
        stresslets.append(_traceless(S))
    return stresslets


def particleStress(fluid, context, bodies=None):
    """The particle stress of the suspension, (1/V) sum of the bodies' stresslets (kJ/mol/nm^3, 3 x 3),
    V the fluid's box. bodies: lists of particles, one per body (e.g. ``[f.particles for f in
    builder.fibres]`` plus ``[[p]]`` for each free sphere); default: every sphere its own body."""
    if bodies is None:
        bodies = [[p] for p in _sphere_particles(fluid)]
    nx, ny, nz = fluid.getGridSize()
    volume = nx * ny * nz * fluid.getSpacing() ** 3
    return sum(bodyStresslets(fluid, context, bodies), np.zeros((3, 3))) / volume


def forceMoments(fluid, context, bodies=None, positions=None):
    """sum over the bodies of (R_b - C) F_b, M_ij = sum (R_b - C)_i F_b,j (kJ/mol, 3 x 3): F_b the net
    force of the fluid on body b (the sum of its spheres' link forces), R_b its centre (the mean of its
    sphere centres), C the centre of the fluid's box. Force-free bodies give zero; bodies held by the
    repulsion between them (eq. 18) and from the walls carry these moments, the interparticle-force
    part of the bulk stress. In a Couette cell (walls on x, flow along y) the walls feel it with the
    stresslets: in the time average, wall shear stress = mu lambda + (sum S_xy + M_xy)/V. Only the
    rows of axes with walls are independent of where a periodic box is cut. bodies and positions as
    :func:`particleStress` and :func:`bodyStresslet`."""
    if bodies is None:
        bodies = [[p] for p in _sphere_particles(fluid)]
    order = {p: i for i, p in enumerate(_sphere_particles(fluid))}
    data = np.frombuffer(fluid._stressletBytes(context), dtype=np.float64).reshape(-1, 12)
    if positions is None:
        positions = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    centre = 0.5 * np.array(fluid.getGridSize(), dtype=float) * fluid.getSpacing()
    M = np.zeros((3, 3))
    for particles in bodies:
        F = sum(data[order[p], 9:] for p in particles)
        M += np.outer(np.mean([positions[p] for p in particles], axis=0) - centre, F)
    return M


def couetteGeometry(fluid):
    """The shear geometry of a Couette cell (walls on one axis): returns (axis, t, area, height), the
    walls' axis (the gradient direction), the unit vector t along the walls' relative velocity
    U_high - U_low (the flow direction), the area of a wall (nm^2) and the gap (nm)."""
    axes = [a for a in range(3) if fluid.hasWalls(a)]
    if len(axes) != 1:
        raise ValueError("a Couette cell has walls on one axis; this fluid has them on %r" % (axes,))
    axis = axes[0]
    low, high = fluid.getWallVelocities(axis)
    relative = np.array(high, dtype=float) - np.array(low, dtype=float)
    speed = np.linalg.norm(relative)
    if not speed > 0:
        raise ValueError("the walls of this Couette cell do not move relative to each other")
    n = np.array(fluid.getGridSize())
    dx = fluid.getSpacing()
    return axis, relative / speed, float(np.prod(np.delete(n, axis))) * dx * dx, n[axis] * dx


def wallShear(fluid, context):
    """The shear of a Couette cell between its walls: returns (wall shear stress, shear rate, viscosity):
    the stress (kJ/mol/nm^3) from the force of the fluid on the two walls along the walls' relative
    velocity t, (F_low - F_high).t/(2 A); the shear rate lambda = |U_high - U_low|/H (1/ps); the
    fluid's dynamic viscosity mu = rho nu (amu/(nm ps))."""
    axis, t, area, height = couetteGeometry(fluid)
    low, high = fluid.getWallVelocities(axis)
    speed = np.linalg.norm(np.array(high, dtype=float) - np.array(low, dtype=float))
    forces = fluid.getWallForces(context)[axis]
    stress = (forces[0] @ t - forces[1] @ t) / (2 * area)
    return stress, speed / height, fluid.getDensity() * fluid.getViscosity()
