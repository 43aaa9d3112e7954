#ifndef OPENMMLB_TESTDEVICELBFLUIDFORCE_H_
#define OPENMMLB_TESTDEVICELBFLUIDFORCE_H_

/*
 * The device platforms' own tests (OpenCL, CUDA: one device code, one set of tests), run beside the
 * shared bodies of TestLBFluidForce.h: the fluid, with and without fixed spheres, against the Reference
 * platform after 200 steps (bit for bit with double arithmetic, either storage; within the float
 * arithmetic's rounding with Precision single), a checkpoint continued, a CPU run's fluid state
 * continued, and the kernel variant. (Fibres and free spheres against Reference: tests/python/test_opencl.py.)
 */
#include "TestLBFluidForce.h"
#include "PlatformComparison.h"

using comparison::Outcome;

typedef void (*SceneBuilder)(scenes::Scene&, Platform&);

/** The sheared box of comparison::fluidScene with two fixed spheres, one of them cut by the wall at x = 0. */
template <bool Single>
static void fixedSpheresScene(scenes::Scene& scene, Platform& platform) {
    scenes::makeBox(scene, 40, 36, 32, 0.7, 0.04, LBFluidForce::Quadratic);
    scene.fluid->setBodyAcceleration(Vec3(3e-6, -2e-6, 4e-6));
    if (Single)
        scene.fluid->setPrecision(LBFluidForce::Single);
    const Vec3 centres[] = {Vec3(1.9, 17.3, 15.2), Vec3(23.6, 18.4, 16.1)};
    const double radii[] = {3.0, 4.2};
    for (int s = 0; s < 2; s++) {
        scene.fluid->addSphere(scene.system->addParticle(0.0), radii[s]);
        scene.positions.push_back(centres[s]);
        scene.radii.push_back(radii[s]);
    }
    scenes::makeContext(scene, platform);
}

static void testAgainstReference(Platform& platform) {
    Platform& reference = Platform::getPlatformByName("Reference");
    const pair<const char*, SceneBuilder> cases[] = {
        {"quadratic, walls, body force", comparison::fluidScene<LBFluidForce::Quadratic, true, true>},
        {"linear, walls, body force", comparison::fluidScene<LBFluidForce::Linear, true, true>},
        {"quadratic, periodic", comparison::fluidScene<LBFluidForce::Quadratic, false, false>},
        {"linear, periodic", comparison::fluidScene<LBFluidForce::Linear, false, false>},
        {"quadratic, walls, body force, single-precision storage", comparison::fluidScene<LBFluidForce::Quadratic, true, true, true>},
        {"linear, periodic, single-precision storage", comparison::fluidScene<LBFluidForce::Linear, false, false, true>},
        {"fixed spheres", fixedSpheresScene<false>},
        {"fixed spheres, single-precision storage", fixedSpheresScene<true>}};
    for (const auto& c : cases) {
        const Outcome expected = comparison::run(c.second, reference, 200);
        // double arithmetic: the same operations in the same order (D3Q15.h), so the same bits; the
        // State's forces (on the spheres) to OpenMM's fixed-point accumulation, 2^-32 kJ/mol/nm
        // (with Precision mixed OpenMM keeps positions as two floats and forces as floats: the spheres'
        // centres come back within 1e-15 relative, which a sphere's coupling sees, the forces within 1e-7)
        const bool spheres = (expected.positions.size() > 1);
        for (const char* precision : {"double", "mixed"}) {
            const bool mixed = (string(precision) == "mixed");
            comparison::assertSame(platform.getName() + " (Precision " + precision + ") against Reference, " + c.first,
                                   comparison::run(c.second, platform, 200, {{"Precision", precision}}), expected,
                                   (spheres && mixed ? 1e-15 : 0.0), (mixed ? 1e-6 : 1e-9));
        }
        // float arithmetic: each step rounds the populations' changes to 6e-8 relative, and the flows
        // here change by ~1e-2 of their size in 200 steps, so 1e-5 of the largest velocity is ample
        // while a wrong term (any coefficient of eq. 8 or Guo's source) would show at 1e-3 or more
        comparison::assertSame(platform.getName() + " (Precision single) against Reference, " + c.first,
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
    comparison::assertSame("a checkpoint continued on " + platform.getName(), comparison::outcomeOf(device), expected, 0.0);
    ASSERT_EQUAL_TOL(200.0, device.context->getState(0).getTime(), 1e-12);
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
    comparison::assertSame("a CPU run's fluid state continued on " + platform.getName(), comparison::outcomeOf(moved), expected, 0.0);
}

static void testVariant(Platform& platform) {
    scenes::Scene scene;
    scene.properties["Precision"] = "double";
    comparison::fluidScene<LBFluidForce::Linear, true, false>(scene, platform);
    const string variant = scene.fluid->getKernelVariant(*scene.context);
    for (const string& part : {platform.getName() + " on", string("double-precision arithmetic"), string("linear equilibrium"), string("walls on x")})
        if (variant.find(part) == string::npos)
            throwException(__FILE__, __LINE__, "the " + platform.getName() + " fluid runs '" + variant + "', without " + part);
}

/** The device platforms' own tests, each timed. */
void runDeviceTests(Platform& platform) {
    TIMED(testAgainstReference(platform));
    TIMED(testCheckpointContinues(platform));
    TIMED(testVariant(platform));
}

#endif
