// What a telemetry segment carries, built once at start-up by the writer and read back from the
// segment's own header by any reader (which therefore needs no compile-time knowledge of it).
//
//   Schema s;
//   auto& ch = s.channel("hand", 1000.0, 1024);         // name, nominal rate [Hz], ring slots
//   TELEOP_TELEMETRY_FIELD(ch, HandSample, torque_f1, "N*m");  // name/type/offset from the struct
//   ch.sample_size(sizeof(HandSample));
//
// or, without a struct, fields laid out in order at their natural alignment:
//   s.channel("link", 1000.0, 256).field("rtt", FieldType::f64, "s").field("lost", FieldType::u32, "");
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace teleop::ipc {

// On-segment codes; never renumber (they are part of the layout version).
enum class FieldType : std::uint8_t { u8 = 1, i8, u16, i16, u32, i32, u64, i64, f32, f64 };

// 0 for a code this build does not know.
std::size_t field_type_size(FieldType t) noexcept;
bool field_type_known(std::uint8_t code) noexcept;
// "f64", "u32", ... ; "?" for an unknown code.
const char* field_type_name(FieldType t) noexcept;

template <class T>
constexpr FieldType field_type_of() {
    using U = std::remove_cv_t<T>;
    if constexpr (std::is_same_v<U, std::uint8_t> || std::is_same_v<U, bool>) return FieldType::u8;
    else if constexpr (std::is_same_v<U, std::int8_t>) return FieldType::i8;
    else if constexpr (std::is_same_v<U, std::uint16_t>) return FieldType::u16;
    else if constexpr (std::is_same_v<U, std::int16_t>) return FieldType::i16;
    else if constexpr (std::is_same_v<U, std::uint32_t>) return FieldType::u32;
    else if constexpr (std::is_same_v<U, std::int32_t>) return FieldType::i32;
    else if constexpr (std::is_same_v<U, std::uint64_t>) return FieldType::u64;
    else if constexpr (std::is_same_v<U, std::int64_t>) return FieldType::i64;
    else if constexpr (std::is_same_v<U, float>) return FieldType::f32;
    else if constexpr (std::is_same_v<U, double>) return FieldType::f64;
    else static_assert(sizeof(T) == 0, "telemetry fields are fixed-width integers, float or double");
}

// Limits of layout version 1 (the reader rejects a header that exceeds them).
inline constexpr std::size_t kMaxNameLen = 31;      // channel and field names, NUL-terminated in 32
inline constexpr std::size_t kMaxUnitLen = 15;      // units, NUL-terminated in 16
inline constexpr std::size_t kMaxChannels = 64;
inline constexpr std::size_t kMaxFields = 1024;     // over all channels
inline constexpr std::size_t kMaxSampleBytes = 4096;
inline constexpr std::uint32_t kMaxCapacity = 1u << 20;

struct FieldSpec {
    std::string name;
    FieldType type = FieldType::f64;
    std::string unit;  // SI, e.g. "rad", "N*m", "s"; empty for counts and flags
    std::uint32_t offset = 0;  // byte offset inside the sample
    bool operator==(const FieldSpec&) const = default;
};

struct ChannelSpec {
    std::string name;
    double rate_hz = 0.0;        // nominal writer rate, for readers' displays
    std::uint32_t capacity = 0;  // ring slots, power of two
    std::uint32_t sample_bytes = 0;  // 0: derived from the fields
    std::vector<FieldSpec> fields;

    // Appends a field at the next offset aligned to its size.
    ChannelSpec& field(std::string_view name, FieldType type, std::string_view unit);
    // Appends a field at an explicit offset (e.g. offsetof of a struct member).
    ChannelSpec& field_at(std::string_view name, FieldType type, std::string_view unit, std::uint32_t offset);
    // Fixes the sample size (e.g. sizeof the struct written); must cover every field.
    ChannelSpec& sample_size(std::uint32_t bytes);

    // The sample size a segment uses: sample_bytes, or the fields' extent rounded up to the
    // largest field's alignment (the sizeof of a C struct declaring the fields in order).
    std::uint32_t effective_sample_bytes() const noexcept;
    const FieldSpec* find(std::string_view field_name) const noexcept;
    bool operator==(const ChannelSpec&) const = default;
};

class Schema {
public:
    // Adds a channel; the reference stays valid until the next channel() call.
    ChannelSpec& channel(std::string_view name, double rate_hz, std::uint32_t capacity);
    const std::vector<ChannelSpec>& channels() const noexcept { return channels_; }
    // Empty when the schema can be laid out; otherwise what is wrong, naming channel and field.
    std::optional<std::string> validate() const;

private:
    std::vector<ChannelSpec> channels_;
};

// Telemetry names (segment, channel, field): 1..31 of [A-Za-z0-9_.-].
bool valid_name(std::string_view name) noexcept;

}  // namespace teleop::ipc

// Declares struct member `member` of `Struct` as a field of channel spec `ch`, with its C++ type
// and offset, so the schema cannot drift from the struct the writer copies.
#define TELEOP_TELEMETRY_FIELD(ch, Struct, member, unit)                                                  \
    (ch).field_at(#member, ::teleop::ipc::field_type_of<decltype(Struct::member)>(), (unit),            \
                  static_cast<std::uint32_t>(offsetof(Struct, member)))
