#ifndef OPENMMLB_CHECKPOINTIO_H_
#define OPENMMLB_CHECKPOINTIO_H_

/* Reading a checkpoint: every read checked, so that a truncated or corrupt one is an error, not data. */

#include "openmm/OpenMMException.h"
#include <cstddef>
#include <istream>
#include <string>

namespace OpenMMLB {

/** Read exactly `bytes` into data, or throw an error of `owner` (a class name) naming what was being read. */
inline void readExactly(std::istream& stream, void* data, size_t bytes, const std::string& owner, const std::string& what) {
    stream.read((char*) data, bytes);
    if (!stream || (size_t) stream.gcount() != bytes)
        throw OpenMM::OpenMMException(owner + ": the checkpoint ends inside " + what + "; it is truncated or corrupt");
}

} // namespace OpenMMLB

#endif
