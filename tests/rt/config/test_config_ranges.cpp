// Every number key has a range, and the parser holds every key to it: each boundary is accepted,
// just outside is refused with "FILE:LINE: key 'a.b': V is outside [LO, HI]"; no cap can be set
// above the hardware's limits; the rules between keys hold, their message naming the other key.
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "rt/config/config.hpp"
#include "rt/config/schema.hpp"
// cmocka.h defines fail() as a macro: include it after the standard headers.
#include "tests/support/cmocka.hpp"

using namespace teleop::config;
namespace d = teleop::config::detail;

namespace {

// A master config in dotted keys, so that the key under test can go on line 1 in any table.
const std::vector<std::pair<std::string, std::string>> kBase = {
    {"role", "\"master\""}, {"devices.falcon", "\"emulated\""}, {"link.peer", "\"127.0.0.1\""},
    {"link.peer_port", "47801"}, {"link.bind_port", "47800"}, {"link.key_file", "\"/etc/teleop/link.key\""}};

using Values = std::vector<std::pair<std::string, std::string>>;  // key = TOML value, in file order

std::string config_text(const Values& first) {
    std::string t;
    std::map<std::string, bool> seen;
    for (const auto& [k, v] : first) { t += k + " = " + v + "\n"; seen[k] = true; }
    for (const auto& [k, v] : kBase)
        if (!seen[k]) t += k + " = " + v + "\n";
    return t;
}

std::string toml_number(const d::Spec& s, double v) {
    char buf[64];
    if (s.type != d::Type::kDouble) {
        std::snprintf(buf, sizeof buf, "%.0f", v);
        return buf;
    }
    std::snprintf(buf, sizeof buf, "%.17g", v);
    std::string t = buf;
    if (t.find_first_of(".e") == std::string::npos) t += ".0";  // a TOML float, as a config would write it
    return t;
}

// The step "just outside" / "just inside" a bound: 1 for an integer, else 1/1000 of the range's decade.
double step(const d::Spec& s) {
    if (s.type != d::Type::kDouble) return 1;
    return std::pow(10.0, std::floor(std::log10(s.hi - s.lo)) - 3);
}

// The number keys' values: `set` over the defaults.
struct World {
    TeleopConfig defaults;
    std::vector<d::Spec> specs = d::schema(defaults);
    std::map<std::string, double> set;
    const d::Spec& spec(const std::string& k) const {
        for (const d::Spec& s : specs)
            if (k == s.path) return s;
        fail_msg("no key %s", k.c_str());
        return specs.front();
    }
    double get(const std::string& k) const {
        auto it = set.find(k);
        return it != set.end() ? it->second : *static_cast<const double*>(spec(k).field);
    }
};

// Sets the keys related to `key` so that every relation holds with it at its value: a relation
// that fails moves its side that is not yet set (grasp cap up to the pre-contact cap, then the clamp).
void satisfy_relations(World& w, const std::string& key, double delta) {
    std::map<std::string, bool> fixed{{key, true}};
    for (int pass = 0; pass < 8; ++pass) {
        for (const d::Relation& r : d::relations()) {
            const double k = w.get(r.key), o = r.scale * w.get(r.other);
            const bool ok = r.side == d::Side::kAtLeast ? k >= o : r.side == d::Side::kAbove ? k > o
                          : r.side == d::Side::kAtMost  ? k <= o : k < o;
            if (ok) continue;
            const double nudge = r.side == d::Side::kAbove ? delta : r.side == d::Side::kBelow ? -delta : 0;
            if (fixed[r.key]) {
                w.set[r.other] = (k - nudge) / r.scale;
                fixed[r.other] = true;
            } else {
                w.set[r.key] = o + nudge;
                fixed[r.key] = true;
            }
        }
    }
}

void expect_accepted(const d::Spec& s, double v) {
    World w;
    w.set[s.path] = v;
    satisfy_relations(w, s.path, step(s) / 10);
    Values vals{{s.path, toml_number(s, v)}};
    for (const auto& [k, x] : w.set)
        if (k != s.path) vals.push_back({k, toml_number(w.spec(k), x)});
    const std::string text = config_text(vals);
    TeleopConfig c;
    std::string err;
    if (!parse_config(text, "teleop.toml", &c, &err)) fail_msg("%s = %.17g refused:\n%s\n%s", s.path, v, err.c_str(), text.c_str());
    const std::vector<d::Spec> got = d::schema(c);
    for (const d::Spec& g : got) {
        if (std::string(g.path) != s.path) continue;
        double back = 0;
        if (g.type == d::Type::kDouble) back = *static_cast<const double*>(g.field);
        else if (g.type == d::Type::kInt) back = *static_cast<const int*>(g.field);
        else if (g.type == d::Type::kUint32) back = *static_cast<const std::uint32_t*>(g.field);
        else back = *static_cast<const std::uint16_t*>(g.field);
        if (back != v) fail_msg("%s = %.17g read back as %.17g", s.path, v, back);
    }
}

void expect_refused(const d::Spec& s, double v) {
    const std::string text = config_text({{s.path, toml_number(s, v)}});
    TeleopConfig c;
    std::string err;
    if (parse_config(text, "teleop.toml", &c, &err)) fail_msg("%s = %.17g accepted", s.path, v);
    const std::string want = std::string("teleop.toml:1: key '") + s.path + "': " + d::number_text(v) + " is outside " +
                             d::interval(s.lo, s.lo_open, s.hi, s.hi_open) + (*s.why ? std::string(": ") + s.why : "");
    if (err != want) fail_msg("%s = %.17g:\n got: %s\nwant: %s", s.path, v, err.c_str(), want.c_str());
}

std::string parse_error(const std::string& text) {
    TeleopConfig c;
    std::string err;
    if (parse_config(text, "teleop.toml", &c, &err)) fail_msg("config unexpectedly accepted:\n%s", text.c_str());
    return err;
}

void expect_error(const std::string& text, const std::string& want) {
    const std::string err = parse_error(text);
    if (err.find(want) == std::string::npos) fail_msg("error:\n%s\ndoes not contain:\n%s", err.c_str(), want.c_str());
}

const std::string kMaster = config_text({});  // 6 lines; a [table] after it starts on line 7

}  // namespace

