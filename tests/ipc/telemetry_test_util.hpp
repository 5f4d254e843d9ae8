// Helpers shared by the telemetry suites: unique segment names, raw segment files made by hand.
#pragma once

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ipc/telemetry_writer.hpp"

namespace teleop::ipc::test {

// Suites of the three build variants may run at the same time: names carry the pid.
inline std::string unique_name(const char* tag) { return "t" + std::to_string(getpid()) + "-" + tag; }

// The bytes of a live segment, as a reader would see them.
inline std::vector<std::byte> read_segment_bytes(const std::string& name) {
    std::vector<std::byte> bytes;
    const int fd = shm_open(segment_shm_name(name).c_str(), O_RDONLY, 0);
    if (fd < 0) return bytes;
    struct stat st {};
    if (fstat(fd, &st) == 0) {
        bytes.resize(static_cast<std::size_t>(st.st_size));
        if (pread(fd, bytes.data(), bytes.size(), 0) != static_cast<ssize_t>(bytes.size())) bytes.clear();
    }
    close(fd);
    return bytes;
}

// Writes a segment file by hand (what a foreign, old or broken writer would leave behind).
inline bool write_raw_segment(const std::string& name, const void* data, std::size_t size) {
    const std::string shm = segment_shm_name(name);
    shm_unlink(shm.c_str());
    const int fd = shm_open(shm.c_str(), O_RDWR | O_CREAT | O_EXCL, 0640);
    if (fd < 0) return false;
    const bool ok = ftruncate(fd, static_cast<off_t>(size)) == 0 &&
                    (size == 0 || pwrite(fd, data, size, 0) == static_cast<ssize_t>(size));
    close(fd);
    return ok;
}

inline void remove_segment(const std::string& name) { shm_unlink(segment_shm_name(name).c_str()); }

inline bool segment_exists(const std::string& name) {
    struct stat st {};
    return stat(segment_path(name).c_str(), &st) == 0;
}

}  // namespace teleop::ipc::test
