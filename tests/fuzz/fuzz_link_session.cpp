// The link's receive path behind the MAC, structure-aware (mavlink's "assembled message" harness):
// the harness plays the master against a real slave Endpoint. It handshakes with the test key
// (hello under the handshake key, the slave's ack read back, the session key derived as the
// master would), then sends a fuzzed script of datagrams: packets assembled from fuzzed header
// fields and payload bytes and *signed* with the session (or handshake) key, so the checks after
// the tag (payload enums, reserved bytes, NaN, ranges) and the replay window are reached; signed
// packets with one byte changed after signing; raw bytes; replays of earlier datagrams; new
// hellos; datagrams from another address; and 1 ms cycles of the slave. Asserted after every
// cycle (a reference model of "nothing stale, out of order or forged is applied"): a command the
// slave applies is exactly one the harness signed under the live session, with that seq, and the
// applied seq only ever grows within a session.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstring>
#include <map>
#include <vector>

#include "ipc/link/auth.hpp"
#include "ipc/link/endpoint.hpp"
#include "ipc/link/wire.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop;
using namespace teleop::link;

namespace {

constexpr PeerAddr kMaster{0x0A000001, 5001};
constexpr PeerAddr kOther{0x0A000009, 5001};

class Wire final : public Datagram {
public:
    IoStatus send(const std::uint8_t* d, std::size_t n) noexcept override {
        last.assign(d, d + n);
        ++sent;
        return IoStatus::kOk;
    }
    IoStatus recv(std::uint8_t* buf, std::size_t cap, std::size_t* len, PeerAddr* from) noexcept override {
        if (next >= inbox.size()) return IoStatus::kEmpty;
        const auto& [bytes, src] = inbox[next++];
        *len = bytes.size();
        if (!bytes.empty()) std::memcpy(buf, bytes.data(), bytes.size() < cap ? bytes.size() : cap);
        *from = src;
        return IoStatus::kOk;
    }
    void push(const std::uint8_t* d, std::size_t n, PeerAddr from) {
        inbox.emplace_back(n ? std::vector<std::uint8_t>(d, d + n) : std::vector<std::uint8_t>{}, from);
    }
    std::vector<std::pair<std::vector<std::uint8_t>, PeerAddr>> inbox;
    std::size_t next = 0;
    std::vector<std::uint8_t> last;
    std::uint64_t sent = 0;
};

Key test_key() {
    std::array<std::uint8_t, kKeySize> raw{};
    raw.fill(0x5A);
    return Key(raw);
}

struct Session {
    std::uint64_t id = 0;
    Mac mac;
    // seq -> every command the harness signed under it: one seq can be signed twice (a fuzzed byte
    // may be the seq's), and the slave applies whichever copy it takes first, refusing the other
    std::map<std::uint64_t, std::vector<MasterCommand>> signed_commands;
};

bool same_command(const MasterCommand& a, const MasterCommand& b) {
    if (a.mode != b.mode || a.select != b.select || a.command != b.command) return false;
    for (std::size_t i = 0; i < a.finger.size(); ++i)
        if (std::memcmp(&a.finger[i], &b.finger[i], sizeof(double)) != 0) return false;
    return std::memcmp(&a.k_p, &b.k_p, sizeof(double)) == 0 && a.lineage == b.lineage;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider in(data, size);
    const Key psk = test_key();
    const Mac handshake(derive_handshake_key(psk));
    EndpointConfig cfg;
    cfg.role = Role::kSlave;
    cfg.peer = kMaster;
    cfg.lost_after = in.ConsumeIntegralInRange<std::uint32_t>(2, 40);
    cfg.replay_window = in.ConsumeIntegralInRange<std::uint32_t>(1, ReplayWindow::kMaxSize);
    Wire wire;
    Endpoint slave(cfg, psk, wire, NonceSource(7));
    rt::Nanos now = rt::kSecond;
    NonceSource my_nonces(11);
    std::map<std::uint64_t, Session> sessions;  // by id: every handshake the slave answered
    std::uint64_t hello_seq = 0, applied_session = 0, applied_seq = 0;
    std::vector<std::vector<std::uint8_t>> history;

    auto hello = [&]() {
        Packet p;
        p.header.kind = Kind::kHello;
        p.header.role = Role::kMaster;
        p.header.seq = ++hello_seq;
        p.header.send_time = now;
        p.hello.initiator = my_nonces.next();
        Bytes b{};
        encode(p, b);
        handshake.sign(b);
        wire.push(b.data(), b.size(), kMaster);
        const std::uint64_t before = wire.sent;
        (void)slave.poll(now += rt::kMillisecond);
        if (wire.sent == before || wire.last.size() != kPacketSize) return;
        Packet ack;
        if (decode(wire.last.data(), wire.last.size(), &ack) != DecodeStatus::kOk || ack.header.kind != Kind::kHelloAck) return;
        Key sk;
        std::uint64_t sid = 0;
        derive_session(psk, p.hello.initiator, ack.ack.responder, &sk, &sid);
        sessions[sid].id = sid;
        sessions[sid].mac = Mac(sk);
    };
    auto cycle = [&]() {
        const SafetyDecision& d = slave.poll(now += rt::kMillisecond);
        (void)d;
        if (slave.fresh()) {
            const std::uint64_t sid = slave.session_id();
            const auto s = sessions.find(sid);
            FUZZ_REQUIRE(s != sessions.end());                       // a session the harness proved
            const auto c = s->second.signed_commands.find(slave.peer_seq());
            FUZZ_REQUIRE(c != s->second.signed_commands.end());      // a seq the harness signed
            bool signed_it = false;  // exactly one of the commands signed under that seq
            for (const MasterCommand& m : c->second) signed_it = signed_it || same_command(m, slave.command());
            FUZZ_REQUIRE(signed_it);
            if (sid == applied_session) FUZZ_REQUIRE(slave.peer_seq() > applied_seq);  // in order
            applied_session = sid;
            applied_seq = slave.peer_seq();
        }
        slave.send(now, SlaveReport{});
    };

    hello();
    while (in.remaining_bytes() > 0) {
        switch (in.ConsumeIntegralInRange<int>(0, 9)) {
            case 0: case 1: case 2: {  // an assembled packet, signed
                Packet p;
                p.header.kind = in.ConsumeIntegralInRange<int>(0, 7) == 0 ? static_cast<Kind>(in.ConsumeIntegralInRange<int>(1, 3)) : Kind::kData;
                p.header.role = in.ConsumeIntegralInRange<int>(0, 15) == 0 ? Role::kSlave : Role::kMaster;
                Session* s = nullptr;
                if (!sessions.empty()) {
                    auto it = sessions.begin();
                    std::advance(it, in.ConsumeIntegralInRange<std::size_t>(0, sessions.size() - 1));
                    s = &it->second;
                }
                p.header.session = s && in.ConsumeIntegralInRange<int>(0, 15) != 0 ? s->id : in.ConsumeIntegral<std::uint64_t>();
                const std::uint64_t base = s ? (s->signed_commands.empty() ? 0 : s->signed_commands.rbegin()->first) : 0;
                p.header.seq = in.ConsumeBool() ? base + in.ConsumeIntegralInRange<std::uint64_t>(0, 3)
                                                : base + static_cast<std::uint64_t>(in.ConsumeIntegralInRange<std::int64_t>(-1100, 400));
                p.header.send_time = in.ConsumeBool() ? now : in.ConsumeIntegral<std::int64_t>();
                p.header.echo_seq = in.ConsumeIntegral<std::uint8_t>();
                p.header.echo_time = in.ConsumeBool() ? now - 500'000 : in.ConsumeIntegral<std::int64_t>();
                p.header.echo_hold = in.ConsumeBool() ? 100'000 : in.ConsumeIntegral<std::int64_t>();
                p.command.mode = static_cast<Mode>(in.ConsumeIntegralInRange<int>(0, 4));
                p.command.select = in.ConsumeIntegral<std::uint8_t>() & (in.ConsumeBool() ? 0xFF : kSelectMask);
                p.command.command = static_cast<CommandKind>(in.ConsumeIntegralInRange<int>(0, 2));
                for (double& f : p.command.finger) f = in.ConsumeFloatingPoint<double>();
                p.command.k_p = in.ConsumeFloatingPoint<double>();
                if (in.ConsumeBool()) {  // the haptic lineage: mostly well formed (command at or after grip)
                    p.command.lineage.grip = in.ConsumeIntegralInRange<std::int64_t>(-(1LL << 62), 1LL << 62);
                    p.command.lineage.command = in.ConsumeBool() ? p.command.lineage.grip + in.ConsumeIntegralInRange<std::int64_t>(0, 2'000'000)
                                                                 : in.ConsumeIntegral<std::int64_t>();
                }
                Bytes b{};
                encode(p, b);
                if (in.ConsumeIntegralInRange<int>(0, 7) == 0) {  // fuzzed payload/reserved bytes
                    const std::size_t at = in.ConsumeIntegralInRange<std::size_t>(2, kSignedSize - 1);
                    b[at] = in.ConsumeIntegral<std::uint8_t>();
                }
                const bool data_packet = p.header.kind == Kind::kData;
                if (data_packet && s && p.header.session == s->id) s->mac.sign(b);
                else handshake.sign(b);
                const bool tamper = in.ConsumeIntegralInRange<int>(0, 7) == 0;
                if (tamper) b[in.ConsumeIntegralInRange<std::size_t>(0, kPacketSize - 1)] ^= in.ConsumeIntegralInRange<std::uint8_t>(1, 255);
                Packet back;
                if (!tamper && data_packet && s && p.header.session == s->id &&
                    decode(b.data(), b.size(), &back) == DecodeStatus::kOk && back.header.kind == Kind::kData)
                    s->signed_commands[back.header.seq].push_back(back.command);  // as decoded: a fuzzed byte may be the seq's
                wire.push(b.data(), b.size(), in.ConsumeIntegralInRange<int>(0, 31) == 0 ? kOther : kMaster);
                history.emplace_back(b.begin(), b.end());
                break;
            }
            case 3: {  // raw bytes (the MAC itself, lengths, headers)
                const std::vector<std::uint8_t> raw = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 200));
                wire.push(raw.data(), raw.size(), kMaster);
                break;
            }
            case 4:  // a replay of an earlier datagram
                if (!history.empty()) {
                    const auto& h = history[in.ConsumeIntegralInRange<std::size_t>(0, history.size() - 1)];
                    wire.push(h.data(), h.size(), kMaster);
                }
                break;
            case 5: hello(); break;
            case 6: now += in.ConsumeIntegralInRange<rt::Nanos>(0, 100) * rt::kMillisecond; break;  // a frozen box
            default: cycle(); break;
        }
        if (wire.inbox.size() > 256) cycle();
    }
    cycle();
    return 0;
}
