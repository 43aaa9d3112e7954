"""Random small scenes, each either running with finite fields or stopping with a message.

Each seed makes one scene (box 8-24 nodes per axis; random walls and wall speeds, tau, equilibrium,
precision, body force; free and fixed spheres; flexible and rigid fibres with random density,
stiffness and torsion), built with FibreBuilder and run for 300 steps on a platform. The outcome is
one of
    ran      finite velocities, densities and positions after the steps, and, where the box is
             fully periodic without a body force, the momentum of fluid plus particles conserved;
    refused  an openmm.OpenMMException (or the builder's ValueError/TypeError) that names the
             class and the cause;
    FAILED   anything else: a crash, another exception, a NaN, a momentum leak, a message without
             its class name, or an instability ("went unstable", a sphere moving more than a node
             in a step) in a scene inside the limits the stability map documents as stable.
Parameters are drawn wide on purpose, past the allowed ranges, so that refusals are exercised too.
Four seeds in ten add a fault, a tenth each (drawn from a stream of their own, so the scene stays the same): a
NaN or infinite sphere position, a push of 1.5-3 times the repulsion's strength K, a checkpoint cut
short (5-99%) and loaded, or a bad Threads property; each must be refused with its class named (the
push may also run: a wall stops it by name, a periodic box lets it go).
The fluid starts on a smooth random flow (a few Fourier modes, up to 0.03 dx/dt), and every free
body with a random rigid motion (up to 0.02 dx/dt and 0.005 rad/dt), so that the momentum check
has momentum to keep.
Every outcome can be reproduced from its seed: python validation/fuzz_scenes.py --seeds 17.

    python validation/fuzz_scenes.py [--count 300] [--platforms Reference CPU] [--steps 300]
"""

import argparse
import collections
import re
import sys
import time

import numpy as np
import openmm as mm

import openmmlb

CLASSES = ("LBFluidForce", "FibreIntegrator", "FibreBuilder", "addFibre", "addSphere")
# Stops that mean an instability, not a refused input.
UNSTABLE = ("went unstable", "more than the lattice spacing", "singular")


def inside_limits(tau, quadratic, wall_speed, fibre_moduli, diameters):
    """Whether a scene lies where the stability map (docs/stability_map.md) says every run is stable: the linear
    equilibrium from tau = 0.51, the quadratic one from tau = 0.6, wall speeds up to 0.2 dx/dt, free
    bodies of D = 4 dx or more (the map's smallest) at densities 0.01-10 of the fluid's (all the fuzz
    draws), fibres up to E = 1e4 with automatic substeps."""
    return (tau >= (0.6 if quadratic else 0.51) and wall_speed <= 0.2 and all(E <= 1e4 for E in fibre_moduli)
            and all(D >= 4 for D in diameters))


def smooth_flow(rng, n, amplitude):
    """A periodic flow of three random Fourier modes, at most amplitude on each component."""
    axes = np.meshgrid(*[2 * np.pi * (np.arange(m) + 0.5) / m for m in n], indexing="ij")
    u = np.zeros(tuple(n) + (3,))
    for d in range(3):
        for _ in range(3):
            k = rng.integers(-2, 3, size=3)
            u[..., d] += np.cos(sum(k[a] * axes[a] for a in range(3)) + rng.uniform(0, 2 * np.pi))
        u[..., d] *= amplitude / 3
    return u


