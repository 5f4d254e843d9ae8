// The object file's loader (drivers/hand_emu/objects_file.cpp): the deployed file and the
// estimator suites' set load with every field; each kind of bad file gets its own message naming
// the file, the line and the key, as the config parser's do.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "drivers/hand_emu/finger_physics.hpp"
#include "drivers/hand_emu/objects.hpp"
#include "tests/support/objects_file.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using hand_emu::HuntCrossley;
using hand_emu::ObjectTable;

namespace {

// One object, line by line (line 1 is [[object]]); `replace` swaps the line starting with its
// key for another text ("" drops it), `extra` goes after the last line.
std::string object_text(const std::string& name, const std::string& key = "", const std::string& line = "",
                        const std::string& extra = "") {
    const std::string lines[] = {
        "[[object]]",
        "name = \"" + name + "\"",
        "label = \"an object\"",
        "k = 2.5",
        "n = 1.5",
        "lambda = 0.75",
        "contact_angle_rad = [0.45, 0.45, 0.50]",
        "[object.provenance]",
        "k = \"a source for k\"",
        "n = \"a source for n\"",
        "lambda = \"a source for lambda\"",
        "contact_angle_rad = \"a source for the angles\"",
    };
    std::string t;
    bool in_provenance = false;
    for (const std::string& l : lines) {
        in_provenance = in_provenance || l == "[object.provenance]";
        const std::string k = l.substr(0, l.find(' '));
        const std::string qualified = in_provenance && l[0] != '[' ? "provenance." + k : k;
        if (!key.empty() && qualified == key) {
            if (!line.empty()) t += line + "\n";
            continue;
        }
        t += l + "\n";
    }
    return t + extra;
}

std::string parse_error(const std::string& text) {
    ObjectTable t;
    std::string error;
    if (hand_emu::parse_objects(text, "t.toml", &t, &error)) return "(loaded)";
    return error;
}

void expect_error(const std::string& text, const std::string& message) {
    const std::string e = parse_error(text);
    if (e.find(message) == std::string::npos)
        fail_msg("file:\n%s\ngave:\n%s\nwanted: %s", text.c_str(), e.c_str(), message.c_str());
}

}  // namespace

static void deployed_file_loads_every_field(void**) {
    const ObjectTable& t = test::objects();
    assert_int_equal(t.objects().size(), 5);
    assert_string_equal(t.names().c_str(), "plush-doll, ocean-ball, tennis-ball, toy-egg, water-bottle");
    for (const HuntCrossley& o : t.objects()) {
        assert_false(o.label.empty());
        assert_true(o.k > 0 && o.n > 0 && o.n <= 3 && o.lambda >= 0);
        for (double a : o.contact_angle) assert_true(a > 0);
        for (const std::string* p : {&o.provenance.k, &o.provenance.n, &o.provenance.lambda, &o.provenance.contact_angle})
            assert_false(p->empty());
    }
    // ids: the 1-based position in the file, 0 for none
    const HuntCrossley* egg = t.find("toy-egg");
    assert_non_null(egg);
    assert_int_equal(t.id_of(egg), 4);
    assert_ptr_equal(t.by_id(4), egg);
    assert_null(t.by_id(0));
    assert_null(t.by_id(6));
    assert_int_equal(t.id_of(nullptr), 0);
    assert_null(t.find("tennis_ball"));
    // the estimator suites' set: another file of the same form
    const ObjectTable e = test::load_object_file("tests/control/objects-exponents.toml");
    assert_int_equal(e.objects().size(), 4);
    assert_true(e.find("hard-n11")->n == 1.1);
}

static void good_text_in_memory(void**) {
    ObjectTable t;
    std::string error;
    const std::string text = "# two objects, integers where numbers go\n" + object_text("a", "k", "k = 3") +
                             object_text("b-2", "n", "n = 3");
    assert_true(hand_emu::parse_objects(text, "t.toml", &t, &error));
    assert_string_equal(t.source().c_str(), "t.toml");
    assert_int_equal(t.objects().size(), 2);
    assert_true(t.find("a")->k == 3.0);
    assert_true(t.find("b-2")->n == 3.0);
    assert_true(t.find("a")->contact_angle[2] == 0.50);
    assert_string_equal(t.find("a")->provenance.lambda.c_str(), "a source for lambda");
}

