// What each box does with the experimenter's commands (docs/commands.md). The master owns the
// pre-contact, the mapping and k_p; the slave box only hosts the emulated world, which owns the
// object placed in the hand. Each box refuses what it does not own ("not this box"), and the
// slave on the rig, with no world, refuses "object" ("no emulated world"). Both stop on "stop",
// through teleopd's safe stop (the SIGTERM path), and answer "status" with their state.
//
// Handlers run on the thread of the loop they command (app::CommandedLoop), just before its tick.
#pragma once

#include <atomic>

#include "ipc/command_drain.hpp"
#include "rt/app/master_control.hpp"
#include "rt/app/object_world.hpp"

namespace teleop::app {

// Shared by both boxes: stop, and the refusal of what a box does not know.
class BoxCommands : public ipc::CommandHandler {
public:
    // For teleopd's main thread: a "stop" was accepted.
    bool stop_requested() const noexcept { return stop_.load(std::memory_order_relaxed); }

protected:
    // stop and status: accepted; unknown kinds: refused; others: `none` (the box decides).
    ipc::command::Reason common(const ipc::command::CommandRecord& r) noexcept;
    static constexpr auto kUndecided = static_cast<ipc::command::Reason>(255);

private:
    std::atomic<bool> stop_{false};
};

class MasterCommands final : public BoxCommands {
public:
    MasterCommands(MasterControl& control, const control::MappingConfig& mapping) noexcept
        : control_(control), mapping_(mapping) {}
    ipc::command::Reason handle(const ipc::command::CommandRecord& r, ipc::CommandState& state) noexcept override;

private:
    ipc::command::Reason apply(const ipc::command::CommandRecord& r) noexcept;
    MasterControl& control_;
    control::MappingConfig mapping_;
};

class SlaveCommands final : public BoxCommands {
public:
    explicit SlaveCommands(ObjectWorld* world) noexcept : world_(world) {}  // nullptr on the rig
    ipc::command::Reason handle(const ipc::command::CommandRecord& r, ipc::CommandState& state) noexcept override;

private:
    ObjectWorld* world_;
};

}  // namespace teleop::app
