// Start-up: make sure the Falcon runs its firmware (fact sheet §2). A state machine: validate the
// user's file as a TI boot table → open → probe (firmware already running? done) → boot mode
// (FTDI set-up, DTR) → handshake "\nC\r"/"\nD,\r" at 9600 baud with retries → autobaud 'A' →
// download in 62-byte chunks checking every echoed byte → normal mode → verify. A failed
// attempt closes and re-opens the device before the next. Failures name the step, the chunk and
// the byte. Start-up code: allocates, blocks on device deadlines, never on the hot path.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "drivers/falcon/boot_table.hpp"
#include "drivers/falcon/ftdi.hpp"
#include "drivers/usb/device.hpp"

namespace teleop::falcon {

struct LoaderConfig {
    std::string firmware_path;  // the user's copy of Novint's firmware; empty: must already run
    bool always_load = false;   // skip the probe and download anyway
    int attempts = 10;          // download attempts, re-opening the device between them
    int handshake_tries = 100;
    rt::Nanos handshake_timeout = 100 * rt::kMillisecond;  // per try
    rt::Nanos autobaud_timeout = 1 * rt::kSecond;
    rt::Nanos chunk_timeout = 1 * rt::kSecond;             // per 62-byte chunk's echo
    rt::Nanos control_timeout = 1 * rt::kSecond;
    int probe_rounds = 10;
    rt::Nanos probe_timeout = 20 * rt::kMillisecond;       // per round
};

enum class LoadStep : std::uint8_t {
    validate, open, probe, boot_mode, handshake, autobaud, download, normal_mode, verify, done, failed
};
const char* to_string(LoadStep s) noexcept;

struct LoadReport {
    bool ok = false;
    bool downloaded = false;  // false: firmware was already running
    int attempts = 0;         // download attempts made
    LoadStep failed_step = LoadStep::done;
    long chunk = -1;          // 1-based chunk of the failure, if in the download
    long byte = -1;           // 0-based byte within that chunk
    std::string message;      // empty on success
    BootTableInfo image;
};

// Probe at normal mode: sends zero commands and waits for one well-formed reply.
bool probe_firmware(ftdi::Ftdi& ftdi, int rounds, rt::Nanos per_round);

class FirmwareLoader {
public:
    FirmwareLoader(usb::Opener& opener, LoaderConfig cfg);
    // On success `device` is open, in normal mode (1.5 Mbaud, 1 ms latency), firmware running.
    LoadReport run(std::unique_ptr<usb::Device>& device);
    LoadStep state() const noexcept { return state_; }

private:
    LoadStep do_validate();
    LoadStep do_open();
    LoadStep do_probe();
    LoadStep do_boot_mode();
    LoadStep do_handshake();
    LoadStep do_autobaud();
    LoadStep do_download();
    LoadStep do_normal_mode();
    LoadStep do_verify();
    LoadStep attempt_failed(std::string why);
    std::string usb_failure(const char* what, usb::Status s) const;
    rt::Nanos deadline(rt::Nanos span) const { return dev_->now() + span; }

    usb::Opener& opener_;
    LoaderConfig cfg_;
    LoadStep state_ = LoadStep::validate;
    LoadReport report_;
    std::vector<std::uint8_t> image_;
    std::unique_ptr<usb::Device> dev_;
    std::unique_ptr<ftdi::Ftdi> ftdi_;
    bool probed_ = false;
};

}  // namespace teleop::falcon
