#include "ReferenceLBFluid.h"
#include "internal/D3Q15.h"
#include "openmm/OpenMMException.h"
#include <cmath>
#include <istream>
#include <ostream>
#include <sstream>

using namespace OpenMMLB;
using namespace std;
namespace lattice = OpenMMLB::D3Q15;

ReferenceLBFluid::ReferenceLBFluid(int nx, int ny, int nz, const Parameters& parameters) : stepCount(0), params(parameters) {
    n[0] = nx;
    n[1] = ny;
    n[2] = nz;
    numNodes = (long long) nx*ny*nz;
    f.resize(lattice::Q*numNodes);
    fNext.resize(lattice::Q*numNodes);
    setEquilibrium(1.0, vector<double>(3*numNodes, 0.0));
}

void ReferenceLBFluid::setParameters(const Parameters& parameters) {
    params = parameters;
}

void ReferenceLBFluid::nodeMoments(long long node, double& rho, double u[3]) const {
    rho = 0;
    double momentum[3] = {0, 0, 0};
    for (int q = 0; q < lattice::Q; q++) {
        const double fq = pop(f, q, node);
        rho += fq;
        for (int d = 0; d < 3; d++)
            momentum[d] += fq*lattice::c[q][d];
    }
    // Half-force velocity of the Guo scheme: u = (sum f c + F/2)/rho, F = rho a.
    for (int d = 0; d < 3; d++)
        u[d] = momentum[d]/rho + 0.5*params.acceleration[d];
}

void ReferenceLBFluid::setEquilibrium(double rho, const vector<double>& u) {
    for (long long node = 0; node < numNodes; node++) {
        double ueq[3];
        for (int d = 0; d < 3; d++)
            ueq[d] = u[3*node+d] - 0.5*params.acceleration[d];
        for (int q = 0; q < lattice::Q; q++)
            pop(f, q, node) = lattice::equilibrium(q, rho, ueq, params.quadratic);
    }
}

void ReferenceLBFluid::step() {
    collide();
    stream();
    stepCount++;
}

void ReferenceLBFluid::collide() {
    const double tau = params.tau;
    for (long long node = 0; node < numNodes; node++) {
        double rho, u[3];
        nodeMoments(node, rho, u);
        if (!(rho > 0.0) || !(u[0]*u[0] + u[1]*u[1] + u[2]*u[2] < lattice::cs2))
            stopUnstable(node, rho, u);
        const double F[3] = {rho*params.acceleration[0], rho*params.acceleration[1], rho*params.acceleration[2]};
        for (int q = 0; q < lattice::Q; q++) {
            const double feq = lattice::equilibrium(q, rho, u, params.quadratic);
            const double source = lattice::guoForcing(q, u, F, tau, params.quadratic);
            pop(f, q, node) = lattice::bgkCollision(pop(f, q, node), feq, tau, source);
        }
    }
}

void ReferenceLBFluid::stream() {
    for (int i = 0; i < n[0]; i++)
        for (int j = 0; j < n[1]; j++)
            for (int k = 0; k < n[2]; k++) {
                const long long node = nodeIndex(i, j, k);
                const int x[3] = {i, j, k};
                double rho = -1.0; // post-collision density, computed when a wall needs it
                for (int q = 0; q < lattice::Q; q++) {
                    int target[3];
                    int wallsCrossed = 0;
                    double wallVelocity[3] = {0, 0, 0};
                    for (int d = 0; d < 3; d++) {
                        target[d] = x[d] + lattice::c[q][d];
                        const bool outside = (target[d] < 0 || target[d] >= n[d]);
                        if (outside && params.walls[d]) {
                            const int side = (target[d] < 0 ? 0 : 1);
                            for (int e = 0; e < 3; e++)
                                wallVelocity[e] += params.wallVelocity[d][side][e];
                            wallsCrossed++;
                        }
                        else if (outside)
                            target[d] = (target[d] + n[d]) % n[d]; // periodic axis
                    }
                    const double fPost = pop(f, q, node);
                    if (wallsCrossed == 0) {
                        pop(fNext, q, nodeIndex(target[0], target[1], target[2])) = fPost;
                        continue;
                    }
                    // The link ends on a wall (on an edge of two walls it sees their mean velocity).
                    if (rho < 0) {
                        rho = 0;
                        for (int p = 0; p < lattice::Q; p++)
                            rho += pop(f, p, node);
                    }
                    for (int e = 0; e < 3; e++)
                        wallVelocity[e] /= wallsCrossed;
                    pop(fNext, lattice::opposite(q), node) = lattice::movingWallBounceBack(q, fPost, rho, wallVelocity);
                }
            }
    f.swap(fNext);
}

void ReferenceLBFluid::stopUnstable(long long node, double rho, const double u[3]) const {
    const long long k = node % n[2], j = (node/n[2]) % n[1], i = node/((long long) n[1]*n[2]);
    const double speed = sqrt(u[0]*u[0] + u[1]*u[1] + u[2]*u[2]);
    stringstream msg;
    msg << "LBFluidForce: the fluid went unstable in LB step " << stepCount << ": node (" << i << ", " << j << ", " << k
        << ") has density " << rho << " and speed " << speed << " in lattice units (Mach " << speed/sqrt(lattice::cs2)
        << "; the lattice needs a positive density and Mach well below 1). The relaxation time is tau = " << params.tau
        << ". Lower the wall speeds, the body acceleration or the step size, or raise the viscosity.";
    throw OpenMM::OpenMMException(msg.str());
}

void ReferenceLBFluid::writeState(ostream& stream) const {
    stream.write((const char*) n, sizeof(n));
    stream.write((const char*) &stepCount, sizeof(stepCount));
    stream.write((const char*) f.data(), sizeof(double)*f.size());
}

void ReferenceLBFluid::readState(istream& stream) {
    int stored[3];
    stream.read((char*) stored, sizeof(stored));
    if (stored[0] != n[0] || stored[1] != n[1] || stored[2] != n[2]) {
        stringstream msg;
        msg << "LBFluidForce: the checkpoint holds a " << stored[0] << " x " << stored[1] << " x " << stored[2]
            << " fluid grid, but this Context's grid is " << n[0] << " x " << n[1] << " x " << n[2];
        throw OpenMM::OpenMMException(msg.str());
    }
    stream.read((char*) &stepCount, sizeof(stepCount));
    stream.read((char*) f.data(), sizeof(double)*f.size());
}
