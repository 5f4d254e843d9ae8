#include "drivers/can/bus.hpp"

namespace teleop::can {

const char* describe(BusState s) noexcept {
    switch (s) {
        case BusState::kActive: return "CAN bus active";
        case BusState::kErrorWarning:
            return "CAN controller in error-warning state (error counter >= 96): check termination "
                   "and cabling";
        case BusState::kErrorPassive:
            return "CAN controller error-passive (error counter >= 128): frames are not being "
                   "acknowledged; check the hand's power, the termination switch and the cable";
        case BusState::kBusOff:
            return "CAN controller is bus-off: it stopped transmitting after too many errors; check "
                   "the termination switch, cabling and hand power, then restart the interface "
                   "(ip link set canX type can restart-ms 100)";
        case BusState::kRestarted:
            return "CAN controller restarted after bus-off; frames flow again";
        case BusState::kDown:
            return "CAN interface is down or gone: bring it up at 1 Mbit/s (ip link set canX up type "
                   "can bitrate 1000000)";
    }
    return "unknown CAN bus state";
}

const char* to_string(TxStatus s) noexcept {
    switch (s) {
        case TxStatus::kOk: return "ok";
        case TxStatus::kQueueFull: return "transmit queue full";
        case TxStatus::kBusOff: return "bus-off";
        case TxStatus::kDown: return "interface down";
        case TxStatus::kError: return "transmit error";
    }
    return "?";
}

const char* to_string(RxStatus s) noexcept {
    switch (s) {
        case RxStatus::kFrame: return "frame";
        case RxStatus::kTimeout: return "timeout";
        case RxStatus::kBusOff: return "bus-off";
        case RxStatus::kDown: return "interface down";
        case RxStatus::kError: return "receive error";
    }
    return "?";
}

}  // namespace teleop::can
