#include "FibreIntegrator.h"
#include "OpenMMLBKernels.h"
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
    context = &contextRef;
    owner = &contextRef.getOwner();
    kernel = context->getPlatform().createKernel(IntegrateFibreStepKernel::Name(), contextRef);
    kernel.getAs<IntegrateFibreStepKernel>().initialize(contextRef, system, *this);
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
    if (context == NULL)
        throw OpenMMException("FibreIntegrator: this Integrator is not bound to a context");
    for (int i = 0; i < steps; ++i) {
        context->updateContextState();
        context->calcForcesAndEnergy(true, false, getIntegrationForceGroups());
        kernel.getAs<IntegrateFibreStepKernel>().execute(*context, *this);
    }
}

void FibreIntegrator::createCheckpoint(ostream& stream) const {
    const_cast<Kernel&>(kernel).getAs<IntegrateFibreStepKernel>().createCheckpoint(*context, stream);
}

void FibreIntegrator::loadCheckpoint(istream& stream) {
    kernel.getAs<IntegrateFibreStepKernel>().loadCheckpoint(*context, stream);
}
