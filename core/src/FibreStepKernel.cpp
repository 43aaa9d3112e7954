/* The integrator's kernel, its step: the bodies and the fluid through one LB step (eqs. 19-40), and its checkpoints. */

#include "openmmlb/CoreKernels.h"
#include "openmmlb/CheckpointIO.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <algorithm>
#include <cmath>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

string CoreIntegrateFibreStepKernel::unstableFibreMessage(int index, double h, const string& what) const {
    const Fibre& fibre = fibres[index];
    const double omegaH = fibre.modeFrequency*h;
    stringstream msg;
    msg << "FibreIntegrator: fibre " << index << " (particles " << fibre.particles.front() << ".." << fibre.particles.back()
        << ") went unstable: " << what << ". Its stiffest elastic mode (bending constant kb = " << fibre.bendingConstant
        << " kJ/mol, torsional stiffness k_t = " << fibre.torsionalStiffness << " kJ/mol/rad) has omega h = " << omegaH
        << " with " << substeps << " substep(s) per LB step, h = " << h << " ps";
    if (omegaH > 1)
        msg << "; leap-frog needs omega h < 2 (the bending estimate errs on the safe side by up to 2). Take more substeps "
            << "(setFibreSubsteps(" << index << ", 0) chooses them from omega, or give at least " << (int) ceil(fibre.modeFrequency*h*substeps)
            << "), make the fibre rigid, or lower its moduli";
    else
        msg << ", within leap-frog's limit, so something else drives it: check the forces on it (e.g. overlapping spheres), "
            << "elastic forces the estimate does not know (set the substeps yourself), and the flow speed";
    return msg.str();
}

