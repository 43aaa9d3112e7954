#include "openmmlb/FibreDynamics.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
#include <cmath>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

/** diag(m, I) + dt Gamma: the mass matrix of the implicit update. */
static Mat6 massPlusDrag(double mass, const Mat3& inertia, const Mat6& drag, double dt) {
    Mat6 a;
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++)
            a.m[i][j] = dt*drag.m[i][j];
    for (int i = 0; i < 3; i++) {
        a.m[i][i] += mass;
        for (int j = 0; j < 3; j++)
            a.m[3+i][3+j] += inertia.m[i][j];
    }
    return a;
}

Mat6 BodyTerms::effectiveMass(double dt) const {
    return massPlusDrag(mass, Mat3::identity(inertia), drag, dt);
}

void BodyTerms::momentumPlusImpulse(const Twist& old, double dt, double out[6]) const {
    for (int d = 0; d < 3; d++) {
        out[d] = mass*old.U[d] + dt*wrench[d];
        out[3+d] = inertia*old.Omega[d] + dt*wrench[3+d];
    }
}

static Twist toTwist(const double x[6]) {
    Twist t;
    t.U = Vec3(x[0], x[1], x[2]);
    t.Omega = Vec3(x[3], x[4], x[5]);
    return t;
}

Twist OpenMMLB::updateFreeSphere(const BodyTerms& body, const Twist& old, double dt) {
    double rhs[6], x[6];
    body.momentumPlusImpulse(old, dt, rhs);
    body.effectiveMass(dt).solve(rhs, x);
    return toTwist(x);
}

// ---- flexible fibre ------------------------------------------------------------------------

namespace {

/** Minv * G with G = [sign*I; a [e]x] (6x3): the twist response of a sphere to a contact impulse. */
void responseToImpulse(const Mat6& minv, double sign, double a, const Vec3& e, double out[6][3]) {
    const Mat3 ex = Mat3::cross(e)*a;
    double G[6][3] = {};
    for (int i = 0; i < 3; i++) {
        G[i][i] = sign;
        for (int j = 0; j < 3; j++)
            G[3+i][j] = ex.m[i][j];
    }
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 3; j++) {
            double s = 0;
            for (int k = 0; k < 6; k++)
                s += minv.m[i][k]*G[k][j];
            out[i][j] = s;
        }
}

/** G^T xi for G = [sign*I; a [e]x]: sign U + Omega x (a e), the velocity of the contact point (times sign for U). */
Vec3 contactVelocity(double sign, double a, const Vec3& e, const Twist& xi) {
    // G^T xi = sign*U + (a [e]x)^T Omega = sign*U - a e x Omega = sign*U + Omega x (a e)
    return xi.U*sign + xi.Omega.cross(e*a);
}

/** G^T (6x3 matrix) for G = [sign*I; a [e]x]. */
Mat3 projectResponse(double sign, double a, const Vec3& e, const double resp[6][3]) {
    const Mat3 exT = (Mat3::cross(e)*a).transpose();
    Mat3 out;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double s = sign*resp[i][j];
            for (int k = 0; k < 3; k++)
                s += exT.m[i][k]*resp[3+k][j];
            out.m[i][j] = s;
        }
    return out;
}

} // namespace

void OpenMMLB::inverseEffectiveMasses(const vector<BodyTerms>& bodies, double dt, vector<Mat6>& minv) {
    minv.resize(bodies.size());
    for (size_t i = 0; i < bodies.size(); i++)
        minv[i] = bodies[i].effectiveMass(dt).inverse();
}

