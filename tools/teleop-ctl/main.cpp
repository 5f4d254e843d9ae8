// teleop-ctl: the experimenter's command-line client of a running teleopd box (docs/commands.md).
// It takes the box's command channel (one writer at a time), publishes one command, and waits,
// bounded, for the box's acknowledgement in its telemetry, which it prints.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "control/precontact.hpp"
#include "ipc/command_ring.hpp"
#include "ipc/telemetry_reader.hpp"
#include "rt/config/config.hpp"

using namespace teleop;
using ipc::command::CommandAck;
using ipc::command::Kind;
using ipc::command::Reason;

namespace {

// One home for these: docs/commands.md lists them.
enum Exit : int {
    kOk = 0,          // the box accepted the command
    kRefused = 1,     // the box refused it (the reason is printed)
    kBusy = 2,        // another writer holds the channel, or the ring is full
    kNoBox = 3,       // no teleopd of that name, it died, or it did not answer in time
    kBadSegment = 4,  // another layout version, a damaged segment, or no permission
    kUsage = 64,      // bad command line (EX_USAGE)
};

struct Args {
    std::string segment = "master";
    double timeout_s = 2.0;
    Kind kind = Kind::none;
    double value = 0.0;
    std::string object;
};

int usage(const char* why) {
    if (why) std::fprintf(stderr, "teleop-ctl: %s\n", why);
    std::fprintf(why ? stderr : stdout,
                 "usage: teleop-ctl [--segment NAME] [--timeout S] COMMAND\n"
                 "commands:\n"
                 "  precontact                  start a pre-contact (master)\n"
                 "  mapping constant|variable   the motion mapping (master)\n"
                 "  kp DEG_PER_M                k_p of the constant mapping, within the config's range (master)\n"
                 "  object NAME                 the object the emulated world places next (slave, emulated hand)\n"
                 "  stop                        stop the box safely, as SIGTERM does\n"
                 "  status                      the box's mapping, k_p, pre-contact or objects, command counts\n"
                 "options:\n"
                 "  --segment NAME  the box's telemetry name (telemetry.name; default: master)\n"
                 "  --timeout S     wait at most S seconds for the acknowledgement (default 2)\n"
                 "  --help, --version\n"
                 "exit: 0 accepted, 1 refused, 2 channel busy or full, 3 no box or no answer, 4 bad segment, 64 usage\n");
    return why ? kUsage : kOk;
}

bool number(const char* s, double* out) {
    char* end = nullptr;
    *out = std::strtod(s, &end);
    return end != s && *end == '\0' && std::isfinite(*out);
}

// false: *why says what is wrong (nullptr for --help, "" for --version).
bool parse(int argc, char** argv, Args* a, const char** why) {
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; ++i) {
        const std::string o = argv[i];
        if (o == "--help" || o == "-h") { *why = nullptr; return false; }
        if (o == "--version") { *why = ""; return false; }
        if (i + 1 >= argc) { *why = "option needs a value (see --help)"; return false; }
        if (o == "--segment") a->segment = argv[++i];
        else if (o == "--timeout") {
            if (!number(argv[++i], &a->timeout_s) || !(a->timeout_s > 0 && a->timeout_s <= 60)) { *why = "--timeout needs seconds in (0, 60]"; return false; }
        } else { *why = "unknown option (see --help)"; return false; }
    }
    if (i >= argc) { *why = "no command (see --help)"; return false; }
    const std::string c = argv[i++];
    static std::string message;  // *why outlives this call
    if (c != "precontact" && c != "stop" && c != "status" && c != "mapping" && c != "kp" && c != "object") {
        message = "unknown command '" + c + "' (see --help)";
        *why = message.c_str();
        return false;
    }
    const bool one_arg = c == "mapping" || c == "kp" || c == "object";
    if (argc - i != (one_arg ? 1 : 0)) {
        message = c + (one_arg ? " takes exactly one argument (see --help)" : " takes no argument (see --help)");
        *why = message.c_str();
        return false;
    }
    const char* arg = one_arg ? argv[i] : nullptr;
    if (c == "precontact") a->kind = Kind::precontact;
    else if (c == "stop") a->kind = Kind::stop;
    else if (c == "status") a->kind = Kind::status;
    else if (c == "mapping") {
        a->kind = Kind::mapping;
        if (std::strcmp(arg, "constant") == 0) a->value = ipc::command::kMappingConstant;
        else if (std::strcmp(arg, "variable") == 0) a->value = ipc::command::kMappingVariable;
        else { *why = "mapping is constant or variable"; return false; }
    } else if (c == "kp") {
        a->kind = Kind::kp;
        if (!number(arg, &a->value)) { *why = "kp needs a number of deg/m, e.g. kp 440"; return false; }
    } else if (c == "object") {
        a->kind = Kind::object;
        a->object = arg;
        if (a->object.empty() || a->object.size() >= ipc::command::kObjectNameBytes) { *why = "object needs a name of 1..31 characters"; return false; }
    } else {
        *why = "unknown command (see --help)";
        return false;
    }
    return true;
}

