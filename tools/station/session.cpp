#include "tools/station/session.hpp"

#include "tools/station/request.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

namespace teleop::station {

using experiment::TrialRecord;
using nlohmann::json;

std::int64_t unix_ns() {
    timespec t{};
    clock_gettime(CLOCK_REALTIME, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

namespace {

std::string sys_error(const std::string& what, const std::string& path) { return what + " " + path + ": " + std::strerror(errno); }

// Writes all of `text` and fsyncs; the file is opened with `flags`. A failed write or fsync
// (a full disk) cuts the file back to where it was, so no torn row is left for the next append
// to run into (a resume would cut the file there and lose every row after it).
bool write_synced(const std::string& path, int flags, const std::string& text, std::string* why) {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC, 0644);
    if (fd < 0) return *why = sys_error("cannot open", path), false;
    const off_t before = ::lseek(fd, 0, SEEK_END);
    const auto failed = [&](const char* what) {
        *why = sys_error(what, path);
        if (before >= 0 && ::ftruncate(fd, before) != 0) *why += "; and cannot cut it back: " + std::string(std::strerror(errno));
        ::close(fd);
        return false;
    };
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return failed("cannot write");
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) return failed("cannot fsync");
    ::close(fd);
    return true;
}

bool make_dir(const std::string& path, std::string* why) {
    if (::mkdir(path.c_str(), 0755) == 0 || errno == EEXIST) return true;
    return *why = sys_error("cannot create", path), false;
}

bool read_file(const std::string& path, std::string* text) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::ostringstream s;
    s << in.rdbuf();
    *text = s.str();
    return true;
}

// A JSON value into a record's field, by the column's kind.
bool take(const json& v, std::uint32_t& f) { return v.is_number_unsigned() && v.get<std::uint64_t>() <= 0xffffffffu ? (f = v.get<std::uint32_t>(), true) : false; }
bool take(const json& v, std::int64_t& f) { return v.is_number_integer() ? (f = v.get<std::int64_t>(), true) : false; }
bool take(const json& v, double& f) {
    if (v.is_null()) return f = NAN, true;
    return v.is_number() ? (f = v.get<double>(), true) : false;
}
bool take(const json& v, std::string& f) { return v.is_string() ? (f = v.get<std::string>(), true) : false; }

json record_json(const TrialRecord& r) {
    json j;
#define TELEOP_TRIAL_JSON(kind, name, meaning) j[#name] = r.name;
    TELEOP_TRIAL_COLUMNS(TELEOP_TRIAL_JSON)
#undef TELEOP_TRIAL_JSON
    for (auto& [k, v] : j.items())  // real columns: none (NaN) is null
        if (v.is_number_float() && !std::isfinite(v.get<double>())) v = nullptr;
    return j;
}

// Reads back trials.csv; cuts a torn or unreadable tail. Returns the rows kept, or -1 (*why).
long recover_rows(const std::string& path, json* note, std::vector<TrialRecord>* kept, std::string* why) {
    std::string text;
    if (!read_file(path, &text)) return *why = sys_error("cannot read", path), -1;
    const std::string header = experiment::csv_header();
    if (text.compare(0, header.size(), header) != 0)
        return *why = path + ": its header is not the trial record of this station (version " +
                      std::to_string(experiment::kRecordVersion) + ")", -1;
    std::size_t pos = header.size(), good_end = pos;
    long rows = 0;
    while (pos < text.size()) {
        const std::size_t nl = text.find('\n', pos);
        TrialRecord r;
        std::string bad;
        if (nl == std::string::npos || !experiment::parse_row(std::string_view(text).substr(pos, nl - pos), r, &bad)) {
            *note = {{"event", "cut"}, {"t_unix_ns", unix_ns()}, {"bytes", text.size() - pos},
                     {"why", nl == std::string::npos ? "a torn last row (the trial in progress at a crash)" : bad}};
            if (::truncate(path.c_str(), static_cast<off_t>(good_end)) != 0) return *why = sys_error("cannot cut", path), -1;
            break;
        }
        ++rows;
        kept->push_back(r);
        pos = good_end = nl + 1;
    }
    return rows;
}

}  // namespace

