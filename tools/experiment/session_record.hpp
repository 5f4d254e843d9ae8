// The per-trial record of an experiment session, one home for its layout: the operator station
// (tools/teleop-station) writes it for real participants and the experiment code writes it for
// simulated ones, so one analysis reads both. docs/station.md ("The session record") has the
// columns as a table; tests/station/test_station_record.cpp checks that table against this list.
//
//   SESSION_DIR/trials.csv     header line, then one row per finished trial, appended and
//                              fsync'd per trial (a crash loses at most the trial in progress)
//   SESSION_DIR/session.json   the sidecar (participant, seed, config hash, git revision, start
//                              and end times, every command and acknowledgement), replaced
//                              atomically (write, fsync, rename) after every event
//
// Cells: integers in decimal, reals with round-trip precision ("" for none: not applicable or
// not measured), text as 0..63 characters of [A-Za-z0-9_.+-] (no quoting is ever needed).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

namespace teleop::experiment {

inline constexpr int kRecordVersion = 1;
inline constexpr const char* kTrialsFile = "trials.csv";
inline constexpr const char* kSidecarFile = "session.json";

// C(kind, name, meaning), kind one of u32 (count), i64 (Unix ns), real (double, NaN = ""), text.
// The order is the CSV's column order: append new columns at the end and bump kRecordVersion.
#define TELEOP_TRIAL_COLUMNS(C)                                                                         \
    C(u32, trial, "1-based number of the trial in the session, in the order run")                      \
    C(text, experiment, "exp1 (2AFC staircase, one object) or exp2 (training + identification)")        \
    C(text, phase, "staircase, training-test (exp2: a training round's test trial) or identification")    \
    C(u32, block, "1-based block: the position in the session's mapping order (exp2), 1 for exp1")      \
    C(text, mapping, "constant or variable (the motion mapping of the trial)")                          \
    C(text, object, "the object presented (kebab-case id of the objects file)")                         \
    C(real, kp_reference_deg_per_m, "exp1: k_p of the reference presentation; exp2: none")              \
    C(real, kp_comparison_deg_per_m, "exp1: k_p of the comparison; exp2: the k_p the trial ran with")   \
    C(i64, comparison_first, "exp1: 1 if the comparison was presented first, 0 if second; exp2: -1")   \
    C(real, ks_paper, "K_s the pre-contact estimated (paper scale); none without a pre-contact")        \
    C(text, answer, "exp1: first or second (the one felt stiffer); exp2: the object named")             \
    C(i64, correct, "1 right, 0 wrong, -1 not scored (training)")                                       \
    C(real, response_s, "seconds from the end of the presentation to the answer")                       \
    C(i64, t_start_unix_ns, "the trial's start, Unix time in ns")                                       \
    C(i64, t_end_unix_ns, "the answer's time, Unix time in ns")                                         \
    C(text, source, "station (a real participant) or simulated (the simulated participant)")

#define TELEOP_TRIAL_CPP_u32 std::uint32_t
#define TELEOP_TRIAL_CPP_i64 std::int64_t
#define TELEOP_TRIAL_CPP_real double
#define TELEOP_TRIAL_CPP_text std::string
#define TELEOP_TRIAL_INIT_u32 0
#define TELEOP_TRIAL_INIT_i64 0
#define TELEOP_TRIAL_INIT_real NAN
#define TELEOP_TRIAL_INIT_text
#define TELEOP_TRIAL_MEMBER(kind, name, meaning) TELEOP_TRIAL_CPP_##kind name{TELEOP_TRIAL_INIT_##kind};

struct TrialRecord {
    TELEOP_TRIAL_COLUMNS(TELEOP_TRIAL_MEMBER)
};

struct ColumnDoc {
    const char* name;
    const char* kind;
    const char* meaning;
};
inline std::vector<ColumnDoc> trial_columns() {
#define TELEOP_TRIAL_DOC(kind, name, meaning) {#name, #kind, meaning},
    return {TELEOP_TRIAL_COLUMNS(TELEOP_TRIAL_DOC)};
#undef TELEOP_TRIAL_DOC
}

// A text cell's rule; the empty string is allowed.
inline bool valid_text(std::string_view s) {
    if (s.size() > 63) return false;
    for (char c : s)
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
              c == '+' || c == '-'))
            return false;
    return true;
}