// The world's objects by id: the 1-based position in the slave's objects file (emulation.objects_file).
std::string object_name(std::uint8_t id) { return id == 0 ? "none" : "#" + std::to_string(id); }

std::string what(const Args& a) {
    char buf[96];
    if (a.kind == Kind::kp) std::snprintf(buf, sizeof buf, "kp %g deg/m", a.value);
    else if (a.kind == Kind::mapping) std::snprintf(buf, sizeof buf, "mapping %s", a.value == ipc::command::kMappingVariable ? "variable" : "constant");
    else if (a.kind == Kind::object) std::snprintf(buf, sizeof buf, "object %s", a.object.c_str());
    else std::snprintf(buf, sizeof buf, "%s", ipc::kind_name(a.kind));
    return buf;
}

// The reason, said for this command.
std::string why_refused(const Args& a, const CommandAck& ack) {
    const auto r = static_cast<Reason>(ack.reason);
    const bool master = ack.box == ipc::command::kBoxMaster;
    char buf[256];
    switch (r) {
        case Reason::out_of_range:
            std::snprintf(buf, sizeof buf, "k_p must be within the config's [%g, %g] deg/m", ack.kp_min_deg_per_m, ack.kp_max_deg_per_m);
            return buf;
        case Reason::wrong_state:
            if (a.kind == Kind::kp) return "the variable mapping sets k_p from K_s: send `mapping constant` first";
            if (ack.precontact == static_cast<std::uint8_t>(control::PreContactState::approach) ||
                ack.precontact == static_cast<std::uint8_t>(control::PreContactState::contact) ||
                ack.precontact == static_cast<std::uint8_t>(control::PreContactState::release))
                return std::string("a pre-contact is already running (state ") +
                       control::to_string(static_cast<control::PreContactState>(ack.precontact)) + ")";
            return "the link to the slave is not up";
        case Reason::not_this_box:
            return master ? "objects are the slave box's emulated world: use the slave's --segment"
                          : "this is the slave box: use the master's --segment";
        case Reason::no_world: return "this slave drives a real hand: the objects are placed by hand";
        case Reason::unknown_object: return "the emulated world has no object '" + a.object + "' (names as in emulation.objects, docs/config.md)";
        case Reason::unknown_kind: return "this teleopd does not know the command";
        case Reason::malformed: return "the record arrived damaged; send it again";
        case Reason::accepted: break;
    }
    return "";
}

