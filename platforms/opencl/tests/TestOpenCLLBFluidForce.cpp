/*
 * The shared bodies of TestLBFluidForce.h on the OpenCL platform (those of the fluid alone); and the
 * OpenCL platform's own: the fluid against the Reference platform after 200 steps (bit for bit with
 * double arithmetic, either storage; within the float arithmetic's rounding with Precision single),
 * a checkpoint continued, a CPU run's fluid state continued, the kernel variant, and the scenes it refuses.
 */
#include "TestLBFluidForce.h"
#include "PlatformComparison.h"

using comparison::Outcome;

typedef void (*SceneBuilder)(scenes::Scene&, Platform&);

static void testAgainstReference(Platform& platform) {
    Platform& reference = Platform::getPlatformByName("Reference");
    const pair<const char*, SceneBuilder> cases[] = {
        {"quadratic, walls, body force", comparison::fluidScene<LBFluidForce::Quadratic, true, true>},
        {"linear, walls, body force", comparison::fluidScene<LBFluidForce::Linear, true, true>},
        {"quadratic, periodic", comparison::fluidScene<LBFluidForce::Quadratic, false, false>},
        {"linear, periodic", comparison::fluidScene<LBFluidForce::Linear, false, false>},
        {"quadratic, walls, body force, single-precision storage", comparison::fluidScene<LBFluidForce::Quadratic, true, true, true>},
        {"linear, periodic, single-precision storage", comparison::fluidScene<LBFluidForce::Linear, false, false, true>}};
    for (const auto& c : cases) {
        const Outcome expected = comparison::run(c.second, reference, 200);
        // double arithmetic: the same operations in the same order (D3Q15.h), so the same bits
        for (const char* precision : {"double", "mixed"})
            comparison::assertSame(string("OpenCL (Precision ") + precision + ") against Reference, " + c.first,
                                   comparison::run(c.second, platform, 200, {{"Precision", precision}}), expected, 0.0);
        // float arithmetic: each step rounds the populations' changes to 6e-8 relative, and the flows
        // here change by ~1e-2 of their size in 200 steps, so 1e-5 of the largest velocity is ample
        // while a wrong term (any coefficient of eq. 8 or Guo's source) would show at 1e-3 or more
        comparison::assertSame(string("OpenCL (Precision single) against Reference, ") + c.first,
                               comparison::run(c.second, platform, 200, {{"Precision", "single"}}), expected, 1e-5);
    }
}

/**
 * A checkpoint continues to the bit: taken after 120 steps, loaded into a Context that has run on
 * since, 80 more steps give the Reference platform's 200.
 */
static void testCheckpointContinues(Platform& platform) {
    SceneBuilder build = comparison::fluidScene<LBFluidForce::Quadratic, true, true>;
    const Outcome expected = comparison::run(build, Platform::getPlatformByName("Reference"), 200);
    scenes::Scene device;
    device.properties["Precision"] = "double";
    build(device, platform);
    device.integrator.step(120);
    stringstream checkpoint;
    device.context->createCheckpoint(checkpoint);
    device.integrator.step(7); // state to be overwritten
    device.context->loadCheckpoint(checkpoint);
    device.integrator.step(80);
    Outcome found;
    State state = device.context->getState(State::Positions | State::Velocities | State::Forces);
    found.positions = state.getPositions();
    found.velocities = state.getVelocities();
    found.forces = state.getForces();
    device.integrator.getAngularVelocities(found.spins);
    device.fluid->getVelocityField(*device.context, found.velocityField);
    device.fluid->getDensityField(*device.context, found.densityField);
    device.fluid->getSolidField(*device.context, found.solidField);
    comparison::assertSame("an OpenCL checkpoint continued", found, expected, 0.0);
    ASSERT_EQUAL_TOL(200.0, state.getTime(), 1e-12);
    ASSERT_EQUAL(200, (int) device.context->getStepCount());
    // a run moved here from the CPU platform (OpenMM loads a checkpoint only where it was written;
    // the fluid's state goes anywhere) ends the same
    stringstream fluidState;
    {
        scenes::Scene cpu;
        build(cpu, Platform::getPlatformByName("CPU"));
        cpu.integrator.step(120);
        cpu.fluid->createFluidState(*cpu.context, fluidState);
    }
    scenes::Scene moved;
    moved.properties["Precision"] = "double";
    build(moved, platform);
    moved.fluid->loadFluidState(*moved.context, fluidState);
    moved.integrator.step(80);
    moved.fluid->getVelocityField(*moved.context, found.velocityField);
    moved.fluid->getDensityField(*moved.context, found.densityField);
    comparison::assertSame("a CPU run's fluid state continued on OpenCL", found, expected, 0.0);
}

static void testVariantAndRefusals(Platform& platform) {
    scenes::Scene scene;
    scene.properties["Precision"] = "double";
    comparison::fluidScene<LBFluidForce::Linear, true, false>(scene, platform);
    const string variant = scene.fluid->getKernelVariant(*scene.context);
    for (const char* part : {"OpenCL on", "double-precision arithmetic", "linear equilibrium", "walls on x"})
        if (variant.find(part) == string::npos)
            throwException(__FILE__, __LINE__, "the OpenCL fluid runs '" + variant + "', without " + part);
    // spheres and moving particles are not on the device yet: refused by name, not run wrong
    {
        System system;
        system.addParticle(0.0);
        system.setDefaultPeriodicBoxVectors(Vec3(8, 0, 0), Vec3(0, 8, 0), Vec3(0, 0, 8));
        LBFluidForce* fluid = new LBFluidForce(8, 8, 8, 1.0);
        fluid->addSphere(0, 1.5);
        system.addForce(fluid);
        FibreIntegrator integrator(1.0);
        ASSERT_THROWS_WITH(Context(system, integrator, platform), "1 spheres", "OpenCL platform", "CPU or Reference");
    }
    {
        System system;
        system.addParticle(0.0);
        system.addParticle(2.0);
        system.setDefaultPeriodicBoxVectors(Vec3(8, 0, 0), Vec3(0, 8, 0), Vec3(0, 0, 8));
        system.addForce(new LBFluidForce(8, 8, 8, 1.0));
        FibreIntegrator integrator(1.0);
        ASSERT_THROWS_WITH(Context(system, integrator, platform), "particle 1 has mass 2", "OpenCL platform");
    }
}

void runPlatformTests(Platform& platform) {
    testAgainstReference(platform);
    testCheckpointContinues(platform);
    testVariantAndRefusals(platform);
}
