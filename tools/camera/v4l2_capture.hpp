// A V4L2 capture device by path, in MJPEG (the camera compresses; the slave box only forwards),
// memory-mapped buffers, one frame at a time. Non-real-time: the camera server's own thread, never
// the 1 kHz link or the hand's loops.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace teleop::camera {

class V4l2Capture {
public:
    V4l2Capture() = default;
    V4l2Capture(const V4l2Capture&) = delete;
    V4l2Capture& operator=(const V4l2Capture&) = delete;
    ~V4l2Capture();

    // Opens `device`, asks MJPEG at width x height, maps 4 buffers and starts streaming; false and
    // *why (naming the device and the step) if any of it fails.
    bool open(const std::string& device, std::uint32_t width, std::uint32_t height, std::string* why);
    // The next frame's bytes into *frame, waiting at most timeout_ms; false on timeout or error (*why).
    bool next(std::string* frame, int timeout_ms, std::string* why);

private:
    struct Buffer {
        void* start = nullptr;
        std::size_t length = 0;
    };
    int fd_ = -1;
    std::vector<Buffer> buffers_;
    std::string device_;
};

}  // namespace teleop::camera