void print_state(const CommandAck& ack) {
    if (ack.box == ipc::command::kBoxMaster) {
        std::printf("  %s mapping, k_p target %g deg/m (range %g..%g), pre-contact %s\n",
                    ack.variable_mapping ? "variable" : "constant", ack.k_p_deg_per_m, ack.kp_min_deg_per_m,
                    ack.kp_max_deg_per_m, control::to_string(static_cast<control::PreContactState>(ack.precontact)));
    } else {
        std::printf("  object in the hand %s, placed next %s (ids: positions in emulation.objects_file)\n",
                    object_name(ack.placed_object).c_str(),
                    ack.next_object ? object_name(ack.next_object).c_str() : "(the trial list's)");
    }
    std::printf("  commands: %llu accepted, %llu refused (%llu malformed)\n", static_cast<unsigned long long>(ack.accepted),
                static_cast<unsigned long long>(ack.refused), static_cast<unsigned long long>(ack.malformed));
}

int fail(int code, const std::string& message) {
    std::fprintf(stderr, "teleop-ctl: %s\n", message.c_str());
    return code;
}

}  // namespace

int main(int argc, char** argv) {
    Args a;
    const char* why = nullptr;
    if (!parse(argc, argv, &a, &why)) {
        if (why != nullptr && *why == '\0') {
            std::printf("teleop-ctl, command segment layout version %u\n", ipc::command::kVersion);
            return kOk;
        }
        return usage(why);
    }
    // The cursor first, so the acknowledgement cannot slip past before we look.
    auto telemetry = ipc::SegmentReader::open(a.segment);
    if (!telemetry) return fail(kNoBox, telemetry.error());
    auto acks = telemetry.value().cursor("command");
    if (!acks) return fail(kBadSegment, acks.error() + ": is this teleopd older than the command channel?");
    if (acks.value().spec().sample_bytes != sizeof(CommandAck))
        return fail(kBadSegment, "the \"command\" channel of " + telemetry.value().info().path + " has samples of " +
                                     std::to_string(acks.value().spec().sample_bytes) + " bytes, this tool expects " +
                                     std::to_string(sizeof(CommandAck)));

    ipc::CommandWriter::OpenError open_error{};
    auto writer = ipc::CommandWriter::open(a.segment, &open_error);
    if (!writer) {
        using E = ipc::CommandWriter::OpenError;
        const int code = open_error == E::busy ? kBusy : open_error == E::missing || open_error == E::stale ? kNoBox : kBadSegment;
        return fail(code, writer.error());
    }
    auto seq = writer.value().submit(a.kind, a.value, a.object);
    if (!seq) return fail(kBusy, seq.error());

    timespec t0{};
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        CommandAck ack{};
        while (acks.value().next(&ack) == ipc::ChannelCursor::Poll::sample) {
            if (ack.seq != seq.value()) continue;
            const char* box = ack.box == ipc::command::kBoxMaster ? "master" : "slave";
            if (ack.reason != static_cast<std::uint8_t>(Reason::accepted)) {
                return fail(kRefused, a.segment + " (" + box + ") " + ipc::reason_text(static_cast<Reason>(ack.reason)) +
                                          ": " + what(a) + " (command " + std::to_string(ack.seq) + "): " + why_refused(a, ack));
            }
            std::printf("teleop-ctl: %s (%s) accepted %s (command %llu)\n", a.segment.c_str(), box, what(a).c_str(),
                        static_cast<unsigned long long>(ack.seq));
            print_state(ack);
            return kOk;
        }
        timespec now{};
        clock_gettime(CLOCK_MONOTONIC, &now);
        if (static_cast<double>(now.tv_sec - t0.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec - t0.tv_nsec) > a.timeout_s) {
            return fail(kNoBox, "no acknowledgement of command " + std::to_string(seq.value()) + " from " + a.segment + " within " +
                                    std::to_string(a.timeout_s).substr(0, 4) + " s: is its control loop running? (" +
                                    std::to_string(writer.value().pending()) + " commands still queued)");
        }
        const timespec poll{0, 2'000'000};  // a tool's wait, not a loop's: the box answers within a tick
        nanosleep(&poll, nullptr);
    }
}
