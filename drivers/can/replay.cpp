#include "drivers/can/replay.hpp"

#include <cstring>
#include <fstream>
#include <sstream>

namespace teleop::can {

LogReplay::LogReplay(EmuBus& bus) : bus_(bus), port_(bus.attach(*this)) {}

std::unique_ptr<LogReplay> LogReplay::load(EmuBus& bus, const std::string& path, std::string* err) {
    std::ifstream in(path);
    if (!in) {
        if (err) *err = "cannot read CAN log '" + path + "': " + std::strerror(errno);
        return nullptr;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    auto r = from_text(bus, ss.str(), err);
    if (!r && err) *err = "CAN log '" + path + "': " + *err;
    return r;
}

std::unique_ptr<LogReplay> LogReplay::from_text(EmuBus& bus, const std::string& text, std::string* err) {
    std::unique_ptr<LogReplay> r(new LogReplay(bus));
    if (r->port_ < 0) {
        if (err) *err = "the emulated bus has no free port for the log replay";
        return nullptr;
    }
    std::size_t pos = 0, line_no = 0;
    while (pos < text.size()) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string::npos) end = text.size();
        ++line_no;
        LogEntry e;
        const ParseStatus s = parse_line(text.data() + pos, end - pos, e);
        if (s == ParseStatus::kOk) {
            if (e.f.is_error())
                ++r->error_frames_;  // the controller's reports, not frames anyone sent
            else
                r->entries_.push_back(e);
        } else if (s != ParseStatus::kBlank) {
            ++r->skipped_;
            if (r->first_problem_.empty())
                r->first_problem_ = "line " + std::to_string(line_no) + ": " + to_string(s);
        }
        pos = end + 1;
    }
    if (r->entries_.empty()) {
        if (err)
            *err = "no CAN frames in the log (expected candump -l lines \"(sec.usec) can0 ID#DATA\")" +
                   (r->first_problem_.empty() ? std::string() : "; " + r->first_problem_);
        return nullptr;
    }
    return r;
}

void LogReplay::start(rt::Nanos at) noexcept {
    next_ = 0;
    offset_ = at - entries_.front().t;
    schedule();
}

void LogReplay::schedule() noexcept {
    while (next_ < entries_.size() && !ifname_.empty() &&
           std::strncmp(entries_[next_].ifname, ifname_.c_str(), 16) != 0)
        ++next_;
    if (next_ < entries_.size()) bus_.set_timer(port_, entries_[next_].t + offset_);
}

void LogReplay::on_timer(rt::Nanos at) noexcept {
    while (next_ < entries_.size() && entries_[next_].t + offset_ <= at) {
        const LogEntry& e = entries_[next_++];
        if (!ifname_.empty() && std::strncmp(e.ifname, ifname_.c_str(), 16) != 0) continue;
        if (bus_.transmit(port_, e.f, e.t + offset_) == TxStatus::kOk) ++sent_;
    }
    schedule();
}

}  // namespace teleop::can
