#include "FibreIntegrator.h"
#include "LBFluidForce.h"
#include "OpenMMLBKernels.h"
#include "openmmlb/MemoryStream.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <cmath>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

FibreIntegrator::FibreIntegrator(double stepSize) {
    if (!(stepSize > 0.0) || !std::isfinite(stepSize)) {
        stringstream msg;
        msg << "FibreIntegrator: stepSize = " << stepSize << " ps is not allowed: it must be a finite number greater than 0";
        throw OpenMMException(msg.str());
    }
    setStepSize(stepSize);
    setConstraintTolerance(1e-10);
}

void FibreIntegrator::initialize(ContextImpl& contextRef) {
    if (owner != NULL && &contextRef.getOwner() != owner)
        throw OpenMMException("FibreIntegrator: this Integrator is already bound to a context");
    const System& system = contextRef.getSystem();
    if (system.getNumConstraints() > 0) {
        stringstream msg;
        msg << "FibreIntegrator: the System has " << system.getNumConstraints()
            << " constraints; FibreIntegrator does not apply System constraints (fibres keep their bond lengths through FibreIntegrator itself)";
        throw OpenMMException(msg.str());
    }
    // The integrator advances the System's fluid (at most one, as LBFluidForce checks); it hands it to its kernel.
    const LBFluidForce* fluid = NULL;
    for (int i = 0; i < system.getNumForces(); i++)
        if (dynamic_cast<const LBFluidForce*>(&system.getForce(i)) != NULL)
            fluid = dynamic_cast<const LBFluidForce*>(&system.getForce(i));
    context = &contextRef;
    owner = &contextRef.getOwner();
    kernel = context->getPlatform().createKernel(IntegrateFibreStepKernel::Name(), contextRef);
    kernel.getAs<IntegrateFibreStepKernel>().initialize(contextRef, system, *this, fluid);
    snapshotValid = false;
}

void FibreIntegrator::cleanup() {
    kernel = Kernel();
}

vector<string> FibreIntegrator::getKernelNames() {
    vector<string> names;
    names.push_back(IntegrateFibreStepKernel::Name());
    return names;
}

double FibreIntegrator::computeKineticEnergy() {
    return kernel.getAs<IntegrateFibreStepKernel>().computeKineticEnergy(*context, *this);
}

void FibreIntegrator::step(int steps) {
    requireContext("step");
    if (steps < 0) {
        stringstream msg;
        msg << "FibreIntegrator::step: steps = " << steps << " is not allowed: it must be 0 or more";
        throw OpenMMException(msg.str());
    }
    // The kernel computes the forces itself (the hydrodynamic ones are implicit in the new velocity).
    IntegrateFibreStepKernel& stepper = kernel.getAs<IntegrateFibreStepKernel>();
    for (int i = 0; i < steps; ++i) {
        lock_guard<recursive_mutex> guard(*stepLock);
        if (recoveryInterval > 0) {
            if (!snapshotValid || stepsSinceSnapshot >= recoveryInterval ||
                    outsideChanges + stepper.getFluidChanges(*context) != snapshotChanges)
                takeSnapshot();
            context->getPositions(beforePositions);
            context->getVelocities(beforeVelocities);
            stepper.getAngularVelocities(*context, beforeSpins);
        }
        try {
            stepper.execute(*context, *this);
        }
        catch (const OpenMMException& failure) {
            throw OpenMMException(failure.what() + recover());
        }
        stepsSinceSnapshot++;
    }
}

void FibreIntegrator::takeSnapshot() {
    if (!snapshot)
        snapshot = make_shared<MemoryBuffer>();
    snapshotValid = false;
    try {
        snapshot->clear();
        ostream out(snapshot.get());
        inSnapshot = true;
        context->createCheckpoint(out);
        inSnapshot = false;
        if (!out)
            throw OpenMMException("FibreIntegrator: writing the recovery checkpoint failed");
    }
    catch (const bad_alloc&) {
        inSnapshot = false;
        snapshot->release();
        stringstream msg;
        msg << "FibreIntegrator: there is not enough memory for the checkpoint that undoes a failed step (it holds the fluid's "
            << "populations once more); call setRecoveryInterval(0) to run without it";
        throw OpenMMException(msg.str());
    }
    catch (...) {
        inSnapshot = false;
        throw;
    }
    snapshotValid = true;
    stepsSinceSnapshot = 0;
    snapshotChanges = outsideChanges + kernel.getAs<IntegrateFibreStepKernel>().getFluidChanges(*context);
}

