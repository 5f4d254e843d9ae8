// The page assets (tools/teleop-station/www, installed to PREFIX/share/teleop/station), read once
// at start-up: only files found there are ever served, so no request path reaches the file system.
#pragma once

#include <map>
#include <string>

namespace teleop::station {

struct Asset {
    std::string content_type, body;
};

class Assets {
public:
    // Reads every regular file of `dir` (not recursive); false and *why if it has no index.html.
    bool load(const std::string& dir, std::string* why);
    // "/" is index.html, "/experimenter" experimenter.html, "/x.js" x.js; nullptr if none.
    const Asset* find(const std::string& path) const;
    std::string names() const;  // for the 404 message

private:
    std::map<std::string, Asset> files_;
};

// The www directory beside the program: build/bin -> tools/teleop-station/www (a build tree),
// PREFIX/bin -> PREFIX/share/teleop/station (an installed one). Empty if neither exists.
std::string default_www_dir();

}  // namespace teleop::station
