#ifndef OPENMMLB_TESTFIBREINTEGRATOR_H_
#define OPENMMLB_TESTFIBREINTEGRATOR_H_

/*
 * Fibres against independent numbers: constraints exact, dry conservation laws as leap-frog allows,
 * rigid bodies, the torsion rotor's frequency, the paper's tumbling periods with Jeffery-Cox, the
 * momentum of fluid plus fibre, and the message of an unstable fibre.
 */

#include "TestHarness.h"
#include "TestPairRepulsion.h"
#include "FibreScenes.h"
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <vector>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;
using namespace scenes;

/** A small deterministic generator of normal deviates (Box-Muller on a linear congruential sequence). */
class Normal {
public:
    explicit Normal(unsigned long long seed) : state(seed) {
    }
    double operator()(double sigma) {
        const double u1 = uniform(), u2 = uniform();
        return sigma*sqrt(-2*log(u1))*cos(2*PI*u2);
    }
private:
    double uniform() {
        state = state*6364136223846793005ULL + 1442695040888963407ULL;
        return ((state >> 11) + 0.5)/9007199254740992.0;
    }
    unsigned long long state;
};

/** Centres of a chain bent by the same angle at every joint, bonds exactly D long, in the xy plane. */
static vector<Vec3> arc(int n, double D, double curvature, Vec3 origin = Vec3(200, 200, 200)) {
    vector<Vec3> points(1, origin);
    for (int i = 1; i < n; i++) {
        const double angle = curvature*(i - 0.5*(n-1));
        points.push_back(points.back() + Vec3(cos(angle), sin(angle), 0)*D);
    }
    return points;
}

/** A straight chain along x with random transverse kinks of the given size; bonds exactly D. */
static vector<Vec3> kinkedChain(int n, double D, double amplitude, unsigned long long seed, double origin = 200) {
    Normal normal(seed);
    vector<Vec3> x(n);
    for (int i = 0; i < n; i++)
        x[i] = Vec3(origin + i*D, origin + normal(amplitude), origin + normal(amplitude));
    vector<Vec3> chain(1, x[0]);
    for (int i = 1; i < n; i++) {
        const Vec3 d = x[i] - x[i-1];
        chain.push_back(chain.back() + d*(D/sqrt(d.dot(d))));
    }
    return chain;
}

static double norm(const Vec3& v) {
    return sqrt(v.dot(v));
}

/** The largest | |R_j+1 - R_j| - D |/D. */
static double bondError(const vector<Vec3>& x, const vector<int>& fibre, double D) {
    double worst = 0;
    for (size_t j = 0; j+1 < fibre.size(); j++)
        worst = max(worst, fabs(norm(x[fibre[j+1]] - x[fibre[j]]) - D)/D);
    return worst;
}

/** The largest |V_j - V_j+1| at the contacts, with the mid-step bond direction (the integrator's definition). */
static double contactSlip(const vector<Vec3>& x0, const vector<Vec3>& x1, const vector<Vec3>& v, const vector<Vec3>& w,
                          const vector<int>& fibre, double a) {
    double worst = 0;
    for (size_t j = 0; j+1 < fibre.size(); j++) {
        const int p = fibre[j], q = fibre[j+1];
        Vec3 e = (x0[q] - x0[p]) + (x1[q] - x1[p]);
        e /= norm(e);
        const Vec3 left = v[p] + w[p].cross(e*a), right = v[q] + w[q].cross(e*(-a));
        worst = max(worst, norm(left - right));
    }
    return worst;
}

/** The same random velocities and spins for the 5 spheres of the dry fibre scenes (seed 7). */
static void setRandomTwists(Scene& scene, Context& context) {
    Normal normal(7);
    vector<Vec3> v(5), w(5);
    for (int i = 0; i < 5; i++) {
        v[i] = Vec3(normal(0.002), normal(0.002), normal(0.002));
        w[i] = Vec3(normal(0.0005), normal(0.0005), normal(0.0005));
    }
    context.setVelocities(v);
    scene.integrator.setAngularVelocities(w);
}

/** The largest sphere speed |U| + a |Omega| of a fibre. */
static double speedScale(const vector<Vec3>& v, const vector<Vec3>& w, const vector<int>& fibre, double a) {
    double s = 0;
    for (int p : fibre)
        s = max(s, norm(v[p]) + a*norm(w[p]));
    return s;
}