string FibreIntegrator::recover() {
    if (recoveryInterval == 0)
        return ". The Context holds what the failed step left (recovery is off, setRecoveryInterval(0)); load a checkpoint to go on";
    if (!snapshotValid)
        return ". The Context holds what the failed step left; load a checkpoint to go on";
    IntegrateFibreStepKernel& stepper = kernel.getAs<IntegrateFibreStepKernel>();
    snapshotValid = false;
    try {
        snapshot->rewind();
        istream in(snapshot.get());
        inSnapshot = true;
        context->loadCheckpoint(in);
        inSnapshot = false;
        for (int k = 0; k < stepsSinceSnapshot; k++)
            stepper.execute(*context, *this);
        vector<Vec3> positions, velocities, spins;
        context->getPositions(positions);
        context->getVelocities(velocities);
        stepper.getAngularVelocities(*context, spins);
        if (positions != beforePositions || velocities != beforeVelocities || spins != beforeSpins)
            return ". The Context could not be restored to the state before this step (repeating the steps since the "
                   "integrator's recovery checkpoint led elsewhere: a Force's parameters were changed since); load a checkpoint to go on";
    }
    catch (const exception& e) {
        inSnapshot = false;
        return string(". The Context could not be restored to the state before this step (") + e.what() + "); load a checkpoint to go on";
    }
    snapshotValid = true;
    snapshotChanges = outsideChanges + stepper.getFluidChanges(*context);
    stringstream msg;
    msg << ". The Context is as it was before this step (step " << context->getStepCount() << ")";
    return msg.str();
}

void FibreIntegrator::setRecoveryInterval(int steps) {
    if (steps < 0) {
        stringstream msg;
        msg << "FibreIntegrator::setRecoveryInterval: steps = " << steps << " is not allowed: use 0 (no recovery) or 1 or more";
        throw OpenMMException(msg.str());
    }
    recoveryInterval = steps;
    snapshotValid = false;
    if (steps == 0 && snapshot)
        snapshot->release();
}

int FibreIntegrator::getRecoveryInterval() const {
    return recoveryInterval;
}

void FibreIntegrator::beginQuery() const {
    stepLock->lock();
}

void FibreIntegrator::endQuery() const {
    stepLock->unlock();
}

void FibreIntegrator::checkFibre(const char* method, int fibre) const {
    if (fibre < 0 || fibre >= (int) fibres.size()) {
        stringstream msg;
        msg << "FibreIntegrator::" << method << ": fibre = " << fibre << " is out of range 0.." << (int) fibres.size()-1;
        throw OpenMMException(msg.str());
    }
}

void FibreIntegrator::requireNoContext(const char* method) const {
    if (context != NULL)
        throw OpenMMException(string("FibreIntegrator::") + method + ": fibres are fixed once a Context exists; call it before creating the Context");
}

void FibreIntegrator::requireContext(const char* method) const {
    if (context == NULL)
        throw OpenMMException(string("FibreIntegrator::") + method + ": the integrator is not bound to a Context yet");
}

int FibreIntegrator::addFibre(const vector<int>& particles, const vector<double>& radii) {
    requireNoContext("addFibre");
    if (particles.size() < 2) {
        stringstream msg;
        msg << "FibreIntegrator::addFibre: a fibre needs at least 2 spheres; " << particles.size() << " given";
        throw OpenMMException(msg.str());
    }
    if (!radii.empty() && radii.size() != particles.size()) {
        stringstream msg;
        msg << "FibreIntegrator::addFibre: " << radii.size() << " radii given for " << particles.size() << " particles";
        throw OpenMMException(msg.str());
    }
    for (size_t i = 0; i < particles.size(); i++) {
        if (particles[i] < 0) {
            stringstream msg;
            msg << "FibreIntegrator::addFibre: particle index " << particles[i] << " is not allowed (0 or more)";
            throw OpenMMException(msg.str());
        }
        if (!radii.empty() && !(radii[i] > 0)) {
            stringstream msg;
            msg << "FibreIntegrator::addFibre: radius " << radii[i] << " nm of particle " << particles[i] << " must be greater than 0";
            throw OpenMMException(msg.str());
        }
        for (const Fibre& fibre : fibres)
            for (int p : fibre.particles)
                if (p == particles[i]) {
                    stringstream msg;
                    msg << "FibreIntegrator::addFibre: particle " << p << " is already in a fibre";
                    throw OpenMMException(msg.str());
                }
        for (size_t j = 0; j < i; j++)
            if (particles[j] == particles[i]) {
                stringstream msg;
                msg << "FibreIntegrator::addFibre: particle " << particles[i] << " appears twice";
                throw OpenMMException(msg.str());
            }
    }
    Fibre fibre;
    fibre.particles = particles;
    fibre.radii = radii;
    fibres.push_back(fibre);
    return fibres.size()-1;
}

int FibreIntegrator::getNumFibres() const {
    return fibres.size();
}

const vector<int>& FibreIntegrator::getFibreParticles(int fibre) const {
    checkFibre("getFibreParticles", fibre);
    return fibres[fibre].particles;
}

const vector<double>& FibreIntegrator::getFibreRadii(int fibre) const {
    checkFibre("getFibreRadii", fibre);
    return fibres[fibre].radii;
}