def build(seed):
    """The scene of a seed: (system, fluid, integrator, positions, description)."""
    rng = np.random.default_rng(seed)
    n = [int(v) for v in rng.integers(8, 25, size=3)]
    tau = float(rng.choice([rng.uniform(0.5, 0.52), rng.uniform(0.52, 2.0)], p=[0.1, 0.9]))
    quadratic = bool(rng.random() < 0.5)
    single = bool(rng.random() < 0.3)
    fluid = openmmlb.LBFluidForce(*n, 1.0)
    fluid.setViscosity(openmmlb.units.viscosityFromTau(tau))
    fluid.setDensity(1.0)
    fluid.setEquilibrium(openmmlb.LBFluidForce.Quadratic if quadratic else openmmlb.LBFluidForce.Linear)
    if single:
        fluid.setPrecision(openmmlb.LBFluidForce.Single)
    walls = [bool(rng.random() < 0.4) for _ in range(3)]
    wall_speed = 0.0
    for axis in range(3):
        if walls[axis]:
            velocities = []
            for side in range(2):
                v = np.zeros(3)
                if rng.random() < 0.6:
                    v[(axis + 1 + int(rng.integers(0, 2))) % 3] = rng.uniform(-0.15, 0.15) if rng.random() < 0.95 else 0.25
                wall_speed = max(wall_speed, float(np.abs(v).max()))
                velocities.append(mm.Vec3(*v))
            fluid.setWalls(axis, *velocities)
    force = rng.random() < 0.3
    if force:
        fluid.setBodyAcceleration(mm.Vec3(*rng.uniform(-2e-4, 2e-4, size=3)))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n[0], 0, 0), mm.Vec3(0, n[1], 0), mm.Vec3(0, 0, n[2]))
    system.addForce(fluid)
    integrator = openmmlb.FibreIntegrator(1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    things, moduli, bodies, diameters = [], [], [], []
    for _ in range(int(rng.integers(0, 3))):
        D = float(rng.uniform(1.5, 6.0))
        inside = rng.random() < 0.8  # mostly clear of the walls, sometimes anywhere
        centre = rng.uniform(0, 1, size=3) * (np.array(n) - D) + D / 2 if inside else rng.uniform(0, 1, size=3) * n
        fixed = bool(rng.random() < 0.3)
        first = system.getNumParticles()
        builder.addSphere(centre, D, float(10 ** rng.uniform(-2, 1)), fixed=fixed)
        if not fixed:
            bodies.append(list(range(first, system.getNumParticles())))
            diameters.append(D)
        things.append("%s sphere D %.1f" % ("fixed" if fixed else "free", D))
    for _ in range(int(rng.integers(0, 3))):
        count = int(rng.integers(2, 7))
        D = float(rng.uniform(2.0, 5.0))
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        start = rng.uniform(0, 1, size=3) * n
        if rng.random() < 0.8:  # mostly a chain that fits between the walls, somewhere in the box
            span = np.abs(direction) * D * (count - 1) + D
            centre = span / 2 + rng.uniform(0, 1, size=3) * np.maximum(np.array(n) - span, 0)
            start = centre - direction * D * (count - 1) / 2
        rigid = bool(rng.random() < 0.3)
        E = float(10 ** rng.uniform(0, 4))
        G = float(E / 2.6) if rng.random() < 0.5 else None
        first = system.getNumParticles()
        builder.addFibre(count, D, start, direction, float(10 ** rng.uniform(-2, 1)), E, shear_modulus=G, rigid=rigid)
        bodies.append(list(range(first, system.getNumParticles())))
        moduli.append(E)
        diameters.append(D)
        things.append("%s fibre %dx%.1f E %.3g%s" % ("rigid" if rigid else "flexible", count, D, E, "" if G is None else " G %.3g" % G))
    positions = builder.getPositions()
    if system.getNumParticles() == 0:
        system.addParticle(0.0)  # OpenMM needs a particle; a massless one stays put
        positions = [mm.Vec3(0, 0, 0)]
    description = "box %s, walls %s, tau %.3f, %s, %s%s; %s" % (
        "x".join(map(str, n)), "".join("xyz"[a] for a in range(3) if walls[a]) or "none", tau,
        "quadratic" if quadratic else "linear", "single" if single else "double", ", body force" if force else "",
        ", ".join(things) or "fluid only")
    # momentum is kept in a periodic box without body force or fixed obstacles
    periodic = not any(walls) and not force and not any(t.startswith("fixed") for t in things)
    # a smooth random flow and a random rigid motion of every free body (U + Omega x (x - centre))
    flow = smooth_flow(rng, n, 0.03)
    velocities = [mm.Vec3(0, 0, 0)] * system.getNumParticles()
    spins = [mm.Vec3(0, 0, 0)] * system.getNumParticles()
    x = np.array(positions.value_in_unit(mm.unit.nanometer)) if bodies else None
    for body in bodies:
        U, Omega = rng.uniform(-0.02, 0.02, size=3), rng.uniform(-0.005, 0.005, size=3)
        centre = x[body].mean(axis=0)
        for i in body:
            velocities[i] = mm.Vec3(*(U + np.cross(Omega, x[i] - centre)))
            spins[i] = mm.Vec3(*Omega)
    start = dict(flow=flow, velocities=velocities, spins=spins,
                 inside=inside_limits(tau, quadratic, wall_speed, moduli, diameters))
    description += ", %s the stability map's stable region" % ("inside" if start["inside"] else "outside")
    return system, fluid, integrator, positions, description, periodic, start


def momentum(fluid, context, system):
    state = context.getState(getVelocities=True)
    v = state.getVelocities(asNumpy=True)._value
    m = np.array([system.getParticleMass(i)._value for i in range(system.getNumParticles())])
    p = np.array(fluid.getTotalMomentum(context)) + (m[:, None] * v).sum(axis=0)
    scale = fluid.getTotalMass(context) * 0.01 + (m[:, None] * np.abs(v)).sum()
    return p, scale


FAULTS = ("none", "non-finite position", "force beyond the repulsion", "truncated checkpoint", "threads")


def fault_of(seed):
    """The fault a seed adds to its scene (its own random stream, so the scenes stay those of the seed)."""
    return str(np.random.default_rng([seed, 17]).choice(FAULTS, p=[0.6, 0.1, 0.1, 0.1, 0.1]))


def add_fault(fault, seed, system, positions, platform_name):
    """Apply a fault to a built scene: (positions, Context properties, what was done)."""
    rng = np.random.default_rng([seed, 18])
    spheres = [i for i in range(system.getNumParticles()) if system.getParticleMass(i)._value > 0]
    properties = {}
    if fault == "non-finite position" and spheres:
        x = [list(p) for p in positions.value_in_unit(mm.unit.nanometer)]
        i = int(rng.choice(spheres))
        x[i][int(rng.integers(0, 3))] = float(rng.choice([np.nan, np.inf, -np.inf]))
        return [mm.Vec3(*p) for p in x] * mm.unit.nanometer, properties, "particle %d at %s" % (i, x[i])
    if fault == "force beyond the repulsion" and spheres:
        # K = rho dx^4/dt^2 = 1 here: 1.5 to 3 times the largest force eq. 18 can hold against
        i, F = int(rng.choice(spheres)), float(rng.uniform(1.5, 3.0))
        direction = rng.normal(size=3)
        direction *= F / np.linalg.norm(direction)
        push = mm.CustomExternalForce("-(%.17g*x + %.17g*y + %.17g*z)" % tuple(float(c) for c in direction))
        push.addParticle(i, [])
        system.addForce(push)
        return positions, properties, "particle %d pushed with %.2f K" % (i, F)
    if fault == "threads" and platform_name == "CPU":
        value = str(rng.choice(["0", "-1", "abc", "", "999999", "1", "2"]))
        properties["Threads"] = value
        return positions, properties, "Threads %r" % value
    return positions, properties, fault if fault == "truncated checkpoint" else "none"


def run(seed, platform_name, steps=300):
    """(outcome, detail) for a seed on a platform."""
    try:
        system, fluid, integrator, positions, description, periodic, start = build(seed)
    except (ValueError, TypeError) as error:
        return _refused(str(error), "build")
    except mm.OpenMMException as error:
        return _refused(str(error), "build")
    positions, properties, fault = add_fault(fault_of(seed), seed, system, positions, platform_name)
    if fault != "none":
        description += "; fault: " + fault
        periodic = periodic and fault.startswith("truncated")  # a push adds momentum
    try:
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties)
    except (ValueError, mm.OpenMMException) as error:
        return _refused(str(error), description)
    try:
        context.setPositions(positions)
        fluid.setVelocityField(context, start["flow"])
        context.setVelocities(start["velocities"])
        integrator.setAngularVelocities(start["spins"])
        p0, scale = momentum(fluid, context, system)
        integrator.step(steps)
    except mm.OpenMMException as error:
        if start["inside"] and fault == "none" and any(word in str(error) for word in UNSTABLE):
            return "FAILED", "%s: stopped inside the documented limits: %s" % (description, error)
        return _refused(str(error), description)
    except Exception as error:  # anything else is a defect
        return "FAILED", "%s: %s: %s" % (description, type(error).__name__, error)
    if fault.startswith("particle") and "at [" in fault:
        return "FAILED", description + ": a non-finite position ran"
    if fault.startswith("Threads") and fault not in ("Threads '1'", "Threads '2'"):
        return "FAILED", description + ": an invalid Threads property ran"
    if fault == "truncated checkpoint":
        checkpoint = context.createCheckpoint()
        cut = checkpoint[:int(len(checkpoint) * np.random.default_rng([seed, 19]).uniform(0.05, 0.99))]
        try:
            context.loadCheckpoint(cut)
            return "FAILED", description + ": a checkpoint cut to %d of %d bytes loaded" % (len(cut), len(checkpoint))
        except mm.OpenMMException as error:
            if not any(str(error).startswith(c) for c in CLASSES):
                return "FAILED", "%s: a message without its class: %s" % (description, error)
        context.loadCheckpoint(checkpoint)  # the whole one still loads
    u = fluid.getVelocityField(context)
    rho = fluid.getDensityField(context)
    x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
    if not (np.isfinite(u).all() and np.isfinite(rho).all() and np.isfinite(x).all()):
        return "FAILED", description + ": not finite after %d steps" % steps
    fluid_nodes = fluid.getSolidField(context) < 0
    if not (rho[fluid_nodes] > 0).all():
        return "FAILED", description + ": density %.3g after %d steps" % (rho[fluid_nodes].min(), steps)
    if periodic:
        p1, _ = momentum(fluid, context, system)
        leak = np.abs(p1 - p0).max() / scale
        # OpenMM's CPU platform computes the repulsion in single precision.
        limit = 1e-5 if platform_name != "Reference" else 1e-9
        if leak > limit:
            return "FAILED", description + ": momentum changed by %.3g of its scale" % leak
    return "ran", description


