// Where the operator page finds the camera stream, from the box configs the station is given: the
// one home of the rule (docs/station.md "The camera"; the path is teleop-camera's GET /stream).
#include <string>
#include <vector>

#include "rt/config/config.hpp"

namespace teleop::config {

bool camera_stream_url(const std::vector<TeleopConfig>& boxes, std::string* url, std::string* why) {
    const TeleopConfig* cam = nullptr;
    const TeleopConfig* master = nullptr;
    for (const TeleopConfig& b : boxes) {
        if (b.role == Role::kMaster && master == nullptr) master = &b;
        if (b.camera.device.empty()) continue;
        if (cam != nullptr)
            return *why = cam->source + " and " + b.source + " both set camera.device: say which stream with --camera URL", false;
        cam = &b;
    }
    url->clear();
    if (cam == nullptr) return true;  // no camera configured: the page says "no camera"
    std::string host = cam->camera.bind;
    if (host == "0.0.0.0") {
        // every interface: the slave's address as the master reaches it is the master's link.peer
        if (master == nullptr || master == cam)
            return *why = cam->source + ": camera.bind = \"0.0.0.0\" names no address a browser can reach: give the master's config "
                                        "too (its link.peer is the slave's address), set camera.bind, or give --camera URL", false;
        host = master->link.peer;
    }
    *url = "http://" + host + ":" + std::to_string(cam->camera.port) + "/stream";
    return true;
}

}  // namespace teleop::config