/** A straight fibre in a quiescent fluid feels no force and stays where it is. */
void testStraightFibreStaysStraight(Platform& platform) {
    Scene scene;
    makeBox(scene, 40, 24, 24, 0.8, -1, LBFluidForce::Quadratic);
    Vec3 dir(1, 0.1, 0.05);
    dir /= norm(dir);
    addFibre(scene, 5, 6.0, Vec3(7.3, 11.6, 12.2), dir, 1.0, 3.75); // off the lattice's symmetry
    Context& context = makeContext(scene, platform);
    const int steps = 200;
    scene.integrator.step(steps);
    const vector<Vec3> x = positionsOf(context);
    // By symmetry a straight fibre in fluid at rest feels nothing: it stays where it is and straight
    // to round-off (measured: moved 6e-16 D, off its axis 3e-16 D on Reference; 7e-12 D and 1e-12 D on
    // CPU, whose bending force, OpenMM's CustomCompoundBondForce, rounds differently). On a device
    // platform each force is off by up to its fixed-point resolution e per component: a free sphere
    // would drift at most sqrt(3) e dt^2 n(n+1)/(2m) in n steps (the fluid's drag only slows it), and
    // the axis moves with two of them.
    const double dt = scene.integrator.getStepSize(), m = scene.system->getParticleMass(0);
    const double drift = sqrt(3.0)*forceResolution(platform)*dt*dt*steps*(steps + 1)/(2*m);
    for (int i = 0; i < 5; i++) {
        ASSERT(norm(x[i] - scene.positions[i]) < 2e-11*6.0 + drift);
        const Vec3 r = x[i] - x[0];
        const Vec3 axis = (x[4] - x[0])/norm(x[4] - x[0]);
        ASSERT(norm(r - axis*r.dot(axis)) < 3e-12*6.0 + 3*drift);
    }
}

/** An arc relaxing in fluid for 1000 steps: bonds within 1e-10 D, contacts slip < 1e-8 of the sphere speed. */
void testBendingFibreKeepsBondsAndContacts(Platform& platform) {
    const double D = 6.0;
    Scene scene;
    makeBox(scene, 40, 40, 24, 1.0, -1, LBFluidForce::Quadratic);
    addFibre(scene, 5, D, Vec3(), Vec3(1, 0, 0), 1.0, 3.75);
    scene.positions = arc(5, D, 0.15, Vec3(8.2, 17.3, 12.1));
    Context& context = makeContext(scene, platform);
    const vector<int>& fibre = scene.fibres[0];
    double worstBond = 0, worstSlip = 0;
    bool moved = false;
    vector<Vec3> x0 = positionsOf(context), x1, w;
    for (int step = 0; step < 1000; step++) {
        scene.integrator.step(1);
        State state = context.getState(State::Positions | State::Velocities);
        x1 = state.getPositions();
        scene.integrator.getAngularVelocities(w);
        worstBond = max(worstBond, bondError(x1, fibre, D));
        const double speed = speedScale(state.getVelocities(), w, fibre, 0.5*D);
        worstSlip = max(worstSlip, contactSlip(x0, x1, state.getVelocities(), w, fibre, 0.5*D)/speed);
        moved = moved || speed > 1e-4;
        x0 = x1;
    }
    ASSERT(moved);
    ASSERT(worstBond < 1e-10); // the constraint solve's tolerance (measured 2.2e-11)
    ASSERT(worstSlip < 1e-8);  // measured 9.5e-9
    // It relaxed towards straight.
    ASSERT(norm(x1[4] - x1[0]) > norm(scene.positions[4] - scene.positions[0]));
}