std::optional<Session> Session::start(const std::string& root, const json& p, const SessionContext& ctx, std::string* why) {
    if (!p.is_object()) return *why = "a session is a JSON object {participant, experiment, seed}", std::nullopt;
    const auto participant = p.value("participant", json());
    const auto experiment_name = p.value("experiment", json());
    const auto seed = p.value("seed", json());
    if (!participant.is_string() || participant.get<std::string>().empty() || !experiment::valid_text(participant.get<std::string>()))
        return *why = "participant: 1..63 characters of [A-Za-z0-9_.+-]", std::nullopt;
    if (experiment_name != "exp1" && experiment_name != "exp2") return *why = "experiment: \"exp1\" or \"exp2\"", std::nullopt;
    if (!seed.is_number_unsigned()) return *why = "seed: a non-negative integer", std::nullopt;
    json order = p.value("mapping_order", json::array({"variable", "constant"}));
    if (!order.is_array() || order.empty()) return *why = "mapping_order: an array of \"constant\" / \"variable\"", std::nullopt;
    for (const json& m : order)
        if (m != "constant" && m != "variable") return *why = "mapping_order: an array of \"constant\" / \"variable\"", std::nullopt;

    Session s;
    s.dir_ = root + "/" + participant.get<std::string>() + "-" + experiment_name.get<std::string>() + "-seed" +
             std::to_string(seed.get<std::uint64_t>());
    if (!make_dir(root, why) || !make_dir(s.dir_, why)) return std::nullopt;
    const std::string csv = s.dir_ + "/" + experiment::kTrialsFile, side = s.dir_ + "/" + experiment::kSidecarFile;
    std::string old;
    if (read_file(side, &old)) {  // resume
        s.sidecar_ = json::parse(old, nullptr, false);
        if (s.sidecar_.is_discarded() || !s.sidecar_.is_object()) return *why = side + ": not JSON; move it away to start afresh", std::nullopt;
        json note;
        const long rows = recover_rows(csv, &note, &s.recovered_, why);
        if (rows < 0) return std::nullopt;
        s.trials_ = static_cast<std::uint32_t>(rows);
        if (!note.is_null()) s.sidecar_["events"].push_back(note);
        s.sidecar_["resumed_unix_ns"].push_back(unix_ns());
        s.sidecar_["end_unix_ns"] = nullptr;
        s.sidecar_["trials"] = s.trials_;
    } else {
        if (!write_synced(csv, O_WRONLY | O_CREAT | O_TRUNC, experiment::csv_header(), why)) return std::nullopt;
        s.sidecar_ = {{"record_version", experiment::kRecordVersion}, {"participant", participant}, {"experiment", experiment_name},
                      {"seed", seed}, {"mapping_order", order}, {"config_hash", ctx.config_hash},
                      {"git_revision", ctx.git_revision}, {"boxes", ctx.boxes}, {"start_unix_ns", unix_ns()},
                      {"end_unix_ns", nullptr}, {"resumed_unix_ns", json::array()}, {"trials", 0}, {"trials_file", experiment::kTrialsFile},
                      {"manual", p.contains("manual") && p["manual"] == true}, {"events", json::array()}};
        if (experiment_name == "exp1" && p.contains("object")) s.sidecar_["object"] = p["object"];
    }
    if (!s.save_sidecar(why)) return std::nullopt;
    return s;
}

bool Session::add_trial(const json& row, json* written, std::string* why) {
    if (!row.is_object()) return *why = "a trial is a JSON object of the record's columns", false;
    TrialRecord r;
    r.t_end_unix_ns = unix_ns();
    r.t_start_unix_ns = r.t_end_unix_ns;
    r.block = 1;
    r.correct = -1;
    r.comparison_first = -1;
    r.experiment = sidecar_.value("experiment", "");
    for (const auto& [key, v] : row.items()) {
        bool known = false, ok = false;
#define TELEOP_TRIAL_TAKE(kind, name, meaning) \
    if (key == #name) known = true, ok = take(v, r.name);
        TELEOP_TRIAL_COLUMNS(TELEOP_TRIAL_TAKE)
#undef TELEOP_TRIAL_TAKE
        if (key == "trial" || key == "source") return *why = "column " + key + " is the station's to set", false;
        if (!known) return *why = "unknown column '" + key + "' (docs/station.md lists the trial record)", false;
        if (!ok) return *why = "column " + key + ": wrong type " + std::string(v.type_name()), false;
    }
    return add_record(std::move(r), written, why);
}

bool Session::add_record(TrialRecord r, json* written, std::string* why) {
    if (r.t_end_unix_ns == 0) r.t_end_unix_ns = unix_ns();
    if (r.t_start_unix_ns == 0) r.t_start_unix_ns = r.t_end_unix_ns;
    r.trial = trials_ + 1;
    r.source = "station";
    if (const std::string bad = experiment::check(r); !bad.empty()) return *why = bad, false;
    if (!write_synced(dir_ + "/" + experiment::kTrialsFile, O_WRONLY | O_APPEND, experiment::csv_row(r), why)) return false;
    ++trials_;
    sidecar_["trials"] = trials_;
    *written = record_json(r);
    return save_sidecar(why);
}

void Session::log_event(json event) {
    event["t_unix_ns"] = unix_ns();
    sidecar_["events"].push_back(std::move(event));
    std::string why;
    if (!save_sidecar(&why)) std::fprintf(stderr, "teleop-station: %s\n", why.c_str());
}

bool Session::end(std::string* why) {
    sidecar_["end_unix_ns"] = unix_ns();
    return save_sidecar(why);
}

json Session::summary() const {
    json j = sidecar_;
    j.erase("events");
    j["dir"] = dir_;
    j["events"] = sidecar_["events"].size();
    return j;
}

bool Session::save_sidecar(std::string* why) {
    const std::string path = dir_ + "/" + experiment::kSidecarFile, tmp = path + ".tmp";
    if (!write_synced(tmp, O_WRONLY | O_CREAT | O_TRUNC, json_text(sidecar_, 2) + "\n", why)) return false;
    if (::rename(tmp.c_str(), path.c_str()) != 0) return *why = sys_error("cannot rename to", path), false;
    const int d = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);  // the rename itself, durable
    if (d >= 0) ::fsync(d), ::close(d);
    return true;
}

}  // namespace teleop::station
