#include "OpenCLLBPlatform.h"
#include "OpenCLLBFluid.h"
#include "openmm/internal/ContextImpl.h"

using namespace OpenMMLB;
using namespace OpenMM;

void OpenCLLBPlatform::copy(ContextImpl& context) const {
    context.getPositions(positions);
    context.getVelocities(velocities);
    context.getForces(forces);
    time = context.getTime();
    stepCount = context.getStepCount();
}

ParticleArrays OpenCLLBPlatform::particles(ContextImpl& context) const {
    if (!stepping)
        copy(context);
    return ParticleArrays{&positions, &velocities, &forces, &time, &stepCount};
}

void OpenCLLBPlatform::beginStep(ContextImpl& context) const {
    copy(context);
    stepping = true;
}

void OpenCLLBPlatform::endStep(ContextImpl& context) const {
    stepping = false;
    context.setTime(time);
    context.setStepCount(stepCount);
}

LBFluid* OpenCLLBPlatform::createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const {
    if (single)
        return new OpenCLLBFluid<float>(grid, parameters, cl, doubleArithmetic);
    return new OpenCLLBFluid<double>(grid, parameters, cl, doubleArithmetic);
}
