#ifndef OPENMMLB_TESTLBFLUIDFORCE_H_
#define OPENMMLB_TESTLBFLUIDFORCE_H_

/*
 * The D3Q15 fluid against independent numbers: lattice moments, the exact Couette profile,
 * conservation laws, bit-identical checkpoints, XML round trip and input errors.
 */

#include "TestHarness.h"
#include "TestBoundaryLinks.h"
#include "openmmlb/D3Q15.h"
#include "openmm/serialization/XmlSerializer.h"
#include <cmath>
#include <sstream>
#include <vector>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;
namespace lattice = OpenMMLB::D3Q15;

static const double PI = 3.14159265358979323846;

/** A System holding only the fluid (OpenMM needs one particle: a massless, fixed one). */
static System* fluidSystem(LBFluidForce* fluid) {
    System* system = new System();
    system->addParticle(0.0);
    int n[3];
    fluid->getGridSize(n[0], n[1], n[2]);
    const double dx = fluid->getSpacing();
    system->setDefaultPeriodicBoxVectors(Vec3(n[0]*dx, 0, 0), Vec3(0, n[1]*dx, 0), Vec3(0, 0, n[2]*dx));
    system->addForce(fluid);
    return system;
}

static vector<Vec3> one(1, Vec3(1.0, 1.0, 1.0));

void testLatticeMoments() {
    double sumW = 0, first[3] = {0, 0, 0}, second[3][3] = {}, third[3][3][3] = {}, fourth[3][3][3][3] = {};
    for (int q = 0; q < lattice::Q; q++) {
        const int p = lattice::opposite(q);
        for (int d = 0; d < 3; d++)
            ASSERT_EQUAL(-lattice::c[q][d], lattice::c[p][d]);
        ASSERT_EQUAL(q, lattice::opposite(p));
        ASSERT_EQUAL(lattice::w[q], lattice::w[p]);
        sumW += lattice::w[q];
        for (int a = 0; a < 3; a++) {
            first[a] += lattice::w[q]*lattice::c[q][a];
            for (int b = 0; b < 3; b++) {
                second[a][b] += lattice::w[q]*lattice::c[q][a]*lattice::c[q][b];
                for (int g = 0; g < 3; g++) {
                    third[a][b][g] += lattice::w[q]*lattice::c[q][a]*lattice::c[q][b]*lattice::c[q][g];
                    for (int h = 0; h < 3; h++)
                        fourth[a][b][g][h] += lattice::w[q]*lattice::c[q][a]*lattice::c[q][b]*lattice::c[q][g]*lattice::c[q][h];
                }
            }
        }
    }
    const double eps = 1e-15;
    ASSERT_ABS_TOL(1.0, sumW, eps);
    for (int a = 0; a < 3; a++) {
        ASSERT_ABS_TOL(0.0, first[a], eps);
        for (int b = 0; b < 3; b++) {
            // sum w c_a c_b = cs^2 delta_ab
            ASSERT_ABS_TOL(a == b ? lattice::cs2 : 0.0, second[a][b], eps);
            for (int g = 0; g < 3; g++) {
                ASSERT_ABS_TOL(0.0, third[a][b][g], eps);
                for (int h = 0; h < 3; h++) {
                    // isotropy: sum w c_a c_b c_g c_h = cs^4 (d_ab d_gh + d_ag d_bh + d_ah d_bg)
                    const double iso = lattice::cs2*lattice::cs2*((a == b)*(g == h) + (a == g)*(b == h) + (a == h)*(b == g));
                    ASSERT_ABS_TOL(iso, fourth[a][b][g][h], eps);
                }
            }
        }
    }
}

