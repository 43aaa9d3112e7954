#ifndef OPENMMLB_CHECKPOINTIO_H_
#define OPENMMLB_CHECKPOINTIO_H_

/*
 * Checkpoints: the openmm-lb part of a Context's checkpoint is framed (a tag, the payload's length and
 * its FNV-1a checksum), so that a truncated or altered one is refused before any of it is used; each
 * section inside starts with its name, version and the platform that wrote it; every read is checked.
 */

#include "openmm/OpenMMException.h"
#include <cstddef>
#include <istream>
#include <ostream>
#include <string>

namespace OpenMM {
class Platform;
}

namespace OpenMMLB {

/** Read exactly `bytes` into data, or throw an error of `owner` (a class name) naming what was being read. */
inline void readExactly(std::istream& stream, void* data, size_t bytes, const std::string& owner, const std::string& what) {
    stream.read((char*) data, bytes);
    if (!stream || (size_t) stream.gcount() != bytes)
        throw OpenMM::OpenMMException(owner + ": the checkpoint ends inside " + what + "; it is truncated or corrupt");
}

/** readExactly for the integrator's checkpoint (its errors name FibreIntegrator). */
void readChecked(std::istream& stream, void* data, size_t bytes, const std::string& what);
/** Write the payload framed: tag, length, checksum, payload. */
void writeFramed(std::ostream& stream, const std::string& payload);
/** Read a framed payload, refusing a missing tag, a short payload or a wrong checksum. */
std::string readFramed(std::istream& stream);
void writeSectionHeader(std::ostream& stream, const std::string& section, int version, const OpenMM::Platform& platform);
/** Refuse a section of another name or version, or written on another platform. */
void readSectionHeader(std::istream& stream, const std::string& section, int version, const OpenMM::Platform& platform);
/** The same for a section any platform reads; returns the platform that wrote it. */
std::string readPortableSectionHeader(std::istream& stream, const std::string& section, int version);

} // namespace OpenMMLB

#endif
