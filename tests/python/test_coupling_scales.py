"""Sphere coupling in physical units and its torques: the same scenes at dx, dt, rho != 1 give the
lattice-unit results to round-off; angular momentum of fluid plus a moving, spinning sphere is
conserved; a spinning sphere decays at the Stokes rotlet rate 8 pi mu a^3 Omega."""

import numpy as np
import openmm as mm
import pytest

import openmmlb
import fixtures

# A unit system far from lattice units: dx = 2.5 nm, dt = 0.3 ps, rho = 602.2 amu/nm^3 (1 g/cm^3).
PHYSICAL = dict(spacing=2.5, step=0.3, density=602.2)
LATTICE = dict(spacing=1.0, step=1.0, density=1.0)
OFF_LATTICE = (0.23, -0.31, 0.17)

# The populations live in lattice units, so a scene scaled with dx, dt, rho (lengths x dx, speeds x
# dx/dt, masses x rho dx^3, moduli x rho dx^2/dt^2) repeats the lattice run up to the round-off of
# the unit conversions: measured relative differences 0 to 4e-14 below (both platforms alike). A wrong
# power of dx or dt in a conversion changes them at O(1).
SAME = 1.5e-13


# ---- 1. scale invariance, with the implicit drag mattering (light spheres: drag dt/m >> 1) -------

def test_free_sphere_in_shear_is_the_same_in_physical_units(platform):
    # D = 4, rho_s/rho_f = 0.1 (m = 3.4 rho dx^3: the drag stops it within a few steps, drag dt/m >> 1),
    # off the lattice's symmetry so that it also drifts: Omega/lambda and max |U|/(lambda D) over 200 steps.
    # Measured: Omega/lambda = 0.49742 in both (differing by 6e-16), drift 0.0544 (by 4e-14).
    lattice = openmmlb.scenes.sphereInShear(platform, 4.0, 0.1, offset=OFF_LATTICE, steps=200, **LATTICE)
    physical = openmmlb.scenes.sphereInShear(platform, 4.0, 0.1, offset=OFF_LATTICE, steps=200, **PHYSICAL)
    assert physical[0] == pytest.approx(lattice[0], rel=SAME)
    assert physical[1] == pytest.approx(lattice[1], rel=SAME)
    # The physics it repeats: a torque-free sphere spins at lambda/2 (Jeffery 1922); measured 0.4974
    # (walls and staircase: -0.5%, as in test_spheres.py), and it does drift off the symmetric point.
    assert lattice[0] == pytest.approx(0.5, rel=0.015)
    assert lattice[1] > 0.01


def test_released_sphere_is_the_same_in_physical_units(platform):
    # Released at U0 = 0.01 dx/dt, Omega0 = 1e-3/dt, D = 4, rho_s/rho_f = 0.1, 10 steps: (|U - U_c|/U0,
    # |Omega|/Omega0) while the light sphere is still being slowed (measured 0.0082 and 0.0037: the drag
    # has taken 99% of its motion). Measured: equal to 7e-16.
    lattice = fixtures.released_sphere(platform, 4.0, 0.1, offset=OFF_LATTICE, steps=10, **LATTICE)
    physical = fixtures.released_sphere(platform, 4.0, 0.1, offset=OFF_LATTICE, steps=10, **PHYSICAL)
    assert physical[0] == pytest.approx(lattice[0], rel=SAME)
    assert physical[1] == pytest.approx(lattice[1], rel=SAME)
    # Both still move and spin (so the drag is at work), and the momentum of fluid plus sphere is
    # conserved in both unit systems (measured drift 1e-18 of M U0: round-off).
    assert lattice[0] > 1e-3 and lattice[1] > 1e-3
    assert lattice[2] < 1e-13 and physical[2] < 1e-13


def test_fibre_in_shear_is_the_same_in_physical_units(platform):
    # A 5-sphere fibre, D = 3, rho_s/rho_f = 0.1, E = 37.5 and G = E/2.6 rho dx^2/dt^2 (bending, torsion,
    # repulsion, constraints all converted), 150 steps in a Couette cell 24 nodes wide: the angle turned.
    # Measured: 0.036133 rad in both, differing by 3.7e-14 relative; bond errors 8e-16.
    kwargs = dict(steps=150, shear_modulus=37.5 / 2.6)
    lattice = fixtures.fibre_in_shear(platform, 3.0, 0.1, **kwargs, **LATTICE)
    physical = fixtures.fibre_in_shear(platform, 3.0, 0.1, **kwargs, **PHYSICAL)
    assert physical["turned"] == pytest.approx(lattice["turned"], rel=SAME)
    assert lattice["bond_error"] < 1e-12 and physical["bond_error"] < 1e-12
    # and it turns as Jeffery's orbit with Cox's aspect ratio says: measured 0.0361 against 0.0373
    # (-3.2%: a coarse D = 3 fibre near the walls); 10% is 3x that.
    assert lattice["turned"] == pytest.approx(lattice["jeffery"], rel=0.1)