/** One node's collision for the scene's flags: D3Q15::collide, the function both platforms call. */
template <bool Quadratic, bool Force>
static void checkCollisionMoments(double tau, const double a[3]) {
    // populations of a node near rest, with a flow and a perturbed stress
    double g[lattice::Q], drho = 0, j[3] = {0, 0, 0};
    for (int q = 0; q < lattice::Q; q++) {
        g[q] = 0.01*sin(1.7*q + 0.3) + 0.004*lattice::c[q][0] - 0.002*lattice::c[q][2];
        drho += g[q];
        for (int d = 0; d < 3; d++)
            j[d] += g[q]*lattice::c[q][d];
    }
    const lattice::Collision<double> k(tau, a);
    double after[lattice::Q], rho, mm;
    for (int q = 0; q < lattice::Q; q++)
        after[q] = g[q];
    lattice::collide<double, double, Quadratic, Force>(after, k, rho, mm);
    ASSERT_ABS_TOL(1.0 + drho, rho, 1e-15);
    // mass is kept, and Guo's scheme adds exactly the force density F = rho a to the momentum:
    // j* = j - (j - (j + F/2))/tau + (1 - 1/(2 tau)) F = j + F
    double drhoAfter = 0, jAfter[3] = {0, 0, 0}, stress[3][3] = {};
    for (int q = 0; q < lattice::Q; q++) {
        drhoAfter += after[q];
        for (int d = 0; d < 3; d++) {
            jAfter[d] += after[q]*lattice::c[q][d];
            for (int e = 0; e < 3; e++)
                stress[d][e] += after[q]*lattice::c[q][d]*lattice::c[q][e];
        }
    }
    ASSERT_ABS_TOL(drho, drhoAfter, 1e-15);
    for (int d = 0; d < 3; d++)
        ASSERT_ABS_TOL(j[d] + (Force ? rho*a[d] : 0.0), jAfter[d], 1e-15);
    if (tau == 1.0 && !Force) {
        // omega = 1 leaves the equilibrium, whose second moment is drho c_s^2 delta + rho u u (eq. 8),
        // without the u u term for the linear one
        for (int d = 0; d < 3; d++)
            for (int e = 0; e < 3; e++)
                ASSERT_ABS_TOL((d == e ? drho*lattice::cs2 : 0.0) + (Quadratic ? j[d]*j[e]/rho : 0.0), stress[d][e], 1e-15);
    }
    // a vector of nodes gives each lane what the node alone gives, to the bit
    typedef double Vector4 __attribute__((vector_size(32)));
    Vector4 lanes[lattice::Q], rhoLanes, mmLanes;
    for (int q = 0; q < lattice::Q; q++)
        for (int l = 0; l < 4; l++)
            lanes[q][l] = (l == 0 ? g[q] : g[(q + 3*l) % lattice::Q]);
    lattice::collide<double, Vector4, Quadratic, Force>(lanes, k, rhoLanes, mmLanes);
    for (int q = 0; q < lattice::Q; q++)
        ASSERT_EQUAL(after[q], lanes[q][0]);
    ASSERT_EQUAL(rho, rhoLanes[0]);
    ASSERT_EQUAL(mm, mmLanes[0]);
}

void testCollisionMoments() {
    // c_opp(q) . v = -(c_q . v) to the bit, which the collision uses to compute one c.u per pair
    const double v[3] = {0.1234567, -0.7654321, 0.3141593};
    for (int q = 1; q < lattice::Q; q++)
        ASSERT_EQUAL(-lattice::cdot(q, v), lattice::cdot(lattice::opposite(q), v));
    const double none[3] = {0, 0, 0}, a[3] = {1e-4, -3e-5, 2e-5};
    for (double tau : {0.6, 1.0, 1.7}) {
        checkCollisionMoments<false, false>(tau, none);
        checkCollisionMoments<true, false>(tau, none);
        checkCollisionMoments<false, true>(tau, a);
        checkCollisionMoments<true, true>(tau, a);
    }
}

