"""A Couette cell from rest to steady state (case a1 of the validation list).

Walls at x = 0 and x = H move at -U and +U along y; the fluid starts at rest and relaxes to the
linear profile u_y = (2U/H)(x - H/2), which half-way bounce-back reproduces exactly. Paper-style
lattice units: dx = 1 nm, dt = 1 ps, rho = 1 amu/nm^3, tau = 1 (nu = 1/6 nm^2/ps).

    python examples/couette.py [--output out/couette.png] [--platform Reference]
"""

import argparse
import os

import numpy as np
import openmm as mm

import openmmlb


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=os.path.join("out", "couette.png"), help="PNG of the profile")
    parser.add_argument("--platform", default="Reference", help="OpenMM platform (Reference or CPU)")
    parser.add_argument("--tolerance", type=float, default=1e-6, help="stop when max |u - u_exact| < tolerance * U")
    args = parser.parse_args()

    H, U = 60, 0.05  # nodes across the gap, wall speed (nm/ps)
    tau = 1.0
    nu = openmmlb.units.viscosityFromTau(tau)
    fluid = openmmlb.LBFluidForce(H, 4, 4, 1.0)
    fluid.setViscosity(nu)
    fluid.setDensity(1.0)
    fluid.setEquilibrium(openmmlb.LBFluidForce.Linear)
    fluid.setWalls(0, mm.Vec3(0, -U, 0), mm.Vec3(0, U, 0))

    system = mm.System()
    system.addParticle(0.0)  # OpenMM needs a particle; a massless one stays fixed
    system.setDefaultPeriodicBoxVectors(mm.Vec3(H, 0, 0), mm.Vec3(0, 4, 0), mm.Vec3(0, 0, 4))
    system.addForce(fluid)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(args.platform))
    context.setPositions([mm.Vec3(0, 0, 0)])

    x = np.arange(H) + 0.5
    exact = 2 * U / H * (x - H / 2)
    # The start-up deviation decays like its slowest odd mode, exp(-4 pi^2 nu t / H^2).
    efold = H * H / (4 * np.pi ** 2 * nu)
    print(f"Couette cell: H = {H} nm, walls at -/+{U} nm/ps, tau = {tau}, slowest mode e-folds in {efold:.0f} steps")
    print(f"{'step':>7} {'max|u-u_exact|/U':>18} {'slope/exact':>12}")
    snapshots = {}
    step, chunk = 0, 500
    while True:
        u = fluid.getVelocityField(context)[:, :, :, 1].mean(axis=(1, 2))
        error = np.max(np.abs(u - exact)) / U
        if step in (0, 500, 1500, 4000) or error < args.tolerance:
            snapshots[step] = u
        print(f"{step:7d} {error:18.3e} {(u[-1] - u[0]) / (exact[-1] - exact[0]):12.6f}")
        if error < args.tolerance:
            break
        integrator.step(chunk)
        step += chunk
    print(f"steady after {step} steps: max deviation {error:.2e} U (analytic profile is exact for half-way bounce-back)")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    xs = np.linspace(0, H, 200)
    ax.plot(2 * U / H * (xs - H / 2), xs, "k-", lw=1, label="analytic steady profile")
    for s, u in sorted(snapshots.items()):
        ax.plot(u, x, "o", ms=3, label=f"LB, step {s}")
    ax.set_xlabel("$u_y$ (nm/ps)")
    ax.set_ylabel("x (nm)")
    ax.set_ylim(0, H)
    ax.axhline(0, color="grey", lw=3)
    ax.axhline(H, color="grey", lw=3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Couette start-up, D3Q15 BGK, tau = 1")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    fig.savefig(args.output, dpi=120)
    print(f"profile written to {args.output}")


if __name__ == "__main__":
    main()
