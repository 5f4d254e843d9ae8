// A V4L2 capture device by path, memory-mapped buffers, one frame at a time. It takes MJPEG (or
// JPEG) when the device offers it: the camera compresses, the slave box only forwards. Otherwise
// YUYV or RGB24, which the caller encodes (tools/camera/jpeg.hpp): the kernel's vivid test driver
// and many cameras offer no compressed format. Non-real-time: the camera server's own thread,
// never the 1 kHz link or the hand's loops.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tools/camera/jpeg.hpp"

namespace teleop::camera {

// What open() settled on with the driver.
struct CaptureFormat {
    bool compressed = false;               // MJPEG/JPEG: forwarded as it is
    PixelFormat raw = PixelFormat::kYuyv;  // else the layout to encode
    std::string name;                      // "MJPEG", "JPEG", "YUYV", "RGB24"
    std::uint32_t width = 0, height = 0, stride = 0;
    double device_fps = 0;                 // the frame interval the driver set (0: it does not say)
};

// A dequeued frame: valid until requeue().
struct CapturedFrame {
    const unsigned char* data = nullptr;
    std::size_t size = 0;
    std::uint64_t t_ns = 0;  // CLOCK_MONOTONIC when the driver captured it (0: the driver's clock is another)
    std::uint32_t sequence = 0;
};

// A V4L2 pixel format's four characters as v4l2-ctl prints them ("YUYV", "Y16-BE"), printable only.
std::string fourcc_text(std::uint32_t fourcc);

class V4l2Capture {
public:
    V4l2Capture() = default;
    V4l2Capture(const V4l2Capture&) = delete;
    V4l2Capture& operator=(const V4l2Capture&) = delete;
    ~V4l2Capture();

    // Opens `device`, picks MJPEG > JPEG > YUYV > RGB24 among the formats it offers, asks exactly
    // width x height (a device that gives another size is refused, naming what it gave) and a frame
    // interval of 1/fps, maps 4 buffers and starts streaming; false and *why (naming the device and
    // the step) if any of it fails.
    bool open(const std::string& device, std::uint32_t width, std::uint32_t height, std::uint32_t fps, std::string* why);
    const CaptureFormat& format() const { return format_; }
    // The next frame, waiting at most timeout_ms; false on timeout or error (*why). Give it back
    // with requeue() before the next dequeue.
    bool dequeue(CapturedFrame* f, int timeout_ms, std::string* why);
    bool requeue(std::string* why);

private:
    struct Buffer {
        void* start = nullptr;
        std::size_t length = 0;
    };
    int fd_ = -1;
    std::vector<Buffer> buffers_;
    std::string device_;
    CaptureFormat format_;
    std::uint32_t held_ = 0;
    bool holding_ = false;
};

}  // namespace teleop::camera
