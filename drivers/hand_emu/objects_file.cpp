// The object file's reader (start-up code: it allocates, and reports every problem it finds in the
// config parser's form, "FILE:LINE: key 'object[I].KEY' (NAME): what is wrong, got X").
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <toml++/toml.h>

#include "drivers/barrett/convert.hpp"
#include "drivers/hand_emu/objects.hpp"

namespace teleop::hand_emu {
namespace {

const char* const kObjectKeys[] = {"name", "label", "k", "n", "lambda", "contact_angle_rad", "provenance"};
const char* const kProvenanceKeys[] = {"k", "n", "lambda", "contact_angle_rad"};

std::string describe(const toml::node& n) {
    if (auto s = n.value_exact<std::string>()) return "\"" + *s + "\" (a string)";
    if (auto i = n.value_exact<std::int64_t>()) return std::to_string(*i);
    if (auto d = n.value_exact<double>()) {
        std::ostringstream o;
        o << *d;
        return o.str();
    }
    if (auto b = n.value_exact<bool>()) return *b ? "true" : "false";
    if (n.is_table()) return "a table";
    if (n.is_array()) return "an array";
    return "a date/time";
}

std::optional<double> number(const toml::node& n) {
    if (auto i = n.value_exact<std::int64_t>()) return static_cast<double>(*i);
    if (auto d = n.value_exact<double>(); d && std::isfinite(*d)) return *d;
    return std::nullopt;
}

bool kebab(const std::string& s) {
    if (s.empty() || s.size() > 64 || s.front() == '-' || s.back() == '-' || s.find("--") != std::string::npos)
        return false;
    return s.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-") == std::string::npos;
}

template <std::size_t N>
bool known(const char* const (&keys)[N], std::string_view k) {
    for (const char* x : keys)
        if (k == x) return true;
    return false;
}

class Reader {
public:
    explicit Reader(const std::string& source) : source_(source) {}

    void file(const toml::table& t, std::vector<HuntCrossley>* out) {
        for (auto&& [key, node] : t)
            if (key.str() != "object") at(line(key), "unknown key '" + std::string(key.str()) + "' (an object file holds [[object]] tables)");
        const toml::node* objs = t.get("object");
        const toml::array* a = objs ? objs->as_array() : nullptr;
        if (a == nullptr || a->empty() || !a->is_array_of_tables()) {
            at(objs ? line(*objs) : 0, "needs one [[object]] table per object");
            return;
        }
        for (std::size_t i = 0; i < a->size(); ++i) out->push_back(object(*a->get(i)->as_table(), i + 1, *out));
    }

    std::vector<std::string> errors_;

private:
    template <class T>
    static int line(const T& n) { return static_cast<int>(n.source().begin.line); }

    void at(int ln, const std::string& what) {
        errors_.push_back(source_ + (ln > 0 ? ":" + std::to_string(ln) : "") + ": " + what);
    }
    void bad(const toml::node& n, const std::string& key, const std::string& what) {
        at(line(n), "key '" + prefix_ + key + "'" + who_ + ": " + what + ", got " + describe(n));
    }

    HuntCrossley object(const toml::table& t, std::size_t index, const std::vector<HuntCrossley>& before) {
        HuntCrossley o;
        prefix_ = "object[" + std::to_string(index) + "].";
        who_.clear();
        if (const toml::node* n = t.get("name")) {
            const auto s = n->value_exact<std::string>();
            if (!s || !kebab(*s)) {
                bad(*n, "name", "must be a kebab-case id of 1 to 64 lower-case letters, digits and '-' (\"tennis-ball\")");
            } else {
                o.name = *s;
                who_ = " (" + o.name + ")";
                for (const HuntCrossley& b : before)
                    if (b.name == o.name) bad(*n, "name", "names an object already in the file");
            }
        }
        for (auto&& [key, node] : t)
            if (!known(kObjectKeys, key.str())) at(line(key), "unknown key '" + prefix_ + std::string(key.str()) + "'" + who_);
        for (const char* k : kObjectKeys)
            if (!t.contains(k)) at(line(t), "[[object]] number " + std::to_string(index) + who_ + ": missing key '" + k + "'");
        if (const toml::node* n = t.get("label")) {
            const auto s = n->value_exact<std::string>();
            if (!s || s->empty()) bad(*n, "label", "must be a non-empty string");
            else o.label = *s;
        }
        scalar(t, "k", &o.k, [](double v) { return v > 0; }, "must be a number > 0");
        scalar(t, "n", &o.n, [](double v) { return v > 0 && v <= 3; }, "must be a number in (0, 3]");
        scalar(t, "lambda", &o.lambda, [](double v) { return v >= 0; }, "must be a number >= 0");
        angles(t, &o);
        provenance(t, &o.provenance);
        return o;
    }
    template <class Ok>
    void scalar(const toml::table& t, const char* key, double* field, Ok ok, const char* what) {
        const toml::node* n = t.get(key);
        if (n == nullptr) return;
        const auto v = number(*n);
        if (!v || !ok(*v)) return bad(*n, key, what);
        *field = *v;
    }

