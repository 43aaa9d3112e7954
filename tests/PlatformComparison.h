#ifndef OPENMMLB_PLATFORMCOMPARISON_H_
#define OPENMMLB_PLATFORMCOMPARISON_H_

/*
 * Run the same scene on two platforms (or with two thread counts) and compare what comes out:
 * fluid fields, forces, positions, velocities, angular velocities.
 */

#include "FibreScenes.h"
#include "TestHarness.h"
#include <algorithm>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace comparison {

using namespace OpenMM;
using namespace OpenMMLB;
using namespace std;

/** Everything a run produces, in the Context's order. */
struct Outcome {
    vector<Vec3> velocityField, positions, velocities, forces, spins;
    vector<double> densityField;
    vector<int> solidField;
};

/** What a scene's Context holds now. */
inline Outcome outcomeOf(scenes::Scene& scene) {
    Outcome out;
    State state = scene.context->getState(State::Positions | State::Velocities | State::Forces);
    out.positions = state.getPositions();
    out.velocities = state.getVelocities();
    out.forces = state.getForces();
    scene.integrator.getAngularVelocities(out.spins);
    if (scene.fluid != NULL) {
        scene.fluid->getVelocityField(*scene.context, out.velocityField);
        scene.fluid->getDensityField(*scene.context, out.densityField);
        scene.fluid->getSolidField(*scene.context, out.solidField);
    }
    return out;
}

/** Build a scene (the builder adds fluid, particles and initial state), run it for steps on a platform. */
inline Outcome run(const function<void(scenes::Scene&, Platform&)>& build, Platform& platform, int steps,
                   const map<string, string>& properties = {}) {
    scenes::Scene scene;
    scene.properties = properties;
    build(scene, platform);
    scene.integrator.step(steps);
    return outcomeOf(scene);
}

/** max |a - b| relative to max |b| (0 for two zero arrays). */
inline double relative(const vector<Vec3>& a, const vector<Vec3>& b) {
    double difference = 0, scale = 0;
    for (size_t i = 0; i < a.size(); i++)
        for (int d = 0; d < 3; d++) {
            difference = max(difference, fabs(a[i][d] - b[i][d]));
            scale = max(scale, fabs(b[i][d]));
        }
    return scale == 0 ? difference : difference/scale;
}

inline double relative(const vector<double>& a, const vector<double>& b) {
    double difference = 0, scale = 0;
    for (size_t i = 0; i < a.size(); i++) {
        difference = max(difference, fabs(a[i] - b[i]));
        scale = max(scale, fabs(b[i]));
    }
    return scale == 0 ? difference : difference/scale;
}

/**
 * Assert two outcomes agree to a relative tolerance (0: bit for bit); names what differs. The forces
 * are State's, which OpenMM's own kernels compute (not the ones the integrator used): forceTolerance,
 * if given, applies to them.
 */
inline void assertSame(const string& what, const Outcome& a, const Outcome& b, double tolerance, double forceTolerance = -1) {
    ASSERT(a.positions.size() == b.positions.size() && a.velocityField.size() == b.velocityField.size());
    ASSERT(a.solidField == b.solidField);
    const pair<string, double> errors[] = {
        {"velocity field", relative(a.velocityField, b.velocityField)}, {"density field", relative(a.densityField, b.densityField)},
        {"positions", relative(a.positions, b.positions)}, {"velocities", relative(a.velocities, b.velocities)},
        {"forces", relative(a.forces, b.forces)}, {"angular velocities", relative(a.spins, b.spins)}};
    for (const auto& error : errors)
        if (!(error.second <= (error.first == "forces" && forceTolerance >= 0 ? forceTolerance : tolerance))) {
            stringstream msg;
            msg << what << ": the " << error.first << " differ by " << error.second << " relative (allowed "
                << (error.first == "forces" && forceTolerance >= 0 ? forceTolerance : tolerance) << ")";
            OpenMM::throwException(__FILE__, __LINE__, msg.str());
        }
}

/**
 * A 40 x 36 x 32 box (enough for the threads) with the given equilibrium, walls moving on x and a
 * body force, in a sheared flow; populations in single precision if Single.
 */
template <LBFluidForce::EquilibriumType Equilibrium, bool Walls, bool Force, bool Single = false>
inline void fluidScene(scenes::Scene& scene, Platform& platform) {
    scenes::makeBox(scene, 40, 36, 32, 0.7, Walls ? 0.04 : -1, Equilibrium);
    if (Force)
        scene.fluid->setBodyAcceleration(Vec3(3e-6, -2e-6, 4e-6));
    if (Single)
        scene.fluid->setPrecision(LBFluidForce::Single);
    scenes::makeContext(scene, platform);
    vector<Vec3> u(40*36*32);
    for (int i = 0; i < 40; i++)
        for (int j = 0; j < 36; j++)
            for (int k = 0; k < 32; k++)
                u[(i*36+j)*32+k] = Vec3(0.01*sin(2*PI*j/36), 0.02*cos(2*PI*k/32), 0.015*sin(2*PI*(i+j)/40));
    scene.fluid->setVelocityField(*scene.context, u);
}

} // namespace comparison

#endif
