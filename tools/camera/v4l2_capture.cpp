#include "tools/camera/v4l2_capture.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace teleop::camera {

namespace {
int xioctl(int fd, unsigned long req, void* arg) {
    int r;
    do r = ioctl(fd, req, arg);
    while (r < 0 && errno == EINTR);
    return r;
}

}  // namespace

std::string fourcc_text(std::uint32_t f) {
    std::string s;
    for (int i = 0; i < 4; ++i) {
        const char c = static_cast<char>((f >> (8 * i)) & (i == 3 ? 0x7F : 0xFF));  // bit 31: big-endian variant
        s += c >= 0x20 && c < 0x7F ? c : '?';
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return (f & (1U << 31)) ? s + "-BE" : s;
}

namespace {

// The formats this server takes, best first: compressed ones are forwarded, the rest encoded.
struct Known {
    std::uint32_t fourcc;
    const char* name;
    bool compressed;
    PixelFormat raw;
};
constexpr Known kKnown[] = {
    {V4L2_PIX_FMT_MJPEG, "MJPEG", true, PixelFormat::kYuyv},
    {V4L2_PIX_FMT_JPEG, "JPEG", true, PixelFormat::kYuyv},
    {V4L2_PIX_FMT_YUYV, "YUYV", false, PixelFormat::kYuyv},
    {V4L2_PIX_FMT_RGB24, "RGB24", false, PixelFormat::kRgb24},
};
}  // namespace

V4l2Capture::~V4l2Capture() {
    if (fd_ >= 0) {
        v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        xioctl(fd_, VIDIOC_STREAMOFF, &type);
    }
    for (const Buffer& b : buffers_) munmap(b.start, b.length);
    if (fd_ >= 0) close(fd_);
}

bool V4l2Capture::open(const std::string& device, std::uint32_t width, std::uint32_t height, std::uint32_t fps, std::string* why) {
    device_ = device;
    const auto fail = [&](const char* step) { return *why = device + ": " + step + ": " + std::strerror(errno), false; };
    fd_ = ::open(device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) return fail("open");
    v4l2_capability cap{};
    if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) return fail("VIDIOC_QUERYCAP (not a V4L2 device?)");
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING))
        return *why = device + ": not a streaming capture device", false;

    // the best format the device offers
    std::string offered;
    const Known* pick = nullptr;
    for (std::uint32_t i = 0;; ++i) {
        v4l2_fmtdesc d{};
        d.index = i;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (xioctl(fd_, VIDIOC_ENUM_FMT, &d) < 0) break;
        offered += (offered.empty() ? "" : " ") + fourcc_text(d.pixelformat);
        for (const Known& k : kKnown)
            if (k.fourcc == d.pixelformat && (pick == nullptr || &k < pick)) pick = &k;
    }
    if (pick == nullptr)
        return *why = device + ": offers none of MJPEG, JPEG, YUYV, RGB24 (it offers: " + (offered.empty() ? "nothing" : offered) + ")", false;

    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = width;
    fmt.fmt.pix.height = height;
    fmt.fmt.pix.pixelformat = pick->fourcc;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) return fail("VIDIOC_S_FMT");
    if (fmt.fmt.pix.pixelformat != pick->fourcc)
        return *why = device + ": asked " + pick->name + ", the driver set " + fourcc_text(fmt.fmt.pix.pixelformat), false;
    if (fmt.fmt.pix.width != width || fmt.fmt.pix.height != height)
        return *why = device + ": " + pick->name + " at " + std::to_string(width) + "x" + std::to_string(height) +
                      " not offered (the driver's nearest: " + std::to_string(fmt.fmt.pix.width) + "x" +
                      std::to_string(fmt.fmt.pix.height) + ")", false;
    format_.compressed = pick->compressed;
    format_.raw = pick->raw;
    format_.name = pick->name;
    format_.width = fmt.fmt.pix.width;
    format_.height = fmt.fmt.pix.height;
    format_.stride = fmt.fmt.pix.bytesperline != 0 ? fmt.fmt.pix.bytesperline : width * (pick->raw == PixelFormat::kRgb24 ? 3 : 2);

    // the frame interval, where the driver lets it be set (the server caps the rate anyway)
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (fps > 0 && xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
        parm.parm.capture.timeperframe = {1, fps};
        xioctl(fd_, VIDIOC_S_PARM, &parm);
    }
    if (xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator != 0)
        format_.device_fps = static_cast<double>(parm.parm.capture.timeperframe.denominator) / parm.parm.capture.timeperframe.numerator;

    v4l2_requestbuffers req{};
    req.count = 4;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0 || req.count < 2) return fail("VIDIOC_REQBUFS");
    for (std::uint32_t i = 0; i < req.count; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = i;
        if (xioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) return fail("VIDIOC_QUERYBUF");
        void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
        if (p == MAP_FAILED) return fail("mmap");
        buffers_.push_back({p, b.length});
        if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) return fail("VIDIOC_QBUF");
    }
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) return fail("VIDIOC_STREAMON");
    return true;
}

bool V4l2Capture::dequeue(CapturedFrame* f, int timeout_ms, std::string* why) {
    pollfd p{fd_, POLLIN, 0};
    const int r = poll(&p, 1, timeout_ms);
    if (r == 0) return *why = device_ + ": no frame within " + std::to_string(timeout_ms) + " ms", false;
    if (r < 0) return *why = device_ + ": poll: " + std::strerror(errno), false;
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &b) < 0) return *why = device_ + ": VIDIOC_DQBUF: " + std::strerror(errno), false;
    if (b.index >= buffers_.size()) return *why = device_ + ": VIDIOC_DQBUF: buffer index out of range", false;
    const Buffer& buf = buffers_[b.index];
    held_ = b.index;
    holding_ = true;
    f->data = static_cast<const unsigned char*>(buf.start);
    f->size = b.bytesused <= buf.length ? b.bytesused : buf.length;
    f->sequence = b.sequence;
    f->t_ns = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC
                  ? static_cast<std::uint64_t>(b.timestamp.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(b.timestamp.tv_usec) * 1000ULL
                  : 0;
    return true;
}

bool V4l2Capture::requeue(std::string* why) {
    if (!holding_) return true;
    holding_ = false;
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = held_;
    if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) return *why = device_ + ": VIDIOC_QBUF: " + std::strerror(errno), false;
    return true;
}

}  // namespace teleop::camera
