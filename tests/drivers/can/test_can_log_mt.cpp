// The CAN log writer's single-producer/single-consumer ring under two threads (TSan variant too):
// the 1 kHz loop appends while a logger thread flushes; every line that was not counted as dropped
// reaches the file whole and in order.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <unistd.h>

#include "drivers/can/can_log.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/temp_file.hpp"

using namespace teleop;
using namespace teleop::can;

static void producer_and_flusher(void**) {
    test::TempFile file("test_can_log_mt");
    assert_true(file.ok());
    const char* path = file.path();
    const int fd = file.release_fd();
    constexpr int kFrames = 100000;
    std::uint64_t lines = 0, dropped = 0;
    {
        LogWriter w(fd, "can0", 16 * 1024);
        std::atomic<bool> done{false};
        std::thread flusher([&] {
            while (!done.load(std::memory_order_acquire)) w.flush();
            w.flush();
        });
        for (int i = 0; i < kFrames; ++i) {
            Frame f;
            f.id = static_cast<std::uint32_t>(i & 0x7FF);
            f.dlc = 4;
            std::memcpy(f.data, &i, 4);
            w.append(f, static_cast<rt::Nanos>(i) * rt::kMicrosecond);
            // paced like a loop (bursts, then a pause) so most lines get through
            if (i % 100 == 99) std::this_thread::sleep_for(std::chrono::microseconds(50));
        }
        done.store(true, std::memory_order_release);
        flusher.join();
        lines = w.lines();
        dropped = w.dropped();
    }
    assert_int_equal(lines + dropped, kFrames);
    std::ifstream in(path);
    std::string l;
    std::uint64_t n = 0;
    rt::Nanos last = -1;
    while (std::getline(in, l)) {
        LogEntry e;
        assert_int_equal(parse_line(l.data(), l.size(), e), ParseStatus::kOk);
        int i = 0;
        std::memcpy(&i, e.f.data, 4);
        assert_int_equal(e.t, static_cast<rt::Nanos>(i) * rt::kMicrosecond);
        assert_true(e.t > last);
        last = e.t;
        ++n;
    }
    print_message("%llu lines written, %llu dropped\n", static_cast<unsigned long long>(n),
                  static_cast<unsigned long long>(dropped));
    assert_int_equal(n, lines);
    assert_true(n > 0);
}

int main() {
    const struct CMUnitTest tests[] = {cmocka_unit_test(producer_and_flusher)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