/** Energy (synchronised at full steps) spread and angular-momentum drift of a bent, spinning dry fibre. */
static void runDryFlexible(Platform& platform, double dt, double& spread, double& momentumDrift, int substeps = 1,
                           double* roundingDrift = NULL) {
    const double D = 8.0, totalTime = 400.0;
    Scene scene;
    makeBox(scene, 0, 0, 0, 0, -1, LBFluidForce::Linear, 400.0, dt);
    addFibre(scene, 5, D, Vec3(), Vec3(1, 0, 0), 1.0, 37.5);
    scene.integrator.setFibreSubsteps(0, substeps);
    scene.positions = arc(5, D, 0.05);
    Context& context = makeContext(scene, platform);
    setRandomTwists(scene, context);
    const double m = scene.system->getParticleMass(0), inertia = 0.4*m*0.25*D*D;
    scene.integrator.step(1); // the first step projects the random velocities onto the constraints
    vector<double> energies;
    vector<Vec3> momenta;
    double arms = 0; // the largest sum of |R_i| seen, for the angular momentum a force rounding can give
    for (int sample = 0; sample < (int) (totalTime/dt/10); sample++) {
        State s1 = context.getState(State::Positions | State::Velocities | State::Energy);
        double sum = 0;
        for (int i = 0; i < 5; i++)
            sum += norm(s1.getPositions()[i]);
        arms = max(arms, 1.5*sum); // (the positions between samples: the fibre moves little in 10 steps)
        vector<Vec3> w1, w2;
        scene.integrator.getAngularVelocities(w1);
        scene.integrator.step(1);
        State s2 = context.getState(State::Velocities);
        scene.integrator.getAngularVelocities(w2);
        double kinetic = 0;
        Vec3 L;
        for (int i = 0; i < 5; i++) {
            const Vec3 vf = (s1.getVelocities()[i] + s2.getVelocities()[i])*0.5, wf = (w1[i] + w2[i])*0.5;
            kinetic += 0.5*m*vf.dot(vf) + 0.5*inertia*wf.dot(wf);
            L += s1.getPositions()[i].cross(s1.getVelocities()[i])*m + w1[i]*inertia;
        }
        energies.push_back(kinetic + s1.getPotentialEnergy());
        momenta.push_back(L);
        scene.integrator.step(9);
    }
    double mean = 0, lo = energies[0], hi = energies[0];
    for (double e : energies) {
        mean += e/energies.size();
        lo = min(lo, e);
        hi = max(hi, e);
    }
    spread = (hi - lo)/mean;
    double scale = max(fabs(momenta[0][0]), max(fabs(momenta[0][1]), fabs(momenta[0][2])));
    momentumDrift = 0;
    for (const Vec3& L : momenta)
        for (int d = 0; d < 3; d++)
            momentumDrift = max(momentumDrift, fabs(L[d] - momenta[0][d])/scale);
    // forces off by up to e per component give each step a torque of at most sqrt(3) e sum |R_i| about the origin
    if (roundingDrift != NULL)
        *roundingDrift = sqrt(3.0)*forceResolution(platform)*arms*totalTime/scale;
}

/** Dry: angular momentum conserved, energy error second order in the step (halving it quarters the error). */
void testDryFlexibleFibreConservesAsLeapFrogAllows(Platform& platform) {
    double spread1, drift1, spread2, drift2, rounding1, rounding2;
    runDryFlexible(platform, 1.0, spread1, drift1, 1, &rounding1);
    runDryFlexible(platform, 0.5, spread2, drift2, 1, &rounding2);
    ASSERT(spread1 < 0.02);
    ASSERT(spread2 < spread1/3);
    // round-off (measured 5.6e-13 on Reference, 1.6e-10 on CPU), and a device platform's force rounding
    ASSERT(drift1 <= 5e-10 + rounding1 && drift2 <= 5e-10 + rounding2);
}

/**
 * Without fluid, k substeps of an LB step dt are leap-frog at the step dt/k: a bent, spinning dry fibre
 * with (dt = 1, k = 2 and 4) follows (dt = 1/2 and 1/4, k = 1) to round-off, so the energy error is
 * second order in the substep, as testDryFlexibleFibreConservesAsLeapFrogAllows shows for dt.
 */
void testSubstepsAreLeapFrogAtTheSubstep(Platform& platform) {
    const double D = 8.0;
    auto run = [&](double dt, int substeps, int steps) {
        Scene scene;
        makeBox(scene, 0, 0, 0, 0, -1, LBFluidForce::Linear, 400.0, dt);
        addFibre(scene, 5, D, Vec3(), Vec3(1, 0, 0), 1.0, 37.5, 37.5/2.6, false, false);
        scene.integrator.setFibreSubsteps(0, substeps);
        scene.positions = arc(5, D, 0.05);
        Context& context = makeContext(scene, platform);
        setRandomTwists(scene, context);
        ASSERT_EQUAL(substeps, scene.integrator.getSubsteps());
        scene.integrator.step(steps);
        return positionsOf(context);
    };
    for (int k : {2, 4}) {
        const vector<Vec3> sub = run(1.0, k, 50), fine = run(1.0/k, 1, 50*k);
        double worst = 0;
        for (int i = 0; i < 5; i++)
            worst = max(worst, norm(sub[i] - fine[i]));
        ASSERT(worst < 1e-15*D); // the same operations: measured 0
    }
}

/**
 * The integrator evaluates a force group straight through its ForceImpls when each is computed in place
 * (custom bond, compound bond and external forces, harmonic bonds), and through the platform's whole
 * force pass otherwise. Both give the same step: a dry bent, spinning fibre with 4 substeps follows the
 * same path with a zero-valued CustomNonbondedForce in the substep group (which takes the whole pass) to
 * round-off, and an end-to-end spring moves it alike as a CustomBondForce (in place) and as a
 * CustomNonbondedForce (the whole pass: on the CPU platform in single precision, summed over its
 * threads' buffers).
 */