/** Walls on x moving at -U and +U along y: from rest, the fluid converges to exactly u_y = lambda (x - H/2). */
void testCouetteIsExact(Platform& platform, double tau, LBFluidForce::EquilibriumType equilibrium) {
    const int H = 16; // the profile is exact at any width; the steps grow as H^2
    const double dx = 0.5, dt = 0.25, U = 0.05*dx/dt; // wall speed 0.05 in lattice units
    LBFluidForce* fluid = new LBFluidForce(H, 2, 1, dx);
    fluid->setViscosity(lattice::viscosityFromTau(tau)*dx*dx/dt);
    fluid->setDensity(3.0);
    fluid->setEquilibrium(equilibrium);
    fluid->setWalls(0, Vec3(0, -U, 0), Vec3(0, U, 0));
    System* system = fluidSystem(fluid);
    FibreIntegrator integrator(dt);
    Context context(*system, integrator, platform);
    context.setPositions(one);
    // Start from rest plus an even perturbation, so that every mode must decay; the slowest one
    // (sin(pi x/H)) decays as exp(-pi^2 nu t/H^2). A step that never moves the fluid fails twice:
    // the profile stays at rest, and the perturbation is still there.
    const double lambda = 2*U/(H*dx);
    vector<Vec3> u(H*2);
    for (int i = 0; i < H; i++)
        for (int j = 0; j < 2; j++)
            u[i*2+j] = Vec3(0, 0.3*U*sin(PI*(i+0.5)/H), 0);
    fluid->setVelocityField(context, u);
    const double nu = lattice::viscosityFromTau(tau);
    const int steps = (int) (30.0*H*H/(PI*PI*nu));
    integrator.step(steps/30); // one e-folding of the slowest mode: far from the profile yet
    fluid->getVelocityField(context, u);
    double early = 0;
    for (int i = 0; i < H; i++)
        early = max(early, fabs(u[i*2][1] - lambda*((i+0.5)*dx - 0.5*H*dx)));
    ASSERT(early > 1e-3*U);
    integrator.step(steps - steps/30);
    fluid->getVelocityField(context, u);
    double worst = 0;
    for (int i = 0; i < H; i++)
        for (int j = 0; j < 2; j++) {
            const Vec3 exact(0, lambda*((i+0.5)*dx - 0.5*H*dx), 0);
            for (int d = 0; d < 3; d++)
                worst = max(worst, fabs(u[i*2+j][d] - exact[d]));
        }
    if (!(worst <= 1e-10*U)) {
        stringstream msg;
        msg << "Couette tau=" << tau << " eq=" << equilibrium << ": max |u - u_exact|/U = " << worst/U << " after " << steps << " steps";
        throwException(__FILE__, __LINE__, msg.str());
    }
    delete system;
}

static double totalMomentumNorm(const Vec3& p) {
    return sqrt(p.dot(p));
}

/** Periodic box: mass and momentum are conserved to round-off; with a body force dP/dt = M a. */
void testConservation(Platform& platform, LBFluidForce::EquilibriumType equilibrium) {
    const int nx = 8, ny = 6, nz = 5;
    const double dx = 1.0, dt = 1.0;
    LBFluidForce* fluid = new LBFluidForce(nx, ny, nz, dx);
    fluid->setViscosity(lattice::viscosityFromTau(0.8));
    fluid->setDensity(1.0);
    fluid->setEquilibrium(equilibrium);
    System* system = fluidSystem(fluid);
    FibreIntegrator integrator(dt);
    Context context(*system, integrator, platform);
    context.setPositions(one);
    vector<Vec3> u(nx*ny*nz);
    for (int i = 0; i < nx; i++)
        for (int j = 0; j < ny; j++)
            for (int k = 0; k < nz; k++)
                u[(i*ny+j)*nz+k] = Vec3(0.02*sin(2*PI*j/ny + 0.3), 0.015*cos(2*PI*(i+k)/nx), 0.01*sin(2*PI*(i*k)/nz))
                                   + Vec3(0.003, -0.002, 0.001);
    fluid->setVelocityField(context, u);
    const double mass0 = fluid->getTotalMass(context);
    const Vec3 p0 = fluid->getTotalMomentum(context);
    ASSERT_ABS_TOL(nx*ny*nz*1.0, mass0, 1e-12);
    integrator.step(300);
    ASSERT_ABS_TOL(mass0, fluid->getTotalMass(context), 1e-13*mass0);
    const Vec3 p1 = fluid->getTotalMomentum(context);
    for (int d = 0; d < 3; d++)
        ASSERT_ABS_TOL(p0[d], p1[d], 1e-14*mass0);

    // A body acceleration a adds exactly M a dt of momentum per step.
    const Vec3 a(2e-6, -1e-6, 3e-6);
    fluid->setBodyAcceleration(a);
    fluid->updateParametersInContext(context);
    const Vec3 p2 = fluid->getTotalMomentum(context);
    const int steps = 200;
    integrator.step(steps);
    const Vec3 p3 = fluid->getTotalMomentum(context);
    for (int d = 0; d < 3; d++)
        ASSERT_ABS_TOL(p2[d] + mass0*a[d]*steps*dt, p3[d], 1e-14*mass0);
    ASSERT_ABS_TOL(mass0, fluid->getTotalMass(context), 1e-13*mass0);
    delete system;
}

