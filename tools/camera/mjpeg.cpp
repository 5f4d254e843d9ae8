#include "tools/camera/mjpeg.hpp"

namespace teleop::camera {

std::string stream_head(std::string_view boundary) {
    return "HTTP/1.1 200 OK\r\nServer: teleop-camera\r\nCache-Control: no-cache, no-store\r\nPragma: no-cache\r\n"
           "Connection: close\r\nContent-Type: multipart/x-mixed-replace; boundary=" +
           std::string(boundary) + "\r\n\r\n";
}

std::string part(std::string_view jpeg, std::string_view boundary, std::uint64_t capture_ns, std::uint64_t dequeue_ns) {
    std::string p = "--" + std::string(boundary) + "\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(jpeg.size()) + "\r\n";
    if (capture_ns != 0) p += std::string(kCaptureHeader) + ": " + std::to_string(capture_ns) + "\r\n";
    if (dequeue_ns != 0) p += std::string(kDequeueHeader) + ": " + std::to_string(dequeue_ns) + "\r\n";
    p += "\r\n";
    p.append(jpeg);
    p += "\r\n";
    return p;
}

bool whole_jpeg(std::string_view d, std::size_t* length) {
    if (d.size() < 4 || static_cast<unsigned char>(d[0]) != 0xFF || static_cast<unsigned char>(d[1]) != 0xD8) return false;
    // the last EOI: trailing zero padding is not part of the image
    std::size_t end = d.size();
    while (end > 2 && d[end - 1] == '\0') --end;
    if (end < 4 || static_cast<unsigned char>(d[end - 2]) != 0xFF || static_cast<unsigned char>(d[end - 1]) != 0xD9) return false;
    if (length) *length = end;
    return true;
}

std::string no_camera_answer(std::string_view why) {
    std::string escaped;
    for (char c : why) {
        if (c == '"' || c == '\\') escaped += '\\';
        if (static_cast<unsigned char>(c) >= 0x20) escaped += c;
    }
    const std::string body = "{\"error\":\"no camera: " + escaped + "\"}";
    return "HTTP/1.1 503 Service Unavailable\r\nServer: teleop-camera\r\nConnection: close\r\nContent-Type: application/json\r\n"
           "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

}  // namespace teleop::camera
