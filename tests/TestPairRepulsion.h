#ifndef OPENMMLB_TESTPAIRREPULSION_H_
#define OPENMMLB_TESTPAIRREPULSION_H_

/*
 * The integrator's own evaluation of the eq. 18 pair repulsion (PairRepulsion) against OpenMM's
 * Reference kernel for the same CustomNonbondedForce: the same forces, for every cut-off method,
 * with periodic images, exclusions, particles that are not spheres (on = 0) and overlapping pairs.
 */

#include "TestHarness.h"
#include "FibreForces.h"
#include "openmmlb/PairRepulsion.h"
#include <cmath>
#include <vector>

inline void testPairRepulsionIsOpenMMs() {
    using namespace OpenMM;
    using namespace std;
    const Vec3 box(30.0, 28.0, 33.0);
    const int n = 60;
    unsigned long long state = 7;
    auto uniform = [&]() {
        state = state*6364136223846793005ULL + 1442695040888963407ULL;
        return (state >> 11)*(1.0/9007199254740992.0);
    };
    for (CustomNonbondedForce::NonbondedMethod method :
         {CustomNonbondedForce::NoCutoff, CustomNonbondedForce::CutoffNonPeriodic, CustomNonbondedForce::CutoffPeriodic}) {
        System system;
        system.setDefaultPeriodicBoxVectors(Vec3(box[0], 0, 0), Vec3(0, box[1], 0), Vec3(0, 0, box[2]));
        CustomNonbondedForce* force = new CustomNonbondedForce(OpenMMLB::FibreForces::repulsionEnergy());
        force->addGlobalParameter("lb_repulsion_K", 1.3);
        force->addGlobalParameter("lb_repulsion_H", 10.0);
        force->addPerParticleParameter("radius");
        force->addPerParticleParameter("on");
        force->setNonbondedMethod(method);
        force->setCutoffDistance(9.0);  // 3 cells a side of the periodic box
        vector<Vec3> positions;
        for (int i = 0; i < n; i++) {
            system.addParticle(1.0);
            const double radius = 1.5 + 1.5*uniform();
            force->addParticle({radius, i % 7 == 3 ? 0.0 : 1.0});
            // clusters, so that many pairs are close, overlap (gap < 0) or meet across a face of the box
            const Vec3 centre = Vec3(box[0]*((i/6) % 3)/3, box[1]*((i/6) % 2)/2, box[2]*((i/6) % 5)/5);
            positions.push_back(centre + Vec3(6*uniform() - 3, 6*uniform() - 3, 6*uniform() - 3));
        }
        for (int i = 0; i + 1 < n; i += 5)
            force->addExclusion(i, i + 1);
        system.addForce(force);
        OpenMMLB::PairRepulsion repulsion(*force);
        VerletIntegrator integrator(0.001);
        Context context(system, integrator, Platform::getPlatformByName("Reference"));
        // without a periodic cut-off the cells cover the spheres' extent: also with one sphere far out,
        // which makes it wide (and its cells fewer)
        for (int far = 0; far < (method == CustomNonbondedForce::CutoffNonPeriodic ? 2 : 1); far++) {
            if (far)
                positions[5] += Vec3(400.0, -300.0, 250.0);
            vector<Vec3> ours(n);
            repulsion.addForces(1.3, 10.0, box, positions, ours);
            context.setPositions(positions);
            const vector<Vec3> reference = context.getState(State::Forces).getForces();
            double largest = 0;
            int touched = 0;
            for (int i = 0; i < n; i++) {
                largest = max(largest, sqrt(reference[i].dot(reference[i])));
                touched += reference[i].dot(reference[i]) > 1e-6;
            }
            ASSERT(touched > n/3);  // the scene tests something
            for (int i = 0; i < n; i++)
                for (int k = 0; k < 3; k++)
                    ASSERT_ABS_TOL(reference[i][k], ours[i][k], 1e-12*largest);
        }
    }
}

#endif