void testSubstepForcesWithAndWithoutTheForcePass(Platform& platform) {
    const double D = 8.0, kp = 5.0, rest = 30.0;
    enum Extra {None, Zero, SpringBond, SpringNonbonded};
    auto run = [&](Extra extra) {
        Scene scene;
        makeBox(scene, 0, 0, 0, 0, -1, LBFluidForce::Linear, 400.0, 1.0);
        addFibre(scene, 5, D, Vec3(), Vec3(1, 0, 0), 1.0, 37.5, 37.5/2.6, false, false);
        scene.integrator.setFibreSubsteps(0, 4);
        scene.positions = arc(5, D, 0.05);
        Force* force = NULL;
        const string spring = "0.5*kp*(r - " + to_string(rest) + ")^2";
        if (extra == Zero) {
            CustomNonbondedForce* zero = new CustomNonbondedForce("0*r");
            for (int i = 0; i < 5; i++)
                zero->addParticle();
            force = zero;
        }
        else if (extra == SpringBond) {
            CustomBondForce* bond = new CustomBondForce(spring);
            bond->addGlobalParameter("kp", kp);
            bond->addBond(0, 4);
            force = bond;
        }
        else if (extra == SpringNonbonded) {
            CustomNonbondedForce* pair = new CustomNonbondedForce(spring);
            pair->addGlobalParameter("kp", kp);
            for (int i = 0; i < 5; i++)
                pair->addParticle();
            pair->addInteractionGroup({0}, {4});
            force = pair;
        }
        if (force != NULL) {
            force->setForceGroup(1); // the bending's group: evaluated at every substep
            scene.system->addForce(force);
        }
        Context& context = makeContext(scene, platform);
        setRandomTwists(scene, context);
        ASSERT_EQUAL(4, scene.integrator.getSubsteps());
        scene.integrator.step(200);
        return positionsOf(context);
    };
    auto distance = [](const vector<Vec3>& a, const vector<Vec3>& b) {
        double worst = 0;
        for (int i = 0; i < 5; i++)
            worst = max(worst, norm(a[i] - b[i]));
        return worst;
    };
    const vector<Vec3> alone = run(None), withZero = run(Zero), bond = run(SpringBond), pair = run(SpringNonbonded);
    ASSERT(distance(alone, withZero) <= 1e-15*D); // a zero force changes nothing (measured 0)
    ASSERT(distance(bond, alone) > 0.05*D);      // the spring matters (measured 0.09 D)
    ASSERT(distance(pair, bond) <= 2e-6*D);      // and is the same spring either way (Reference 0; CPU 6e-7 D: OpenMM's single-precision nonbonded kernel)
}

/**
 * A torque-free rigid body, dry: tumbling about z (a principal axis), or also spinning about its axis
 * (so that the angular velocity precesses about the fixed angular momentum), or a planar curved body
 * tumbling about its normal. L and E are conserved, the shape exact, every sphere turns with the body.
 */
void testDryRigidFibreRotatesAsOneBody(Platform& platform, Vec3 omega, double curvature) {
    const double D = 8.0;
    Scene scene;
    makeBox(scene, 0, 0, 0, 0, -1, LBFluidForce::Linear);
    addFibre(scene, 5, D, Vec3(), Vec3(1, 0, 0), 1.0, 37.5, 0, true);
    scene.positions = (curvature != 0 ? arc(5, D, curvature) : arc(5, D, 0.0));
    Context& context = makeContext(scene, platform);
    Vec3 centre;
    for (const Vec3& p : scene.positions)
        centre += p*0.2;
    vector<Vec3> v;
    for (const Vec3& p : scene.positions)
        v.push_back(Vec3(0.001, 0.002, 0) + omega.cross(p - centre));
    context.setVelocities(v);
    scene.integrator.setAngularVelocities(vector<Vec3>(5, omega));
    const double m = scene.system->getParticleMass(0), inertia = 0.4*m*0.25*D*D;
    const bool precessing = (omega[0] != 0);
    auto invariants = [&](Vec3& L, double& E, vector<double>& distances, vector<Vec3>& w) {
        State state = context.getState(State::Positions | State::Velocities);
        const vector<Vec3>& x = state.getPositions();
        const vector<Vec3>& u = state.getVelocities();
        scene.integrator.getAngularVelocities(w);
        Vec3 c, mean;
        for (int i = 0; i < 5; i++) {
            c += x[i]*0.2;
            mean += u[i]*0.2;
        }
        L = Vec3();
        E = 0;
        distances.clear();
        for (int i = 0; i < 5; i++) {
            L += (x[i] - c).cross(u[i] - mean)*m + w[i]*inertia;
            E += 0.5*m*u[i].dot(u[i]) + 0.5*inertia*w[i].dot(w[i]);
            for (int j = 0; j < 5; j++)
                distances.push_back(norm(x[i] - x[j]));
        }
    };
    Vec3 L0, L;
    double E0, E;
    vector<double> d0, d;
    vector<Vec3> w;
    invariants(L0, E0, d0, w);
    const double scale = max(fabs(L0[0]), max(fabs(L0[1]), fabs(L0[2])));
    for (int block = 0; block < 10; block++) {
        scene.integrator.step(100);
        invariants(L, E, d, w);
        // Read off the state, L and E carry an O(|Omega| dt) error when Omega precesses (measured:
        // L 4.7e-4, E 2.2e-7); steady tumbling conserves both to round-off (measured 2e-14).
        for (int k = 0; k < 3; k++)
            ASSERT(fabs(L[k] - L0[k]) <= (precessing ? 1e-3 : 1e-12)*scale);
        ASSERT(fabs(E - E0) <= (precessing ? 1e-6 : 1e-12)*E0);
        for (size_t k = 0; k < d.size(); k++)
            ASSERT(fabs(d[k] - d0[k]) <= 1e-9*D); // no internal deformation
        for (int i = 1; i < 5; i++)
            ASSERT(w[i] == w[0]); // every sphere turns with the body
    }
    const vector<Vec3> x = positionsOf(context);
    ASSERT(fabs(atan2(x[4][1] - x[0][1], x[4][0] - x[0][0])*180/PI) > 20); // it did turn
}