FibreSolveResult OpenMMLB::updateFlexibleFibre(const vector<Vec3>& positions, const vector<double>& radii, const vector<BodyTerms>& bodies,
                                              const vector<Mat6>& minv, const vector<Twist>& old, double dt, double tolerance,
                                              vector<Twist>& next, vector<Vec3>& midBonds) {
    const int N = positions.size(), C = N-1;
    // The free update xi* = (M + dt Gamma)^-1 (M xi_old + dt W) of every sphere.
    vector<Twist> free(N);
    for (int i = 0; i < N; i++) {
        double rhs[6], x[6];
        bodies[i].momentumPlusImpulse(old[i], dt, rhs);
        for (int a = 0; a < 6; a++) {
            double s = 0;
            for (int b = 0; b < 6; b++)
                s += minv[i].m[a][b]*rhs[b];
            x[a] = s;
        }
        free[i] = toTwist(x);
    }
    vector<Vec3> dOld(C);
    vector<double> D(C);
    for (int j = 0; j < C; j++) {
        dOld[j] = positions[j+1] - positions[j];
        D[j] = radii[j] + radii[j+1];
    }
    // Impulses act at the contact points of the current positions, lever arms a e(t), so that they
    // carry no net angular momentum (R_j + a_j e = R_j+1 - a_j+1 e); the constraints are measured
    // with the mid-step directions e_mid, iterated.
    vector<Vec3> eNow(C), e(C);
    for (int j = 0; j < C; j++)
        e[j] = eNow[j] = dOld[j]/sqrt(dOld[j].dot(dOld[j]));
    next = free;
    FibreSolveResult result;
    // The slip is measured against the fastest surface speed, but at least 1e-12 of a bond length per
    // step (a fibre at rest would otherwise have to reach a slip of exactly zero).
    double speedScale = 0, shortest = 1e300;
    for (int i = 0; i < N; i++)
        speedScale = max(speedScale, sqrt(free[i].U.dot(free[i].U)) + radii[i]*sqrt(free[i].Omega.dot(free[i].Omega)));
    for (int j = 0; j < C; j++)
        shortest = min(shortest, D[j]);
    speedScale = max(speedScale, 1e-12*shortest/dt);
    // Twist responses of each sphere to the impulse of the contact on its right (+) and on its left (-).
    vector<double> plus(N*18, 0.0), minus(N*18, 0.0);
    auto P = [&](int i) { return reinterpret_cast<double(*)[3]>(&plus[18*i]); };
    auto M = [&](int i) { return reinterpret_cast<double(*)[3]>(&minus[18*i]); };
    for (int i = 0; i < N; i++) {
        if (i < C)
            responseToImpulse(minv[i], 1.0, radii[i], eNow[i], P(i));
        if (i > 0)
            responseToImpulse(minv[i], -1.0, radii[i], eNow[i-1], M(i));
    }
    const int maxIterations = 100;
    vector<Vec3> Q(C), rhs(C), dPrime(C);
    vector<Mat3> diag(C), upper(C), lower(C), cPrime(C);
    for (int iteration = 1; iteration <= maxIterations; iteration++) {
        // slip_j = Gm_{j,+}^T xi_j + Gm_{j+1,-}^T xi_{j+1} = target_j, with xi = xi* + dt Minv Gn Q:
        // block tridiagonal K Q = target - slip(free).
        for (int j = 0; j < C; j++) {
            diag[j] = (projectResponse(1.0, radii[j], e[j], P(j)) + projectResponse(-1.0, radii[j+1], e[j], M(j+1)))*dt;
            if (j+1 < C) {
                upper[j] = projectResponse(-1.0, radii[j+1], e[j], P(j+1))*dt;     // row j, impulse j+1
                lower[j+1] = projectResponse(1.0, radii[j+1], e[j+1], M(j+1))*dt;  // row j+1, impulse j
            }
            const Vec3 freeSlip = contactVelocity(1.0, radii[j], e[j], free[j]) + contactVelocity(-1.0, radii[j+1], e[j], free[j+1]);
            // Radial target: (U_j - U_j+1).e = -(D^2 - |d_old|^2)/(dt |d_old + d_new|), which makes |d_new| = D.
            const Vec3 dNew = dOld[j] + (next[j+1].U - next[j].U)*dt;
            const Vec3 sum = dOld[j] + dNew;
            const double target = -(D[j]*D[j] - dOld[j].dot(dOld[j]))/(dt*sqrt(sum.dot(sum)));
            rhs[j] = e[j]*target - freeSlip;
        }
        // Block Thomas: forward elimination, back substitution.
        for (int j = 0; j < C; j++) {
            Mat3 denom = diag[j];
            Vec3 r = rhs[j];
            if (j > 0) {
                denom = denom - lower[j]*cPrime[j-1];
                r = r - lower[j]*dPrime[j-1];
            }
            const Mat3 inv = denom.inverse();
            if (j+1 < C)
                cPrime[j] = inv*upper[j];
            dPrime[j] = inv*r;
        }
        for (int j = C-1; j >= 0; j--)
            Q[j] = (j+1 < C ? dPrime[j] - cPrime[j]*Q[j+1] : dPrime[j]);
        // New twists: xi_i = xi*_i + dt (Minv Gn_{i,+} Q_i + Minv Gn_{i,-} Q_{i-1})
        for (int i = 0; i < N; i++) {
            double x[6];
            for (int a = 0; a < 6; a++) {
                double s = 0;
                for (int b = 0; b < 3; b++) {
                    if (i < C)
                        s += P(i)[a][b]*Q[i][b];
                    if (i > 0)
                        s += M(i)[a][b]*Q[i-1][b];
                }
                x[a] = s*dt;
            }
            next[i].U = free[i].U + Vec3(x[0], x[1], x[2]);
            next[i].Omega = free[i].Omega + Vec3(x[3], x[4], x[5]);
        }
        // Mid-step bond directions from the new positions; converged when the bonds have length D
        // and the contacts do not slip at those directions.
        result.iterations = iteration;
        result.bondError = 0;
        result.slip = 0;
        for (int j = 0; j < C; j++) {
            const Vec3 dNew = dOld[j] + (next[j+1].U - next[j].U)*dt;
            const Vec3 sum = dOld[j] + dNew;
            e[j] = sum/sqrt(sum.dot(sum));
            result.bondError = max(result.bondError, fabs(sqrt(dNew.dot(dNew)) - D[j])/D[j]);
            const Vec3 slip = contactVelocity(1.0, radii[j], e[j], next[j]) + contactVelocity(-1.0, radii[j+1], e[j], next[j+1]);
            // the radial part is the bond-length rate, checked through bondError
            const Vec3 tangential = slip - e[j]*slip.dot(e[j]);
            result.slip = max(result.slip, sqrt(tangential.dot(tangential)));
        }
        if (result.bondError <= tolerance && result.slip <= tolerance*speedScale) {
            midBonds = e;
            return result;
        }
    }
    stringstream msg;
    msg << "its constraints did not converge in " << maxIterations << " iterations (bond-length error "
        << result.bondError << ", contact slip " << result.slip << " nm/ps): it bends or twists too far in one step";
    throw OpenMMException(msg.str());
}