void CoreIntegrateFibreStepKernel::updateFibre(int index, double h, const vector<BodyTerms>& bodies, const vector<Vec3>& forces,
                                                 vector<Vec3>& positions, vector<Vec3>& velocities, double weight,
                                                 vector<Vec3>& surfaceVelocities, vector<Vec3>& surfaceSpins, bool firstSubstep) {
    Fibre& fibre = fibres[index];
    const int N = fibre.particles.size();
    vector<Vec3>& R = fibre.R;
    vector<BodyTerms>& fb = fibre.bodies;
    vector<Twist>& old = fibre.old;
    vector<Twist>& next = fibre.next;
    R.resize(N);
    fb.resize(N);
    old.resize(N);
    for (int k = 0; k < N; k++) {
        const int p = fibre.particles[k];
        R[k] = positions[p];
        fb[k] = bodies[p];
        for (int d = 0; d < 3; d++)
            fb[k].wrench[d] += forces[p][d];
        old[k] = Twist{velocities[p], angularVelocities[p]};
    }
    if (fibre.rigid) {
        vector<Vec3> v(N), spins(N);
        for (int k = 0; k < N; k++) {
            v[k] = old[k].U;
            spins[k] = old[k].Omega;
        }
        if (!fibre.angularMomentumKnown) {
            fibre.angularMomentum = rigidAngularMomentum(R, v, spins, fb);
            fibre.angularMomentumKnown = true;
        }
        updateRigidFibre(R, fb, fibre.angularMomentum, h, v, next);
        for (int k = 0; k < N; k++) {
            const int p = fibre.particles[k];
            positions[p] = R[k];
            velocities[p] = v[k];
            angularVelocities[p] = next[k].Omega;
            surfaceVelocities[p] += next[k].U*weight;
            surfaceSpins[p] += next[k].Omega*weight;
        }
        return;
    }
    for (int j = 0; j+1 < N; j++) {
        const Vec3 d = R[j+1] - R[j];
        const double D = fibre.radii[j] + fibre.radii[j+1], length = sqrt(d.dot(d));
        if (fabs(length - D) > 1e-6*D) {
            stringstream msg;
            msg << "FibreIntegrator: bond " << j << " (particles " << fibre.particles[j] << ", " << fibre.particles[j+1]
                << ") is " << length << " nm long, but the spheres' radii add up to " << D
                << " nm; fibre spheres must touch (place them at distance a_i + a_j)";
            throw OpenMMException(msg.str());
        }
        // Eq. 6: sphere j+1 gets -k_t (phi_j - phi0) e_j, sphere j the opposite (phi0 = 0).
        if (fibre.torsionalStiffness != 0.0) {
            const Vec3 torque = d*(fibre.torsionalStiffness*fibre.twist[j]/length);
            for (int e = 0; e < 3; e++) {
                fb[j+1].wrench[3+e] -= torque[e];
                fb[j].wrench[3+e] += torque[e];
            }
        }
    }
    vector<Vec3>& midBonds = fibre.midBonds;
    if (firstSubstep)
        inverseEffectiveMasses(fb, h, fibre.inverseMasses);
    try {
        updateFlexibleFibre(R, fibre.radii, fb, fibre.inverseMasses, old, h, tolerance, next, midBonds);
    }
    catch (const OpenMMException& e) {
        throw OpenMMException(unstableFibreMessage(index, h, e.what()));
    }
    // A runaway elastic mode shows as neighbours spinning apart (a rigid motion has equal spins), and
    // leap-frog's instability (omega h > 2) has an amplification below -1: the relative spins flip
    // sign at every substep and grow. Stop when they have done so 20-fold over at least 4 substeps, or
    // for 30 substeps in a row (a stable mode near omega h = 2 flips too, but its envelope beats
    // within a few substeps), or when they pass 1 rad per substep or a surface speed of 0.5 dx/dt
    // whatever the cause; before the fluid next to the fibre goes unstable.
    const double dxPerDt = (fluid != NULL ? fluid->getSpacing()/fluid->getStepSize() : 0.0);
    vector<Vec3>& spins = fibre.spins;
    spins.resize(N-1);
    double norm2 = 0, dot = 0, worstRate = 0, worstSpeed = 0;
    int worst = 0;
    for (int j = 0; j+1 < N; j++) {
        spins[j] = next[j+1].Omega - next[j].Omega;
        norm2 += spins[j].dot(spins[j]);
        if (fibre.lastSpins.size() == spins.size())
            dot += spins[j].dot(fibre.lastSpins[j]);
        const double rate = sqrt(spins[j].dot(spins[j])), speed = rate*0.5*(fibre.radii[j] + fibre.radii[j+1]);
        if (rate > worstRate) {
            worstRate = rate;
            worstSpeed = speed;
            worst = j;
        }
    }
    const double size = sqrt(norm2);
    if (dot < 0 && size > fibre.lastSpinSize && size*h > 1e-9) {
        fibre.flips++;
        fibre.growth *= size/fibre.lastSpinSize;
    }
    else {
        fibre.flips = 0;
        fibre.growth = 1;
    }
    fibre.lastSpins.swap(spins);
    fibre.lastSpinSize = size;
    const bool flipping = (fibre.flips >= 4 && fibre.growth >= 20) || fibre.flips >= 30;
    if (flipping || worstRate*h > 1.0 || (fluid != NULL && worstSpeed > 0.5*dxPerDt)) {
        stringstream what;
        what << "spheres " << worst << " and " << worst+1 << " spin apart at " << worstRate << " rad/ps (" << worstRate*h << " rad per substep";
        if (fluid != NULL)
            what << ", surface speed " << worstSpeed/dxPerDt << " dx/dt";
        what << ")";
        if (flipping)
            what << ", the spins flipping sign at every substep for " << fibre.flips << " substeps and growing " << fibre.growth << "-fold";
        throw OpenMMException(unstableFibreMessage(index, h, what.str()));
    }
    for (int k = 0; k < N; k++) {
        const int p = fibre.particles[k];
        velocities[p] = next[k].U;
        angularVelocities[p] = next[k].Omega;
        positions[p] += velocities[p]*h;
        surfaceVelocities[p] += next[k].U*weight;
        surfaceSpins[p] += next[k].Omega*weight;
    }
    // The twist of each bond grows with the relative spin about its mid-step direction (eq. 6).
    if (fibre.torsionalStiffness != 0.0)
        for (int j = 0; j+1 < N; j++)
            fibre.twist[j] += h*(next[j+1].Omega - next[j].Omega).dot(midBonds[j]);
}

