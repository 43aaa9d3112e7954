#include "openmmlb/CheckpointIO.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include <cstring>
#include <sstream>
#include <vector>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

static void writeString(ostream& stream, const string& text) {
    const int length = text.size();
    stream.write((const char*) &length, sizeof(length));
    stream.write(text.data(), length);
}

void OpenMMLB::readChecked(istream& stream, void* data, size_t bytes, const string& what) {
    readExactly(stream, data, bytes, "FibreIntegrator", what);
}

static string readString(istream& stream) {
    int length = 0;
    readChecked(stream, &length, sizeof(length), "a section name");
    if (length < 0 || length > 1000)
        return "";
    string text(length, ' ');
    readChecked(stream, &text[0], length, "a section name");
    return text;
}

// The openmm-lb part of a checkpoint: a tag, the payload's length and its FNV-1a checksum, then the payload,
// so that a truncated or altered checkpoint is refused before any of it is used.
static const char checkpointTag[8] = {'O', 'p', 'e', 'n', 'M', 'M', 'L', 'B'};

static unsigned long long checksum(const string& data) {
    unsigned long long hash = 14695981039346656037ULL;
    for (unsigned char c : data)
        hash = (hash ^ c)*1099511628211ULL;
    return hash;
}

void OpenMMLB::writeFramed(ostream& stream, const string& payload) {
    const unsigned long long length = payload.size(), sum = checksum(payload);
    stream.write(checkpointTag, sizeof(checkpointTag));
    stream.write((const char*) &length, sizeof(length));
    stream.write((const char*) &sum, sizeof(sum));
    stream.write(payload.data(), payload.size());
}

string OpenMMLB::readFramed(istream& stream) {
    char tag[sizeof(checkpointTag)] = {};
    unsigned long long length = 0, sum = 0;
    stream.read(tag, sizeof(tag));
    if (!stream || memcmp(tag, checkpointTag, sizeof(tag)) != 0)
        throw OpenMMException("FibreIntegrator: the checkpoint holds no openmm-lb section where one should start; it is truncated, "
                              "corrupt, or was not written by a Context with a FibreIntegrator of this version of openmm-lb");
    readChecked(stream, &length, sizeof(length), "the length of the openmm-lb section");
    readChecked(stream, &sum, sizeof(sum), "the checksum of the openmm-lb section");
    // read in pieces, so that a wrong length never allocates more than the stream holds
    string payload;
    vector<char> piece(1 << 20);
    while (payload.size() < length) {
        const size_t want = (size_t) min<unsigned long long>(piece.size(), length - payload.size());
        stream.read(piece.data(), want);
        payload.append(piece.data(), stream.gcount());
        if ((size_t) stream.gcount() != want) {
            stringstream msg;
            msg << "FibreIntegrator: the checkpoint is truncated: its openmm-lb section should hold " << length << " bytes, but only "
                << payload.size() << " are left";
            throw OpenMMException(msg.str());
        }
    }
    if (checksum(payload) != sum)
        throw OpenMMException("FibreIntegrator: the checkpoint's openmm-lb section does not match its checksum; the checkpoint is corrupt");
    return payload;
}

/** Each section of a checkpoint starts with its name, its version and the platform that wrote it. */
void OpenMMLB::writeSectionHeader(ostream& stream, const string& section, int version, const Platform& platform) {
    writeString(stream, section);
    stream.write((const char*) &version, sizeof(version));
    writeString(stream, platform.getName());
}

string OpenMMLB::readPortableSectionHeader(istream& stream, const string& section, int version) {
    const string name = readString(stream);
    int stored = 0;
    readChecked(stream, &stored, sizeof(stored), "a section version");
    const string from = readString(stream);
    if (name != section || stored != version) {
        stringstream msg;
        msg << section << ": the checkpoint does not hold a version " << version << " '" << section
            << "' section here (found '" << name << "', version " << stored << "); it was written by another version of openmm-lb";
        throw OpenMMException(msg.str());
    }
    return from;
}

void OpenMMLB::readSectionHeader(istream& stream, const string& section, int version, const Platform& platform) {
    const string from = readPortableSectionHeader(stream, section, version);
    if (from != platform.getName())
        throw OpenMMException(section + ": the checkpoint was written on the " + from + " platform; this Context runs on " +
                              platform.getName() + ". Load it into a Context on the same platform");
}

