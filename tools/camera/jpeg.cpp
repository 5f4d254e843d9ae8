#include "tools/camera/jpeg.hpp"

#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <jpeglib.h>

namespace teleop::camera {

namespace {

// libjpeg's errors end in error_exit, which must not return: back to the setjmp with the message.
// The functions that setjmp hold only trivially destructible locals, so longjmp skips no destructor.
struct ErrorMgr {
    jpeg_error_mgr pub;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

void on_error(j_common_ptr c) {
    ErrorMgr* e = reinterpret_cast<ErrorMgr*>(c->err);
    (*c->err->format_message)(c, e->message);
    std::longjmp(e->jump, 1);
}

// A decoder's warning (corrupt data it worked around, a premature end) is kept: a client that
// checks frames calls the JPEG invalid. Trace messages (level > 0) are not.
void on_message(j_common_ptr c, int level) {
    ErrorMgr* e = reinterpret_cast<ErrorMgr*>(c->err);
    if (level >= 0) return;
    if (c->err->num_warnings++ == 0) (*c->err->format_message)(c, e->message);
}

void yuyv_row(const unsigned char* src, std::uint32_t width, unsigned char* row) {
    for (std::uint32_t x = 0; x + 1 < width; x += 2, src += 4, row += 6) {
        // Y0 Cb Y1 Cr: both pixels of the pair share Cb and Cr
        row[0] = src[0], row[1] = src[1], row[2] = src[3];
        row[3] = src[2], row[4] = src[1], row[5] = src[3];
    }
}

bool compress(const RawFrame& f, int quality, unsigned char* row, unsigned char** out, unsigned long* out_size, char* message) {
    jpeg_compress_struct c;
    ErrorMgr err;
    std::memset(&c, 0, sizeof c);
    c.err = jpeg_std_error(&err.pub);
    err.pub.error_exit = on_error;
    if (setjmp(err.jump)) {
        std::memcpy(message, err.message, sizeof err.message);
        jpeg_destroy_compress(&c);
        return false;
    }
    jpeg_create_compress(&c);
    jpeg_mem_dest(&c, out, out_size);
    c.image_width = f.width;
    c.image_height = f.height;
    c.input_components = 3;
    c.in_color_space = f.format == PixelFormat::kYuyv ? JCS_YCbCr : JCS_RGB;
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, quality, TRUE);
    jpeg_start_compress(&c, TRUE);
    while (c.next_scanline < c.image_height) {
        const unsigned char* src = f.data + static_cast<std::size_t>(c.next_scanline) * f.stride;
        JSAMPROW r = row;
        if (f.format == PixelFormat::kYuyv) yuyv_row(src, f.width, row);
        else std::memcpy(row, src, static_cast<std::size_t>(f.width) * 3);
        jpeg_write_scanlines(&c, &r, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    return true;
}

bool decompress(const unsigned char* data, unsigned long size, Decoded* out, char* message) {
    jpeg_decompress_struct d;
    ErrorMgr err;
    std::memset(&d, 0, sizeof d);
    d.err = jpeg_std_error(&err.pub);
    err.pub.error_exit = on_error;
    err.pub.emit_message = on_message;
    if (setjmp(err.jump)) {
        std::memcpy(message, err.message, sizeof err.message);
        jpeg_destroy_decompress(&d);
        return false;
    }
    jpeg_create_decompress(&d);
    jpeg_mem_src(&d, data, size);
    jpeg_read_header(&d, TRUE);
    d.out_color_space = JCS_RGB;
    jpeg_start_decompress(&d);
    out->width = d.output_width;
    out->height = d.output_height;
    out->rgb.resize(static_cast<std::size_t>(d.output_width) * d.output_height * 3);
    while (d.output_scanline < d.output_height) {
        JSAMPROW r = out->rgb.data() + static_cast<std::size_t>(d.output_scanline) * d.output_width * 3;
        jpeg_read_scanlines(&d, &r, 1);
    }
    jpeg_finish_decompress(&d);
    const bool warned = err.pub.num_warnings > 0;
    if (warned) std::memcpy(message, err.message, sizeof err.message);
    jpeg_destroy_decompress(&d);
    return !warned;
}

}  // namespace

bool JpegEncoder::encode(const RawFrame& f, int quality, std::string* jpeg, std::string* why) {
    const std::uint32_t bpp = f.format == PixelFormat::kYuyv ? 2 : 3;
    if (f.width == 0 || f.height == 0) return *why = "frame of no pixels", false;
    if (f.format == PixelFormat::kYuyv && f.width % 2 != 0) return *why = "YUYV frame of odd width " + std::to_string(f.width), false;
    if (f.stride < f.width * bpp) return *why = "row stride " + std::to_string(f.stride) + " < width * " + std::to_string(bpp), false;
    if (f.size < static_cast<std::size_t>(f.stride) * (f.height - 1) + f.width * bpp)
        return *why = "frame of " + std::to_string(f.size) + " bytes, short of " + std::to_string(f.height) + " rows of " +
                      std::to_string(f.stride), false;
    if (quality < 1 || quality > 100) return *why = "JPEG quality " + std::to_string(quality) + " outside 1..100", false;
    row_.resize(static_cast<std::size_t>(f.width) * 3);
    unsigned char* out = nullptr;
    unsigned long out_size = 0;
    char message[JMSG_LENGTH_MAX] = {};
    const bool ok = compress(f, quality, row_.data(), &out, &out_size, message);
    if (ok) jpeg->assign(reinterpret_cast<const char*>(out), out_size);
    else *why = std::string("libjpeg: ") + message;
    std::free(out);
    return ok;
}

bool decode_jpeg(std::string_view jpeg, Decoded* out, std::string* why) {
    char message[JMSG_LENGTH_MAX] = {};
    if (jpeg.empty()) return *why = "empty JPEG", false;
    if (decompress(reinterpret_cast<const unsigned char*>(jpeg.data()), jpeg.size(), out, message)) return true;
    *why = std::string("libjpeg: ") + message;
    return false;
}

}  // namespace teleop::camera