void CoreIntegrateFibreStepKernel::execute(ContextImpl& context, const FibreIntegrator& integrator) {
    // the whole step holds both locks (always in this order), so queries from other threads wait for it
    lock_guard<recursive_mutex> guard(lock);
    unique_lock<recursive_mutex> fluidGuard;
    if (fluid != NULL)
        fluidGuard = unique_lock<recursive_mutex>(fluid->getLock());
    const double dt = integrator.getStepSize();
    if (fluid != NULL && dt != fluid->getStepSize()) {
        stringstream msg;
        msg << "FibreIntegrator: the step size was changed from " << fluid->getStepSize() << " ps to " << dt
            << " ps after the Context was created, but the fluid's relaxation time was derived from the old step; "
            << "call context.reinitialize(True) after changing the step size";
        throw OpenMMException(msg.str());
    }
    // the platform's particle arrays (or its copies of them) for the step; dropped if the step stops
    struct Step {
        const LBPlatform& seam;
        bool ended = false;
        ~Step() {
            if (!ended)
                seam.abortStep();
        }
    } step{*seam};
    seam->beginStep(context);
    ParticleArrays data = seam->particles(context);
    vector<Vec3>& positions = *data.positions;
    vector<Vec3>& velocities = *data.velocities;
    vector<Vec3>& forces = *data.forces;
    const int numParticles = positions.size();
    const int groups = integrator.getIntegrationForceGroups(), inner = groups & integrator.getSubstepForceGroups();
    const bool sub = (substeps > 1);
    // The explicit forces at x(t); with substeps split into the groups held over the LB step and
    // those evaluated at every substep.
    if (sub) {
        computeForces(context, groups & ~inner);
        heldForces = forces;
        computeForces(context, inner);
        firstForces = forces;
        for (int i = 0; i < numParticles; i++)
            firstForces[i] += heldForces[i];
    }
    else
        computeForces(context, groups);

    // The hydrodynamic terms of this LB step: explicit wrench and implicit drag of every sphere.
    vector<BodyTerms> bodies(numParticles);
    for (int i = 0; i < numParticles; i++) {
        bodies[i].mass = masses[i];
        bodies[i].inertia = sphereInertia(masses[i], radii[i]);
    }
    if (fluid != NULL) {
        vector<SphereCoupling> couplings;
        fluid->collide(context, couplings);
        for (const SphereCoupling& c : couplings) {
            BodyTerms& b = bodies[c.particle];
            for (int a = 0; a < 6; a++) {
                b.wrench[a] += c.wrench[a];
                for (int k = 0; k < 6; k++)
                    b.drag.m[a][k] += c.drag[a][k];
            }
        }
    }
    // What the fluid sees: the surface twist of every sphere over the step (zero for fixed ones).
    vector<Vec3> surfaceVelocities(numParticles), surfaceSpins(numParticles);

    // Flexible fibres with substeps go first, while every other particle stays at x(t); the fluid
    // sees their mean surface twist, which is also what the implicit drag acted on, so the momentum
    // of fluid plus fibres is kept.
    if (sub) {
        const double h = dt/substeps;
        for (int s = 0; s < substeps; s++) {
            if (s > 0) {
                computeForces(context, inner);
                for (int i = 0; i < numParticles; i++)
                    forces[i] += heldForces[i];
            }
            const vector<Vec3>& now = (s == 0 ? firstForces : forces);
            if (s == 0)
                meanForces.assign(numParticles, Vec3());
            for (int i = 0; i < numParticles; i++)
                meanForces[i] += now[i]*(1.0/substeps);
            seam->forEachFibre(fibres.size(), [&](int f) {
                if (!fibres[f].rigid)
                    updateFibre(f, h, bodies, now, positions, velocities, 1.0/substeps, surfaceVelocities, surfaceSpins, s == 0);
            });
        }
    }
    // The others feel the mean force of the substeps: a pair force between a sub-cycled particle and
    // another then gives both the same impulse, and the momentum is kept.
    const vector<Vec3>& start = (sub ? meanForces : forces);

    // Particles outside fibres: leap-frog (eqs. 25-26), spheres also turn (eq. 20).
    for (int i = 0; i < numParticles; i++) {
        if (particleFibre[i] >= 0)
            continue;
        if (masses[i] == 0.0) {
            angularVelocities[i] = Vec3();
            continue; // fixed
        }
        BodyTerms b = bodies[i];
        for (int d = 0; d < 3; d++)
            b.wrench[d] += start[i][d];
        if (radii[i] > 0.0) {
            const Twist next = updateFreeSphere(b, Twist{velocities[i], angularVelocities[i]}, dt);
            velocities[i] = next.U;
            angularVelocities[i] = next.Omega;
        }
        else
            velocities[i] += Vec3(b.wrench[0], b.wrench[1], b.wrench[2])*(dt/masses[i]);
        positions[i] += velocities[i]*dt;
        surfaceVelocities[i] = velocities[i];
        surfaceSpins[i] = angularVelocities[i];
    }

    // Rigid fibres (and flexible ones without substeps): one step. Fibres are independent of each
    // other: each updates only its own particles.
    seam->forEachFibre(fibres.size(), [&](int f) {
        if (!sub || fibres[f].rigid)
            updateFibre(f, dt, bodies, start, positions, velocities, 1.0, surfaceVelocities, surfaceSpins, true);
    });
    if (fluid != NULL) {
        checkWalls(positions, velocities, start, bodies);
        fluid->bounceBack(context, surfaceVelocities, surfaceSpins);
    }
    *data.time += dt;
    (*data.stepCount)++;
    seam->endStep(context);
    step.ended = true;
    for (Fibre& fibre : fibres) {
        fibre.loadedPositions.clear(); // from here on a change of the particles is the user's
        fibre.loadedVelocities.clear();
    }
}