/**
 * A closed box (walls on all three axes) keeps its mass to round-off however its walls move: a
 * lid-driven cavity (the lid y = 16 moving along x, into the side wall x = 16), and the same with the
 * side wall x = 16 also moving, along z, and the floor along x and z. The links through edges and
 * corners meet walls of different velocities.
 */
void testClosedBoxKeepsItsMass(Platform& platform, LBFluidForce::EquilibriumType equilibrium, bool allMoving) {
    const int n = 16;
    LBFluidForce* fluid = new LBFluidForce(n, n, n, 1.0);
    fluid->setViscosity(lattice::viscosityFromTau(0.8));
    fluid->setDensity(1.0);
    fluid->setEquilibrium(equilibrium);
    fluid->setWalls(0, Vec3(), allMoving ? Vec3(0, 0, 0.03) : Vec3());
    fluid->setWalls(1, allMoving ? Vec3(0.02, 0, -0.01) : Vec3(), Vec3(0.05, 0, 0));
    fluid->setWalls(2, Vec3(), Vec3());
    System* system = fluidSystem(fluid);
    FibreIntegrator integrator(1.0);
    Context context(*system, integrator, platform);
    context.setPositions(one);
    const double mass0 = fluid->getTotalMass(context);
    // Locally too: from rest, one step changes a node's density only by the moving-wall terms of its
    // links, which must cancel at every node, edges and corners included (giving edge links the mean
    // velocity of the walls they cross leaves 6 w U = 0.0042 at edge nodes, measured).
    integrator.step(1);
    vector<double> rho;
    fluid->getDensityField(context, rho);
    double worst = 0;
    for (double r : rho)
        worst = max(worst, fabs(r - 1.0));
    ASSERT(worst < 1e-15);
    integrator.step(4999);
    vector<Vec3> u;
    fluid->getVelocityField(context, u);
    ASSERT(fabs(u[((n/2)*n + n-1)*n + n/2][0]) > 1e-3); // the lid drags the fluid below it
    ASSERT_ABS_TOL(mass0, fluid->getTotalMass(context), 1e-12*mass0);
    delete system;
}

/** Two runs' fluid velocities, and one particle's position and velocity, the same to the bit. */
static void assertSameRun(const vector<Vec3>& uA, const State& sA, const vector<Vec3>& uB, const State& sB, int particle) {
    ASSERT_EQUAL(uA.size(), uB.size());
    for (size_t i = 0; i < uA.size(); i++)
        for (int d = 0; d < 3; d++)
            ASSERT(uA[i][d] == uB[i][d]);
    ASSERT(sA.getPositions()[particle] == sB.getPositions()[particle]);
    ASSERT(sA.getVelocities()[particle] == sB.getVelocities()[particle]);
}

/** createCheckpoint/loadCheckpoint continue a run bit-identically, fluid and particles alike. */
void testCheckpoint(Platform& platform) {
    const int nx = 10, ny = 4, nz = 3;
    LBFluidForce* fluid = new LBFluidForce(nx, ny, nz, 1.0);
    fluid->setViscosity(0.1);
    fluid->setDensity(1.0);
    fluid->setWalls(0, Vec3(0, -0.02, 0.01), Vec3(0, 0.03, 0));
    fluid->setBodyAcceleration(Vec3(0, 1e-5, 0));
    System* system = fluidSystem(fluid);
    system->addParticle(2.0);
    CustomExternalForce* pull = new CustomExternalForce("0.3*x + 0.1*y*y");
    pull->addParticle(1);
    system->addForce(pull);
    FibreIntegrator integrator(1.0);
    Context context(*system, integrator, platform);
    vector<Vec3> positions = {Vec3(1, 1, 1), Vec3(5, 2, 1.5)};
    context.setPositions(positions);
    context.setVelocities({Vec3(), Vec3(0.01, 0.02, 0)});
    integrator.step(40);
    stringstream checkpoint;
    context.createCheckpoint(checkpoint);
    integrator.step(60);
    vector<Vec3> uA;
    fluid->getVelocityField(context, uA);
    State sA = context.getState(State::Positions | State::Velocities);
    context.loadCheckpoint(checkpoint);
    integrator.step(60);
    vector<Vec3> uB;
    fluid->getVelocityField(context, uB);
    State sB = context.getState(State::Positions | State::Velocities);
    assertSameRun(uA, sA, uB, sB, 1);
    ASSERT_EQUAL(sA.getStepCount(), sB.getStepCount());
    delete system;
}