def array_drag(platform, spacing, step, density, box=16, a=4.0, g=1e-5, steps=150, tau=1.0):
    """Case c1's scene (a fixed sphere in a periodic cube, driven by a body acceleration g in dx/dt^2)
    for a fixed number of steps from rest: (drag / (6 pi mu a U_s), U_s/(g dt)), U_s the superficial
    velocity (the whole cell's mean, the sphere's nodes counting zero)."""
    nu = openmmlb.units.viscosityFromTau(tau, spacing, step)
    system, fluid, integrator = openmmlb.fluidBox((box,) * 3, spacing=spacing, step=step, density=density,
                                                   viscosity=nu, equilibrium=openmmlb.LBFluidForce.Linear)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addSphere(np.full(3, box / 2 * spacing), 2 * a * spacing, density, fixed=True)
    acceleration = g * spacing / step ** 2
    fluid.setBodyAcceleration(mm.Vec3(acceleration, 0, 0))
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    fluid_nodes = fluid.getSolidField(context) < 0
    integrator.step(steps)
    force = context.getState(getForces=True).getForces(asNumpy=True)._value[0, 0]
    superficial = fluid.getVelocityField(context)[..., 0][fluid_nodes].sum() / box ** 3
    return force / (6 * np.pi * density * nu * a * spacing * superficial), superficial / (acceleration * step)


def test_fixed_sphere_array_drag_is_the_same_in_physical_units(platform):
    # Case c1's fixed sphere (a = 4, L = 16), 150 steps from rest: the drag in units of Stokes' 6 pi mu a U
    # and the flow in units of g dt. Measured: 2.846 and 75.12 in both, bit for bit (a still-developing flow: only the equality
    # is asserted, not Hasimoto's steady value, which test_spheres.py checks in lattice units).
    lattice = array_drag(platform, **LATTICE)
    physical = array_drag(platform, **PHYSICAL)
    assert physical[0] == pytest.approx(lattice[0], rel=SAME)
    assert physical[1] == pytest.approx(lattice[1], rel=SAME)
    assert lattice[0] > 1 and lattice[1] > 1  # the sphere does resist, and the fluid does move


# ---- 2a. angular momentum of fluid plus sphere ------------------------------------------------------

@pytest.mark.parametrize("units", [LATTICE, PHYSICAL], ids=["lattice", "physical"])
def test_angular_momentum_of_fluid_and_a_moving_spinning_sphere_is_conserved(platform, units):
    """L = sum_fluid (x - X0) x j + (R - X0) x M U + I Omega, I = (2/5) M a^2, about the box centre X0.

    Exact in a periodic box until populations wrap around: streaming keeps sum x x c f (c x c = 0),
    BGK is local, a bounce-back link takes from the fluid x x dP = (x + c/2) x dP, which the sphere
    gets (force dP, torque (x + c/2 - R) x dP), and covering (uncovering) a node moves (x - R) x j into
    (out of) the sphere's spin (eq. 15). Leap-frog: U, Omega are a half step ahead of R, and
    (R(t + dt) - X0) x M U(t + dt/2) = (R(t) - X0) x M U(t + dt/2) as U x U = 0, so the state after a
    step pairs consistently (as released_sphere does for the linear momentum)."""
    dx, dt, rho = units["spacing"], units["step"], units["density"]
    box, D, U0 = 24, 6.0, 0.1  # 0.1 node per step: a node covered and one uncovered most steps
    system, fluid, integrator = openmmlb.fluidBox((box,) * 3, spacing=dx, step=dt, density=rho, tau=1.0,
                                                   equilibrium=openmmlb.LBFluidForce.Linear)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    R0 = (np.full(3, box / 2) + OFF_LATTICE) * dx
    builder.addSphere(R0, D * dx, rho)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    a = D / 2 * dx
    U = np.array([U0, 0, 0]) * dx / dt
    axis = np.array([0.3, 0.2, 1.0])
    omega = axis / np.linalg.norm(axis) * U0 / (D / 2) / dt  # surface speed U0, about a tilted axis
    x = (np.arange(box) + 0.5) * dx
    X = np.stack(np.meshgrid(x, x, x, indexing="ij"), axis=-1)
    # The fluid moves rigidly with the sphere out to 1.5 nodes beyond its surface and rests beyond: the
    # nodes it covers carry momentum, and the flow reaches the box's faces only after 8 steps.
    near = np.linalg.norm(X - R0, axis=-1) < a + 1.5 * dx
    fluid.setVelocityField(context, np.where(near[..., None], U + np.cross(omega, X - R0), 0.0))
    context.setVelocities([mm.Vec3(*U)])
    integrator.setAngularVelocities([mm.Vec3(*omega)])
    M = system.getParticleMass(0)._value
    inertia = 0.4 * M * a * a
    X0 = np.full(3, box / 2) * dx

    def angular_momentum():
        state = context.getState(getPositions=True, getVelocities=True)
        R = state.getPositions(asNumpy=True)._value[0]
        V = state.getVelocities(asNumpy=True)._value[0]
        spin = np.array(integrator.getAngularVelocities()[0])
        fluid_nodes = fluid.getSolidField(context) < 0  # the map of the last step's start
        j = fluid.getDensityField(context)[..., None] * fluid.getVelocityField(context) * dx ** 3
        total = np.cross(X[fluid_nodes] - X0, j[fluid_nodes]).sum(axis=0) + np.cross(R - X0, M * V) + inertia * spin
        # the nodes the next step covers (fluid now, inside the sphere at R), and their torque about R
        covered = fluid_nodes & (np.linalg.norm(X - R, axis=-1) < a)
        return total, np.cross(X[covered] - R, j[covered]).sum(axis=0), covered.sum()

    L0, torque, count = angular_momentum()
    scale = inertia * np.linalg.norm(omega)
    drift, covering_torque, covered = 0.0, np.zeros(3), 0
    for _ in range(7):
        covering_torque += torque  # of the nodes the coming step covers
        covered += count
        integrator.step(1)
        L, torque, count = angular_momentum()
        drift = max(drift, np.abs(L - L0).max() / scale)
    # Measured drift 9e-14 (lattice units) and 6e-14 (physical) of I |Omega0| over 7 steps: round-off. At
    # step 8 the wrap-around starts (3e-6), by step 12 it is 5e-4. The bound is 10x the round-off measured.
    assert drift < 1e-12
    # The test can see the covering impulse's torque: 12 nodes were covered, carrying (x - R) x j summed
    # to 0.163 I |Omega0|, so a flipped sign shows as 0.33 of I |Omega0| (the mutant: 0.298).
    assert covered >= 8
    assert np.linalg.norm(covering_torque) / scale > 0.05