void CoreIntegrateFibreStepKernel::checkWalls(const vector<Vec3>& positions, const vector<Vec3>& velocities, const vector<Vec3>& systemForces,
                                                const vector<BodyTerms>& bodies) const {
    const LBGrid& grid = fluid->getGrid();
    const char* axes = "xyz";
    for (int d = 0; d < 3; d++) {
        if (!grid.walls[d])
            continue;
        const double L = grid.n[d]*fluid->getSpacing();
        for (size_t i = 0; i < positions.size(); i++) {
            if (masses[i] == 0.0 || radii[i] == 0.0)
                continue;
            const double x = positions[i][d], a = radii[i];
            if (x - a >= 0 && x + a <= L)
                continue;
            const bool low = (x - a < 0);
            // the fluid's force at the new twist: W - drag xi
            Vec3 fluidForce(bodies[i].wrench[0], bodies[i].wrench[1], bodies[i].wrench[2]);
            for (int e = 0; e < 3; e++)
                for (int k = 0; k < 3; k++)
                    fluidForce[e] -= bodies[i].drag.m[e][k]*velocities[i][k] + bodies[i].drag.m[e][3+k]*angularVelocities[i][k];
            stringstream msg;
            msg << "FibreIntegrator: the sphere of particle " << i;
            if (particleFibre[i] >= 0)
                msg << " (fibre " << particleFibre[i] << ")";
            msg << " reached the no-slip wall at " << axes[d] << " = " << (low ? 0.0 : L) << " nm: after this step its centre is at "
                << axes[d] << " = " << x << " nm, its surface " << (low ? -(x - a) : x + a - L) << " nm beyond the wall (radius " << a
                << " nm). The forces on it this step: " << systemForces[i][d] << " kJ/mol/nm along " << axes[d]
                << " from the System's forces (" << systemForces[i][0] << ", " << systemForces[i][1] << ", " << systemForces[i][2]
                << "), " << fluidForce[d] << " from the fluid. A wall repulsion must be stronger than what pushes the sphere: "
                << "lower that force, or raise the repulsion's strength";
            throw OpenMMException(msg.str());
        }
    }
}

