#include <arpa/inet.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "rt/config/config.hpp"
#include "rt/config/schema.hpp"

namespace teleop::config {
namespace {

using detail::Spec;
using detail::Type;

// How a value reads in "got ..." (TOML spelling, plus its type when the type is the problem).
std::string describe(const toml::node& n) {
    if (auto s = n.value_exact<std::string>()) return "\"" + *s + "\" (a string)";
    if (auto i = n.value_exact<std::int64_t>()) return std::to_string(*i);
    if (auto d = n.value_exact<double>()) return detail::number_text(*d);
    if (auto b = n.value_exact<bool>()) return *b ? "true" : "false";
    if (n.is_table()) return "a table";
    if (n.is_array()) return "an array";
    return "a date/time";
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

class Parser {
public:
    Parser(TeleopConfig& c, const std::string& source) : c_(c), source_(source), specs_(detail::schema(c)) {}

    void walk(const toml::table& t, const std::string& prefix) {
        for (auto&& [key, node] : t) {
            const std::string path = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
            const int line = static_cast<int>(key.source().begin.line);
            if (Spec* s = find(path)) {
                lines_[path] = line;
                assign(*s, node, path, line);
            } else if (is_prefix(path)) {
                if (node.is_table()) {
                    walk(*node.as_table(), path);
                } else {
                    lines_[path] = line;
                    error(path, "must be a table ([" + path + "] or { ... })", describe(node));
                }
            } else {
                unknown(path, line, node.is_table());
            }
        }
    }

    void finish() {
        const bool role_known = lines_.count("role") != 0;
        for (const Spec& s : specs_) {
            if (!s.required || lines_.count(s.path)) continue;
            if (s.required_role >= 0 && (!role_known || static_cast<int>(c_.role) != s.required_role)) continue;
            std::string why = s.required_role >= 0 ? std::string(" (needed by a ") + to_string(c_.role) + ")" : "";
            errors_.push_back(source_ + ": missing required key '" + s.path + "'" + why);
        }
        if (c_.telemetry_name.empty()) c_.telemetry_name = to_string(c_.role);
        if (c_.emulation.objects_file.empty()) c_.emulation.objects_file = resolve("objects.toml");
        if (!c_.link.peer.empty() && c_.link.peer == c_.link.bind && c_.link.peer_port == c_.link.bind_port)
            error("link.peer_port", "equals link.bind_port on the same address: the box would talk to itself",
                  std::to_string(c_.link.peer_port));
        relation_checks();
        if (errors_.empty()) control_checks();
    }

    std::vector<std::string> errors_;

private:
    Spec* find(const std::string& path) {
        for (Spec& s : specs_)
            if (path == s.path) return &s;
        return nullptr;
    }
    bool is_prefix(const std::string& path) const {
        for (const Spec& s : specs_)
            if (std::strncmp(s.path, path.c_str(), path.size()) == 0 && s.path[path.size()] == '.') return true;
        return false;
    }

    void unknown(const std::string& path, int line, bool table) {
        std::string best;
        std::size_t best_d = 4;
        for (const Spec& s : specs_) {
            // Candidates: the key itself when a key is unknown, its enclosing tables when a table is.
            std::string cand = s.path;
            for (;;) {
                if ((cand == s.path) != table) {
                    const std::size_t d = edit_distance(path, cand);
                    if (d < best_d) { best_d = d; best = cand; }
                }
                const auto dot = cand.rfind('.');
                if (dot == std::string::npos) break;
                cand.resize(dot);
            }
        }
        std::string m = source_ + ":" + std::to_string(line) + ": unknown " + (table ? "table" : "key") + " '" + path + "'";
        if (!best.empty()) m += " (did you mean '" + best + "'?)";
        errors_.push_back(m);
    }

    void error(const std::string& path, const std::string& what, const std::string& got) {
        auto it = lines_.find(path);
        const std::string where = it == lines_.end() ? source_ : source_ + ":" + std::to_string(it->second);
        errors_.push_back(where + ": key '" + path + "': " + what + (got.empty() ? "" : ", got " + got));
    }
    void bad(const Spec& s, const std::string& path, const std::string& what, const toml::node& n) {
        failed_.insert(s.path);
        error(path, what, describe(n));
    }
    // "FILE:LINE: key 'a.b': 70 is outside [0.1, 2]", and why the range ends there if it is the hardware's.
    void outside(const Spec& s, const std::string& got, const std::string& range, const std::string& why) {
        failed_.insert(s.path);
        auto it = lines_.find(s.path);
        const std::string where = it == lines_.end() ? source_ : source_ + ":" + std::to_string(it->second);
        errors_.push_back(where + ": key '" + s.path + "': " + got + " is outside " + range + (why.empty() ? "" : ": " + why));
    }
    static std::string range_of(const Spec& s) { return detail::interval(s.lo, s.lo_open, s.hi, s.hi_open); }
    static bool inside(double v, double lo, bool lo_open, double hi, bool hi_open) {
        return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    }

    // The rules between keys, on the keys whose own range held: each key's range narrowed by
    // every relation it has, the message saying which.
    void relation_checks() {
        for (const Spec& s : specs_) {
            double lo = s.lo, hi = s.hi;
            bool lo_open = s.lo_open, hi_open = s.hi_open;
            std::string rules;
            bool skip = failed_.count(s.path) != 0;
            for (const detail::Relation& r : detail::relations()) {
                if (std::strcmp(r.key, s.path) != 0) continue;
                const Spec* o = find(r.other);
                if (o == nullptr || failed_.count(r.other)) { skip = true; break; }
                const double b = r.scale * *static_cast<const double*>(o->field);
                const bool open = r.side == detail::Side::kAbove || r.side == detail::Side::kBelow;
                if (r.side == detail::Side::kAtLeast || r.side == detail::Side::kAbove) {
                    if (b > lo || (b == lo && open)) { lo = b; lo_open = open; }
                } else if (b < hi || (b == hi && open)) {
                    hi = b;
                    hi_open = open;
                }
                rules += std::string(rules.empty() ? "must be " : " and ") + detail::relation_text(r) + " = " + detail::number_text(b);
            }
            if (skip || rules.empty()) continue;
            const double v = *static_cast<const double*>(s.field);
            if (inside(v, lo, lo_open, hi, hi_open)) continue;
            const std::string got = detail::number_text(v) + (lines_.count(s.path) ? "" : " (the default)");
            outside(s, got, detail::interval(lo, lo_open, hi, hi_open) + " (" + rules + ")", "");
        }
    }

    std::string resolve(const std::string& p) const {
        if (p.empty() || p[0] == '/') return p;
        const auto slash = source_.rfind('/');
        return slash == std::string::npos ? p : source_.substr(0, slash + 1) + p;
    }

    void assign(Spec& s, const toml::node& n, const std::string& path, int line) {
        (void)line;
        const auto str = n.value_exact<std::string>();
        switch (s.type) {
        case Type::kDouble: {
            std::optional<double> v = n.value_exact<double>();
            if (auto i = n.value_exact<std::int64_t>()) v = static_cast<double>(*i);
            if (!v) return bad(s, path, "must be a number in " + range_of(s), n);
            if (!std::isfinite(*v)) return bad(s, path, "must be a finite number", n);
            if (!inside(*v, s.lo, s.lo_open, s.hi, s.hi_open)) return outside(s, describe(n), range_of(s), s.why);
            *static_cast<double*>(s.field) = *v;
            return;
        }
        case Type::kInt: case Type::kUint32: case Type::kPort: {
            const auto v = n.value_exact<std::int64_t>();
            if (!v) return bad(s, path, "must be an integer in " + range_of(s), n);
            if (!inside(static_cast<double>(*v), s.lo, false, s.hi, false)) return outside(s, describe(n), range_of(s), s.why);
            if (s.type == Type::kInt) *static_cast<int*>(s.field) = static_cast<int>(*v);
            else if (s.type == Type::kUint32) *static_cast<std::uint32_t*>(s.field) = static_cast<std::uint32_t>(*v);
            else *static_cast<std::uint16_t*>(s.field) = static_cast<std::uint16_t>(*v);
            return;
        }
        case Type::kBool: {
            const auto v = n.value_exact<bool>();
            if (!v) return bad(s, path, "must be true or false", n);
            *static_cast<bool*>(s.field) = *v;
            return;
        }
        case Type::kString:
            if (!str || str->empty() || str->size() > 200 ||
                str->find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-") != std::string::npos)
                return bad(s, path, "must be a name of 1 to 200 letters, digits, '.', '_' or '-'", n);
            *static_cast<std::string*>(s.field) = *str;
            return;
        case Type::kNote: {  // free text for people: printable ASCII, one line
            bool printable = str && str->size() <= 400;
            for (char ch : str ? *str : std::string()) printable = printable && ch >= 0x20 && ch < 0x7f;
            if (!printable) return bad(s, path, "must be one line of at most 400 printable ASCII characters", n);
            *static_cast<std::string*>(s.field) = *str;
            return;
        }
        case Type::kPath:
            if (!str) return bad(s, path, "must be a file path (a string)", n);
            if (str->empty() && std::string(s.path) == "link.key_file") return bad(s, path, "must not be empty", n);
            *static_cast<std::string*>(s.field) = resolve(*str);
            return;
        case Type::kDevice:  // a device node by absolute path (never relative to the config's directory)
            if (!str || (!str->empty() && ((*str)[0] != '/' || str->size() > 200 ||
                                           str->find_first_of(" \t\n\r\"") != std::string::npos)))
                return bad(s, path, "must be an absolute device path such as \"/dev/video0\" (\"\" for none)", n);
            *static_cast<std::string*>(s.field) = *str;
            return;
        case Type::kIpv4: {
            in_addr a{};
            if (!str || ::inet_pton(AF_INET, str->c_str(), &a) != 1)
                return bad(s, path, "must be an IPv4 address such as \"10.0.0.2\"", n);
            *static_cast<std::string*>(s.field) = *str;
            return;
        }
        case Type::kChoice: {
            std::string names;
            for (const detail::Choice& ch : s.choices) {
                if (str && *str == ch.name) return s.set_choice(ch.value);
                names += (names.empty() ? "\"" : ", \"") + std::string(ch.name) + "\"";
            }
            return bad(s, path, "must be one of " + names, n);
        }
        case Type::kHand: {
            auto& h = *static_cast<HandDevice*>(s.field);
            if (str && *str == "emulated") { h = HandDevice{}; return; }
            if (str && str->rfind("socketcan:", 0) == 0) {
                const std::string ifname = str->substr(10);
                if (!ifname.empty() && ifname.size() <= 15 && ifname.find_first_of("/ \t:") == std::string::npos) {
                    h.emulated = false;
                    h.can_interface = ifname;
                    return;
                }
                return bad(s, path, "needs an interface name of 1 to 15 characters after 'socketcan:' (e.g. \"socketcan:can0\")", n);
            }
            return bad(s, path, "must be \"socketcan:IFNAME\" or \"emulated\"", n);
        }
        case Type::kObjectList: {
            // Names only: which exist is the objects file's business (emulation.objects_file),
            // checked when the emulated world is built.
            const toml::array* a = n.as_array();
            const std::string what = "must be an array of 1 to " + std::to_string(kMaxEmulationTrials) +
                                     " object names, kebab-case ids from emulation.objects_file (\"tennis-ball\")";
            if (a == nullptr || a->empty() || a->size() > static_cast<std::size_t>(kMaxEmulationTrials))
                return bad(s, path, what, n);
            std::vector<std::string> names;
            for (const toml::node& e : *a) {
                const auto name = e.value_exact<std::string>();
                if (!name || name->empty() || name->find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-") != std::string::npos)
                    return bad(s, path, what, e);
                names.push_back(*name);
            }
            *static_cast<std::vector<std::string>*>(s.field) = names;
            return;
        }
        case Type::kConditionList: {
            const toml::array* a = n.as_array();
            const std::string what = "must be an array of 1 to " + std::to_string(kMaxEmulationTrials) +
                                     " conditions, each \"variable\" or \"constant\"";
            if (a == nullptr || a->empty() || a->size() > static_cast<std::size_t>(kMaxEmulationTrials))
                return bad(s, path, what, n);
            std::vector<std::string> names;
            for (const toml::node& e : *a) {
                const auto name = e.value_exact<std::string>();
                if (!name || (*name != "variable" && *name != "constant")) return bad(s, path, what, e);
                names.push_back(*name);
            }
            *static_cast<std::vector<std::string>*>(s.field) = names;
            return;
        }
        case Type::kFalcon: {
            auto& f = *static_cast<FalconDevice*>(s.field);
            if (str && *str == "emulated") { f = FalconDevice{}; return; }
            if (str && *str == "usb") { f.emulated = false; f.usb_index = 0; return; }
            if (str && str->rfind("usb:", 0) == 0) {
                const std::string idx = str->substr(4);
                if (!idx.empty() && idx.size() <= 2 && idx.find_first_not_of("0123456789") == std::string::npos &&
                    std::stoi(idx) <= 15) {
                    f.emulated = false;
                    f.usb_index = std::stoi(idx);
                    return;
                }
                return bad(s, path, "needs a device index from 0 to 15 after 'usb:' (e.g. \"usb:1\")", n);
            }
            return bad(s, path, "must be \"usb\", \"usb:INDEX\" or \"emulated\"", n);
        }
        }
    }

    // control::validate knows the control ranges and cross-field rules; its message starts
    // "control config: FIELD = VALUE is invalid: WHY". Put it in our form, on the key's line.
    void control_checks() {
        const std::string m = control::validate(c_.control);
        if (m.empty()) return;
        const std::string head = "control config: ";
        const auto eq = m.find(" = "), inv = m.find(" is invalid: ");
        if (m.rfind(head, 0) != 0 || eq == std::string::npos || inv == std::string::npos) {
            errors_.push_back(source_ + ": " + m);
            return;
        }
        const std::string field = "control." + m.substr(head.size(), eq - head.size());
        const std::string value = m.substr(eq + 3, inv - eq - 3);
        const bool in_file = lines_.count(field) != 0;
        error(field, m.substr(inv + 13), in_file ? value : value + " (the default)");
    }

    TeleopConfig& c_;
    std::string source_;
    std::vector<Spec> specs_;
    std::map<std::string, int> lines_;
    std::set<std::string> failed_;  // keys whose value was refused (their relations are not checked)
};

}  // namespace

const char* to_string(Role r) { return r == Role::kMaster ? "master" : "slave"; }
const char* to_string(RtPolicy p) { return p == RtPolicy::kEnforce ? "enforce" : "best_effort"; }

bool parse_config(std::string_view text, const std::string& source_name, TeleopConfig* out, std::string* error) {
    TeleopConfig c;
    c.source = source_name;
    toml::table tbl;
    try {
        tbl = toml::parse(text, source_name);
    } catch (const toml::parse_error& e) {
        *error = source_name + ":" + std::to_string(e.source().begin.line) + ":" +
                 std::to_string(e.source().begin.column) + ": TOML syntax error: " + std::string(e.description());
        return false;
    }
    Parser p(c, source_name);
    p.walk(tbl, "");
    p.finish();
    if (!p.errors_.empty()) {
        error->clear();
        for (const std::string& e : p.errors_) *error += (error->empty() ? "" : "\n") + e;
        return false;
    }
    *out = std::move(c);
    return true;
}

bool load_config(const std::string& path, TeleopConfig* out, std::string* error) {
    // O_NONBLOCK and a regular file only: a FIFO (or a device) here would block start-up in open().
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    struct stat st {};
    if (fd < 0 || ::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        *error = "cannot read config " + path + ": " + (fd < 0 ? std::strerror(errno) : "not a regular file");
        if (fd >= 0) ::close(fd);
        return false;
    }
    std::string text;
    char buf[4096];
    ssize_t n;
    while ((n = ::read(fd, buf, sizeof buf)) > 0 || (n < 0 && errno == EINTR)) {
        if (n > 0) text.append(buf, static_cast<std::size_t>(n));
    }
    const int e = errno;
    ::close(fd);
    if (n < 0) {
        *error = "cannot read config " + path + ": " + std::strerror(e);
        return false;
    }
    return parse_config(text, path, out, error);
}

}  // namespace teleop::config
