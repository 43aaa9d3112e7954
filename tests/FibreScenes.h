#ifndef OPENMMLB_FIBRESCENES_H_
#define OPENMMLB_FIBRESCENES_H_

/*
 * Scenes for the C++ tests: fluid boxes and fibres built the way the Python FibreBuilder builds them
 * (the same forces, from FibreForces), in paper-style lattice units (dx = 1 nm, dt = 1 ps, rho = 1).
 */

#include "OpenMMLB.h"
#include "OpenMM.h"
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace scenes {

using namespace OpenMM;
using namespace OpenMMLB;

static const double PI = 3.14159265358979323846;

/** A System, its fluid (or none) and a FibreIntegrator; the positions of the particles added. */
struct Scene {
    System* system = new System();
    LBFluidForce* fluid = NULL;
    FibreIntegrator integrator;
    CustomCompoundBondForce* bending = NULL;
    CustomNonbondedForce* repulsion = NULL;
    CustomExternalForce* walls = NULL;
    std::vector<Vec3> positions;
    std::vector<double> radii;       // per particle (0: not a sphere)
    std::vector<std::vector<int>> fibres;
    std::map<std::string, std::string> properties; // of the platform, for makeContext
    std::unique_ptr<Context> context;
    Scene() : integrator(1.0) {
    }
    ~Scene() {
        context.reset();
        delete system;
    }
    Scene(const Scene&) = delete;
};

/**
 * A box of fluid nx x ny x nz nodes (dx = 1 nm, rho = 1) with tau, walls on x moving at -/+U along y
 * when U is given (U >= 0), the given equilibrium; or, with nx = 0, no fluid at all (a dry box of
 * side dryBox nm).
 */
inline void makeBox(Scene& scene, int nx, int ny, int nz, double tau, double U, LBFluidForce::EquilibriumType equilibrium,
                    double dryBox = 400.0, double dt = 1.0) {
    scene.integrator.setStepSize(dt);
    if (nx == 0) {
        scene.system->setDefaultPeriodicBoxVectors(Vec3(dryBox, 0, 0), Vec3(0, dryBox, 0), Vec3(0, 0, dryBox));
        return;
    }
    scene.fluid = new LBFluidForce(nx, ny, nz, 1.0);
    scene.fluid->setViscosity((tau - 0.5)/3.0/dt);
    scene.fluid->setDensity(1.0);
    scene.fluid->setEquilibrium(equilibrium);
    if (U >= 0)
        scene.fluid->setWalls(0, Vec3(0, -U, 0), Vec3(0, U, 0));
    scene.system->setDefaultPeriodicBoxVectors(Vec3(nx, 0, 0), Vec3(0, ny, 0), Vec3(0, 0, nz));
    scene.system->addForce(scene.fluid);
}

/** The repulsion of eq. 18 between every pair of spheres but bonded neighbours (K = 1, H = 10), made on first use. */
inline void addRepulsion(Scene& scene) {
    if (scene.repulsion != NULL)
        return;
    scene.repulsion = new CustomNonbondedForce(FibreForces::repulsionEnergy());
    scene.repulsion->addGlobalParameter("lb_repulsion_K", 1.0);
    scene.repulsion->addGlobalParameter("lb_repulsion_H", 10.0);
    scene.repulsion->addPerParticleParameter("radius");
    scene.repulsion->addPerParticleParameter("on");
    scene.repulsion->setNonbondedMethod(CustomNonbondedForce::NoCutoff);
    scene.system->addForce(scene.repulsion);
}

/**
 * A fibre of n touching spheres of diameter D from start along dir (unit), density rho_s, Young's
 * modulus E (bending kb = E pi a^4/(4 D)), shear modulus G (torsion k_t = G pi a^3/4; 0: none), rigid or
 * flexible; the repulsion between its non-bonded spheres when flexible with 3 or more. Returns its index.
 */
inline int addFibre(Scene& scene, int n, double D, Vec3 start, Vec3 dir, double density, double E, double G = 0,
                    bool rigid = false, bool repulsion = true) {
    const double a = 0.5*D, mass = density*PI*D*D*D/6;
    std::vector<int> particles;
    for (int i = 0; i < n; i++) {
        const int p = scene.system->addParticle(mass);
        particles.push_back(p);
        scene.positions.push_back(start + dir*(i*D));
        scene.radii.push_back(a);
        if (scene.fluid != NULL)
            scene.fluid->addSphere(p, a);
    }
    const int fibre = scene.integrator.addFibre(particles, scene.fluid != NULL ? std::vector<double>() : std::vector<double>(n, a));
    scene.fibres.push_back(particles);
    if (rigid) {
        scene.integrator.setFibreRigid(fibre, true);
        return fibre;
    }
    if (n >= 3) {
        if (scene.bending == NULL) {
            scene.bending = new CustomCompoundBondForce(3, FibreForces::bendingEnergy(false));
            scene.bending->addPerBondParameter("kb");
            // As FibreBuilder does: bending in its own group, evaluated at every substep; the rest once per LB step.
            scene.bending->setForceGroup(1);
            scene.integrator.setSubstepForceGroups(1 << 1);
            scene.system->addForce(scene.bending);
        }
        for (int i = 1; i+1 < n; i++)
            scene.bending->addBond({particles[i-1], particles[i], particles[i+1]}, {E*PI*a*a*a*a/4/D});
        if (repulsion)
            addRepulsion(scene);
    }
    if (G > 0)
        scene.integrator.setFibreTorsionalStiffness(fibre, G*PI*a*a*a/4);
    return fibre;
}

/** Create the Context (after every particle is added): the repulsion gets its per-particle parameters and exclusions. */
inline Context& makeContext(Scene& scene, Platform& platform) {
    if (scene.system->getNumParticles() == 0) {
        scene.system->addParticle(0.0); // OpenMM needs one particle: a massless one stays fixed
        scene.positions.push_back(Vec3());
        scene.radii.push_back(0);
    }
    if (scene.fluid != NULL && scene.fluid->hasWalls(0) && !scene.fibres.empty()) {
        // the same law against the walls at x = 0 and nx dx
        int n[3];
        scene.fluid->getGridSize(n[0], n[1], n[2]);
        scene.walls = new CustomExternalForce(FibreForces::wallEnergy(0, n[0]*scene.fluid->getSpacing()));
        scene.walls->addGlobalParameter("lb_repulsion_K", 1.0);
        scene.walls->addGlobalParameter("lb_repulsion_H", 10.0);
        scene.walls->addPerParticleParameter("radius");
        scene.walls->addPerParticleParameter("on");
        for (int p = 0; p < scene.system->getNumParticles(); p++)
            if (scene.radii[p] > 0)
                scene.walls->addParticle(p, {scene.radii[p], 1.0});
        scene.system->addForce(scene.walls);
    }
    if (scene.repulsion != NULL) {
        for (int p = 0; p < scene.system->getNumParticles(); p++)
            scene.repulsion->addParticle({scene.radii[p], scene.radii[p] > 0 ? 1.0 : 0.0});
        for (const std::vector<int>& fibre : scene.fibres)
            for (size_t i = 0; i+1 < fibre.size(); i++)
                scene.repulsion->addExclusion(fibre[i], fibre[i+1]);
    }
    scene.context.reset(new Context(*scene.system, scene.integrator, platform, scene.properties));
    scene.context->setPositions(scene.positions);
    return *scene.context;
}

/** The linear Couette profile u_y = (2U/H)(x - H/2) at the nodes (i + 1/2), nm/ps. */
inline void setCouette(Scene& scene, double U) {
    int n[3];
    scene.fluid->getGridSize(n[0], n[1], n[2]);
    std::vector<Vec3> u((size_t) n[0]*n[1]*n[2]);
    for (int i = 0; i < n[0]; i++)
        for (int j = 0; j < n[1]*n[2]; j++)
            u[(size_t) i*n[1]*n[2] + j] = Vec3(0, 2*U/n[0]*(i + 0.5 - 0.5*n[0]), 0);
    scene.fluid->setVelocityField(*scene.context, u);
}

/**
 * The resolution of a platform's force sums: OpenMM's device platforms add every force into 64-bit fixed
 * point, 2^-32 kJ/mol/nm a unit, truncating, so each particle's force is off by up to that per component
 * and the forces of a pair no longer cancel exactly; Reference and CPU add in double (0: round-off only).
 */
inline double forceResolution(const Platform& platform) {
    const std::string name = platform.getName();
    return (name == "OpenCL" || name == "CUDA") ? 1.0/4294967296.0 : 0.0;
}

inline std::vector<Vec3> positionsOf(Context& context) {
    return context.getState(State::Positions).getPositions();
}

inline std::vector<Vec3> velocitiesOf(Context& context) {
    return context.getState(State::Velocities).getVelocities();
}

} // namespace scenes

#endif
