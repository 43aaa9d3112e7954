"""3D flows: shear waves and a Taylor-Green vortex on the CPU vector path in both precisions, single
against double precision, Guo's forcing in an accelerating stream, and walls meeting at edges."""

import numpy as np
import openmm as mm
import pytest

import openmmlb
from conftest import fluid_context, node_coordinates, tau_to_viscosity

pytestmark = pytest.mark.device  # no bodies: every test here runs on the device platforms too

Linear, Quadratic = openmmlb.LBFluidForce.Linear, openmmlb.LBFluidForce.Quadratic
Single, Double = openmmlb.LBFluidForce.Single, openmmlb.LBFluidForce.Double
PRECISIONS = [pytest.param(Double, id="double"), pytest.param(Single, id="single")]

# D3Q15 (eq. 9), written out here independently of the plugin: rest, 6 axis, 8 body diagonals.
C = np.array([[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
             + [[x, y, z] for x in (1, -1) for y in (1, -1) for z in (1, -1)])
W = np.array([2 / 9] + [1 / 9] * 6 + [1 / 72] * 8)


def lattice_shear_rate(k, tau):
    """Decay rate per step of the shear eigenmode of linear BGK (von Neumann analysis): one Fourier mode
    exp(i k.x) of f_q evolves as f(t+1) = diag(exp(-i k.c_q)) [(1 - 1/tau) f + f_eq/tau], with
    f_eq,q = w_q (rho + 3 c_q.j); the shear eigenvalue is the one nearest exp(-nu k^2). It is
    nu k^2 (1 + O(k^2)): the O(k^2) is the lattice's dispersion, 2e-3 at k = 2 pi/32, tau = 0.8."""
    k = np.asarray(k, float)
    equilibrium = W[:, None] * (1 + 3 * C @ C.T)
    step = np.exp(-1j * (C @ k))[:, None] * ((1 - 1 / tau) * np.eye(15) + equilibrium / tau)
    eigenvalues = np.linalg.eigvals(step)
    nu = tau_to_viscosity(tau)
    return -np.log(np.abs(eigenvalues[np.argmin(np.abs(eigenvalues - np.exp(-nu * k @ k)))]))


def box(shape, tau, precision=Double, equilibrium=Quadratic, acceleration=None):
    fluid = openmmlb.LBFluidForce(*shape, 1.0)
    fluid.setViscosity(tau_to_viscosity(tau))
    fluid.setDensity(1.0)
    fluid.setPrecision(precision)
    fluid.setEquilibrium(equilibrium)
    if acceleration is not None:
        fluid.setBodyAcceleration(mm.Vec3(*acceleration))
    return fluid


# ---- shear wave along z and Taylor-Green vortex: the vectorised rows -----------------------------

def shear_wave_along_z(fluid, context, integrator, nz, tau, A=1e-3):
    """Start u_x = A sin(2 pi z/nz) in a (1, 1, nz) box and run a quarter, then half an e-folding time:
    (its decay rate per step over the second run, its amplitude then, the velocity field then)."""
    k, z = 2 * np.pi / nz, node_coordinates(nz)
    u0 = np.zeros((1, 1, nz, 3))
    u0[0, 0, :, 0] = A * np.sin(k * z)
    fluid.setVelocityField(context, u0)
    steps = int(0.25 / (tau_to_viscosity(tau) * k * k))  # a quarter e-folding time

    def amplitude():
        return 2.0 / nz * np.sum(fluid.getVelocityField(context)[0, 0, :, 0] * np.sin(k * z))

    integrator.step(steps)
    a1 = amplitude()
    integrator.step(2 * steps)
    a2 = amplitude()
    return np.log(a1 / a2) / (2 * steps), a2, fluid.getVelocityField(context)[0, 0]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("nz", [32, 64])
def test_shear_wave_along_z_decays_at_the_lattice_rate(platform, precision, nz):
    """u_x = A sin(2 pi z/L) along the CPU sweep's rows (in single precision nz = 32 is two vectors
    of 16, nz = 64 adds two aligned inner ones) decays at the linear-BGK eigenvalue, nu k^2 (1 + O(k^2))."""
    tau = 0.8
    fluid = box((1, 1, nz), tau, precision)
    context, integrator = fluid_context(fluid, platform)
    k, z = 2 * np.pi / nz, node_coordinates(nz)
    rate, a2, u = shear_wave_along_z(fluid, context, integrator, nz, tau)
    exact = lattice_shear_rate([0, 0, k], tau)
    # The lattice's own dispersion: 2.1e-3 (nz = 32) and 5.1e-4 (nz = 64) above nu k^2.
    assert abs(exact / (tau_to_viscosity(tau) * k * k) - 1) < 3e-3
    # Measured |rate/exact - 1|: double 6.5e-13 on both; single 1e-7 (Reference, float storage),
    # 3e-6 (nz = 32) and 1e-5 (nz = 64) on the CPU (float arithmetic; its rounding bias per step is
    # ~1e-8 of the amplitude against a decay of 1e-3 per step). Bounds 3x the worst.
    assert abs(rate / exact - 1) < (2e-12 if precision == Double else 3e-5)
    noise = 1e-13 if precision == Double else 1e-6  # float rounding of the populations, ~1e-7 of A
    assert np.max(np.abs(u[:, 0] - a2 * np.sin(k * z))) < noise * a2  # still one pure sine
    assert np.max(np.abs(u[:, 1:])) < noise * a2
    # The shear wave has no pressure: rho = 1 exactly (double), to float rounding of 1e-3 (single).
    assert np.max(np.abs(fluid.getDensityField(context) - 1)) < noise * a2


def taylor_green(shape, A):
    """u = A (sin kx x cos ky y cos kz z, -cos kx x sin ky y cos kz z, 0) at the node centres, kx = ky."""
    k = [2 * np.pi / n for n in shape]
    x, y, z = np.meshgrid(*[kk * node_coordinates(n) for kk, n in zip(k, shape)], indexing="ij")
    modes = np.stack([np.sin(x) * np.cos(y) * np.cos(z), -np.cos(x) * np.sin(y) * np.cos(z), 0 * x], -1)
    return A * modes, modes, np.array(k)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("equilibrium", [pytest.param(Linear, id="linear"), pytest.param(Quadratic, id="quadratic")])
def test_taylor_green_vortex_decays(platform, precision, equilibrium):
    """A 3D Taylor-Green vortex on 16 x 16 x 64 decays at nu (kx^2 + ky^2 + kz^2) (Stokes; the
    nonlinear terms are O(A k t) relative), keeps its shape, u_z = 0, and keeps rho = 1 (linear) or
    rho - 1 = 3 p (quadratic) within the pressure scale of order A^2 that the nonlinear terms build."""
    tau, A, shape = 0.8, 1e-3, (16, 16, 64)
    fluid = box(shape, tau, precision, equilibrium)
    context, integrator = fluid_context(fluid, platform)
    u0, modes, k = taylor_green(shape, A)
    fluid.setVelocityField(context, u0)
    nu = tau_to_viscosity(tau)
    steps = int(0.5 / (nu * k @ k))  # half an e-folding time: 15 steps

    def amplitudes():
        u = fluid.getVelocityField(context)
        return np.array([np.sum(u[..., d] * modes[..., d]) / np.sum(modes[..., d] ** 2) for d in range(2)]), u

    integrator.step(steps)  # the start from equilibrium populations relaxes in a few tau
    a1, _ = amplitudes()
    integrator.step(steps)
    a2, u = amplitudes()
    rate = np.log(a1 / a2) / steps
    # Stokes: the field is one shear eigenmode (it is odd under x <-> y, so it cannot mix with the
    # sound mode or u_z, both even). Measured |rate/exact - 1| for u_x and u_y: linear 3e-11 (double),
    # 3e-9 (Reference single), 2.7e-7 (CPU single); quadratic 2e-7 (the O(A) nonlinear terms).
    exact = lattice_shear_rate(k, tau)
    assert abs(exact / (nu * k @ k) - 1) < 1e-2  # dispersion at kx = ky = 2 pi/16: 4.0e-3
    assert np.all(np.abs(rate / exact - 1) < (1e-10 if equilibrium == Linear and precision == Double else 1e-6))
    shape_error = np.max(np.abs(u - a2.mean() * modes)) / a2.mean()
    rho = fluid.getDensityField(context) - 1
    t = 2 * steps
    if equilibrium == Linear:
        # measured shape error 9e-16 (double), 9e-8 (single); |rho - 1| 0 and 3e-11; |u_z| 0 and 1e-11
        assert shape_error < (1e-14 if precision == Double else 3e-7)
        assert np.max(np.abs(rho)) < (1e-15 if precision == Double else 1e-10)
        assert np.max(np.abs(u[..., 2])) < (1e-15 if precision == Double else 1e-10)
    else:
        # The nonlinear terms: second harmonics of relative size ~ A k t / 2 = 6e-3 at most; measured 4.3e-4.
        assert shape_error < 1.5e-3
        # rho - 1 = 3 p and u_z (driven by -dp/dz) stay within bounds of the size of the pressure the
        # nonlinear terms build, about A^2, and of A^2 kz t/4 = 7e-7; these are not its exact maxima
        # (the box is not cubic), but sound needs
        # L/c_s ~ 50 steps to set the pressure up, so after 30 steps it is at 0.1 of it (measured
        # rho - 1 = 1.2e-7, u_z = 1.6e-7).
        assert np.max(np.abs(rho)) < 9 * A * A / 8
        assert np.max(np.abs(u[..., 2])) < A * A * k[2] * t / 4


# ---- single against double precision --------------------------------------------------------

def mixed_flow(wall_axis, precision, platform):
    """A 3D flow on 5 x 6 x 48 with the quadratic equilibrium, a body acceleration, and walls on one
    axis sliding against each other: every term of the sweep and the wall pass runs. Returns u, rho."""
    shape, A, U = (5, 6, 48), 0.02, 0.02
    fluid = box(shape, 0.7, precision, Quadratic, acceleration=(2e-5, -1e-5, 3e-5))
    slide = [mm.Vec3(0, U, U), mm.Vec3(U, 0, U), mm.Vec3(U, U, 0)][wall_axis]
    fluid.setWalls(wall_axis, -slide, slide)
    context, integrator = fluid_context(fluid, platform)
    x, y, z = np.meshgrid(*[2 * np.pi * node_coordinates(n) / n for n in shape], indexing="ij")
    u0 = A * np.stack([np.sin(y + 2 * z), np.cos(x - z) * np.sin(2 * z), np.sin(x + y) + np.cos(3 * z)], -1)
    fluid.setVelocityField(context, u0)
    integrator.step(100)
    return fluid.getVelocityField(context), fluid.getDensityField(context)


@pytest.mark.parametrize("wall_axis", [1, 2])
def test_single_precision_follows_double(platform, wall_axis):
    """Single precision (float storage on Reference, float arithmetic on the CPU) against the Reference
    platform in double: they differ by float rounding only (eps = 6e-8 per operation)."""
    u_double, rho_double = mixed_flow(wall_axis, Double, mm.Platform.getPlatformByName("Reference"))
    u_single, rho_single = mixed_flow(wall_axis, Single, platform)
    scale = np.max(np.abs(u_double))
    du = np.max(np.abs(u_single - u_double)) / scale
    drho = np.max(np.abs(rho_single - rho_double))
    # Measured max|du|/max|u| and max|drho|: Reference 6.1e-8 and 1.5e-9 (storage rounding only),
    # CPU 5.5e-7 and 1.6e-8 (float arithmetic: ~100 steps x a few eps). Bounds ~3x.
    reference = platform.getName() == "Reference"
    assert du < (2e-7 if reference else 2e-6)
    assert drho < (5e-9 if reference else 5e-8)


# ---- Guo's forcing in an accelerating stream ------------------------------------------------

@pytest.mark.parametrize("precision", PRECISIONS)
def test_guo_forcing_advects_a_shear_wave_with_the_accelerating_stream(platform, precision):
    """Periodic box, uniform acceleration a along z, shear wave u_x = A sin(k z): the Navier-Stokes
    solution is the wave carried by the stream u_z = a t, u_x = A exp(-nu k^2 t) sin(k (z - a t^2/2)).
    Guo's u-dependent terms (second moment u F + F u) cancel an extra stress (tau - 1/2)(u F + F u)
    that would otherwise add a drift ~ (tau - 1/2) a t: here 0.02 nodes, a phase of 2e-3 rad."""
    tau, a, A, n, steps = 1.0, 1e-4, 1e-3, 64, 400
    fluid = box((1, 1, n), tau, precision, Quadratic, acceleration=(0, 0, a))
    context, integrator = fluid_context(fluid, platform)
    k, z = 2 * np.pi / n, node_coordinates(n)
    u0 = np.zeros((1, 1, n, 3))
    u0[0, 0, :, 0] = A * np.sin(k * z)
    fluid.setVelocityField(context, u0)  # u_z = 0 at t = 0 (the plugin reports Guo's u = j/rho + a/2)

    def mode():
        u = fluid.getVelocityField(context)[0, 0]
        return 2.0 / n * np.sum(u[:, 0] * np.exp(-1j * k * z)), u

    m0, _ = mode()
    integrator.step(steps)
    m1, u = mode()
    shift = a * steps ** 2 / 2  # 8 nodes; final u_z = a t = 0.04 (Mach 0.07)
    phase_error = np.angle(m1 / m0 * np.exp(1j * k * shift))
    amplitude_error = abs(m1 / m0) / np.exp(-tau_to_viscosity(tau) * k * k * steps) - 1
    # Measured phase error 2.4e-6 (double), 1.7e-6 / -3.0e-6 rad (single, Reference / CPU): the
    # quadratic equilibrium's O(u^3) Galilean error. Without the u-terms: 1.97e-3 rad (measured on
    # the mutant), = k (tau - 1/2) a t.
    assert abs(phase_error) < 1e-5
    # Measured 1.03e-3: the lattice dispersion (5e-4 at k = 2 pi/64) and O(u_z^2) Galilean error.
    assert abs(amplitude_error) < 3e-3
    # The stream: u_z = a t exactly (momentum grows by rho a per step); measured 2e-16 (double),
    # 3.9e-9 and 3.0e-7 (single, Reference / CPU: float rounding of 400 additions to 0.04).
    assert np.max(np.abs(u[:, 2] - a * steps)) < (1e-14 if precision == Double else 1e-6)


# ---- walls on two axes: edges ---------------------------------------------------------------

def duct(shape, tau, yWall, zWall, equilibrium=Quadratic):
    fluid = box(shape, tau, Double, equilibrium)
    fluid.setWalls(1, mm.Vec3(yWall, 0, 0), mm.Vec3(yWall, 0, 0))
    fluid.setWalls(2, mm.Vec3(zWall, 0, 0), mm.Vec3(zWall, 0, 0))
    return fluid


@pytest.mark.parametrize("equilibrium", [pytest.param(Linear, id="linear"), pytest.param(Quadratic, id="quadratic")])
def test_duct_with_all_walls_sliding_moves_as_one(platform, equilibrium):
    """A duct along x, walls on y and z all sliding at U along x: the fluid moves at U everywhere,
    the nodes at the edges (whose diagonal links cross two walls and see the walls' mean) included.
    Uniform U is a fixed point of eq. 13 (g_opp = w(rho - 3 c.U) = f_eq at U), so it holds to round-off
    from the start, and from rest it is reached at the slowest rate nu pi^2 (1/8^2 + 1/32^2)."""
    shape, U, tau = (1, 8, 32), 0.02, 1.0
    fluid = duct(shape, tau, U, U, equilibrium)
    context, integrator = fluid_context(fluid, platform)
    uniform = np.zeros(shape + (3,))
    uniform[..., 0] = U
    fluid.setVelocityField(context, uniform)
    integrator.step(50)
    assert np.max(np.abs(fluid.getVelocityField(context) - uniform)) < 1e-13 * U  # measured 0
    assert np.max(np.abs(fluid.getDensityField(context) - 1)) < 1e-14  # measured 0
    fluid.setVelocityField(context, 0 * uniform)
    rate = tau_to_viscosity(tau) * np.pi ** 2 * (1 / 8 ** 2 + 1 / 32 ** 2)
    integrator.step(int(33 / rate))  # 33 e-folds: 5e-15 of U left
    u = fluid.getVelocityField(context)
    if equilibrium == Linear:
        assert np.max(np.abs(u - uniform)) < 1e-13 * U  # measured 1.1e-14 U
    else:
        # The quadratic equilibrium's lattice error (no Navier-Stokes term: u.grad u = 0 here) drives
        # a transient u_y, u_z ~ 2e-9 U at 600 steps that decays at the slower sound damping;
        # measured |u_x - U| 1.0e-12 U, |u_y|, |u_z| 7.7e-11 U at 1208 steps.
        assert np.max(np.abs(u[..., 0] - U)) < 3e-12 * U
        assert np.max(np.abs(u[..., 1:])) < 3e-10 * U


def test_duct_with_different_wall_speeds_is_symmetric(platform):
    """Square duct, y walls at U1 and z walls at U2 along x, linear equilibrium (Stokes): by
    superposition and the y <-> z symmetry of the lattice, u_x(y, z) + u_x(z, y) = U1 + U2 at every
    node, u_x = (U1 + U2)/2 on the diagonals. Steady u_x is harmonic: against the series for the
    square, u = U2 + (U1 - U2) sum_odd m 4/(m pi) sin(m pi z/H) cosh(m pi (y - H/2)/H)/cosh(m pi/2)."""
    H, U1, U2, tau = 12, 0.02, -0.01, 1.0
    fluid = duct((1, H, H), tau, U1, U2, Linear)
    context, integrator = fluid_context(fluid, platform)
    rate = tau_to_viscosity(tau) * np.pi ** 2 * 2 / H ** 2
    integrator.step(int(33 / rate))
    u = fluid.getVelocityField(context)[0, :, :, 0]
    y = node_coordinates(H)
    Y, Z = np.meshgrid(y, y, indexing="ij")
    phi = sum(4 / (m * np.pi) * np.sin(m * np.pi * Z / H) * np.cosh(m * np.pi * (Y - H / 2) / H) / np.cosh(m * np.pi / 2)
              for m in range(1, 200, 2))
    series = U2 + (U1 - U2) * phi
    sym = np.max(np.abs(u + u.T - (U1 + U2))) / abs(U1 - U2)
    err = np.abs(u - series) / abs(U1 - U2)
    assert sym < 1e-12  # measured 5.7e-15
    # Half-way bounce-back is second order, but the wall speed jumps at the corners: measured
    # 2.1e-3 |U1 - U2| off the series away from them (3 nodes in), 1.4e-2 at the corner nodes.
    assert err[3:-3, 3:-3].max() < 6e-3
    assert err.max() < 4e-2
