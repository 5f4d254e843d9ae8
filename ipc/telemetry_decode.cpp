// Validation and decoding of a segment image: every size, offset and name in the header is
// checked before anything is dereferenced, so a truncated, foreign or corrupt file yields a
// specific message and never a crash.
#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "ipc/telemetry_layout.hpp"
#include "ipc/telemetry_reader.hpp"

namespace teleop::ipc {

using namespace layout;

namespace {

std::string hex64(std::uint64_t v) {
    char b[24];
    std::snprintf(b, sizeof b, "0x%016" PRIx64, v);
    return b;
}

// A NUL-terminated name inside a fixed array; false if no NUL is found.
bool read_name(const char* field, std::size_t cap, std::string& out) {
    const void* nul = std::memchr(field, '\0', cap);
    if (nul == nullptr) return false;
    out.assign(field, static_cast<const char*>(nul));
    return true;
}

}  // namespace

std::string decode_segment(const std::byte* base, std::uint64_t file_bytes, SegmentInfo& out,
                           std::vector<std::uint64_t>& ring_offsets) {
    if (file_bytes < sizeof(SegmentHeader)) {
        return "truncated: the file is " + std::to_string(file_bytes) + " bytes, smaller than the " +
               std::to_string(sizeof(SegmentHeader)) + "-byte header";
    }
    const std::uint64_t magic = load_acquire(reinterpret_cast<const std::uint64_t*>(base));
    if (magic == 0) {
        return "not initialised: no magic yet (its writer is still starting, or died while starting)";
    }
    if (magic != kMagic) {
        if (__builtin_bswap64(magic) == kMagic) return "written on a machine of the other byte order";
        return "not a teleop telemetry segment (magic " + hex64(magic) + ", expected " + hex64(kMagic) + ")";
    }
    SegmentHeader h;
    std::memcpy(&h, base, sizeof h);
    if (h.version != kVersion) {
        return "layout version " + std::to_string(h.version) + ", this reader understands version " +
               std::to_string(kVersion) + ": use a teleop-telemetry built from the same tree as the writer";
    }
    if (h.total_bytes > file_bytes) {
        return "truncated: the header says " + std::to_string(h.total_bytes) + " bytes but the file has only " +
               std::to_string(file_bytes);
    }
    if (h.total_bytes < file_bytes) {
        return "inconsistent size: the file has " + std::to_string(file_bytes) + " bytes but the header says " +
               std::to_string(h.total_bytes);
    }
    if (h.channel_count == 0 || h.channel_count > kMaxChannels) {
        return "inconsistent header: channel count " + std::to_string(h.channel_count) + " outside [1, " +
               std::to_string(kMaxChannels) + "]";
    }
    if (h.field_count > kMaxFields) {
        return "inconsistent header: field count " + std::to_string(h.field_count) + " exceeds " +
               std::to_string(kMaxFields);
    }
    if (h.channel_desc_bytes != sizeof(ChannelDesc) || h.field_desc_bytes != sizeof(FieldDesc)) {
        return "inconsistent header: descriptor sizes " + std::to_string(h.channel_desc_bytes) + "/" +
               std::to_string(h.field_desc_bytes) + ", version 1 has " + std::to_string(sizeof(ChannelDesc)) +
               "/" + std::to_string(sizeof(FieldDesc));
    }
    const std::uint64_t cdo = sizeof(SegmentHeader);
    const std::uint64_t fdo = cdo + std::uint64_t{sizeof(ChannelDesc)} * h.channel_count;
    const std::uint64_t hdr_end = round_up(fdo + std::uint64_t{sizeof(FieldDesc)} * h.field_count, kLine);
    if (h.channel_desc_offset != cdo || h.field_desc_offset != fdo || h.header_bytes != hdr_end) {
        return "inconsistent header: descriptor tables at " + std::to_string(h.channel_desc_offset) + "/" +
               std::to_string(h.field_desc_offset) + ", header end " + std::to_string(h.header_bytes) +
               "; expected " + std::to_string(cdo) + "/" + std::to_string(fdo) + ", " + std::to_string(hdr_end);
    }
    if (hdr_end > h.total_bytes) {
        return "truncated: descriptor tables end at byte " + std::to_string(hdr_end) + ", past the " +
               std::to_string(h.total_bytes) + "-byte segment";
    }
    SegmentInfo info;
    if (!read_name(h.name, sizeof h.name, info.name)) return "inconsistent header: segment name not terminated";
    info.version = h.version;
    info.total_bytes = h.total_bytes;
    info.writer_pid = h.writer_pid;
    info.created_unix_ns = h.created_unix_ns;
    std::vector<std::uint64_t> offsets;
    std::uint32_t next_field = 0;
    std::uint64_t prev_ring_end = hdr_end;
    for (std::uint32_t i = 0; i < h.channel_count; ++i) {
        ChannelDesc cd;
        std::memcpy(&cd, base + cdo + i * sizeof(ChannelDesc), sizeof cd);
        ChannelSpec c;
        const std::string where = "channel " + std::to_string(i);
        if (!read_name(cd.name, sizeof cd.name, c.name) || !valid_name(c.name)) {
            return where + ": invalid or unterminated name";
        }
        const std::string cw = "channel '" + c.name + "'";
        if (cd.capacity < 2 || cd.capacity > kMaxCapacity || (cd.capacity & (cd.capacity - 1)) != 0) {
            return cw + ": capacity " + std::to_string(cd.capacity) + " is not a power of two in [2, " +
                   std::to_string(kMaxCapacity) + "]";
        }
        if (cd.sample_bytes == 0 || cd.sample_bytes > kMaxSampleBytes || cd.slot_stride != slot_stride(cd.sample_bytes)) {
            return cw + ": sample size " + std::to_string(cd.sample_bytes) + " / slot stride " +
                   std::to_string(cd.slot_stride) + " inconsistent";
        }
        if (cd.first_field != next_field || cd.field_count == 0 || cd.field_count > h.field_count - next_field) {
            return cw + ": fields [" + std::to_string(cd.first_field) + ", +" + std::to_string(cd.field_count) +
                   ") do not follow the previous channel's inside the " + std::to_string(h.field_count) +
                   "-entry field table";
        }
        const std::uint64_t ring_bytes = sizeof(RingControl) + std::uint64_t{cd.capacity} * cd.slot_stride;
        if (cd.ring_bytes != ring_bytes || cd.ring_offset % kLine != 0 || cd.ring_offset < prev_ring_end ||
            cd.ring_offset > h.total_bytes || ring_bytes > h.total_bytes - cd.ring_offset) {
            return cw + ": ring [" + std::to_string(cd.ring_offset) + ", +" + std::to_string(cd.ring_bytes) +
                   ") overlaps another part or lies outside the " + std::to_string(h.total_bytes) + "-byte segment";
        }
        if (!(cd.rate_hz >= 0.0 && cd.rate_hz < 1e9)) return cw + ": rate is not a number in [0, 1e9) Hz";
        prev_ring_end = cd.ring_offset + ring_bytes;
        c.rate_hz = cd.rate_hz;
        c.capacity = cd.capacity;
        c.sample_bytes = cd.sample_bytes;
        for (std::uint32_t k = 0; k < cd.field_count; ++k) {
            FieldDesc fd;
            std::memcpy(&fd, base + fdo + std::uint64_t{cd.first_field + k} * sizeof(FieldDesc), sizeof fd);
            FieldSpec f;
            if (!read_name(fd.name, sizeof fd.name, f.name) || !valid_name(f.name)) {
                return cw + " field " + std::to_string(k) + ": invalid or unterminated name";
            }
            const std::string fw = cw + " field '" + f.name + "'";
            if (!read_name(fd.unit, sizeof fd.unit, f.unit)) return fw + ": unit not terminated";
            if (!field_type_known(fd.type)) return fw + ": unknown type code " + std::to_string(fd.type);
            f.type = static_cast<FieldType>(fd.type);
            f.offset = fd.offset;
            if (std::uint64_t{fd.offset} + field_type_size(f.type) > cd.sample_bytes) {
                return fw + ": offset " + std::to_string(fd.offset) + " + " +
                       std::to_string(field_type_size(f.type)) + " bytes lies outside the " +
                       std::to_string(cd.sample_bytes) + "-byte sample";
            }
            c.fields.push_back(std::move(f));
        }
        next_field += cd.field_count;
        offsets.push_back(cd.ring_offset);
        info.channels.push_back(std::move(c));
    }
    if (next_field != h.field_count) {
        return "inconsistent header: channels use " + std::to_string(next_field) + " of " +
               std::to_string(h.field_count) + " fields";
    }
    info.path = out.path;
    out = std::move(info);
    ring_offsets = std::move(offsets);
    return {};
}

double field_value(const FieldSpec& f, const void* sample) noexcept {
    const auto* p = static_cast<const std::byte*>(sample) + f.offset;
    const auto get = [p](auto v) {
        std::memcpy(&v, p, sizeof v);
        return static_cast<double>(v);
    };
    switch (f.type) {
        case FieldType::u8: return get(std::uint8_t{});
        case FieldType::i8: return get(std::int8_t{});
        case FieldType::u16: return get(std::uint16_t{});
        case FieldType::i16: return get(std::int16_t{});
        case FieldType::u32: return get(std::uint32_t{});
        case FieldType::i32: return get(std::int32_t{});
        case FieldType::u64: return get(std::uint64_t{});
        case FieldType::i64: return get(std::int64_t{});
        case FieldType::f32: return get(float{});
        case FieldType::f64: return get(double{});
    }
    return 0.0;
}

int format_field(const FieldSpec& f, const void* sample, char* buf, std::size_t size) noexcept {
    const auto* p = static_cast<const std::byte*>(sample) + f.offset;
    const auto get = [p](auto v) {
        std::memcpy(&v, p, sizeof v);
        return v;
    };
    switch (f.type) {
        case FieldType::u8: return std::snprintf(buf, size, "%u", unsigned{get(std::uint8_t{})});
        case FieldType::i8: return std::snprintf(buf, size, "%d", int{get(std::int8_t{})});
        case FieldType::u16: return std::snprintf(buf, size, "%u", unsigned{get(std::uint16_t{})});
        case FieldType::i16: return std::snprintf(buf, size, "%d", int{get(std::int16_t{})});
        case FieldType::u32: return std::snprintf(buf, size, "%" PRIu32, get(std::uint32_t{}));
        case FieldType::i32: return std::snprintf(buf, size, "%" PRId32, get(std::int32_t{}));
        case FieldType::u64: return std::snprintf(buf, size, "%" PRIu64, get(std::uint64_t{}));
        case FieldType::i64: return std::snprintf(buf, size, "%" PRId64, get(std::int64_t{}));
        case FieldType::f32: return std::snprintf(buf, size, "%.9g", static_cast<double>(get(float{})));
        case FieldType::f64: return std::snprintf(buf, size, "%.17g", get(double{}));
    }
    return std::snprintf(buf, size, "?");
}

}  // namespace teleop::ipc
