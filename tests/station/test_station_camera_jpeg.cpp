// The camera server's encoder for devices without MJPEG (tools/camera/jpeg.hpp), without a device:
// a synthetic YUYV frame (rows padded as a driver's bytesperline pads them) and an RGB24 frame of
// eight colour bars, encoded and decoded back by libjpeg at their size and, bar by bar, roughly
// their colours; malformed frames refused by name; a JPEG cut short or not a JPEG does not decode.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tools/camera/jpeg.hpp"
#include "tools/camera/mjpeg.hpp"
#include "tests/support/cmocka.hpp"  // last: it defines fail()

using namespace teleop::camera;

namespace {

// Eight vertical bars, as the vivid driver draws them: white, yellow, cyan, green, magenta, red,
// blue, black (R, G, B at 75 %: 191 or 0).
constexpr unsigned char kBar[8][3] = {{191, 191, 191}, {191, 191, 0}, {0, 191, 191}, {0, 191, 0},
                                      {191, 0, 191},   {191, 0, 0},   {0, 0, 191},   {0, 0, 0}};

// The bars as YUYV with `pad` bytes after each row (a driver's bytesperline), JFIF's full-range
// BT.601 YCbCr, the space the encoder hands libjpeg the samples in.
std::vector<unsigned char> yuyv_bars(std::uint32_t w, std::uint32_t h, std::uint32_t pad) {
    std::vector<unsigned char> f((w * 2 + pad) * h, 0xEE);
    const auto clamp = [](double v) { return static_cast<unsigned char>(v < 0 ? 0 : v > 255 ? 255 : v + 0.5); };
    for (std::uint32_t y = 0; y < h; ++y)
        for (std::uint32_t x = 0; x < w; x += 2) {
            const unsigned char* c = kBar[x * 8 / w];
            const double r = c[0], g = c[1], b = c[2];
            unsigned char* p = &f[y * (w * 2 + pad) + x * 2];
            p[0] = p[2] = clamp(0.299 * r + 0.587 * g + 0.114 * b);
            p[1] = clamp(128 - 0.168736 * r - 0.331264 * g + 0.5 * b);
            p[3] = clamp(128 + 0.5 * r - 0.418688 * g - 0.081312 * b);
        }
    return f;
}

// "" when every bar's centre decodes within `tol` of its colour, else the first that does not.
std::string bars_off(const Decoded& d, int tol) {
    for (int b = 0; b < 8; ++b) {
        const std::uint32_t x = static_cast<std::uint32_t>((2 * b + 1) * d.width / 16), y = d.height / 2;
        const unsigned char* p = &d.rgb[(y * d.width + x) * 3];
        for (int c = 0; c < 3; ++c)
            if (std::abs(p[c] - kBar[b][c]) > tol)
                return "bar " + std::to_string(b) + ": (" + std::to_string(p[0]) + "," + std::to_string(p[1]) + "," + std::to_string(p[2]) + ")";
    }
    return "";
}

}  // namespace

static void yuyv_frame_encodes_to_its_size_and_colours(void**) {
    const std::uint32_t w = 160, h = 120, pad = 32;
    const std::vector<unsigned char> f = yuyv_bars(w, h, pad);
    JpegEncoder enc;
    std::string jpeg, why;
    assert_true(enc.encode({f.data(), f.size(), w, h, w * 2 + pad, PixelFormat::kYuyv}, 90, &jpeg, &why));
    assert_true(whole_jpeg(jpeg));
    Decoded d;
    if (!decode_jpeg(jpeg, &d, &why)) fail_msg("%s", why.c_str());
    assert_int_equal(d.width, w);
    assert_int_equal(d.height, h);
    const std::string off = bars_off(d, 20);
    if (!off.empty()) fail_msg("YUYV: %s", off.c_str());
    // the same encoder again (its row buffer reused), a lower quality: smaller, still the bars
    std::string small;
    assert_true(enc.encode({f.data(), f.size(), w, h, w * 2 + pad, PixelFormat::kYuyv}, 20, &small, &why));
    assert_true(small.size() < jpeg.size());
    assert_true(decode_jpeg(small, &d, &why));
    assert_string_equal(bars_off(d, 40).c_str(), "");
}

static void rgb24_frame_encodes_to_its_size_and_colours(void**) {
    const std::uint32_t w = 96, h = 40;
    std::vector<unsigned char> f(w * 3 * h);
    for (std::uint32_t y = 0; y < h; ++y)
        for (std::uint32_t x = 0; x < w; ++x) std::memcpy(&f[(y * w + x) * 3], kBar[x * 8 / w], 3);
    JpegEncoder enc;
    std::string jpeg, why;
    assert_true(enc.encode({f.data(), f.size(), w, h, w * 3, PixelFormat::kRgb24}, 90, &jpeg, &why));
    Decoded d;
    assert_true(decode_jpeg(jpeg, &d, &why));
    assert_int_equal(d.width, w);
    assert_int_equal(d.height, h);
    assert_string_equal(bars_off(d, 20).c_str(), "");
}

static void malformed_frames_are_refused_by_name(void**) {
    const std::vector<unsigned char> f = yuyv_bars(16, 8, 0);
    JpegEncoder enc;
    std::string jpeg, why;
    assert_false(enc.encode({f.data(), f.size(), 15, 8, 32, PixelFormat::kYuyv}, 80, &jpeg, &why));
    assert_string_equal(why.c_str(), "YUYV frame of odd width 15");
    assert_false(enc.encode({f.data(), f.size() - 1, 16, 8, 32, PixelFormat::kYuyv}, 80, &jpeg, &why));
    assert_string_equal(why.c_str(), "frame of 255 bytes, short of 8 rows of 32");
    assert_false(enc.encode({f.data(), f.size(), 16, 8, 31, PixelFormat::kYuyv}, 80, &jpeg, &why));
    assert_string_equal(why.c_str(), "row stride 31 < width * 2");
    assert_false(enc.encode({f.data(), f.size(), 16, 8, 32, PixelFormat::kYuyv}, 0, &jpeg, &why));
    assert_string_equal(why.c_str(), "JPEG quality 0 outside 1..100");
    // a JPEG cut short, or not a JPEG at all, does not decode as a valid frame
    assert_true(enc.encode({f.data(), f.size(), 16, 8, 32, PixelFormat::kYuyv}, 80, &jpeg, &why));
    Decoded d;
    assert_false(decode_jpeg(jpeg.substr(0, jpeg.size() / 2), &d, &why));
    assert_non_null(std::strstr(why.c_str(), "libjpeg: "));
    assert_false(decode_jpeg("GIF89a", &d, &why));
    assert_false(decode_jpeg("", &d, &why));
}

int main() {
    const CMUnitTest tests[] = {
        cmocka_unit_test(yuyv_frame_encodes_to_its_size_and_colours),
        cmocka_unit_test(rgb24_frame_encodes_to_its_size_and_colours),
        cmocka_unit_test(malformed_frames_are_refused_by_name),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