def _refused(message, description):
    if not any(message.startswith(c) for c in CLASSES):
        return "FAILED", "%s: a message without its class: %s" % (description, message)
    return "refused", message


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=300)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--seeds", type=int, nargs="*", help="run only these seeds")
    parser.add_argument("--platforms", nargs="+", default=["Reference", "CPU"])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--verbose", action="store_true")
    args = parser.parse_args()
    seeds = args.seeds if args.seeds else range(args.first, args.first + args.count)
    outcomes = collections.Counter()
    reasons = collections.Counter()
    failures = []
    t0 = time.perf_counter()
    for seed in seeds:
        for platform in args.platforms:
            outcome, detail = run(seed, platform, args.steps)
            outcomes[outcome] += 1
            if outcome == "refused":
                reasons[re.sub(r"[-+]?[0-9][0-9.e+-]*", "#", detail)[:70]] += 1
            if outcome == "FAILED":
                failures.append((seed, platform, detail))
            if args.verbose or outcome == "FAILED":
                print("seed %4d %-9s %-7s %s" % (seed, platform, outcome, detail), flush=True)
    print("%d runs in %.0f s: %s" % (sum(outcomes.values()), time.perf_counter() - t0,
                                     ", ".join("%d %s" % (v, k) for k, v in sorted(outcomes.items()))))
    for reason, count in reasons.most_common():
        print("  refused %4d x  %s" % (count, reason))
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
