#include "ipc/link/wire.hpp"

#include <bit>
#include <cmath>
#include <cstring>

namespace teleop::link {

const char* to_string(Mode m) noexcept {
    switch (m) {
    case Mode::kIdle: return "idle";
    case Mode::kPreContact: return "pre-contact";
    case Mode::kGrasp: return "grasp";
    case Mode::kRelease: return "release";
    }
    return "?";
}

const char* to_string(SlaveState s) noexcept {
    switch (s) {
    case SlaveState::kIdle: return "idle";
    case SlaveState::kFollowing: return "following";
    case SlaveState::kPreContact: return "pre-contact";
    case SlaveState::kGrasping: return "grasping";
    case SlaveState::kHolding: return "holding";
    case SlaveState::kFault: return "fault";
    }
    return "?";
}
namespace {

void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
    p[0] = static_cast<std::uint8_t>(v);
    p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u64(std::uint8_t* p, std::uint64_t v) noexcept {
    for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_i64(std::uint8_t* p, std::int64_t v) noexcept { put_u64(p, static_cast<std::uint64_t>(v)); }
void put_f64(std::uint8_t* p, double v) noexcept { put_u64(p, std::bit_cast<std::uint64_t>(v)); }

std::uint16_t get_u16(const std::uint8_t* p) noexcept {
    return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint64_t get_u64(const std::uint8_t* p) noexcept {
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}
std::int64_t get_i64(const std::uint8_t* p) noexcept { return static_cast<std::int64_t>(get_u64(p)); }
double get_f64(const std::uint8_t* p) noexcept { return std::bit_cast<double>(get_u64(p)); }

bool all_zero(const std::uint8_t* p, std::size_t n) noexcept {
    std::uint8_t acc = 0;
    for (std::size_t i = 0; i < n; ++i) acc |= p[i];
    return acc == 0;
}

// Offsets, as in docs/protocol.md.
constexpr std::size_t kOffMagic = 0, kOffVersion = 2, kOffKind = 3, kOffRole = 4, kOffFlags = 5,
                      kOffReserved = 6, kOffSession = 8, kOffSeq = 16, kOffSendTime = 24,
                      kOffEchoSeq = 32, kOffEchoTime = 40, kOffEchoHold = 48;

void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
    for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
    return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
           static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

// The lineage's stamps at payload offset `off` (docs/protocol.md): grip, command, then (report
// only) the slave's three durations.
constexpr std::size_t kOffCommandLineage = 48, kOffReportLineage = 80;

void encode_lineage(const Lineage& l, bool durations, std::uint8_t* p) noexcept {
    put_i64(p, l.grip);
    put_i64(p + 8, l.command);
    if (!durations) return;
    put_u32(p + 16, l.slave_control_ns);
    put_u32(p + 20, l.can_ns);
    put_u32(p + 24, l.slave_report_ns);
}

// No lineage is all zero; a lineage's command was sent at or after its grip sample.
bool decode_lineage(const std::uint8_t* p, bool durations, Lineage* l) noexcept {
    l->grip = get_i64(p);
    l->command = get_i64(p + 8);
    if (durations) {
        l->slave_control_ns = get_u32(p + 16);
        l->can_ns = get_u32(p + 20);
        l->slave_report_ns = get_u32(p + 24);
    }
    if (l->grip == 0)
        return l->command == 0 && l->slave_control_ns == 0 && l->can_ns == 0 && l->slave_report_ns == 0;
    return l->command >= l->grip;
}

void encode_command(const MasterCommand& c, std::uint8_t* p) noexcept {
    p[0] = static_cast<std::uint8_t>(c.mode);
    p[1] = c.select;
    p[2] = static_cast<std::uint8_t>(c.command);
    for (int i = 0; i < kAxes; ++i) put_f64(p + 8 + 8 * i, c.finger[i]);
    put_f64(p + 40, c.k_p);
    encode_lineage(c.lineage, false, p + kOffCommandLineage);
}

void encode_report(const SlaveReport& r, std::uint8_t* p) noexcept {
    p[0] = static_cast<std::uint8_t>(r.state);
    p[1] = r.contact;
    for (int i = 0; i < kFingers; ++i) put_f64(p + 8 + 8 * i, r.force[i]);
    for (int i = 0; i < kAxes; ++i) put_f64(p + 32 + 8 * i, r.angle[i]);
    put_f64(p + 64, r.k_s);
    put_f64(p + 72, r.k_s_rel_std);
    encode_lineage(r.lineage, true, p + kOffReportLineage);
}

bool decode_command(const std::uint8_t* p, MasterCommand* c) noexcept {
    if (p[0] > static_cast<std::uint8_t>(Mode::kRelease)) return false;
    if ((p[1] & ~kSelectMask) != 0) return false;
    if (p[2] > static_cast<std::uint8_t>(CommandKind::kTargets)) return false;
    if (!all_zero(p + 3, 5) || !all_zero(p + kOffCommandLineage + 16, kPayloadSize - kOffCommandLineage - 16)) return false;
    if (!decode_lineage(p + kOffCommandLineage, false, &c->lineage)) return false;
    c->mode = static_cast<Mode>(p[0]);
    c->select = p[1];
    c->command = static_cast<CommandKind>(p[2]);
    for (int i = 0; i < kAxes; ++i) {
        c->finger[i] = get_f64(p + 8 + 8 * i);
        if (!std::isfinite(c->finger[i])) return false;
    }
    c->k_p = get_f64(p + 40);
    return std::isfinite(c->k_p) && c->k_p >= 0.0;
}

bool decode_report(const std::uint8_t* p, SlaveReport* r) noexcept {
    if (p[0] > static_cast<std::uint8_t>(SlaveState::kFault)) return false;
    if ((p[1] & ~kContactMask) != 0) return false;
    if (!all_zero(p + 2, 6) || !all_zero(p + kOffReportLineage + 28, kPayloadSize - kOffReportLineage - 28)) return false;
    if (!decode_lineage(p + kOffReportLineage, true, &r->lineage)) return false;
    r->state = static_cast<SlaveState>(p[0]);
    r->contact = p[1];
    for (int i = 0; i < kFingers; ++i) {
        r->force[i] = get_f64(p + 8 + 8 * i);
        if (!std::isfinite(r->force[i])) return false;
    }
    for (int i = 0; i < kAxes; ++i) {
        r->angle[i] = get_f64(p + 32 + 8 * i);
        if (!std::isfinite(r->angle[i])) return false;
    }
    r->k_s = get_f64(p + 64);
    r->k_s_rel_std = get_f64(p + 72);
    return std::isfinite(r->k_s) && r->k_s >= 0.0 && std::isfinite(r->k_s_rel_std) && r->k_s_rel_std >= 0.0;
}

}  // namespace

void encode(const Packet& pk, Bytes& out) noexcept {
    std::memset(out.data(), 0, out.size());
    std::uint8_t* p = out.data();
    const Header& h = pk.header;
    put_u16(p + kOffMagic, kMagic);
    p[kOffVersion] = kVersion;
    p[kOffKind] = static_cast<std::uint8_t>(h.kind);
    p[kOffRole] = static_cast<std::uint8_t>(h.role);
    put_u64(p + kOffSession, h.session);
    put_u64(p + kOffSeq, h.seq);
    put_i64(p + kOffSendTime, h.send_time);
    put_u64(p + kOffEchoSeq, h.echo_seq);
    put_i64(p + kOffEchoTime, h.echo_time);
    put_i64(p + kOffEchoHold, h.echo_hold);
    std::uint8_t* body = p + kHeaderSize;
    switch (h.kind) {
    case Kind::kHello:
        std::memcpy(body, pk.hello.initiator.data(), kNonceSize);
        break;
    case Kind::kHelloAck:
        std::memcpy(body, pk.ack.initiator.data(), kNonceSize);
        std::memcpy(body + kNonceSize, pk.ack.responder.data(), kNonceSize);
        break;
    case Kind::kData:
        if (h.role == Role::kMaster) encode_command(pk.command, body);
        else encode_report(pk.report, body);
        break;
    }
}

DecodeStatus check_header(const std::uint8_t* p, std::size_t len) noexcept {
    if (len != kPacketSize) return DecodeStatus::kMalformed;
    if (get_u16(p + kOffMagic) != kMagic) return DecodeStatus::kMalformed;
    if (p[kOffVersion] != kVersion) return DecodeStatus::kWrongVersion;
    const std::uint8_t kind = p[kOffKind], role = p[kOffRole];
    if (kind < 1 || kind > 3 || role < 1 || role > 2) return DecodeStatus::kMalformed;
    if (p[kOffFlags] != 0 || p[kOffReserved] != 0 || p[kOffReserved + 1] != 0)
        return DecodeStatus::kMalformed;
    return DecodeStatus::kOk;
}

DecodeStatus decode(const std::uint8_t* p, std::size_t len, Packet* out) noexcept {
    const DecodeStatus s = check_header(p, len);
    if (s != DecodeStatus::kOk) return s;
    Header& h = out->header;
    h.kind = static_cast<Kind>(p[kOffKind]);
    h.role = static_cast<Role>(p[kOffRole]);
    h.session = get_u64(p + kOffSession);
    h.seq = get_u64(p + kOffSeq);
    h.send_time = get_i64(p + kOffSendTime);
    h.echo_seq = get_u64(p + kOffEchoSeq);
    h.echo_time = get_i64(p + kOffEchoTime);
    h.echo_hold = get_i64(p + kOffEchoHold);
    if (h.echo_hold < 0) return DecodeStatus::kMalformed;
    const std::uint8_t* body = p + kHeaderSize;
    switch (h.kind) {
    case Kind::kHello:
        if (h.session != 0 || !all_zero(body + kNonceSize, kPayloadSize - kNonceSize))
            return DecodeStatus::kMalformed;
        std::memcpy(out->hello.initiator.data(), body, kNonceSize);
        return DecodeStatus::kOk;
    case Kind::kHelloAck:
        if (h.session != 0 || !all_zero(body + 2 * kNonceSize, kPayloadSize - 2 * kNonceSize))
            return DecodeStatus::kMalformed;
        std::memcpy(out->ack.initiator.data(), body, kNonceSize);
        std::memcpy(out->ack.responder.data(), body + kNonceSize, kNonceSize);
        return DecodeStatus::kOk;
    case Kind::kData:
        if (h.session == 0 || h.seq == 0) return DecodeStatus::kMalformed;
        if (h.role == Role::kMaster)
            return decode_command(body, &out->command) ? DecodeStatus::kOk : DecodeStatus::kMalformed;
        return decode_report(body, &out->report) ? DecodeStatus::kOk : DecodeStatus::kMalformed;
    }
    return DecodeStatus::kMalformed;
}

}  // namespace teleop::link