/** Two spheres with relative spin about their bond: phi'' = -k_t (1/I1 + 1/I2) phi, a harmonic rotor. */
void testTorsionRotorFrequency(Platform& platform) {
    const double D = 8.0, dt = 0.05;
    Scene scene;
    makeBox(scene, 0, 0, 0, 0, -1, LBFluidForce::Linear, 400.0, dt);
    addFibre(scene, 2, D, Vec3(200, 200, 200), Vec3(1, 0, 0), 1.0, 37.5, 37.5/2.6);
    makeContext(scene, platform);
    const double m = scene.system->getParticleMass(0), inertia = 0.4*m*0.25*D*D;
    const double kt = scene.integrator.getFibreTorsionalStiffness(0);
    ASSERT_EQUAL_TOL(37.5/2.6*PI*pow(0.5*D, 3)/4, kt, 1e-12);
    const double omegaT = sqrt(2*kt/inertia);
    scene.integrator.setAngularVelocities({Vec3(0.001, 0, 0), Vec3(-0.001, 0, 0)});
    vector<double> twists;
    double amplitude = 0, previous = 0;
    vector<double> crossings;
    for (int step = 1; step <= 800; step++) {
        scene.integrator.step(1);
        scene.integrator.getFibreTwists(0, twists);
        if (step > 1 && (twists[0] > 0) != (previous > 0))
            crossings.push_back(step*dt);
        amplitude = max(amplitude, fabs(twists[0]));
        previous = twists[0];
    }
    ASSERT(crossings.size() >= 3);
    const double period = 2*(crossings.back() - crossings.front())/(crossings.size() - 1);
    ASSERT_EQUAL_TOL(2*PI/omegaT, period, 2e-3);
    ASSERT_EQUAL_TOL(0.002/omegaT, amplitude, 1e-2);
}

/**
 * Case e1 (Qi 2007, section 3.2): the 5-sphere fibre in a Couette cell 1.5 L x 2.1 L x 2.1 L tumbles;
 * the period is twice the time between its end-to-end vector passing 110 and 290 degrees. Returns T lambda.
 */
static double tumblingPeriod(Platform& platform, double D, double tau, double U, bool rigid) {
    const double E = 37.5;
    const int n = 5;
    const double L = n*D;
    const int H = (int) round(1.5*L), W = (int) round(2.1*L);
    Scene scene;
    makeBox(scene, H, W, W, tau, U, LBFluidForce::Quadratic);
    const Vec3 axis(cos(95*PI/180), sin(95*PI/180), 0);
    const Vec3 centre(0.5*H, 0.5*W, 0.5*W);
    addFibre(scene, n, D, centre - axis*(0.5*(n-1)*D), axis, 1.0, E, 0, rigid);
    Context& context = makeContext(scene, platform);
    setCouette(scene, U);
    const double shear = 2*U/H;
    vector<double> crossings;
    double turned = 0, before = 0, previous = 0;
    int step = 0;
    while (crossings.size() < 2) {
        if (step > 1.7*40/shear)
            throwException(__FILE__, __LINE__, "tumbling: no half period within 0.85 of 40/lambda");
        scene.integrator.step(10);
        step += 10;
        const vector<Vec3> x = positionsOf(context);
        const double angle = atan2(x[n-1][1] - x[0][1], x[n-1][0] - x[0][0])*180/PI;
        turned = (step == 10 ? angle : turned + fmod(angle - previous + 540.0, 360.0) - 180.0); // unwrapped
        const double target = 110 + 180*crossings.size();
        if (step > 10 && turned >= target && before < target)
            crossings.push_back(step - 10*(turned - target)/(turned - before));
        previous = angle;
        before = turned;
    }
    return 2*(crossings[1] - crossings[0])*shear;
}

