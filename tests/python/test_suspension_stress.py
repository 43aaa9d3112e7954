"""The stress of a suspension: a sphere's stresslet (LBFluidForce.getParticleStresslets) against
Einstein's and against the momentum balance of its Couette cell, and the SuspensionStressReporter."""

import io

import numpy as np
import openmm as mm
import pytest

import openmmlb
from openmmlb import analysis


def sphere_in_couette(platform, n=24, radius=4.0, U=0.02):
    """A free sphere of radius 4 at the centre of an n^3 Couette cell (tau = 1, walls on x at -/+U along
    y, lattice units), started from the plain Couette flow."""
    system, fluid, integrator = openmmlb.fluidBox((n, n, n), tau=1.0, wall_speed=U)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addSphere((n / 2, n / 2, n / 2), 2 * radius, 1.0)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, U))
    return system, fluid, integrator, builder, context


def test_sphere_stresslet_is_einsteins_and_balances_the_wall_force(platform):
    n, a, U = 24, 4.0, 0.02
    system, fluid, integrator, builder, context = sphere_in_couette(platform, n, a, U)
    nu = fluid.getViscosity()
    mu, rate, area = fluid.getDensity() * nu, 2 * U / n, n * n
    integrator.step(int(2.5 * (n / 2) ** 2 / nu))  # 2.5 diffusion times across the half gap
    S = fluid.getParticleStresslets(context)[0]
    assert np.allclose(S, S.T) and abs(np.trace(S)) < 1e-9 * abs(S[0, 1])  # symmetric, traceless
    # Einstein (1906): a force- and torque-free sphere in the shear u_y = lambda x has the stresslet
    # S_xy = (20/3) pi mu a^3 E_xy = (10/3) pi mu a^3 lambda. Here it is larger by the confinement:
    # walls 2a from the surface and the periodic images 6a apart (volume fraction 2%). Measured:
    # 1.077 in this 24^3 cell, 1.057 in 32^3, 1.049 in 40^3 (docs/suspensions.md); the staircase
    # sphere's own size adds about 1% (its hydrodynamic radius is 4.016 at tau = 1, docs/method.md).
    einstein = 10 / 3 * np.pi * mu * a ** 3 * rate
    assert 1.0 < S[0, 1] / einstein < 1.12
    # momentum balance: the walls carry the mean stress mu lambda + S_xy/V, so their force exceeds the
    # plain cell's mu lambda A by S_xy/H
    tau_wall, measured_rate, measured_mu = analysis.wallShear(fluid, context)
    assert measured_rate == pytest.approx(rate, rel=1e-12) and measured_mu == pytest.approx(mu, rel=1e-12)
    excess = (tau_wall - mu * rate) * area * n
    assert excess == pytest.approx(S[0, 1], rel=1e-3)  # measured: to 1e-4
    # the particle stress is S/V, and the reporter writes what the analysis gives
    P = analysis.particleStress(fluid, context)
    assert np.allclose(P, S / n ** 3, rtol=1e-12, atol=0)
    out = io.StringIO()
    reporter = openmmlb.SuspensionStressReporter(out, 1, fluid, builder=builder)

    class FakeSimulation:  # what the reporter reads of an app.Simulation
        pass
    simulation = FakeSimulation()
    simulation.context, simulation.currentStep = context, 0
    reporter.report(simulation, context.getState())
    header, row = out.getvalue().splitlines()
    values = dict(zip(header.split(","), map(float, row.split(","))))
    assert values["wall_shear_stress"] == pytest.approx(tau_wall, rel=1e-7)
    assert values["particle_shear_stress"] == pytest.approx(P[0, 1], rel=1e-7)
    assert values["relative_viscosity"] == pytest.approx(tau_wall / (mu * rate), rel=1e-7)
    # 1 + (S_xy/V)/(mu lambda): the dilute suspension's relative viscosity, 1 + 2.5 phi for Einstein
    assert values["relative_viscosity"] == pytest.approx(1 + S[0, 1] / n ** 3 / (mu * rate), rel=2e-3)


