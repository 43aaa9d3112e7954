#ifndef OPENMMLB_CPULBKERNELFACTORY_H_
#define OPENMMLB_CPULBKERNELFACTORY_H_

#include "openmm/KernelFactory.h"

namespace OpenMMLB {

class CpuLBKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const;
};

} // namespace OpenMMLB

#endif