/**
 * The same with a free sphere moving and spinning through a Couette cell, across nodes: the
 * restarted run rebuilds the sphere's links from the solid map, the continuous one changed them
 * node by node as the sphere moved, and both must give the same bits.
 */
void testCheckpointWithSphere(Platform& platform) {
    const int n = 14;
    LBFluidForce* fluid = new LBFluidForce(n, n, n, 1.0);
    fluid->setViscosity(lattice::viscosityFromTau(0.8));
    fluid->setDensity(1.0);
    fluid->setWalls(0, Vec3(0, -0.03, 0), Vec3(0, 0.03, 0));
    System* system = new System();
    system->setDefaultPeriodicBoxVectors(Vec3(n, 0, 0), Vec3(0, n, 0), Vec3(0, 0, n));
    const double radius = 2.3, mass = 10.0*4.0/3.0*PI*radius*radius*radius;
    system->addParticle(mass);
    fluid->addSphere(0, radius);
    system->addForce(fluid);
    FibreIntegrator integrator(1.0);
    Context context(*system, integrator, platform);
    context.setPositions({Vec3(6.3, 12.9, 8.2)}); // near the periodic edge in y, so that it wraps
    context.setVelocities({Vec3(0.02, 0.06, -0.04)});
    integrator.setAngularVelocities({Vec3(0.004, -0.002, 0.006)});
    integrator.step(15);
    stringstream checkpoint;
    context.createCheckpoint(checkpoint);
    const Vec3 x0 = context.getState(State::Positions).getPositions()[0];
    integrator.step(50);
    vector<Vec3> uA;
    fluid->getVelocityField(context, uA);
    State sA = context.getState(State::Positions | State::Velocities);
    const Vec3 moved = sA.getPositions()[0] - x0;
    ASSERT(sqrt(moved.dot(moved)) > 1.0); // it crossed nodes
    context.loadCheckpoint(checkpoint);
    integrator.step(50);
    vector<Vec3> uB;
    fluid->getVelocityField(context, uB);
    State sB = context.getState(State::Positions | State::Velocities);
    assertSameRun(uA, sA, uB, sB, 0);
    delete system;
}

void testSerialization() {
    LBFluidForce fluid(7, 5, 3, 0.4);
    fluid.setViscosity(0.25);
    fluid.setDensity(12.5);
    fluid.setEquilibrium(LBFluidForce::Linear);
    fluid.setWalls(2, Vec3(0.1, -0.2, 0), Vec3(0, 0.3, 0));
    fluid.setBodyAcceleration(Vec3(1e-3, 0, -2e-3));
    fluid.setForceGroup(3);
    fluid.setName("solvent");
    fluid.addSphere(4, 1.5);
    fluid.addSphere(2, 0.75);
    stringstream buffer;
    XmlSerializer::serialize<LBFluidForce>(&fluid, "Force", buffer);
    LBFluidForce* copy = XmlSerializer::deserialize<LBFluidForce>(buffer);
    int n[3];
    copy->getGridSize(n[0], n[1], n[2]);
    ASSERT(n[0] == 7 && n[1] == 5 && n[2] == 3);
    ASSERT_EQUAL(0.4, copy->getSpacing());
    ASSERT_EQUAL(0.25, copy->getViscosity());
    ASSERT_EQUAL(12.5, copy->getDensity());
    ASSERT_EQUAL(LBFluidForce::Linear, copy->getEquilibrium());
    ASSERT(!copy->hasWalls(0) && !copy->hasWalls(1) && copy->hasWalls(2));
    Vec3 low, high;
    copy->getWallVelocities(2, low, high);
    ASSERT_EQUAL_VEC(Vec3(0.1, -0.2, 0), low, 0);
    ASSERT_EQUAL_VEC(Vec3(0, 0.3, 0), high, 0);
    ASSERT_EQUAL_VEC(Vec3(1e-3, 0, -2e-3), copy->getBodyAcceleration(), 0);
    ASSERT_EQUAL(3, copy->getForceGroup());
    ASSERT_EQUAL(string("solvent"), copy->getName());
    ASSERT_EQUAL(2, copy->getNumSpheres());
    int particle;
    double radius;
    copy->getSphereParameters(1, particle, radius);
    ASSERT(particle == 2 && radius == 0.75);
    delete copy;

    FibreIntegrator integrator(0.125);
    integrator.setIntegrationForceGroups(5);
    stringstream buffer2;
    XmlSerializer::serialize<Integrator>(&integrator, "Integrator", buffer2);
    Integrator* copy2 = XmlSerializer::deserialize<Integrator>(buffer2);
    ASSERT(dynamic_cast<FibreIntegrator*>(copy2) != NULL);
    ASSERT_EQUAL(0.125, copy2->getStepSize());
    ASSERT_EQUAL(5, copy2->getIntegrationForceGroups());
    delete copy2;
}

