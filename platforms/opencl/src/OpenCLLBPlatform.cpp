#include "OpenCLLBPlatform.h"
#include "OpenCLLBFluid.h"
#include "openmm/internal/ContextImpl.h"

using namespace OpenMMLB;
using namespace OpenMM;

ParticleArrays OpenCLLBPlatform::particles(ContextImpl& context) const {
    context.getPositions(positions);
    context.getVelocities(velocities);
    context.getForces(forces);
    time = context.getTime();
    stepCount = context.getStepCount();
    return ParticleArrays{&positions, &velocities, &forces, &time, &stepCount};
}

void OpenCLLBPlatform::endStep(ContextImpl& context) const {
    context.setTime(time);
    context.setStepCount(stepCount);
}

LBFluid* OpenCLLBPlatform::createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const {
    if (single)
        return new OpenCLLBFluid<float>(grid, parameters, cl, doubleArithmetic);
    return new OpenCLLBFluid<double>(grid, parameters, cl, doubleArithmetic);
}