void FibreIntegrator::setFibreRigid(int fibre, bool rigid) {
    checkFibre("setFibreRigid", fibre);
    requireNoContext("setFibreRigid");
    fibres[fibre].rigid = rigid;
}

bool FibreIntegrator::getFibreRigid(int fibre) const {
    checkFibre("getFibreRigid", fibre);
    return fibres[fibre].rigid;
}

void FibreIntegrator::setFibreTorsionalStiffness(int fibre, double stiffness) {
    checkFibre("setFibreTorsionalStiffness", fibre);
    if (!(stiffness >= 0) || !std::isfinite(stiffness)) {
        stringstream msg;
        msg << "FibreIntegrator::setFibreTorsionalStiffness: stiffness = " << stiffness << " kJ/mol/rad is not allowed: it must be finite and 0 or more";
        throw OpenMMException(msg.str());
    }
    requireNoContext("setFibreTorsionalStiffness");
    fibres[fibre].torsionalStiffness = stiffness;
}

double FibreIntegrator::getFibreTorsionalStiffness(int fibre) const {
    checkFibre("getFibreTorsionalStiffness", fibre);
    return fibres[fibre].torsionalStiffness;
}

void FibreIntegrator::setFibreSubsteps(int fibre, int substeps) {
    checkFibre("setFibreSubsteps", fibre);
    if (substeps < 0) {
        stringstream msg;
        msg << "FibreIntegrator::setFibreSubsteps: substeps = " << substeps << " is not allowed: use 0 (automatic) or 1 or more";
        throw OpenMMException(msg.str());
    }
    requireNoContext("setFibreSubsteps");
    fibres[fibre].substeps = substeps;
}

int FibreIntegrator::getFibreSubsteps(int fibre) const {
    checkFibre("getFibreSubsteps", fibre);
    return fibres[fibre].substeps;
}

int FibreIntegrator::getSubsteps() const {
    requireContext("getSubsteps");
    return const_cast<Kernel&>(kernel).getAs<IntegrateFibreStepKernel>().getSubsteps(*context);
}

double FibreIntegrator::getFibreModeFrequency(int fibre) const {
    checkFibre("getFibreModeFrequency", fibre);
    requireContext("getFibreModeFrequency");
    return const_cast<Kernel&>(kernel).getAs<IntegrateFibreStepKernel>().getFibreModeFrequency(*context, fibre);
}

void FibreIntegrator::setSubstepForceGroups(int groups) {
    requireNoContext("setSubstepForceGroups");
    substepGroups = groups;
}

int FibreIntegrator::getSubstepForceGroups() const {
    return substepGroups;
}

void FibreIntegrator::getAngularVelocities(vector<Vec3>& angularVelocities) const {
    requireContext("getAngularVelocities");
    const_cast<Kernel&>(kernel).getAs<IntegrateFibreStepKernel>().getAngularVelocities(*context, angularVelocities);
}

void FibreIntegrator::setAngularVelocities(const vector<Vec3>& angularVelocities) {
    requireContext("setAngularVelocities");
    if ((int) angularVelocities.size() != context->getSystem().getNumParticles()) {
        stringstream msg;
        msg << "FibreIntegrator::setAngularVelocities: " << angularVelocities.size() << " angular velocities given for "
            << context->getSystem().getNumParticles() << " particles";
        throw OpenMMException(msg.str());
    }
    kernel.getAs<IntegrateFibreStepKernel>().setAngularVelocities(*context, angularVelocities);
    kernel.getAs<IntegrateFibreStepKernel>().stateChanged(*context);
    outsideChanges++;
}

void FibreIntegrator::getFibreTwists(int fibre, vector<double>& twists) const {
    checkFibre("getFibreTwists", fibre);
    requireContext("getFibreTwists");
    const_cast<Kernel&>(kernel).getAs<IntegrateFibreStepKernel>().getFibreTwists(*context, fibre, twists);
}

void FibreIntegrator::stateChanged(State::DataType changed) {
    outsideChanges++;
    if (context != NULL && (changed == State::Positions || changed == State::Velocities))
        kernel.getAs<IntegrateFibreStepKernel>().stateChanged(*context);
    if (context != NULL && changed == State::Energy) // ContextImpl::systemChanged: a Force's parameters were updated
        kernel.getAs<IntegrateFibreStepKernel>().forcesChanged(*context);
}

void FibreIntegrator::createCheckpoint(ostream& stream) const {
    IntegrateFibreStepKernel& stepper = const_cast<Kernel&>(kernel).getAs<IntegrateFibreStepKernel>();
    if (inSnapshot)
        stepper.createSnapshot(*context, stream);
    else
        stepper.createCheckpoint(*context, stream);
}

void FibreIntegrator::loadCheckpoint(istream& stream) {
    outsideChanges++;
    if (inSnapshot)
        kernel.getAs<IntegrateFibreStepKernel>().loadSnapshot(*context, stream);
    else
        kernel.getAs<IntegrateFibreStepKernel>().loadCheckpoint(*context, stream);
}
