#ifndef OPENMMLB_MEMORYSTREAM_H_
#define OPENMMLB_MEMORYSTREAM_H_

/*
 * A stream over blocks of memory that keeps them between uses: the integrator's recovery snapshot
 * (a Context checkpoint kept in memory) is rewritten every few hundred steps without reallocating,
 * and grows a block at a time (never a copy of what it holds, never twice what it needs).
 */

#include <fstream>
#include <memory>
#include <new>
#include <streambuf>
#include <string>
#include <utility>
#include <vector>

namespace OpenMMLB {

/** The memory this machine has available for a new allocation (MemAvailable), in bytes; 0 if unknown. */
inline double availableMemory() {
    std::ifstream meminfo("/proc/meminfo");
    std::string name, unit;
    double kilobytes;
    while (meminfo >> name >> kilobytes >> unit)
        if (name == "MemAvailable:")
            return kilobytes*1024;
    return 0;
}

class MemoryBuffer : public std::streambuf {
public:
    static const size_t blockSize = 1 << 20;
    /** Start writing from the beginning (the blocks are kept). */
    void clear() {
        used.assign(blocks.size(), 0);
        writing = 0;
        setg(NULL, NULL, NULL);
    }
    /** Start reading what was written. */
    void rewind() {
        reading = 0;
        showBlock();
    }
    /**
     * The next count bytes of the stream as places to fill (pieces of its blocks, in order), so that
     * several threads can write them at once; the stream holds them from here on.
     */
    std::vector<std::pair<char*, size_t>> reserve(size_t count) {
        std::vector<std::pair<char*, size_t>> pieces;
        while (count > 0) {
            pieces.push_back(claim(count));
            count -= pieces.back().second;
        }
        return pieces;
    }
    /** Give the memory back. */
    void release() {
        blocks.clear();
        used.clear();
        writing = 0;
        setg(NULL, NULL, NULL);
    }
protected:
    std::streamsize xsputn(const char* data, std::streamsize count) {
        for (std::streamsize done = 0; done < count; ) {
            const std::pair<char*, size_t> piece = claim(count - done);
            std::copy(data + done, data + done + piece.second, piece.first);
            done += piece.second;
        }
        return count;
    }
    int_type overflow(int_type c) {
        if (!traits_type::eq_int_type(c, traits_type::eof())) {
            const char byte = traits_type::to_char_type(c);
            xsputn(&byte, 1);
        }
        return traits_type::not_eof(c);
    }
    int_type underflow() {
        while (gptr() == egptr() && reading + 1 < blocks.size() && used[reading + 1] > 0) {
            reading++;
            showBlock();
        }
        return gptr() == egptr() ? traits_type::eof() : traits_type::to_int_type(*gptr());
    }
private:
    /** The place for up to count more bytes, in the block being written (or a new one); the stream holds them. */
    std::pair<char*, size_t> claim(size_t count) {
        if (writing == blocks.size() || used[writing] == blockSize) {
            if (writing < blocks.size())
                writing++;
            if (writing == blocks.size())
                addBlock();
        }
        const size_t n = std::min(blockSize - used[writing], count);
        char* place = blocks[writing].get() + used[writing];
        used[writing] += n;
        return std::make_pair(place, n);
    }
    void addBlock() {
        // refuse before the machine runs out: Linux would hand out the memory and stop the process later
        const double available = availableMemory();
        if (available > 0 && available < 64.0*blockSize)
            throw std::bad_alloc();
        blocks.emplace_back(new char[blockSize]);
        used.push_back(0);
    }
    void showBlock() {
        char* begin = reading < blocks.size() ? blocks[reading].get() : NULL;
        setg(begin, begin, begin + (reading < blocks.size() ? used[reading] : 0));
    }
    std::vector<std::unique_ptr<char[]>> blocks;
    std::vector<size_t> used;
    size_t writing = 0, reading = 0;
};

} // namespace OpenMMLB

#endif
