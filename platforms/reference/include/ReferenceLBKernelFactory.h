#ifndef OPENMMLB_REFERENCELBKERNELFACTORY_H_
#define OPENMMLB_REFERENCELBKERNELFACTORY_H_

#include "openmm/KernelFactory.h"

namespace OpenMMLB {

class ReferenceLBKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const;
};

} // namespace OpenMMLB

#endif
