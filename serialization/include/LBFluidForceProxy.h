#ifndef OPENMMLB_LBFLUIDFORCEPROXY_H_
#define OPENMMLB_LBFLUIDFORCEPROXY_H_

#include "openmm/serialization/SerializationProxy.h"

namespace OpenMMLB {

/** XML (de)serialization of LBFluidForce, version 1. */
class LBFluidForceProxy : public OpenMM::SerializationProxy {
public:
    LBFluidForceProxy();
    void serialize(const void* object, OpenMM::SerializationNode& node) const;
    void* deserialize(const OpenMM::SerializationNode& node) const;
};

/** XML (de)serialization of FibreIntegrator, version 1. */
class FibreIntegratorProxy : public OpenMM::SerializationProxy {
public:
    FibreIntegratorProxy();
    void serialize(const void* object, OpenMM::SerializationNode& node) const;
    void* deserialize(const OpenMM::SerializationNode& node) const;
};

} // namespace OpenMMLB

#endif
