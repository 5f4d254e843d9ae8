#include "ipc/telemetry_schema.hpp"

#include <algorithm>

namespace teleop::ipc {

std::size_t field_type_size(FieldType t) noexcept {
    switch (t) {
        case FieldType::u8:
        case FieldType::i8: return 1;
        case FieldType::u16:
        case FieldType::i16: return 2;
        case FieldType::u32:
        case FieldType::i32:
        case FieldType::f32: return 4;
        case FieldType::u64:
        case FieldType::i64:
        case FieldType::f64: return 8;
    }
    return 0;
}

bool field_type_known(std::uint8_t code) noexcept {
    return code >= static_cast<std::uint8_t>(FieldType::u8) && code <= static_cast<std::uint8_t>(FieldType::f64);
}

const char* field_type_name(FieldType t) noexcept {
    switch (t) {
        case FieldType::u8: return "u8";
        case FieldType::i8: return "i8";
        case FieldType::u16: return "u16";
        case FieldType::i16: return "i16";
        case FieldType::u32: return "u32";
        case FieldType::i32: return "i32";
        case FieldType::u64: return "u64";
        case FieldType::i64: return "i64";
        case FieldType::f32: return "f32";
        case FieldType::f64: return "f64";
    }
    return "?";
}

bool valid_name(std::string_view name) noexcept {
    if (name.empty() || name.size() > kMaxNameLen) return false;
    return std::all_of(name.begin(), name.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
               c == '.' || c == '-';
    });
}

ChannelSpec& ChannelSpec::field(std::string_view field_name, FieldType type, std::string_view unit_name) {
    std::uint32_t end = 0;
    for (const FieldSpec& f : fields) {
        end = std::max(end, f.offset + static_cast<std::uint32_t>(field_type_size(f.type)));
    }
    const auto size = static_cast<std::uint32_t>(field_type_size(type));
    const std::uint32_t align = size == 0 ? 1 : size;
    return field_at(field_name, type, unit_name, (end + align - 1) / align * align);
}

ChannelSpec& ChannelSpec::field_at(std::string_view field_name, FieldType type, std::string_view unit_name,
                                   std::uint32_t off) {
    fields.push_back(FieldSpec{std::string(field_name), type, std::string(unit_name), off});
    return *this;
}

ChannelSpec& ChannelSpec::sample_size(std::uint32_t bytes) {
    sample_bytes = bytes;
    return *this;
}

std::uint32_t ChannelSpec::effective_sample_bytes() const noexcept {
    if (sample_bytes != 0) return sample_bytes;
    // Like a C struct of the same fields: the extent rounded up to the largest field's alignment,
    // so a struct declared in field order has exactly this size.
    std::uint64_t end = 0, align = 1;
    for (const FieldSpec& f : fields) {
        end = std::max<std::uint64_t>(end, std::uint64_t{f.offset} + field_type_size(f.type));
        align = std::max<std::uint64_t>(align, field_type_size(f.type));
    }
    end = (end + align - 1) / align * align;
    return end > kMaxSampleBytes ? static_cast<std::uint32_t>(kMaxSampleBytes + 1) : static_cast<std::uint32_t>(end);
}

const FieldSpec* ChannelSpec::find(std::string_view field_name) const noexcept {
    for (const FieldSpec& f : fields) {
        if (f.name == field_name) return &f;
    }
    return nullptr;
}

ChannelSpec& Schema::channel(std::string_view name, double rate_hz, std::uint32_t capacity) {
    channels_.push_back(ChannelSpec{std::string(name), rate_hz, capacity, 0, {}});
    return channels_.back();
}

std::optional<std::string> Schema::validate() const {
    if (channels_.empty()) return "telemetry schema has no channels: add at least one with Schema::channel()";
    if (channels_.size() > kMaxChannels) {
        return "telemetry schema has " + std::to_string(channels_.size()) + " channels, the limit is " +
               std::to_string(kMaxChannels);
    }
    std::size_t total_fields = 0;
    for (std::size_t i = 0; i < channels_.size(); ++i) {
        const ChannelSpec& c = channels_[i];
        const std::string where = "telemetry channel '" + c.name + "'";
        if (!valid_name(c.name)) return where + ": name must be 1..31 characters of [A-Za-z0-9_.-]";
        for (std::size_t j = 0; j < i; ++j) {
            if (channels_[j].name == c.name) return where + ": declared twice";
        }
        if (!(c.rate_hz >= 0.0 && c.rate_hz < 1e9)) return where + ": rate must be in [0, 1e9) Hz";
        if (c.capacity < 2 || c.capacity > kMaxCapacity || (c.capacity & (c.capacity - 1)) != 0) {
            return where + ": capacity " + std::to_string(c.capacity) + " must be a power of two in [2, " +
                   std::to_string(kMaxCapacity) + "]";
        }
        if (c.fields.empty()) return where + ": has no fields";
        const std::uint32_t size = c.effective_sample_bytes();
        if (size == 0 || size > kMaxSampleBytes) {
            return where + ": sample size " + std::to_string(size) + " bytes must be in [1, " +
                   std::to_string(kMaxSampleBytes) + "]";
        }
        total_fields += c.fields.size();
        for (std::size_t k = 0; k < c.fields.size(); ++k) {
            const FieldSpec& f = c.fields[k];
            const std::string fw = where + " field '" + f.name + "'";
            if (!valid_name(f.name)) return fw + ": name must be 1..31 characters of [A-Za-z0-9_.-]";
            for (std::size_t m = 0; m < k; ++m) {
                if (c.fields[m].name == f.name) return fw + ": declared twice";
            }
            if (f.unit.size() > kMaxUnitLen) return fw + ": unit longer than 15 characters";
            const std::size_t fsize = field_type_size(f.type);
            if (fsize == 0) return fw + ": unknown field type";
            if (std::uint64_t{f.offset} + fsize > size) {
                return fw + ": bytes [" + std::to_string(f.offset) + ", " + std::to_string(f.offset + fsize) +
                       ") lie outside the " + std::to_string(size) + "-byte sample";
            }
        }
    }
    if (total_fields > kMaxFields) {
        return "telemetry schema has " + std::to_string(total_fields) + " fields, the limit is " +
               std::to_string(kMaxFields);
    }
    return std::nullopt;
}

}  // namespace teleop::ipc
