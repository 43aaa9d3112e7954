#ifndef OPENMMLB_MEMORYSTREAM_H_
#define OPENMMLB_MEMORYSTREAM_H_

/*
 * A stream over a byte buffer that keeps its capacity between uses: the integrator's recovery
 * snapshot (a Context checkpoint kept in memory) is rewritten every few hundred steps without
 * reallocating.
 */

#include <istream>
#include <ostream>
#include <streambuf>
#include <vector>

namespace OpenMMLB {

class MemoryBuffer : public std::streambuf {
public:
    /** Start writing from the beginning (the capacity is kept). */
    void clear() {
        bytes.clear();
        setg(NULL, NULL, NULL);
    }
    /** Start reading what was written. */
    void rewind() {
        char* begin = bytes.empty() ? NULL : bytes.data();
        setg(begin, begin, begin + bytes.size());
    }
    size_t size() const {
        return bytes.size();
    }
    /** Give the memory back. */
    void release() {
        std::vector<char>().swap(bytes);
        setg(NULL, NULL, NULL);
    }
protected:
    std::streamsize xsputn(const char* data, std::streamsize count) {
        bytes.insert(bytes.end(), data, data + count);
        return count;
    }
    int_type overflow(int_type c) {
        if (!traits_type::eq_int_type(c, traits_type::eof()))
            bytes.push_back(traits_type::to_char_type(c));
        return traits_type::not_eof(c);
    }
private:
    std::vector<char> bytes;
};

} // namespace OpenMMLB

#endif