double CoreIntegrateFibreStepKernel::computeKineticEnergy(ContextImpl& context, const FibreIntegrator& integrator) {
    lock_guard<recursive_mutex> guard(lock);
    // Translation at the full step, v(t) = v(t-dt/2) + (dt/2) F(t)/m (exact for free particles),
    // plus the spin energy (1/2) I omega^2 of every sphere at the half step.
    ParticleArrays data = seam->particles(context);
    const vector<Vec3>& velocities = *data.velocities;
    const vector<Vec3>& forces = *data.forces;
    const double dt = integrator.getStepSize();
    double energy = 0.0;
    for (size_t i = 0; i < velocities.size(); i++)
        if (masses[i] != 0.0) {
            const Vec3 v = velocities[i] + forces[i]*(0.5*dt/masses[i]);
            energy += 0.5*masses[i]*v.dot(v) + 0.5*sphereInertia(masses[i], radii[i])*angularVelocities[i].dot(angularVelocities[i]);
        }
    return energy;
}

void CoreIntegrateFibreStepKernel::getAngularVelocities(ContextImpl& context, vector<Vec3>& result) {
    lock_guard<recursive_mutex> guard(lock);
    result = angularVelocities;
}

void CoreIntegrateFibreStepKernel::setAngularVelocities(ContextImpl& context, const vector<Vec3>& values) {
    lock_guard<recursive_mutex> guard(lock);
    for (size_t i = 0; i < values.size(); i++)
        angularVelocities[i] = (masses[i] == 0.0 || radii[i] == 0.0 ? Vec3() : values[i]);
    if (fluid != NULL)
        fluid->setSpins(angularVelocities);
}

void CoreIntegrateFibreStepKernel::stateChanged(ContextImpl& context) {
    lock_guard<recursive_mutex> guard(lock);
    // A rigid fibre's L is state: it is derived again from its particles only if they changed. OpenMM
    // tells the integrator of positions and velocities right after it loads a checkpoint too, when
    // they are the checkpoint's and L is the checkpoint's (deriving it there would leave the run).
    bool loaded = false;
    for (const Fibre& fibre : fibres)
        loaded = loaded || !fibre.loadedPositions.empty();
    const vector<Vec3>* positions = NULL;
    const vector<Vec3>* velocities = NULL;
    if (loaded) {
        ParticleArrays data = seam->particles(context);
        positions = data.positions;
        velocities = data.velocities;
    }
    for (Fibre& fibre : fibres) {
        bool asLoaded = !fibre.loadedPositions.empty();
        for (size_t k = 0; asLoaded && k < fibre.particles.size(); k++)
            asLoaded = ((*positions)[fibre.particles[k]] == fibre.loadedPositions[k] && (*velocities)[fibre.particles[k]] == fibre.loadedVelocities[k]);
        if (!asLoaded) {
            fibre.angularMomentumKnown = false;
            fibre.loadedPositions.clear();
            fibre.loadedVelocities.clear();
        }
        fibre.lastSpins.clear();
        fibre.flips = 0;
        fibre.growth = 1;
    }
}

void CoreIntegrateFibreStepKernel::forcesChanged(ContextImpl& context) {
    lock_guard<recursive_mutex> guard(lock);
    direct.clear(); // the pair repulsion's radii and exclusions are read again at the next step
}

void CoreIntegrateFibreStepKernel::getFibreTwists(ContextImpl& context, int fibre, vector<double>& twists) {
    lock_guard<recursive_mutex> guard(lock);
    twists = fibres[fibre].twist;
}

void CoreIntegrateFibreStepKernel::createCheckpoint(ContextImpl& context, ostream& out) {
    stringstream stream;
    createSnapshot(context, stream);
    writeFramed(out, stream.str());
}