void testTumblingLikeThePaper(Platform& platform) {
    // D = 4 at R = lambda L^2/nu = 16: tau = 0.8, U_w = 0.06 (lambda = 4e-3), quadratic equilibrium.
    // Independent bounds:
    // - rigid: Jeffery's period with Cox's r_e = 1.24 r/sqrt(ln r) is T lambda = 31.99 in unbounded
    //   flow, and the walls at 1.5 L can only slow the fibre; the paper's rigid-particle method gives
    //   33.5, and +5% of it allows for D = 4 against the paper's D = 8: [31.99, 35.2] (measured 33.36);
    // - flexible, E = 37.5 (2 substeps): the paper's 35.16 +-5% (measured 35.56);
    // - gap: the paper finds the flexible chain 5.0% slower than the rigid body; with an allowance of
    //   half that for the resolution and for details of Qi's code the paper does not give, the gap must
    //   lie in [2.5%, 7.5%] (measured 6.6%; 6.4-6.8% at D = 4-8 and tau = 1: its spheres counter-rotate
    //   without slipping, gear modes). A flexible fibre that turns as fast as the rigid one fails.
    const double re = 1.24*5/sqrt(log(5.0)), jeffery = 2*PI*(re + 1/re);
    ASSERT_EQUAL_TOL(31.99, jeffery, 1e-3);
    const double rigid = tumblingPeriod(platform, 4.0, 0.8, 0.06, true);
    const double flexible = tumblingPeriod(platform, 4.0, 0.8, 0.06, false);
    std::cout << "e1 at D = 4, R = 16: rigid T lambda = " << rigid << ", flexible " << flexible << std::endl;
    ASSERT(jeffery <= rigid && rigid <= 1.05*33.5);
    ASSERT(0.95*35.16 <= flexible && flexible <= 1.05*35.16);
    ASSERT(0.025 <= flexible/rigid - 1 && flexible/rigid - 1 <= 0.075);
    // That a straight chain tumbles alike whatever its stiffness is testStiffFibresTakeSubsteps's
    // (E = 37.5, 1e3, 1e4 turn alike within 1%; here E = 1e3 measured T lambda = 35.56, as E = 37.5).
}

/** N = 50: the block-tridiagonal solve keeps bonds and contacts exact on a long, kinked chain. */
void testLongFibreKeepsConstraints(Platform& platform) {
    const double D = 4.0;
    const int n = 50;
    Scene scene;
    makeBox(scene, 0, 0, 0, 0, -1, LBFluidForce::Linear);
    addFibre(scene, n, D, Vec3(), Vec3(1, 0, 0), 1.0, 5.0, 5.0/2.6);
    scene.positions = kinkedChain(n, D, 0.05*D, 3);
    Context& context = makeContext(scene, platform);
    vector<Vec3> x0, x1, w;
    for (int step = 0; step < 100; step++) {
        x0 = positionsOf(context);
        scene.integrator.step(1);
    }
    State state = context.getState(State::Positions | State::Velocities);
    x1 = state.getPositions();
    scene.integrator.getAngularVelocities(w);
    ASSERT(bondError(x1, scene.fibres[0], D) < 1e-10); // the constraint solve's tolerance (measured 1.1e-12)
    const double speed = speedScale(state.getVelocities(), w, scene.fibres[0], 0.5*D);
    ASSERT(speed > 0);
    ASSERT(contactSlip(x0, x1, state.getVelocities(), w, scene.fibres[0], 0.5*D) < 3e-11*speed); // measured 8.6e-12
}

/** The largest offset of a chain's spheres from its principal axis, nm. */
static double offsetFromAxis(const vector<Vec3>& x, const vector<int>& fibre) {
    Vec3 c;
    for (int p : fibre)
        c += x[p]/fibre.size();
    Vec3 axis = x[fibre.back()] - x[fibre.front()];
    axis /= norm(axis);
    double worst = 0;
    for (int p : fibre) {
        const Vec3 r = x[p] - c;
        worst = max(worst, norm(r - axis*r.dot(axis)));
    }
    return worst;
}

