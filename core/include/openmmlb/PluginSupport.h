#ifndef OPENMMLB_PLUGINSUPPORT_H_
#define OPENMMLB_PLUGINSUPPORT_H_

/*
 * What every platform's plugin library does the same way: register its kernel factory on its own
 * platform, found by name (a platform deriving from another, as CPU from Reference, has kernels of
 * its own), and keep objects that a Context's two kernels share.
 */

#include "OpenMMLBKernels.h"
#include "openmm/Platform.h"
#include "openmm/internal/ContextImpl.h"
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace OpenMMLB {

/** Register the factory for openmm-lb's two kernels on the platform of this name, if OpenMM has it loaded. */
inline void registerKernelFactoryOn(const std::string& platformName, OpenMM::KernelFactory* factory) {
    for (int i = 0; i < OpenMM::Platform::getNumPlatforms(); i++) {
        OpenMM::Platform& platform = OpenMM::Platform::getPlatform(i);
        if (platform.getName() == platformName) {
            platform.registerKernelFactory(CalcLBFluidForceKernel::Name(), factory);
            platform.registerKernelFactory(IntegrateFibreStepKernel::Name(), factory);
            return;
        }
    }
    delete factory;
}

/**
 * The object of type T that a Context's kernels share, made by make() for the first of them and kept
 * while any of them holds it (one per Context and type).
 */
template <class T>
std::shared_ptr<T> sharedPerContext(OpenMM::ContextImpl& context, const std::function<std::shared_ptr<T>()>& make) {
    static std::mutex mutex;
    static std::map<OpenMM::ContextImpl*, std::weak_ptr<T> > objects;
    std::lock_guard<std::mutex> lock(mutex);
    for (auto entry = objects.begin(); entry != objects.end(); )
        entry = (entry->second.expired() ? objects.erase(entry) : std::next(entry));
    std::shared_ptr<T> object = objects[&context].lock();
    if (!object) {
        object = make();
        objects[&context] = object;
    }
    return object;
}

} // namespace OpenMMLB

#endif
