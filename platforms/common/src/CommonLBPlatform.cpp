#include "CommonLBPlatform.h"
#include "CommonLBFluid.h"
#include "LBKernelSources.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <cmath>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

void CommonLBPlatform::copy(ContextImpl& context, bool withForces) const {
    // OpenMM's arrays may hold the particles rounded (single and mixed precision): where they still
    // hold what they held after the last step, the copies keep that step's exact numbers, so that the
    // next step finds its spheres where it put them (an outside change makes a new placement)
    context.getPositions(freshPositions);
    context.getVelocities(freshVelocities);
    if (!(kept && freshPositions == keptPositions && freshVelocities == keptVelocities)) {
        positions.swap(freshPositions);
        velocities.swap(freshVelocities);
        kept = false;
    }
    if (withForces)
        context.getForces(forces);
    else
        forces.resize(positions.size()); // a step computes them before it reads them
    time = context.getTime();
    stepCount = context.getStepCount();
}

ParticleArrays CommonLBPlatform::particles(ContextImpl& context) const {
    if (!stepping)
        copy(context, true);
    return ParticleArrays{&positions, &velocities, &forces, &time, &stepCount};
}

void CommonLBPlatform::beginStep(ContextImpl& context) const {
    if (moving < 0) {
        moving = 0;
        for (int i = 0; i < context.getSystem().getNumParticles(); i++)
            moving |= (context.getSystem().getParticleMass(i) != 0.0);
    }
    copy(context, false);
    stepping = true;
}

void CommonLBPlatform::endStep(ContextImpl& context) const {
    stepping = false;
    if (moving) {
        sendParticles(context, true);
        // what OpenMM holds now, to tell at the next copy whether anything changed it since
        context.getPositions(keptPositions);
        context.getVelocities(keptVelocities);
        kept = true;
    }
    context.setTime(time);
    context.setStepCount(stepCount);
}

void CommonLBPlatform::beforeForcePass(ContextImpl& context) const {
    if (stepping && moving)
        sendParticles(context, false); // (a substep moved them)
}

void CommonLBPlatform::afterForcePass(ContextImpl& context) const {
    if (stepping)
        context.getForces(forces);
}

UpdateStateDataKernel& CommonLBPlatform::stateData(ContextImpl& context) const {
    if (!haveStateKernel) {
        stateKernel = context.getPlatform().createKernel(UpdateStateDataKernel::Name(), context);
        stateKernel.getAs<UpdateStateDataKernel>().initialize(context.getSystem());
        haveStateKernel = true;
    }
    return stateKernel.getAs<UpdateStateDataKernel>();
}

void CommonLBPlatform::sendParticles(ContextImpl& context, bool withVelocities) const {
    stateData(context).setPositions(context, positions);
    if (withVelocities)
        stateData(context).setVelocities(context, velocities);
}

LBFluid* CommonLBPlatform::createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const {
    if (single)
        return new CommonLBFluid<float>(grid, parameters, *backend, doubleArithmetic);
    return new CommonLBFluid<double>(grid, parameters, *backend, doubleArithmetic);
}

void CommonLBPlatform::addForces(ContextImpl& context, const vector<int>& indices, const vector<Vec3>& values) const {
    if (indices.empty())
        return;
    ComputeContext& cc = backend->context();
    if (!cc.getSupports64BitGlobalAtomics())
        throw OpenMMException("LBFluidForce: the " + backend->platformName() + " device " + backend->deviceName() +
                              " has no 64-bit atomics, so OpenMM keeps its forces in per-group buffers, which openmm-lb "
                              "does not add to yet; spheres need the CPU or Reference platform on it");
    if (!forceIndices.isInitialized()) {
        addForcesKernel = backend->compile(lbKernelSources::forces, {})->createKernel("addForces");
        for (int i = 0; i < 5; i++)
            addForcesKernel->addArg();
    }
    reserveArray(*backend, forceIndices, indices.size(), sizeof(int), "lbForceIndices");
    reserveArray(*backend, forceValues, 3*indices.size(), sizeof(long long), "lbForceValues");
    // the device holds the atoms in its own order (OpenMM reorders them): where each of ours is
    const vector<int>& order = cc.getAtomIndex();
    vector<int> where(order.size());
    for (size_t i = 0; i < order.size(); i++)
        where[order[i]] = i;
    vector<int> at(indices.size());
    vector<long long> fixed(3*indices.size());
    for (size_t i = 0; i < indices.size(); i++) {
        at[i] = where[indices[i]];
        for (int d = 0; d < 3; d++)
            fixed[3*i+d] = (long long) llround(values[i][d]*(double) 0x100000000LL);
    }
    forceIndices.uploadSubArray(at.data(), 0, at.size());
    forceValues.uploadSubArray(fixed.data(), 0, fixed.size());
    addForcesKernel->setArg(0, cc.getLongForceBuffer());
    addForcesKernel->setArg(1, forceIndices);
    addForcesKernel->setArg(2, forceValues);
    addForcesKernel->setArg(3, (int) indices.size());
    addForcesKernel->setArg(4, cc.getPaddedNumAtoms());
    launch(addForcesKernel, indices.size());
}