def test_a_fibres_stresslet_adds_the_moments_of_its_sphere_forces(platform):
    # a rigid 3-sphere fibre along the flow-gradient diagonal: its stresslet is its spheres' stresslets
    # plus sym(r F) of each sphere's link force about the fibre's centre (the definition, checked
    # against the sums of the per-sphere values; the end spheres' forces make most of it)
    n, U = 24, 0.02
    system, fluid, integrator = openmmlb.fluidBox((n, n, n), tau=1.0, wall_speed=U)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    d = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    fibre = builder.addFibre(3, 4.0, np.array([n / 2] * 3) - 4.0 * d, d, 1.0, 37.5, rigid=True)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, U))
    integrator.step(100)
    raw = np.frombuffer(fluid._stressletBytes(context), dtype=np.float64).reshape(-1, 12)
    x = context.getState(getPositions=True).getPositions(asNumpy=True)._value[fibre.particles]
    arms = x - x.mean(axis=0)
    expected = sum(raw[i, :9].reshape(3, 3) + 0.5 * (np.outer(arms[i], raw[i, 9:]) + np.outer(raw[i, 9:], arms[i]))
                   for i in range(3))
    expected -= np.trace(expected) / 3 * np.eye(3)
    S = analysis.bodyStresslet(fluid, context, fibre.particles)
    assert np.allclose(S, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    # the end spheres are pulled apart along the extensional axis of the shear: S_xy > 0
    assert S[0, 1] > 0 and abs(np.trace(S)) < 1e-9 * abs(S[0, 1])


def test_a_rigid_fibres_stresslet_over_its_orbit_follows_slender_body_theory():
    """The paper's r = 9 fibre (9 spheres, D = 4), rigid, turning in a Couette cell from 20 degrees off
    the gradient towards the flow. Slender-body theory (Batchelor 1970, leading order in 1/ln 2r): the
    fibre's ends are pulled along its axis p by the strain, S = C (p.E.p)(pp - I/3), so S_xy = C lambda
    p_x^2 p_y^2 with C = pi mu L^3/(6 ln 2r). Its form is checked, the orientation dependence over the
    turn; its size at r = 9 is outside the theory's reach (its corrections go as 1/ln 2r = 0.35): the
    coefficient lies between the leading order and the free-draining chain, which drags every sphere
    by Stokes' law without the others' shielding, 6 pi mu a (p.E.p) sum s_k^2 = 360 pi mu a D^2 (p.E.p)
    (4.3 C). Measured: 3.4 C (docs/suspensions.md). CPU only: the platforms agree to the bit elsewhere."""
    D, rate = 4.0, 2e-3
    H, W = openmmlb.couetteCellSize(9, D)
    U = rate * H / 2
    system, fluid, integrator = openmmlb.fluidBox((H, W, W), tau=1.0, wall_speed=U, equilibrium=openmmlb.LBFluidForce.Linear)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    angle = np.radians(20.0)
    d = np.array([np.cos(angle), np.sin(angle), 0.0])
    fibre = builder.addFibre(9, D, np.array([H / 2, W / 2, W / 2]) - 4 * D * d, d, 1.0, 37.5, rigid=True)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("CPU"))
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, U))
    mu = fluid.getDensity() * fluid.getViscosity()
    from openmmlb.cases.viscosity import slender_body_coefficient
    C = slender_body_coefficient(mu, 9 * D, 9.0)
    integrator.step(int(0.5 / rate))  # past the start-up of the flow around the fibre
    ratios, angles = [], []
    for _ in range(20):  # strain 0.125 per sample, to 3
        integrator.step(int(0.125 / rate))
        x = context.getState(getPositions=True).getPositions(asNumpy=True)._value[fibre.particles]
        p = (x[-1] - x[0]) / np.linalg.norm(x[-1] - x[0])
        S = analysis.bodyStresslet(fluid, context, fibre.particles)
        if p[0] * p[1] >= 0.3:  # 35 to 72 degrees: where the fibre's strain is large
            ratios.append(S[0, 1] / (C * rate * (p[0] * p[1]) ** 2))
            angles.append(np.degrees(np.arctan2(p[1], p[0])))
    assert len(ratios) >= 10 and max(angles) - min(angles) > 25  # the fibre turned through the window
    ratios = np.array(ratios)
    # the form p_x^2 p_y^2: the ratio is the same early and late in the turn (S_xy itself falls by half)
    # and scatters only by the staircase's noise as spheres cross nodes (measured: 6%)
    half = len(ratios) // 2
    assert abs(ratios[:half].mean() / ratios[half:].mean() - 1) < 0.08
    assert ratios.std() < 0.1 * ratios.mean()
    free_draining = 6 * np.pi * mu * (D / 2) * D ** 2 * sum(k * k for k in range(-4, 5)) / C
    assert 1.0 < ratios.mean() < free_draining
    print("S_xy / slender-body theory over %.0f-%.0f degrees: %.3f early, %.3f late, scatter %.3f" % (
        min(angles), max(angles), ratios[:half].mean(), ratios[half:].mean(), ratios.std() / ratios.mean()))