# ---- 2b. rotlet torque -------------------------------------------------------------------------

def test_spinning_sphere_decays_at_the_stokes_rotlet_rate(platform):
    """A heavy sphere (rho_s/rho_f = 500) spun at Omega0 in a quiescent periodic box decays as
    I dOmega/dt = -T with the Stokes torque T = 8 pi mu a^3 Omega/(1 - phi), once the boundary layer has
    formed (t >> a^2/nu = 96 steps). In physical units (dx = 2.5 nm, dt = 0.3 ps, rho = 602.2)."""
    dx, dt, rho = PHYSICAL["spacing"], PHYSICAL["step"], PHYSICAL["density"]
    box, D, ratio, tau = 20, 8.0, 500.0, 1.0
    system, fluid, integrator = openmmlb.fluidBox((box,) * 3, spacing=dx, step=dt, density=rho, tau=tau,
                                                   equilibrium=openmmlb.LBFluidForce.Linear)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    # at the box centre, a lattice vertex: the placement of test_spheres.py's Hasimoto measurement
    builder.addSphere(np.full(3, box / 2 * dx), D * dx, ratio * rho)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    integrator.setAngularVelocities([mm.Vec3(0, 0, 1e-3 / dt)])
    mu = rho * openmmlb.units.viscosityFromTau(tau, dx, dt)
    a = D / 2 * dx  # the nominal radius
    # Periodic cubic array of rotating spheres: the images' rotlets leave a mean counter-vorticity
    # -T/(3 mu L^3) at the sphere (the cell's mean vorticity vanishes), so T = 8 pi mu a^3 Omega/(1 - phi),
    # phi = 4 pi a^3/(3 L^3) = 0.034 here (derived for this test, leading order in phi).
    phi = 4 * np.pi * a ** 3 / (3 * (box * dx) ** 3)
    stokes = 8 * np.pi * mu * a ** 3 / (1 - phi)
    inertia = 0.4 * system.getParticleMass(0)._value * (D / 2 * dx) ** 2
    integrator.step(300)
    before = integrator.getAngularVelocities()[0].z
    integrator.step(100)
    after = integrator.getAngularVelocities()[0].z
    rate = -np.log(after / before) / (100 * dt)
    torque = fluid.getSphereTorques(context)[0].z
    # Measured: I rate/T_Stokes = 1.010 and -torque/(T_Stokes Omega) = 1.010 (in L = 24 the same to
    # 0.03%; without the 1/(1 - phi) the two boxes would differ by 1.4%). What is left: the staircase
    # sphere is hydrodynamically 0.4% larger than nominal in translation (test_spheres.py, Hasimoto),
    # +1.2% in a^3, and the unsteady rotlet's lag, (a^2/3 nu) rate = 5 rho_f/rho_s = 1% at leading
    # order; 2% covers both.
    assert inertia * rate / stokes == pytest.approx(1.0, rel=0.02)
    assert -torque / (stokes * after) == pytest.approx(1.0, rel=0.02)
    assert abs(integrator.getAngularVelocities()[0].x) < 1e-12 * abs(after)
