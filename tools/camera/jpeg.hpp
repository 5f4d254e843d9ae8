// JPEG encoding of uncompressed camera frames (YUYV 4:2:2, RGB24) with libjpeg (Debian's
// libjpeg62-turbo), for devices that offer no MJPEG: the kernel's vivid test driver, many machine-
// vision and older USB cameras. And the decoding a client does, to check what the server sends
// (the unit tests and the real-kernel tier's vivid case). Non-real-time: the camera server's
// capture thread only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace teleop::camera {

enum class PixelFormat : std::uint8_t { kYuyv, kRgb24 };

// One uncompressed frame as the driver laid it out: `stride` bytes per row (bytesperline, at least
// width * 2 for YUYV, width * 3 for RGB24), `height` rows.
struct RawFrame {
    const unsigned char* data = nullptr;
    std::size_t size = 0;
    std::uint32_t width = 0, height = 0, stride = 0;
    PixelFormat format = PixelFormat::kYuyv;
};

// Encodes `f` as a baseline JPEG at `quality` (1..100) into *jpeg; false and *why when the frame is
// malformed (odd width for YUYV, stride too small, fewer bytes than stride * height) or libjpeg
// refuses it. YUYV goes in as YCbCr (no colour conversion here: each pair of pixels shares Cb, Cr).
class JpegEncoder {
public:
    bool encode(const RawFrame& f, int quality, std::string* jpeg, std::string* why);

private:
    std::vector<unsigned char> row_;  // one row as libjpeg takes it, 3 bytes a pixel
};

// A decoded JPEG: width, height, 3 bytes (R, G, B) a pixel, row after row.
struct Decoded {
    std::uint32_t width = 0, height = 0;
    std::vector<unsigned char> rgb;
};
// Decodes a JPEG (false and *why if it is not a whole, valid one: libjpeg's own message).
bool decode_jpeg(std::string_view jpeg, Decoded* out, std::string* why);

}  // namespace teleop::camera