static void each_bad_field_has_its_message(void**) {
    // a missing field, on the line of its [[object]]
    expect_error(object_text("a", "lambda"), "t.toml:1: [[object]] number 1 (a): missing key 'lambda'");
    expect_error(object_text("a") + object_text("b", "name"), "t.toml:13: [[object]] number 2: missing key 'name'");
    // numbers out of range, on the value's line
    expect_error(object_text("a", "k", "k = -2.5"), "t.toml:4: key 'object[1].k' (a): must be a number > 0, got -2.5");
    expect_error(object_text("a", "k", "k = 0"), "key 'object[1].k' (a): must be a number > 0, got 0");
    expect_error(object_text("a", "k", "k = \"stiff\""), "key 'object[1].k' (a): must be a number > 0, got \"stiff\" (a string)");
    expect_error(object_text("a", "n", "n = 0"), "t.toml:5: key 'object[1].n' (a): must be a number in (0, 3], got 0");
    expect_error(object_text("a", "n", "n = 3.5"), "key 'object[1].n' (a): must be a number in (0, 3], got 3.5");
    expect_error(object_text("a", "n", "n = -1.5"), "key 'object[1].n' (a): must be a number in (0, 3], got -1.5");
    expect_error(object_text("a", "n", "n = nan"), "key 'object[1].n' (a): must be a number in (0, 3], got nan");
    expect_error(object_text("a", "lambda", "lambda = -0.1"), "t.toml:6: key 'object[1].lambda' (a): must be a number >= 0, got -0.1");
    expect_error(object_text("a", "contact_angle_rad", "contact_angle_rad = [0.45, 0.45]"),
                 "t.toml:7: key 'object[1].contact_angle_rad' (a): must be 3 angles in rad (F1, F2, F3) from 0 to 2.44");
    expect_error(object_text("a", "contact_angle_rad", "contact_angle_rad = [0.45, 3.0, 0.5]"),
                 "key 'object[1].contact_angle_rad' (a): must be 3 angles in rad (F1, F2, F3) from 0 to 2.44 (the inner link's 140 deg), got 3");
    expect_error(object_text("a", "label", "label = \"\""), "t.toml:3: key 'object[1].label' (a): must be a non-empty string");
    // names: a kebab-case id, once per file
    expect_error(object_text("Tennis_Ball"), "t.toml:2: key 'object[1].name': must be a kebab-case id");
    expect_error(object_text("a") + object_text("a"), "t.toml:14: key 'object[2].name' (a): names an object already in the file");
    // unknown keys, with the line they are on
    expect_error(object_text("a", "", "", "stiffness = 3\n"), "t.toml:13: unknown key 'object[1].provenance.stiffness' (a)");
    expect_error(object_text("a", "lambda", "lambda = 0.75\ndamping = 0.1"), "t.toml:7: unknown key 'object[1].damping' (a)");
    expect_error("version = 2\n" + object_text("a"), "t.toml:1: unknown key 'version' (an object file holds [[object]] tables)");
    // provenance: a source for every number
    expect_error(object_text("a", "provenance.n"), "t.toml:8: key 'object[1].provenance' (a): missing key 'n' (where that number comes from)");
    expect_error(object_text("a", "provenance.k", "k = \"\""), "t.toml:9: key 'object[1].provenance.k' (a): must say where the number comes from");
    // the file as a whole
    expect_error("# nothing here\n", "t.toml: needs one [[object]] table per object");
    expect_error("object = 3\n", "t.toml:1: needs one [[object]] table per object");
    expect_error("[[object]\n", "t.toml:1:");
    expect_error("[[object]\n", "TOML syntax error");
    // every problem at once, one line each
    const std::string two = parse_error(object_text("a", "k", "k = -1") + object_text("b", "n", "n = 4"));
    assert_non_null(strstr(two.c_str(), "key 'object[1].k' (a)"));
    assert_non_null(strstr(two.c_str(), "\nt.toml:17: key 'object[2].n' (b)"));
}

// The finger's link solve (Newton inside the bisection bracket) meets its equation: the drive
// spring's torque equals the object's Hunt-Crossley torque at the solved angle and rate, for soft
// and hard objects, closing fast and slow, opening, and at the clutch.
static void finger_link_solve_meets_its_equation(void**) {
    const double exps[] = {1.0, 1.27, 1.5, 2.3};
    const double ks[] = {0.05, 2.5, 60.0};
    int contacts = 0;
    for (double n : exps)
        for (double k : ks) {
            HuntCrossley o;
            o.k = k;
            o.n = n;
            o.lambda = 0.3 * k;
            hand_emu::FingerParams p{};
            p.counts_per_rad = 60000;
            p.q_max = 2.4;
            p.units_per_nm = 100;
            hand_emu::FingerPhysics f(p, 0.44);
            f.set_object(&o, 0.45);
            double worst = 0;
            for (int i = 0; i < 3000; ++i) {
                const double cmd = i < 2000 ? 40.0 + 30.0 * std::sin(i * 0.01) : -60.0;  // close, then open
                f.step(1e-3, cmd);
                const hand_emu::FingerState& st = f.state();
                if (!st.in_contact) continue;
                ++contacts;
                const double obj = hand_emu::contact_torque(o, st.q - 0.45, st.q_dot);
                worst = std::fmax(worst, std::fabs(st.torque - obj) / std::fmax(1.0, std::fabs(obj)));
            }
            assert_true(worst < 1e-9);
        }
    assert_true(contacts > 1000);  // the scenario does press the objects
}

static void missing_file_names_it(void**) {
    ObjectTable t;
    std::string error;
    assert_false(hand_emu::load_objects("/nonexistent/objects.toml", &t, &error));
    assert_string_equal(error.c_str(), "cannot read object file /nonexistent/objects.toml: No such file or directory");
    assert_true(t.objects().empty());  // nothing half-loaded
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(deployed_file_loads_every_field),
        cmocka_unit_test(good_text_in_memory),
        cmocka_unit_test(each_bad_field_has_its_message),
        cmocka_unit_test(missing_file_names_it),
        cmocka_unit_test(finger_link_solve_meets_its_equation),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