namespace detail {
inline std::string cell(std::uint32_t v) { return std::to_string(v); }
inline std::string cell(std::int64_t v) { return std::to_string(v); }
inline std::string cell(double v) {
    if (!std::isfinite(v)) return "";
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}
inline std::string cell(const std::string& v) { return v; }

inline bool parse(std::string_view s, std::uint32_t& v) {
    const std::string t(s);
    char* end = nullptr;
    const unsigned long long x = std::strtoull(t.c_str(), &end, 10);
    if (t.empty() || t[0] == '-' || *end != '\0' || x > 0xffffffffull) return false;
    v = static_cast<std::uint32_t>(x);
    return true;
}
inline bool parse(std::string_view s, std::int64_t& v) {
    const std::string t(s);
    char* end = nullptr;
    v = std::strtoll(t.c_str(), &end, 10);
    return !t.empty() && *end == '\0';
}
inline bool parse(std::string_view s, double& v) {
    if (s.empty()) { v = NAN; return true; }
    const std::string t(s);
    char* end = nullptr;
    v = std::strtod(t.c_str(), &end);
    return *end == '\0' && std::isfinite(v);
}
inline bool parse(std::string_view s, std::string& v) {
    v = std::string(s);
    return valid_text(s);
}
}  // namespace detail

inline std::string csv_header() {
    std::string h;
#define TELEOP_TRIAL_HEAD(kind, name, meaning) h += (h.empty() ? "" : ",") + std::string(#name);
    TELEOP_TRIAL_COLUMNS(TELEOP_TRIAL_HEAD)
#undef TELEOP_TRIAL_HEAD
    return h + "\n";
}

// One CSV line, newline included. The caller has checked the text cells (check()).
inline std::string csv_row(const TrialRecord& r) {
    std::string line;
    bool first = true;
#define TELEOP_TRIAL_CELL(kind, name, meaning) line += (first ? "" : ",") + detail::cell(r.name), first = false;
    TELEOP_TRIAL_COLUMNS(TELEOP_TRIAL_CELL)
#undef TELEOP_TRIAL_CELL
    return line + "\n";
}

// Empty when every text cell follows the rule; else the first offending column, named.
inline std::string check(const TrialRecord& r) {
#define TELEOP_TRIAL_CHECK(kind, name, meaning)                                                         \
    if constexpr (std::string_view(#kind) == "text")                                                    \
        if (!valid_text(detail::cell(r.name)))                                                          \
            return "column " #name ": text must be 0..63 characters of [A-Za-z0-9_.+-]";
    TELEOP_TRIAL_COLUMNS(TELEOP_TRIAL_CHECK)
#undef TELEOP_TRIAL_CHECK
    return "";
}

// Parses one line (without its newline) of trials.csv; false and *why naming the column if bad.
inline bool parse_row(std::string_view line, TrialRecord& r, std::string* why) {
    std::size_t pos = 0;
    bool ok = true;
    const auto next = [&](const char* name, auto& field) {
        if (!ok) return;
        if (pos > line.size()) { ok = false, *why = std::string("missing column ") + name; return; }
        const std::size_t comma = line.find(',', pos);
        const std::string_view c = line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
        pos = comma == std::string_view::npos ? line.size() + 1 : comma + 1;
        if (!detail::parse(c, field)) ok = false, *why = std::string("column ") + name + ": bad value '" + std::string(c) + "'";
    };
#define TELEOP_TRIAL_PARSE(kind, name, meaning) next(#name, r.name);
    TELEOP_TRIAL_COLUMNS(TELEOP_TRIAL_PARSE)
#undef TELEOP_TRIAL_PARSE
    if (ok && pos <= line.size()) ok = false, *why = "more columns than the record has";
    return ok;
}

}  // namespace teleop::experiment