void testBadInput(Platform& platform) {
    ASSERT_THROWS_WITH(LBFluidForce(0, 4, 4, 1.0), "LBFluidForce", "nx = 0");
    ASSERT_THROWS_WITH(LBFluidForce(4, 4, 4, -1.0), "LBFluidForce", "spacing = -1");
    LBFluidForce f(4, 4, 4, 1.0);
    ASSERT_THROWS_WITH(f.setViscosity(0.0), "LBFluidForce::setViscosity", "viscosity = 0");
    ASSERT_THROWS_WITH(f.setDensity(-2.0), "LBFluidForce::setDensity", "density = -2");
    ASSERT_THROWS_WITH(f.setWalls(3, Vec3(), Vec3()), "LBFluidForce::setWalls", "axis = 3");
    ASSERT_THROWS_WITH(f.setWalls(1, Vec3(0, 0.1, 0), Vec3()), "LBFluidForce::setWalls", "tangentially");
    ASSERT_THROWS_WITH(f.setEquilibrium((LBFluidForce::EquilibriumType) 7), "setEquilibrium", "type = 7");
    ASSERT_THROWS_WITH(FibreIntegrator(0.0), "FibreIntegrator", "stepSize = 0");

    // Context-time checks: wrong integrator, box mismatch, tau too close to 1/2, fast walls.
    {
        LBFluidForce* fluid = new LBFluidForce(4, 4, 4, 1.0);
        fluid->setViscosity(0.1);
        System* system = fluidSystem(fluid);
        VerletIntegrator verlet(1.0);
        ASSERT_THROWS_WITH(Context(*system, verlet, platform), "LBFluidForce", "FibreIntegrator");
        system->setDefaultPeriodicBoxVectors(Vec3(5, 0, 0), Vec3(0, 4, 0), Vec3(0, 0, 4));
        FibreIntegrator integrator(1.0);
        ASSERT_THROWS_WITH(Context(*system, integrator, platform), "LBFluidForce", "5 x 4 x 4", "4 x 4 x 4 nm");
        delete system;
    }
    {
        LBFluidForce* fluid = new LBFluidForce(4, 4, 4, 1.0);
        fluid->setViscosity(1e-3);
        System* system = fluidSystem(fluid);
        FibreIntegrator integrator(1.0);
        ASSERT_THROWS_WITH(Context(*system, integrator, platform), "LBFluidForce", "tau", "0.503", "at least 0.51", "viscosity");
        delete system;
    }
    {
        LBFluidForce* fluid = new LBFluidForce(4, 4, 4, 1.0);
        fluid->setViscosity(0.1);
        fluid->setWalls(0, Vec3(0, 0.5, 0), Vec3());
        System* system = fluidSystem(fluid);
        FibreIntegrator integrator(1.0);
        ASSERT_THROWS_WITH(Context(*system, integrator, platform), "LBFluidForce", "0.5 lattice units");
        delete system;
    }
    {
        // A changed step size is refused at the next step: tau was derived from the old one.
        LBFluidForce* fluid = new LBFluidForce(4, 4, 4, 1.0);
        fluid->setViscosity(0.1);
        System* system = fluidSystem(fluid);
        FibreIntegrator integrator(1.0);
        Context context(*system, integrator, platform);
        context.setPositions(one);
        integrator.setStepSize(0.5);
        ASSERT_THROWS_WITH(integrator.step(1), "FibreIntegrator", "step size");
        delete system;
    }
}