    void angles(const toml::table& t, HuntCrossley* o) {
        const toml::node* n = t.get("contact_angle_rad");
        if (n == nullptr) return;
        const char* what = "must be 3 angles in rad (F1, F2, F3) from 0 to 2.44 (the inner link's 140 deg)";
        const toml::array* a = n->as_array();
        if (a == nullptr || a->size() != 3) return bad(*n, "contact_angle_rad", what);
        for (std::size_t d = 0; d < 3; ++d) {
            const auto v = number(*a->get(d));
            if (!v || *v < 0 || *v > barrett::kInnerMax) return bad(*a->get(d), "contact_angle_rad", what);
            o->contact_angle[d] = *v;
        }
    }

    void provenance(const toml::table& t, HuntCrossley::Provenance* p) {
        const toml::node* n = t.get("provenance");
        if (n == nullptr) return;
        const toml::table* pt = n->as_table();
        if (pt == nullptr) return bad(*n, "provenance", "must be a table with one source per number (k, n, lambda, contact_angle_rad)");
        for (auto&& [key, node] : *pt)
            if (!known(kProvenanceKeys, key.str()))
                at(line(key), "unknown key '" + prefix_ + "provenance." + std::string(key.str()) + "'" + who_);
        std::string* fields[] = {&p->k, &p->n, &p->lambda, &p->contact_angle};
        for (std::size_t i = 0; i < std::size(kProvenanceKeys); ++i) {
            const toml::node* s = pt->get(kProvenanceKeys[i]);
            const std::string key = std::string("provenance.") + kProvenanceKeys[i];
            if (s == nullptr) {
                at(line(*pt), "key '" + prefix_ + "provenance'" + who_ + ": missing key '" + kProvenanceKeys[i] +
                                  "' (where that number comes from)");
                continue;
            }
            const auto v = s->value_exact<std::string>();
            if (!v || v->empty()) bad(*s, key, "must say where the number comes from (a non-empty string)");
            else *fields[i] = *v;
        }
    }

    std::string source_, prefix_, who_;
};

}  // namespace

bool parse_objects(std::string_view text, const std::string& source, ObjectTable* out, std::string* error) {
    toml::table tbl;
    try {
        tbl = toml::parse(text, source);
    } catch (const toml::parse_error& e) {
        *error = source + ":" + std::to_string(e.source().begin.line) + ":" + std::to_string(e.source().begin.column) +
                 ": TOML syntax error: " + std::string(e.description());
        return false;
    }
    Reader r(source);
    ObjectTable t;
    t.source_ = source;
    r.file(tbl, &t.objects_);
    if (!r.errors_.empty()) {
        error->clear();
        for (const std::string& e : r.errors_) *error += (error->empty() ? "" : "\n") + e;
        return false;
    }
    *out = std::move(t);
    return true;
}

bool load_objects(const std::string& path, ObjectTable* out, std::string* error) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        *error = "cannot read object file " + path + ": " + std::strerror(errno);
        return false;
    }
    std::ostringstream text;
    text << in.rdbuf();
    return parse_objects(text.str(), path, out, error);
}

}  // namespace teleop::hand_emu