/**
 * At D = 4 the torsion mode of E = 250, G = E/2.6 has omega dt = 5.7 (4 k_t/I), far above leap-frog's
 * 2. With one forced substep the step stops with a message that names the fibre, omega h and the
 * fix; with the automatic count (6) the kinked chain keeps its bonds and its small kinks.
 */
void testTooStiffFibreStopsWithAMessage(Platform& platform) {
    for (int substeps : {1, 0}) {
        Scene scene;
        makeBox(scene, 0, 0, 0, 0, -1, LBFluidForce::Linear);
        addFibre(scene, 9, 4.0, Vec3(), Vec3(1, 0, 0), 1.0, 250.0, 250.0/2.6);
        scene.integrator.setFibreSubsteps(0, substeps);
        scene.positions = kinkedChain(9, 4.0, 0.01*4.0, 5);
        Context& context = makeContext(scene, platform);
        const double m = PI*64/6, kt = 250.0/2.6*PI*8/4, omega = sqrt(4*kt/(0.4*m*4));
        ASSERT_EQUAL_TOL(omega, scene.integrator.getFibreModeFrequency(0), 1e-12);
        if (substeps == 1) {
            ASSERT_EQUAL(1, scene.integrator.getSubsteps());
            ASSERT_THROWS_WITH(scene.integrator.step(3000), "fibre 0 (particles 0..8) went unstable", "setFibreSubsteps(0, 0)");
        }
        else {
            ASSERT_EQUAL((int) ceil(omega), scene.integrator.getSubsteps());
            const double start = offsetFromAxis(scene.positions, scene.fibres[0]);
            scene.integrator.step(3000);
            const vector<Vec3> x = positionsOf(context);
            ASSERT(bondError(x, scene.fibres[0], 4.0) < 1e-10); // the solve's tolerance (measured 2.7e-13)
            ASSERT(offsetFromAxis(x, scene.fibres[0]) < 2*start); // the kink does not grow (measured 0.66 of it)
        }
    }
}

/**
 * Stiff fibres in shear (D = 4, rho_s = rho_f, G = E/2.6): E = 37.5, 1e3 and 1e4 take 3, 14 and 43
 * substeps and run 4000 steps with bonds exact, straight within 1 degree, all turning with the flow
 * alike (a straight chain's turning does not depend on its stiffness): within 1% of the E = 37.5
 * fibre's angle, and that on a Jeffery orbit whose period lies between Jeffery-Cox's and 25% above it
 * (the flexible chain tumbles 11% slower than Jeffery-Cox in the e1 cell, see testTumblingLikeThePaper).
 */
void testStiffFibresTakeSubsteps(Platform& platform) {
    const double D = 4.0, U = 0.05;
    const int H = 24, W = 32, n = 5;
    vector<double> turnedAngles;
    for (double E : {37.5, 1e3, 1e4}) {
        Scene scene;
        makeBox(scene, H, W, W, 1.0, U, LBFluidForce::Quadratic);
        const Vec3 axis(cos(80*PI/180), sin(80*PI/180), 0), centre(0.5*H, 0.5*W, 0.5*W);
        addFibre(scene, n, D, centre - axis*(0.5*(n-1)*D), axis, 1.0, E, E/2.6);
        Context& context = makeContext(scene, platform);
        setCouette(scene, U);
        const double m = PI*D*D*D/6, kt = E/2.6*PI*8/4, kb = E*PI*16/4/D;
        const double omega = sqrt(max(16*kb/(D*D*m), 4*kt/(0.4*m*4)));
        ASSERT_EQUAL((int) ceil(omega), scene.integrator.getSubsteps());
        double worstBond = 0, worstBend = 0, turned = 0, previous = atan2(axis[1], axis[0]);
        for (int block = 0; block < 40; block++) {
            scene.integrator.step(100);
            const vector<Vec3> x = positionsOf(context);
            worstBond = max(worstBond, bondError(x, scene.fibres[0], D));
            for (int j = 1; j+1 < n; j++) {
                const Vec3 a = x[j] - x[j-1], b = x[j+1] - x[j];
                worstBend = max(worstBend, acos(min(1.0, a.dot(b)/(norm(a)*norm(b)))));
            }
            const double angle = atan2(x[n-1][1] - x[0][1], x[n-1][0] - x[0][0]);
            turned += fmod(angle - previous + 3*PI, 2*PI) - PI;
            previous = angle;
        }
        std::cout << "E = " << E << ": " << scene.integrator.getSubsteps() << " substeps, bond error " << worstBond
                  << ", largest joint angle " << worstBend*180/PI << " deg, turned " << turned*180/PI << " deg" << std::endl;
        ASSERT(worstBond < 1e-10);  // the constraint solve's tolerance (measured 2.2e-11)
        ASSERT(worstBend < 1e-3);   // straight fibres stay straight in shear (measured 3.5e-4 rad)
        turnedAngles.push_back(turned);
    }
    // Jeffery's orbit from phi0 = 80 degrees (from the gradient axis x toward the flow y) over the strain
    // lambda t = (2U/H) 4000: tan phi = r_e tan(psi), psi advancing at r_e/(r_e^2 + 1) per unit strain.
    // The band: periods from Jeffery-Cox's (r_e = 4.887, T lambda = 31.99) to 25% above it (r_e = 6.20).
    auto jefferyTurn = [](double re, double strain) {
        const double phi0 = 80*PI/180, psi = atan(tan(phi0)/re) + strain*re/(re*re + 1);
        const double k = floor(psi/PI + 0.5);
        return atan(re*tan(psi - k*PI)) + k*PI - phi0;
    };
    const double strain = 2*U/H*4000, fast = jefferyTurn(1.24*5/sqrt(log(5.0)), strain), slow = jefferyTurn(6.20, strain);
    std::cout << "Jeffery turns " << slow*180/PI << " to " << fast*180/PI << " deg" << std::endl;
    for (double t : turnedAngles)
        ASSERT_EQUAL_TOL(turnedAngles[0], t, 0.01);
    ASSERT(slow <= turnedAngles[0] && turnedAngles[0] <= fast);
}

