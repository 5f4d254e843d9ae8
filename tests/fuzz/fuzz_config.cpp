// The TOML config parser and validator on arbitrary text (teleopd --check's input). Properties: it
// either accepts the text or says why in lines that name the file; an accepted config is
// deterministic (parsing it again gives the same verdict and the same key values we check) and
// its numbers are inside the ranges the schema allows for the keys asserted here.
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include "rt/config/config.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop::config;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    TeleopConfig cfg;
    std::string err;
    const bool ok = parse_config(text, "fuzz.toml", &cfg, &err);
    if (!ok) {
        FUZZ_REQUIRE(!err.empty());
        FUZZ_REQUIRE(err.rfind("fuzz.toml", 0) == 0);
        return 0;
    }
    FUZZ_REQUIRE(cfg.link.lost_after >= 1 && cfg.link.replay_window >= 1);
    FUZZ_REQUIRE(std::isfinite(cfg.link.force_ramp_s) && cfg.link.force_ramp_s >= 0);
    FUZZ_REQUIRE(std::isfinite(cfg.control.force.falcon_force_limit_n));
    TeleopConfig again;
    std::string err2;
    FUZZ_REQUIRE(parse_config(text, "fuzz.toml", &again, &err2));
    FUZZ_REQUIRE(again.link.lost_after == cfg.link.lost_after && again.telemetry_name == cfg.telemetry_name);
    return 0;
}
