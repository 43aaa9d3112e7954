/*
 * The shared bodies of TestFibreIntegrator.h on the CPU platform, and the CPU platform against the
 * Reference platform: the same scenes after 200 steps agree bit for bit in double precision
 * (fields, forces, positions, velocities, angular velocities; the sweeps do the same operations in the
 * same order, so they agree to the last bit), on 1 and on 2 threads.
 */
#include "TestFibreIntegrator.h"
#include "PlatformComparison.h"
#include <tuple>

using comparison::Outcome;

/** Walls moving on x, a body force, and free spheres crossing nodes (covering and uncovering). */
static void movingSpheres(Scene& scene, Platform& platform) {
    makeBox(scene, 24, 20, 18, 0.9, 0.03, LBFluidForce::Quadratic);
    scene.fluid->setBodyAcceleration(Vec3(0, 2e-5, -1e-5));
    const Vec3 centres[3] = {Vec3(8.3, 6.1, 9.2), Vec3(15.6, 13.4, 7.7), Vec3(12.2, 9.9, 14.8)};
    for (int s = 0; s < 3; s++) {
        const double D = 5.0 + s;
        scene.system->addParticle(1.3*PI*D*D*D/6);
        scene.fluid->addSphere(s, 0.5*D);
        scene.positions.push_back(centres[s]);
        scene.radii.push_back(0.5*D);
    }
    Context& context = makeContext(scene, platform);
    context.setVelocities({Vec3(0.02, -0.01, 0.005), Vec3(-0.015, 0.02, 0.01), Vec3(0.01, 0.01, -0.02)});
    scene.integrator.setAngularVelocities({Vec3(0.001, 0, -0.002), Vec3(0, 0.003, 0), Vec3(-0.001, 0.001, 0.001)});
}

/**
 * A flexible fibre (bending, torsion, wall repulsion; with or without the pair repulsion) in a Couette
 * cell. The integrator evaluates the pair repulsion itself on both platforms (PairRepulsion; OpenMM's
 * CPU kernel for it is single precision and its sums change from run to run on 2 threads).
 */
template <bool Repulsion>
static void flexibleFibre(Scene& scene, Platform& platform) {
    makeBox(scene, 30, 42, 42, 1.0, 0.05, LBFluidForce::Quadratic);
    Vec3 dir(0.3, 1, 0.1);
    dir /= norm(dir);
    addFibre(scene, 5, 4.0, Vec3(15.2, 13.1, 20.6), dir, 1.0, 20.0, 20.0/2.6, false, Repulsion);
    makeContext(scene, platform);
    setCouette(scene, 0.05);
}

/** A rigid fibre in a Couette cell with the linear equilibrium. */
static void rigidFibre(Scene& scene, Platform& platform) {
    makeBox(scene, 30, 42, 42, 0.8, 0.05, LBFluidForce::Linear);
    Vec3 dir(1, 0.4, -0.2);
    dir /= norm(dir);
    addFibre(scene, 5, 4.0, Vec3(7.4, 17.2, 22.3), dir, 1.0, 37.5, 0, true);
    makeContext(scene, platform);
    setCouette(scene, 0.05);
}

/**
 * Forty free spheres in a 48^3 box: enough links that the link passes run on the threads too; the pair
 * repulsion between them with a periodic cut-off (a cell list of 3 cells a side), close pairs included.
 */
static void manySpheres(Scene& scene, Platform& platform) {
    makeBox(scene, 48, 48, 48, 0.8, 0.02, LBFluidForce::Quadratic);
    scene.fluid->setBodyAcceleration(Vec3(1e-5, 0, 0));
    Normal normal(11);
    vector<Vec3> velocities;
    for (int s = 0; s < 40; s++) {
        const double D = 6.0;
        scene.system->addParticle(PI*D*D*D/6);
        scene.fluid->addSphere(s, 0.5*D);
        scene.positions.push_back(Vec3(6 + 12*(s%4) + normal(0.5), 6 + 12*((s/4)%4) + normal(0.5), 8 + 16*(s/16) + normal(0.5)));
        scene.radii.push_back(0.5*D);
        velocities.push_back(Vec3(normal(0.01), normal(0.01), normal(0.01)));
    }
    addRepulsion(scene);
    scene.repulsion->setNonbondedMethod(CustomNonbondedForce::CutoffPeriodic);
    scene.repulsion->setCutoffDistance(15.0);
    Context& context = makeContext(scene, platform);
    context.setVelocities(velocities);
}

void runPlatformTests(Platform& platform) {
    Platform& reference = Platform::getPlatformByName("Reference");
    // The dynamics agree to the bit. State's forces with the pair repulsion are OpenMM's CPU kernel's
    // (single precision: measured 4e-9 and 1.4e-7 relative), not the integrator's.
    const tuple<const char*, void (*)(Scene&, Platform&), double> cases[] = {
        {"moving spheres with walls and a body force", movingSpheres, 0.0}, {"flexible fibre", flexibleFibre<false>, 0.0},
        {"rigid fibre", rigidFibre, 0.0}, {"flexible fibre with pair repulsion", flexibleFibre<true>, 1e-8}};
    for (const auto& c : cases) {
        const Outcome expected = comparison::run(get<1>(c), reference, 200);
        const Outcome found = comparison::run(get<1>(c), platform, 200);
        comparison::assertSame(string("CPU against Reference, ") + get<0>(c), found, expected, 0.0, get<2>(c));
    }
    // The same results on 1 and 2 threads, bit for bit (each node, link and fibre is one thread's work).
    const Outcome one = comparison::run(manySpheres, platform, 100, {{"Threads", "1"}});
    const Outcome two = comparison::run(manySpheres, platform, 100, {{"Threads", "2"}});
    comparison::assertSame("CPU on 1 and 2 threads", two, one, 0.0, 1e-6);
    // and on 2 threads a run repeats to the bit (OpenMM's kernel for the repulsion would not)
    comparison::assertSame("CPU on 2 threads, twice", comparison::run(manySpheres, platform, 100, {{"Threads", "2"}}), two, 0.0, 1e-6);
    const Outcome expected = comparison::run(manySpheres, reference, 100);
    comparison::assertSame("CPU against Reference, 40 spheres", two, expected, 0.0, 1e-6);
}
