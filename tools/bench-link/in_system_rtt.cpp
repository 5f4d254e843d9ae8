#include "tools/bench-link/in_system_rtt.hpp"

#include <ctime>
#include <string>
#include <thread>

#include "ipc/link/endpoint.hpp"
#include "ipc/link/udp.hpp"

namespace teleop::bench {

namespace {

rt::Nanos mono_ns() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<rt::Nanos>(t.tv_sec) * rt::kSecond + t.tv_nsec;
}

void sleep_until(rt::Nanos t) {
    timespec ts{static_cast<time_t>(t / rt::kSecond), static_cast<long>(t % rt::kSecond)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {}
}

// One box's link loop: poll, then send, every 1 ms from `start` (+ phase).
template <class Msg>
void loop(link::Endpoint& e, rt::Nanos start, int cycles, std::vector<double>* rtt_us) {
    Msg msg{};
    std::uint64_t seen = 0;
    for (int i = 0; i < cycles; ++i) {
        const rt::Nanos now = start + static_cast<rt::Nanos>(i) * rt::kMillisecond;
        sleep_until(now);
        e.poll(now);
        e.send(now, msg);
        const link::RttStats& r = e.supervision().rtt();
        if (rtt_us != nullptr && r.count() > seen && e.established()) rtt_us->push_back(1e-3 * static_cast<double>(r.last()));
        seen = r.count();
    }
}

}  // namespace

bool in_system_rtt(const link::Key& key, int cycles, std::vector<double>* master_us, std::string* error) {
    link::UdpDatagram mu, su;
    if (!mu.open({0x7F000001, 0}, {}, error) || !su.open({0x7F000001, 0}, {}, error)) return false;
    mu.set_peer(su.local());
    su.set_peer(mu.local());
    link::EndpointConfig c;
    c.role = link::Role::kMaster;
    c.peer = su.local();
    link::Endpoint master(c, key, mu, link::NonceSource(1));
    c.role = link::Role::kSlave;
    c.peer = mu.local();
    link::Endpoint slave(c, key, su, link::NonceSource(2));
    master_us->clear();
    master_us->reserve(static_cast<std::size_t>(cycles));
    // the boxes' clocks are not in phase: the slave's loop runs 0.4 ms after the master's
    const rt::Nanos start = mono_ns() + 10 * rt::kMillisecond;
    std::thread s([&] { loop<link::SlaveReport>(slave, start + 400 * rt::kMicrosecond, cycles, nullptr); });
    loop<link::MasterCommand>(master, start, cycles, master_us);
    s.join();
    if (!master.established() || master_us->size() < static_cast<std::size_t>(cycles / 2)) {
        *error = "in-system RTT: the session did not stay up (" + std::to_string(master_us->size()) + " samples)";
        return false;
    }
    return true;
}

}  // namespace teleop::bench
