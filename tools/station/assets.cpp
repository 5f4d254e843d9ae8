#include "tools/station/assets.hpp"

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <climits>
#include <fstream>
#include <sstream>

namespace teleop::station {
namespace {

std::string type_of(const std::string& name) {
    const auto ends = [&](const char* ext) {
        const std::string e(ext);
        return name.size() >= e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0;
    };
    if (ends(".html")) return "text/html; charset=utf-8";
    if (ends(".js")) return "text/javascript; charset=utf-8";
    if (ends(".css")) return "text/css; charset=utf-8";
    if (ends(".svg")) return "image/svg+xml";
    if (ends(".png")) return "image/png";
    if (ends(".json")) return "application/json";
    return "application/octet-stream";
}

bool is_dir(const std::string& p) {
    struct stat st{};
    return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

}  // namespace

bool Assets::load(const std::string& dir, std::string* why) {
    DIR* d = opendir(dir.c_str());
    if (d == nullptr) return *why = "cannot read the page assets in " + dir + " (--www DIR)", false;
    while (const dirent* e = readdir(d)) {
        const std::string name = e->d_name, path = dir + "/" + name;
        struct stat st{};
        if (name[0] == '.' || stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
        std::ifstream in(path, std::ios::binary);
        std::ostringstream body;
        body << in.rdbuf();
        files_["/" + name] = {type_of(name), body.str()};
    }
    closedir(d);
    if (!files_.count("/index.html")) return *why = dir + " has no index.html: not the station's page assets (--www DIR)", false;
    return true;
}

const Asset* Assets::find(const std::string& path) const {
    const std::string p = path == "/" ? "/index.html" : path == "/experimenter" ? "/experimenter.html" : path;
    const auto it = files_.find(p);
    return it == files_.end() ? nullptr : &it->second;
}

std::string Assets::names() const {
    std::string s = "/, /experimenter";
    for (const auto& [p, a] : files_) s += ", " + p;
    return s;
}

std::string default_www_dir() {
    char exe[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) return "";
    std::string bin(exe, static_cast<std::size_t>(n));
    bin = bin.substr(0, bin.rfind('/'));
    const std::string up = bin.substr(0, bin.rfind('/'));
    // build/bin (or build/<variant>/bin) in a source tree
    const std::size_t b = bin.rfind("/build/");
    if (b != std::string::npos && is_dir(bin.substr(0, b) + "/tools/teleop-station/www")) return bin.substr(0, b) + "/tools/teleop-station/www";
    if (is_dir(up + "/share/teleop/station")) return up + "/share/teleop/station";
    return "";
}

}  // namespace teleop::station
