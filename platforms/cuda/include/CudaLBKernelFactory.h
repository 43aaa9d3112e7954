#ifndef OPENMMLB_CUDALBKERNELFACTORY_H_
#define OPENMMLB_CUDALBKERNELFACTORY_H_

#include "openmm/KernelFactory.h"

namespace OpenMMLB {

/** Makes openmm-lb's kernels for OpenMM's CUDA platform. */
class CudaLBKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const;
};

} // namespace OpenMMLB

#endif