void CoreIntegrateFibreStepKernel::createSnapshot(ContextImpl& context, ostream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    writeSectionHeader(stream, "FibreIntegrator", 3, getPlatform());
    // the layout it needs: particles, fibres and their sizes, whether there is a fluid
    const int layout[3] = {(int) angularVelocities.size(), (int) fibres.size(), fluid != NULL};
    stream.write((const char*) layout, sizeof(layout));
    for (const Fibre& fibre : fibres) {
        const int size = fibre.particles.size();
        stream.write((const char*) &size, sizeof(size));
    }
    stream.write((const char*) angularVelocities.data(), sizeof(Vec3)*angularVelocities.size());
    for (const Fibre& fibre : fibres) {
        stream.write((const char*) fibre.twist.data(), sizeof(double)*fibre.twist.size());
        stream.write((const char*) &fibre.angularMomentum, sizeof(Vec3));
        stream.write((const char*) &fibre.angularMomentumKnown, sizeof(bool));
    }
    if (fluid != NULL)
        fluid->createCheckpoint(context, stream);
}

void CoreIntegrateFibreStepKernel::loadCheckpoint(ContextImpl& context, istream& in) {
    istringstream stream(readFramed(in));
    loadSnapshot(context, stream);
}

void CoreIntegrateFibreStepKernel::loadSnapshot(ContextImpl& context, istream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    readSectionHeader(stream, "FibreIntegrator", 3, getPlatform());
    int layout[3];
    readChecked(stream, layout, sizeof(layout), "the integrator's layout");
    vector<int> sizes(max(0, min(layout[1], 1 << 24)));
    readChecked(stream, sizes.data(), sizeof(int)*sizes.size(), "the fibres' sizes");
    vector<int> here;
    for (const Fibre& fibre : fibres)
        here.push_back(fibre.particles.size());
    if (layout[2] != (fluid != NULL)) {
        stringstream msg;
        msg << "FibreIntegrator: the checkpoint was written by a Context " << (layout[2] ? "with" : "without") << " an LBFluidForce, "
            << "but this Context has " << (fluid != NULL ? "one" : "none") << "; load it into a Context made from the same System";
        throw OpenMMException(msg.str());
    }
    if (layout[0] != (int) angularVelocities.size() || layout[1] != (int) fibres.size() || sizes != here) {
        const auto describe = [](const vector<int>& v) {
            stringstream text;
            for (size_t i = 0; i < v.size(); i++)
                text << (i > 0 ? " + " : "") << v[i];
            return v.empty() ? string("none") : text.str();
        };
        stringstream msg;
        msg << "FibreIntegrator: the checkpoint holds " << layout[0] << " particles and fibres of " << describe(sizes)
            << " spheres, but this Context has " << angularVelocities.size() << " particles and fibres of " << describe(here)
            << " spheres; load it into a Context made from the same System";
        throw OpenMMException(msg.str());
    }
    readChecked(stream, angularVelocities.data(), sizeof(Vec3)*angularVelocities.size(), "the angular velocities");
    for (Fibre& fibre : fibres) {
        readChecked(stream, fibre.twist.data(), sizeof(double)*fibre.twist.size(), "a fibre's twists");
        readChecked(stream, &fibre.angularMomentum, sizeof(Vec3), "a fibre's angular momentum");
        readChecked(stream, &fibre.angularMomentumKnown, sizeof(bool), "a fibre's angular momentum");
    }
    // the particles as loaded (OpenMM restores them before the integrator's part), for stateChanged()
    ParticleArrays data = seam->particles(context);
    for (Fibre& fibre : fibres) {
        fibre.loadedPositions.clear();
        fibre.loadedVelocities.clear();
        if (!fibre.rigid || !fibre.angularMomentumKnown)
            continue;
        for (int p : fibre.particles) {
            fibre.loadedPositions.push_back((*data.positions)[p]);
            fibre.loadedVelocities.push_back((*data.velocities)[p]);
        }
    }
    if (fluid != NULL) {
        fluid->loadCheckpoint(context, stream);
        fluid->setSpins(angularVelocities);
    }
}