// "Every gain and cap has a range": no number key is left open-ended.
static void every_number_key_has_a_finite_range(void**) {
    TeleopConfig c;
    int n = 0;
    for (const d::Spec& s : d::schema(c)) {
        if (!d::is_numeric(s.type)) continue;
        ++n;
        if (!std::isfinite(s.lo) || !std::isfinite(s.hi) || !(s.lo < s.hi))
            fail_msg("%s has no finite range: %s", s.path, d::interval(s.lo, s.lo_open, s.hi, s.hi_open).c_str());
    }
    assert_true(n > 55);
}

static void every_boundary_accepted_just_outside_refused(void**) {
    TeleopConfig c;
    int checked = 0;
    for (const d::Spec& s : d::schema(c)) {
        if (!d::is_numeric(s.type)) continue;
        const double e = step(s);
        expect_accepted(s, s.lo_open ? s.lo + e : s.lo);
        expect_accepted(s, s.hi_open ? s.hi - e : s.hi);
        expect_refused(s, s.lo_open ? s.lo : s.lo - e);
        expect_refused(s, s.hi_open ? s.hi : s.hi + e);
        ++checked;
    }
    std::printf("  %d keys, 4 values each\n", checked);
}

// The example: this master config passed --check and then drove the hand to 14.7 N.
static void absurd_gains_are_refused(void**) {
    const std::string err = parse_error(kMaster + "[control.mapping]\nalpha_deg_per_m = 1000\nkp_max_deg_per_m = 1e6\n");
    assert_string_equal(err.c_str(),
                        "teleop.toml:8: key 'control.mapping.alpha_deg_per_m': 1000 is outside [0, 10]\n"
                        "teleop.toml:9: key 'control.mapping.kp_max_deg_per_m': 1e6 is outside [10, 5000]");
    expect_error(kMaster + "[control.force]\nk_f = 70\n", "teleop.toml:8: key 'control.force.k_f': 70 is outside [0.1, 2]");
    expect_error(kMaster + "[control.mapping]\nc_deg_per_m = -1e4\n",
                 "teleop.toml:8: key 'control.mapping.c_deg_per_m': -10000 is outside [-5000, 5000]");
    expect_error(kMaster + "[control.contact]\nfilter_window = 0\n",
                 "teleop.toml:8: key 'control.contact.filter_window': 0 is outside [1, 64]");
    expect_error(kMaster + "[rt.io]\ncpu = 1024\n", "teleop.toml:8: key 'rt.io.cpu': 1024 is outside [-1, 1023]");
}

static void caps_never_above_the_hardware(void**) {
    const std::string hand = ": the BH8-280's fingertip force is 2 kg (19.6 N)";
    expect_error(kMaster + "[control.force]\nfinger_force_clamp_n = 20\n",
                 "teleop.toml:8: key 'control.force.finger_force_clamp_n': 20 is outside (0, 19.6]" + hand);
    expect_error(kMaster + "[control.force]\nfinger_force_clamp_n = 19.7\ngrasp_cap_n = 19.7\n",
                 "teleop.toml:9: key 'control.force.grasp_cap_n': 19.7 is outside (0, 19.6]" + hand);
    expect_error(kMaster + "[control.precontact]\nabort_force_n = 25\n",
                 "teleop.toml:8: key 'control.precontact.abort_force_n': 25 is outside (0, 19.6]" + hand);
    expect_error(kMaster + "[control.force]\nfalcon_force_limit_n = 9\n",
                 "teleop.toml:8: key 'control.force.falcon_force_limit_n': 9 is outside (0, 8.9]: the Falcon's maximum force is 8.9 N");
    // at the limits: accepted
    TeleopConfig c;
    std::string err;
    const std::string top = kMaster + "[control.force]\nfinger_force_clamp_n = 19.6\ngrasp_cap_n = 19.6\nprecontact_cap_n = 19.6\n"
                                      "falcon_force_limit_n = 8.9\n[control.precontact]\nabort_force_n = 19.6\n";
    if (!parse_config(top, "teleop.toml", &c, &err)) fail_msg("%s", err.c_str());
}

