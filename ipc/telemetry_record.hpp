// The machinery of a telemetry record declared once (docs/teleopd.md, "Telemetry"). A record is a
// list macro, LIST(F, A, P), one entry per member in layout order:
//   F(type, name, from, unit, meaning)                 a scalar, published under `name`
//   A(type, name, count, prefix, from, unit, meaning)  an array, published as prefix0 .. prefix<count-1>
//   P(name, count)                                     padding bytes, published as nothing
// `from` is the expression the publisher copies into the member: it is read only where the record
// is filled (TELEOP_TM_FILL, inside the publisher named in the list's comment), so it may name that
// publisher's members and locals; in an array's `from`, `i` is the element's index. Units are SI as
// the reader prints them ("" for counts, flags and enums).
//
// From the one list come the struct (TELEOP_TM_STRUCT), its channel's fields in the segment
// (TELEOP_TM_ADD_FIELDS), the rows of its table in docs/ (TELEOP_TM_ADD_DOCS, checked by
// tests/rt/app/test_telemetry_docs.cpp) and the copy that publishes it (TELEOP_TM_FILL): adding a
// field is one line. Never reorder a live record without a layout version bump (readers that copy
// the struct would misread it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ipc/telemetry_schema.hpp"

namespace teleop::ipc {

// A channel's place in the segment: name, nominal rate (0: per event), ring slots.
struct ChannelRow {
    const char* name;
    double rate_hz;
    std::uint32_t capacity;
};

// One row of a channel's field table in docs/.
struct FieldDoc {
    std::string channel, field, unit, meaning;
};

}  // namespace teleop::ipc

// The struct members: `struct S { TELEOP_TM_STRUCT(LIST) };`
#define TELEOP_TM_MEMBER(type, name, from, unit, meaning) type name;
#define TELEOP_TM_ARRAY_MEMBER(type, name, count, prefix, from, unit, meaning) type name[count];
#define TELEOP_TM_PAD_MEMBER(name, count) std::uint8_t name[count];
#define TELEOP_TM_STRUCT(list) list(TELEOP_TM_MEMBER, TELEOP_TM_ARRAY_MEMBER, TELEOP_TM_PAD_MEMBER)

// Nothing, for the padding of every expansion but the struct's.
#define TELEOP_TM_NOTHING(name, count)

// Adds the channel `row` of record `Struct` to Schema `schema`: each field at its member's offset,
// with its member's type.
#define TELEOP_TM_FIELD(type, name, from, unit, meaning) TELEOP_TELEMETRY_FIELD(tm_ch_, TmSample_, name, unit);
#define TELEOP_TM_ARRAY_FIELD(type, name, count, prefix, from, unit, meaning)                             \
    for (std::uint32_t tm_i_ = 0; tm_i_ < (count); ++tm_i_)                                               \
        tm_ch_.field_at(prefix + std::to_string(tm_i_), ::teleop::ipc::field_type_of<type>(), unit,      \
                        static_cast<std::uint32_t>(offsetof(TmSample_, name) + sizeof(type) * tm_i_));
#define TELEOP_TM_ADD_FIELDS(schema, row, Struct, list)                                                   \
    do {                                                                                                  \
        using TmSample_ = Struct;                                                                         \
        ::teleop::ipc::ChannelSpec& tm_ch_ = (schema).channel((row).name, (row).rate_hz, (row).capacity); \
        tm_ch_.sample_size(sizeof(TmSample_));                                                            \
        list(TELEOP_TM_FIELD, TELEOP_TM_ARRAY_FIELD, TELEOP_TM_NOTHING)                                   \
    } while (false)

// Appends the doc rows of channel `row` to std::vector<FieldDoc> `out`, one per published field.
#define TELEOP_TM_DOC(type, name, from, unit, meaning) tm_out_.push_back({tm_channel_, #name, unit, meaning});
#define TELEOP_TM_ARRAY_DOC(type, name, count, prefix, from, unit, meaning)                               \
    for (int tm_i_ = 0; tm_i_ < (count); ++tm_i_)                                                         \
        tm_out_.push_back({tm_channel_, prefix + std::to_string(tm_i_), unit, meaning});
#define TELEOP_TM_ADD_DOCS(out, row, list)                                                                \
    do {                                                                                                  \
        std::vector<::teleop::ipc::FieldDoc>& tm_out_ = (out);                                            \
        const std::string tm_channel_ = (row).name;                                                       \
        list(TELEOP_TM_DOC, TELEOP_TM_ARRAY_DOC, TELEOP_TM_NOTHING)                                       \
    } while (false)

// Fills record `out` from the list's `from` expressions, evaluated where this expands. Real-time:
// plain copies, no allocation.
#define TELEOP_TM_COPY(type, name, from, unit, meaning) tm_rec_.name = static_cast<type>(from);
#define TELEOP_TM_ARRAY_COPY(type, name, count, prefix, from, unit, meaning)                              \
    for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) tm_rec_.name[i] = static_cast<type>(from);
#define TELEOP_TM_FILL(out, list)                                                                         \
    do {                                                                                                  \
        auto& tm_rec_ = (out);                                                                            \
        list(TELEOP_TM_COPY, TELEOP_TM_ARRAY_COPY, TELEOP_TM_NOTHING)                                     \
    } while (false)
