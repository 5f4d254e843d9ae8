// Replays a candump -l log onto the emulated bus as one more node: each frame goes out at its
// logged time offset from start(), so a capture from the rig can drive the emulated hand or the
// driver's decoders. Lines that do not parse are counted and reported, not fatal.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "drivers/can/can_log.hpp"
#include "drivers/can/emu_bus.hpp"

namespace teleop::can {

class LogReplay final : public EmuNode {
public:
    // Start-up: parse a log file / text. nullptr and a message when nothing usable is in it.
    static std::unique_ptr<LogReplay> load(EmuBus& bus, const std::string& path, std::string* err);
    static std::unique_ptr<LogReplay> from_text(EmuBus& bus, const std::string& text, std::string* err);

    // Only frames logged on this interface ("" = all).
    void only_interface(const std::string& ifname) { ifname_ = ifname; }
    // The first frame goes out at `at`, the rest keep their logged spacing.
    void start(rt::Nanos at) noexcept;

    std::size_t frames() const noexcept { return entries_.size(); }
    std::size_t sent() const noexcept { return sent_; }
    std::size_t skipped_lines() const noexcept { return skipped_; }
    std::size_t error_frames() const noexcept { return error_frames_; }
    const std::string& first_problem() const noexcept { return first_problem_; }

    void on_frame(const Frame&, rt::Nanos) noexcept override {}
    void on_timer(rt::Nanos at) noexcept override;

private:
    explicit LogReplay(EmuBus& bus);
    void schedule() noexcept;

    EmuBus& bus_;
    int port_;
    std::vector<LogEntry> entries_;
    std::string ifname_;
    std::size_t next_ = 0, sent_ = 0, skipped_ = 0, error_frames_ = 0;
    rt::Nanos offset_ = 0;
    std::string first_problem_;
};

}  // namespace teleop::can