static void relations_between_keys(void**) {
    const std::string m = kMaster;
    expect_error(m + "[control.mapping]\nkp_constant_deg_per_m = 50\n",
                 "teleop.toml:8: key 'control.mapping.kp_constant_deg_per_m': 50 is outside [100, 1200] "
                 "(must be ≥ kp_min_deg_per_m = 100 and ≤ kp_max_deg_per_m = 1200)");
    expect_error(m + "[control.mapping]\nkp_min_deg_per_m = 500\nkp_max_deg_per_m = 300\nkp_constant_deg_per_m = 400\n",
                 "teleop.toml:9: key 'control.mapping.kp_max_deg_per_m': 300 is outside [500, 5000] (must be ≥ kp_min_deg_per_m = 500)");
    // a default that another key makes invalid: named, marked, and on no line
    expect_error(m + "[control.mapping]\nkp_min_deg_per_m = 2000\n",
                 "teleop.toml: key 'control.mapping.kp_max_deg_per_m': 1200 (the default) is outside [2000, 5000] "
                 "(must be ≥ kp_min_deg_per_m = 2000)");
    expect_error(m + "[control.force]\nprecontact_cap_n = 8\n",
                 "teleop.toml:8: key 'control.force.precontact_cap_n': 8 is outside (0, 7] (must be ≤ grasp_cap_n = 7)");
    expect_error(m + "[control.force]\ngrasp_cap_n = 16\n",
                 "teleop.toml:8: key 'control.force.grasp_cap_n': 16 is outside (0, 15] (must be ≤ finger_force_clamp_n = 15)");
    expect_error(m + "[control.force]\nfinger_force_clamp_n = 6\n",
                 "teleop.toml: key 'control.force.grasp_cap_n': 7 (the default) is outside (0, 6] (must be ≤ finger_force_clamp_n = 6)");
    expect_error(m + "[control.contact]\non_torque = 0.04\noff_torque = 0.04\n",
                 "teleop.toml:9: key 'control.contact.off_torque': 0.04 is outside [0, 0.04) (must be < on_torque = 0.04)");
    expect_error(m + "[control.precontact]\nabort_force_n = 1.5\n",
                 "teleop.toml:8: key 'control.precontact.abort_force_n': 1.5 is outside [2, 19.6] (must be ≥ force.precontact_cap_n = 2)");
    expect_error(m + "[control.estimator]\np0 = 1e9\n",
                 "teleop.toml: key 'control.estimator.p_trace_max': 1e8 (the default) is outside [2e9, 1e15] (must be ≥ 2·p0 = 2e9)");
    // a key refused for its own range is not also reported for its relations
    const std::string err = parse_error(m + "[control.force]\ngrasp_cap_n = 30\n");
    assert_true(err.find('\n') == std::string::npos);
}

// The estimator banks over one unknown at a time: estimating n needs the contact angle given, and
// both are keys, so a config can choose either (docs/estimator.md).
static void one_estimator_bank_at_a_time(void**) {
    const std::string m = kMaster + "[control.estimator]\n";
    expect_error(m + "exponent_mode = \"estimated\"\nmeasure = \"secant_at_torque\"\n",
                 "teleop.toml: key 'control.estimator.onset_mode': estimate either n (exponent_mode) or the contact "
                 "angle (onset_mode), not both, got 1 (the default)");
    TeleopConfig c;
    std::string err;
    assert_true(parse_config(m + "exponent_mode = \"estimated\"\nmeasure = \"secant_at_torque\"\nonset_mode = \"given\"\n",
                             "teleop.toml", &c, &err));
    assert_int_equal(static_cast<int>(c.control.estimator.onset_mode), static_cast<int>(teleop::control::OnsetMode::given));
    assert_string_equal(parse_error(m + "onset_mode = \"guessed\"\n").c_str(),
                        "teleop.toml:8: key 'control.estimator.onset_mode': must be one of \"given\", \"estimated\", got \"guessed\" (a string)");
}

static void ports_from_1(void**) {
    std::string m = kMaster;
    m.replace(m.find("bind_port = 47800"), 17, "bind_port = 0");
    assert_string_equal(parse_error(m).c_str(), "teleop.toml:5: key 'link.bind_port': 0 is outside [1, 65535]");
    m = kMaster;
    m.replace(m.find("peer_port = 47801"), 17, "peer_port = 65536");
    assert_string_equal(parse_error(m).c_str(), "teleop.toml:4: key 'link.peer_port': 65536 is outside [1, 65535]");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_number_key_has_a_finite_range),
        cmocka_unit_test(every_boundary_accepted_just_outside_refused),
        cmocka_unit_test(absurd_gains_are_refused),
        cmocka_unit_test(caps_never_above_the_hardware),
        cmocka_unit_test(relations_between_keys),
        cmocka_unit_test(one_estimator_bank_at_a_time),
        cmocka_unit_test(ports_from_1),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