/**
 * A free sphere launched through a periodic box: the momentum of fluid plus sphere is conserved to
 * round-off through bounce-back, covering and uncovering (eqs. 13-15).
 */
void testSphereMomentumConservation(Platform& platform) {
    const int n = 16;
    LBFluidForce* fluid = new LBFluidForce(n, n, n, 1.0);
    fluid->setViscosity(lattice::viscosityFromTau(0.8));
    fluid->setDensity(1.0);
    System* system = new System();
    system->setDefaultPeriodicBoxVectors(Vec3(n, 0, 0), Vec3(0, n, 0), Vec3(0, 0, n));
    const double radius = 2.5, mass = 5.0*4.0/3.0*PI*radius*radius*radius;
    system->addParticle(mass);
    fluid->addSphere(0, radius);
    system->addForce(fluid);
    FibreIntegrator integrator(1.0);
    Context context(*system, integrator, platform);
    context.setPositions({Vec3(5.3, 7.9, 8.2)});
    context.setVelocities({Vec3(0.04, -0.02, 0.01)});
    integrator.setAngularVelocities({Vec3(0.001, -0.002, 0.003)});
    auto total = [&]() {
        return fluid->getTotalMomentum(context) + context.getState(State::Velocities).getVelocities()[0]*mass;
    };
    const Vec3 p0 = total();
    integrator.step(100);
    const Vec3 p1 = total();
    const Vec3 moved = context.getState(State::Positions).getPositions()[0] - Vec3(5.3, 7.9, 8.2);
    ASSERT(sqrt(moved.dot(moved)) > 1.0); // it crossed nodes
    for (int d = 0; d < 3; d++)
        ASSERT_ABS_TOL(p0[d], p1[d], 1e-12*sqrt(p0.dot(p0)));
    delete system;
}

/** A fluid driven past Mach 1 stops with a message instead of producing NaN (short rows and long ones). */
void testInstabilityIsReported(Platform& platform, int nz) {
    LBFluidForce* fluid = new LBFluidForce(6, 4, nz, 1.0);
    fluid->setViscosity(0.01);
    fluid->setBodyAcceleration(Vec3(0, 0.05, 0));
    System* system = fluidSystem(fluid);
    FibreIntegrator integrator(1.0);
    Context context(*system, integrator, platform);
    context.setPositions(one);
    ASSERT_THROWS_WITH(integrator.step(1000), "LBFluidForce", "unstable", "Mach", "body acceleration");
    delete system;
}

/** Single-precision storage: Couette within 1e-5 of the wall speed (from rest, 30 e-folds). */
void testSinglePrecisionCouette(Platform& platform, LBFluidForce::EquilibriumType equilibrium) {
    const int H = 24;
    const double U = 0.05, tau = 0.8;
    LBFluidForce* fluid = new LBFluidForce(H, 2, 1, 1.0);
    fluid->setViscosity(lattice::viscosityFromTau(tau));
    fluid->setDensity(1.0);
    fluid->setEquilibrium(equilibrium);
    fluid->setPrecision(LBFluidForce::Single);
    fluid->setWalls(0, Vec3(0, -U, 0), Vec3(0, U, 0));
    System* system = fluidSystem(fluid);
    FibreIntegrator integrator(1.0);
    Context context(*system, integrator, platform);
    context.setPositions(one);
    integrator.step((int) (30.0*H*H/(PI*PI*lattice::viscosityFromTau(tau))));
    vector<Vec3> u;
    fluid->getVelocityField(context, u);
    double worst = 0;
    for (int i = 0; i < H; i++)
        worst = max(worst, fabs(u[i*2][1] - 2*U/H*(i + 0.5 - 0.5*H)));
    std::cout << "single-precision Couette, equilibrium " << equilibrium << ": max |u - u_exact| = " << worst/U << " U" << std::endl;
    ASSERT(worst <= 1e-5*U);
    delete system;
}