// ---- rigid fibre ---------------------------------------------------------------------------

void OpenMMLB::updateRigidFibre(vector<Vec3>& positions, const vector<BodyTerms>& bodies, Vec3& angularMomentum, double dt,
                                vector<Vec3>& velocities, vector<Twist>& surface) {
    const int N = positions.size();
    double mass = 0;
    Vec3 centre, momentum;
    for (int i = 0; i < N; i++) {
        mass += bodies[i].mass;
        centre += positions[i]*bodies[i].mass;
        momentum += velocities[i]*bodies[i].mass;
    }
    centre /= mass;
    vector<Vec3> r(N);
    Vec3 force, torque;
    Mat6 drag;
    for (int i = 0; i < N; i++) {
        const BodyTerms& b = bodies[i];
        r[i] = positions[i] - centre;
        const Vec3 f(b.wrench[0], b.wrench[1], b.wrench[2]), t(b.wrench[3], b.wrench[4], b.wrench[5]);
        force += f;
        torque += t + r[i].cross(f);
        // J^T Gamma J with J = [[1, -[r]x], [0, 1]] mapping the body twist to the sphere's
        const Mat3 rx = Mat3::cross(r[i]);
        const Mat3 gtt = b.drag.block(0, 0), gtr = b.drag.block(0, 1), grt = b.drag.block(1, 0), grr = b.drag.block(1, 1);
        const Mat6 add = Mat6::fromBlocks(gtt, gtr - gtt*rx, grt + rx*gtt, grr + rx*gtr - grt*rx - rx*gtt*rx);
        for (int a = 0; a < 6; a++)
            for (int c = 0; c < 6; c++)
                drag.m[a][c] += add.m[a][c];
    }
    const double rhs[6] = {momentum[0] + dt*force[0], momentum[1] + dt*force[1], momentum[2] + dt*force[2],
                           angularMomentum[0] + dt*torque[0], angularMomentum[1] + dt*torque[1], angularMomentum[2] + dt*torque[2]};
    // Implicit midpoint in the orientation: the inertia is taken half way through the rotation,
    // I_mid = sum I_i 1 + m_i (r^2 1 - r r^T) at r_mid = Rot(Omega dt/2) r; iterated.
    Vec3 U, Omega;
    Mat3 inertiaMid;
    for (int iteration = 0; iteration < 50; iteration++) {
        const Mat3 half = Mat3::rotation(Omega*(0.5*dt));
        Mat3 inertia;
        for (int i = 0; i < N; i++) {
            const Mat3 rx = Mat3::cross(half*r[i]);
            inertia = inertia + Mat3::identity(bodies[i].inertia) - (rx*rx)*bodies[i].mass;
        }
        double x[6];
        massPlusDrag(mass, inertia, drag, dt).solve(rhs, x);
        const Vec3 newOmega(x[3], x[4], x[5]);
        const double change = sqrt((newOmega - Omega).dot(newOmega - Omega));
        U = Vec3(x[0], x[1], x[2]);
        Omega = newOmega;
        inertiaMid = inertia;
        if (change <= 1e-15*sqrt(Omega.dot(Omega)) || change == 0)
            break;
    }
    angularMomentum = inertiaMid*Omega; // = L_old + dt (T - drag terms)
    const Mat3 rotation = Mat3::rotation(Omega*dt);
    const Vec3 newCentre = centre + U*dt;
    surface.resize(N);
    for (int i = 0; i < N; i++) {
        surface[i].U = U + Omega.cross(r[i]);
        surface[i].Omega = Omega;
        const Vec3 rNew = rotation*r[i];
        positions[i] = newCentre + rNew;
        velocities[i] = U + Omega.cross(rNew);
    }
}

Vec3 OpenMMLB::rigidAngularMomentum(const vector<Vec3>& positions, const vector<Vec3>& velocities, const vector<Vec3>& spins,
                                    const vector<BodyTerms>& bodies) {
    double mass = 0;
    Vec3 centre, momentum;
    for (size_t i = 0; i < positions.size(); i++) {
        mass += bodies[i].mass;
        centre += positions[i]*bodies[i].mass;
        momentum += velocities[i]*bodies[i].mass;
    }
    centre /= mass;
    const Vec3 U = momentum/mass;
    Vec3 L;
    for (size_t i = 0; i < positions.size(); i++)
        L += (positions[i] - centre).cross(velocities[i] - U)*bodies[i].mass + spins[i]*bodies[i].inertia;
    return L;
}