/**
 * Case g1: a periodic box, no walls, a flexible 5-sphere fibre launched with U and Omega: the momentum
 * of fluid plus spheres is conserved to round-off through bounce-back, covering and uncovering.
 */
void testMomentumOfFluidAndMovingFibre(Platform& platform) {
    Scene scene;
    makeBox(scene, 32, 32, 32, 0.8, -1, LBFluidForce::Quadratic);
    Vec3 dir(1, 0.2, 0.1);
    dir /= norm(dir);
    addFibre(scene, 5, 4.0, Vec3(7.3, 15.2, 16.4), dir, 3.0, 37.5);
    Context& context = makeContext(scene, platform);
    context.setVelocities(vector<Vec3>(5, Vec3(0.05, -0.02, 0.01)));
    scene.integrator.setAngularVelocities(vector<Vec3>(5, Vec3(0, 0, 0.002)));
    const double m = scene.system->getParticleMass(0);
    auto total = [&]() {
        Vec3 p = scene.fluid->getTotalMomentum(context);
        for (const Vec3& v : velocitiesOf(context))
            p += v*m;
        return p;
    };
    const Vec3 p0 = total();
    const double mass0 = scene.fluid->getTotalMass(context);
    // round-off, and on a device platform the forces' fixed-point rounding: up to e per component and
    // particle, so at most 5 e dt of momentum a step (the bending forces no longer cancel exactly)
    const double dt = scene.integrator.getStepSize();
    for (int block = 1; block <= 4; block++) {
        scene.integrator.step(25);
        const Vec3 p = total();
        for (int d = 0; d < 3; d++)
            ASSERT_ABS_TOL(p0[d], p[d], 1e-12*norm(p0)*25*block + 5*forceResolution(platform)*dt*25*block);
    }
    ASSERT(norm(positionsOf(context)[0] - scene.positions[0]) > 1.0); // it crossed nodes: covering and uncovering happened
    // The fluid mass changes by the nodes covered and uncovered (reported, not conserved).
    ASSERT(fabs(scene.fluid->getTotalMass(context) - mass0) < 0.01*mass0);
}

void runTests(Platform& platform) {
    TIMED(testPairRepulsionIsOpenMMs());
    TIMED(testStraightFibreStaysStraight(platform));
    TIMED(testBendingFibreKeepsBondsAndContacts(platform));
    TIMED(testDryFlexibleFibreConservesAsLeapFrogAllows(platform));
    TIMED(testSubstepsAreLeapFrogAtTheSubstep(platform));
    TIMED(testSubstepForcesWithAndWithoutTheForcePass(platform));
    TIMED(testDryRigidFibreRotatesAsOneBody(platform, Vec3(0, 0, 0.003), 0.0));
    TIMED(testDryRigidFibreRotatesAsOneBody(platform, Vec3(0.001, 0, 0.003), 0.0));
    TIMED(testDryRigidFibreRotatesAsOneBody(platform, Vec3(0, 0, 0.003), 0.4));
    TIMED(testTorsionRotorFrequency(platform));
    TIMED(testLongFibreKeepsConstraints(platform));
    TIMED(testTooStiffFibreStopsWithAMessage(platform));
    TIMED(testStiffFibresTakeSubsteps(platform));
    TIMED(testMomentumOfFluidAndMovingFibre(platform));
    TIMED(testTumblingLikeThePaper(platform));
}

#endif