/** Single-precision storage: the shear-wave decay still gives the viscosity within 0.5%. */
void testSinglePrecisionViscosity(Platform& platform) {
    const int n = 64;
    const double tau = 0.8, nu = lattice::viscosityFromTau(tau), k = 2*PI/n;
    LBFluidForce* fluid = new LBFluidForce(n, 1, 1, 1.0);
    fluid->setViscosity(nu);
    fluid->setDensity(1.0);
    fluid->setPrecision(LBFluidForce::Single);
    System* system = fluidSystem(fluid);
    FibreIntegrator integrator(1.0);
    Context context(*system, integrator, platform);
    context.setPositions(one);
    vector<Vec3> u(n);
    for (int i = 0; i < n; i++)
        u[i] = Vec3(0, 1e-3*sin(k*(i + 0.5)), 0);
    fluid->setVelocityField(context, u);
    auto mode = [&]() {
        fluid->getVelocityField(context, u);
        double a = 0;
        for (int i = 0; i < n; i++)
            a += 2.0/n*u[i][1]*sin(k*(i + 0.5));
        return a;
    };
    const int steps = (int) (0.25/(nu*k*k));
    integrator.step(steps);
    const double a1 = mode();
    integrator.step(2*steps);
    const double a2 = mode();
    ASSERT_EQUAL_TOL(nu*k*k, log(a1/a2)/(2*steps), 5e-3);
    delete system;
}

/** Single-precision storage: a periodic box keeps its mass to 1e-6 relative over 1e5 steps. */
void testSinglePrecisionMass(Platform& platform) {
    const int n = 8;
    LBFluidForce* fluid = new LBFluidForce(n, n, n, 1.0);
    fluid->setViscosity(lattice::viscosityFromTau(0.9));
    fluid->setDensity(1.0);
    fluid->setPrecision(LBFluidForce::Single);
    System* system = fluidSystem(fluid);
    FibreIntegrator integrator(1.0);
    Context context(*system, integrator, platform);
    context.setPositions(one);
    vector<Vec3> u(n*n*n);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
            for (int k = 0; k < n; k++)
                u[(i*n+j)*n+k] = Vec3(0.02*sin(2*PI*j/n), 0.015*cos(2*PI*(i+k)/n), 0.01*sin(2*PI*i/n));
    fluid->setVelocityField(context, u);
    const double mass0 = fluid->getTotalMass(context);
    integrator.step(100000);
    ASSERT_ABS_TOL(mass0, fluid->getTotalMass(context), 1e-6*mass0);
    delete system;
}

void runTests(Platform& platform) {
    TIMED(testLatticeMoments());
    TIMED(testCollisionMoments());
    TIMED(testRelinkingIsARebuild());
    if (platform.getName() == "Reference")
        TIMED(testMapFollowsTheSpheres()); // the core's map, the same on every platform
    for (double tau : {0.52, 0.6, 0.8, 1.0, 1.5})
        TIMED(testCouetteIsExact(platform, tau, LBFluidForce::Linear));
    for (double tau : {0.6, 1.0})
        TIMED(testCouetteIsExact(platform, tau, LBFluidForce::Quadratic));
    TIMED(testConservation(platform, LBFluidForce::Quadratic));
    TIMED(testConservation(platform, LBFluidForce::Linear));
    for (bool allMoving : {false, true}) {
        TIMED(testClosedBoxKeepsItsMass(platform, LBFluidForce::Quadratic, allMoving));
        TIMED(testClosedBoxKeepsItsMass(platform, LBFluidForce::Linear, allMoving));
    }
    TIMED(testSerialization());
    TIMED(testInstabilityIsReported(platform, 1));
    TIMED(testInstabilityIsReported(platform, 40));
    TIMED(testSinglePrecisionCouette(platform, LBFluidForce::Linear));
    TIMED(testSinglePrecisionCouette(platform, LBFluidForce::Quadratic));
    TIMED(testSinglePrecisionViscosity(platform));
    TIMED(testSinglePrecisionMass(platform));
    TIMED(testCheckpoint(platform));
    TIMED(testCheckpointWithSphere(platform));
    TIMED(testSphereMomentumConservation(platform));
    TIMED(testBadInput(platform));
}

#endif
