// MJPEG over HTTP (multipart/x-mixed-replace): the framing of the slave-side camera server
// (tools/teleop-camera), apart from any socket or device so that it is tested without either. A
// browser's <img> shows such a stream as live video; each part is one whole JPEG.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace teleop::camera {

inline constexpr std::string_view kBoundary = "teleop-frame";

// The head of the stream's HTTP answer (status line and headers; the parts follow).
std::string stream_head(std::string_view boundary = kBoundary);

// One part: the boundary line, its headers and the JPEG, then CRLF. The headers: type, length, and
// two CLOCK_MONOTONIC stamps (each left out when 0) so that a client on the same machine measures
// the delay: when the driver says it captured the frame (a UVC camera: the start of the frame; the
// vivid test driver: its nominal schedule, not the instant) and when the server dequeued it.
std::string part(std::string_view jpeg, std::string_view boundary = kBoundary, std::uint64_t capture_ns = 0, std::uint64_t dequeue_ns = 0);
inline constexpr std::string_view kCaptureHeader = "X-Capture-Monotonic-Ns";
inline constexpr std::string_view kDequeueHeader = "X-Dequeue-Monotonic-Ns";

// A whole JPEG: starts with SOI (FF D8) and ends with EOI (FF D9), padding after EOI allowed
// (drivers round a buffer's bytesused up). A frame the capture cut short is not sent.
bool whole_jpeg(std::string_view data, std::size_t* length = nullptr);

// The stream's answer when there is no camera: 503 with a JSON error naming why.
std::string no_camera_answer(std::string_view why);

}  // namespace teleop::camera
