// Byte-exact puck frames against vectors written from shared/docs/barretthand-can.md, and decoding
// of every reply form.
#include "tests/support/cmocka.hpp"

#include <cmath>
#include <cstring>
#include <string>

#include "drivers/barrett/convert.hpp"
#include "drivers/barrett/properties.hpp"
#include "drivers/barrett/puck.hpp"

using namespace teleop;
using namespace teleop::barrett;

static void expect_frame(const can::Frame& f, std::uint32_t id, std::initializer_list<int> bytes) {
    assert_int_equal(f.id, id);
    assert_int_equal(f.dlc, bytes.size());
    int i = 0;
    for (int b : bytes) assert_int_equal(f.data[i++], b);
}

static const PropertyTable& t175() {
    std::string why;
    const PropertyTable* t = motor_table(175, 11, &why);
    assert_non_null(t);
    return *t;
}

static void ids_and_groups(void**) {
    assert_int_equal(directed_id(kHostId, kF1), 0x00B);
    assert_int_equal(directed_id(kHostId, kSpread), 0x00E);
    assert_int_equal(group_id(kHostId, kGroupHand), 0x405);
    assert_int_equal(group_id(kF1, kGroupReply), 0x566);
    assert_int_equal(group_id(kSpread, kGroupReply), 0x5C6);
    assert_int_equal(group_id(kF1, kGroupPosition), 0x563);
    assert_int_equal(group_id(kSpread, kGroupPosition), 0x5C3);
    const IdFields f = split_id(0x5A6);
    assert_true(f.group);
    assert_int_equal(f.from, kF3);
    assert_int_equal(f.to, kGroupReply);
}

static void wake_get_set_hi_vectors(void**) {
    const PropertyTable& mon = monitor_table();
    // MAN-D: wake puck 1 = id 0x001, DLC 4, 85 00 02 00
    expect_frame(encode_set(directed_id(kHostId, 1), mon[Prop::STAT], kStatReady, 4), 0x001,
                 {0x85, 0x00, 0x02, 0x00});
    expect_frame(encode_set(directed_id(kHostId, kF1), mon[Prop::STAT], kStatReady, 4), 0x00B,
                 {0x85, 0x00, 0x02, 0x00});
    const PropertyTable& t = t175();
    // MAN-D: "move to DP" = 9D 00 13 00
    expect_frame(encode_set(directed_id(kHostId, kF2), t[Prop::CMD], static_cast<int>(Cmd::kMove), 4),
                 0x00C, {0x9D, 0x00, 0x13, 0x00});
    // HI = CMD 13
    expect_frame(encode_set(directed_id(kHostId, kSpread), t[Prop::CMD], static_cast<int>(Cmd::kHi), 4),
                 0x00E, {0x9D, 0x00, 0x0D, 0x00});
    // the same CMD in libbarrett's 32-bit form
    expect_frame(encode_set(directed_id(kHostId, kF1), t[Prop::CMD], 13, 6), 0x00B,
                 {0x9D, 0x00, 0x0D, 0x00, 0x00, 0x00});
    // GET STAT directed, group GET P and SG
    expect_frame(encode_get(directed_id(kHostId, 7), mon[Prop::STAT]), 0x007, {0x05});
    expect_frame(encode_get(group_id(kHostId, kGroupHand), t[Prop::P]), 0x405, {0x30});
    expect_frame(encode_get(group_id(kHostId, kGroupHand), t[Prop::SG]), 0x405, {0x19});
    // SET P = 100000 (0x000186A0), DLC 6; negative 32-bit; MODE 3 as DLC 4
    expect_frame(encode_set(directed_id(kHostId, kF1), t[Prop::P], 100000, 6), 0x00B,
                 {0xB0, 0x00, 0xA0, 0x86, 0x01, 0x00});
    expect_frame(encode_set(directed_id(kHostId, kF3), t[Prop::P], -2, 6), 0x00D,
                 {0xB0, 0x00, 0xFE, 0xFF, 0xFF, 0xFF});
    expect_frame(encode_set(group_id(kHostId, kGroupHand), t[Prop::MODE], 3, 4), 0x405,
                 {0x88, 0x00, 0x03, 0x00});
    // GET to an arbitrary property keeps bit 7 clear even when given a SET-looking id
    expect_frame(encode_get(0x00B, 0xB0), 0x00B, {0x30});
}

static void property_reply_forms(void**) {
    PropertyReply r{};
    can::Frame f{};
    f.id = 0x566;
    f.dlc = 4;
    const std::uint8_t sg[] = {0x99, 0x00, 0x00, 0x08};  // SG = 2048
    std::memcpy(f.data, sg, 4);
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kOk);
    assert_int_equal(r.from, kF1);
    assert_int_equal(r.prop, 25);
    assert_int_equal(r.value, 2048);
    // sign extension from the top byte received: 16-bit and 32-bit
    const std::uint8_t neg16[] = {0x88, 0x00, 0xFF, 0xFF};
    std::memcpy(f.data, neg16, 4);
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kOk);
    assert_int_equal(r.value, -1);
    const std::uint8_t v8000[] = {0x88, 0x00, 0x00, 0x80};
    std::memcpy(f.data, v8000, 4);
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kOk);
    assert_int_equal(r.value, -32768);
    f.id = 0x5C6;
    f.dlc = 6;
    const std::uint8_t neg32[] = {0xB0, 0x00, 0x60, 0x79, 0xFE, 0xFF};  // -100000
    std::memcpy(f.data, neg32, 6);
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kOk);
    assert_int_equal(r.from, kSpread);
    assert_int_equal(r.value, -100000);
    const std::uint8_t pos32[] = {0xB0, 0x00, 0x00, 0x00, 0x00, 0x80};
    std::memcpy(f.data, pos32, 6);
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kOk);
    assert_int_equal(r.value, INT32_MIN);
    // malformed forms
    f.dlc = 5;
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kBadDlc);
    f.dlc = 4;
    f.data[0] = 0x19;
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kMissingSetBit);
    f.data[0] = 0x99;
    f.data[1] = 1;
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kNonZeroPad);
    f.data[1] = 0;
    f.id = 0x563;
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kWrongGroup);
    f.id = 0x00B;  // a host request is not a reply
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kNotFromPuck);
    f.id = 0x406;  // FROM 0 = host
    assert_int_equal(decode_property_reply(f, r), DecodeStatus::kNotFromPuck);
    // round trip through the puck-side encoder
    const can::Frame e = encode_property_reply(kF2, 25, -1234, 4);
    assert_int_equal(e.id, 0x586);
    assert_int_equal(decode_property_reply(e, r), DecodeStatus::kOk);
    assert_int_equal(r.value, -1234);
}

static void position_reply_forms(void**) {
    // 100000 = 0x0186A0: byte0 = 0x01 | 0x80 as real pucks send it
    const std::int32_t sec = -5;
    const can::Frame f6 = encode_position_reply(kF1, 100000, &sec, true);
    expect_frame(f6, 0x563, {0x81, 0x86, 0xA0, 0xBF, 0xFF, 0xFB});
    PositionReply p{};
    assert_int_equal(decode_position_reply(f6, p), DecodeStatus::kOk);
    assert_int_equal(p.from, kF1);
    assert_int_equal(p.motor, 100000);
    assert_true(p.has_secondary);
    assert_int_equal(p.secondary, -5);
    // the WAM manual's form with bits 7..6 clear decodes the same
    const can::Frame f3 = encode_position_reply(kSpread, -1, nullptr, false);
    expect_frame(f3, 0x5C3, {0x3F, 0xFF, 0xFF});
    assert_int_equal(decode_position_reply(f3, p), DecodeStatus::kOk);
    assert_int_equal(p.motor, -1);
    assert_false(p.has_secondary);
    // extremes of the 22-bit range
    std::uint8_t b[3];
    pack22(2097151, b, true);
    assert_int_equal(unpack22(b), 2097151);
    pack22(-2097152, b, true);
    assert_int_equal(b[0], 0xA0);
    assert_int_equal(unpack22(b), -2097152);
    can::Frame bad = f3;
    bad.dlc = 4;
    assert_int_equal(decode_position_reply(bad, p), DecodeStatus::kBadDlc);
    bad.dlc = 0;
    assert_int_equal(decode_position_reply(bad, p), DecodeStatus::kBadDlc);
}

static void packed_torque_vector(void**) {
    const std::int32_t t[4] = {1, -1, 8191, -9000};  // the last saturates to -8191
    const can::Frame f = encode_packed_torque(0x405, 42, t);
    expect_frame(f, 0x405, {0xAA, 0x00, 0x07, 0xFF, 0xF7, 0xFF, 0xE0, 0x01});
    std::int32_t back[4];
    assert_true(decode_packed_torque(f, back));
    assert_int_equal(back[0], 1);
    assert_int_equal(back[1], -1);
    assert_int_equal(back[2], 8191);
    assert_int_equal(back[3], -8191);
}

static void request_parsing(void**) {
    Request r{};
    can::Frame f = encode_set(0x00B, 48, -70000, 6);
    assert_true(parse_request(f, r));
    assert_true(r.is_set);
    assert_int_equal(r.value, -70000);
    f = encode_set(0x00B, 8, 3, 4);
    assert_true(parse_request(f, r));
    assert_int_equal(r.value, 3);
    f = encode_get(0x405, 25);
    assert_true(parse_request(f, r));
    assert_false(r.is_set);
    f.dlc = 0;
    assert_false(parse_request(f, r));
    f = encode_set(0x00B, 48, 1, 6);
    f.dlc = 2;
    assert_false(parse_request(f, r));
    f.dlc = 8;
    assert_false(parse_request(f, r));
}

static void property_tables_by_version(void**) {
    std::string why;
    const PropertyTable* a = motor_table(175, 11, &why);
    const PropertyTable* b = motor_table(160, 12, &why);
    const PropertyTable* c = motor_table(132, 13, &why);
    assert_non_null(a);
    assert_non_null(b);
    assert_non_null(c);
    for (Prop p : {Prop::P, Prop::SG, Prop::MODE, Prop::CMD, Prop::HOLD, Prop::T}) {
        assert_int_equal((*a)[p], (*b)[p]);
        assert_int_equal((*a)[p], (*c)[p]);
    }
    assert_int_equal((*a)[Prop::HOLD], 77);
    assert_int_equal((*a)[Prop::P], 48);
    assert_true(a->is_wide(Prop::P));
    assert_false(a->is_wide(Prop::SG));
    assert_true(a->has(Prop::IHIT));
    assert_false(b->has(Prop::IHIT));
    assert_true(b->has(Prop::TACTID));
    assert_false(c->has(Prop::TACT));
    assert_true(motor_table(142, 11, &why)->has(Prop::TACT));
    assert_false(motor_table(142, 11, &why)->has(Prop::TACTID));
    assert_int_equal(a->find(25), Prop::SG);
    assert_int_equal(a->find(127), Prop::kCount);
    assert_int_equal(monitor_table()[Prop::STAT], 5);
    assert_false(monitor_table().has(Prop::P));
    why.clear();
    assert_null(motor_table(131, 14, &why));
    assert_true(why.find("131") != std::string::npos);
    assert_true(why.find("puck 14") != std::string::npos);
}

static void conversions(void**) {
    assert_true(std::abs(kInnerCountsPerRad - 81487.3) < 0.1);
    assert_true(std::abs(kSpreadCountsPerRad - 11408.2) < 0.1);
    assert_true(std::abs(kSecondaryCountsPerRad - 32594.9) < 0.1);
    assert_int_equal(rad_to_counts(kInnerMax, kInnerCountsPerRad), 199111);  // 140° (OWD, RCPRG)
    assert_int_equal(rad_to_counts(kSpreadMax, kSpreadCountsPerRad), 35840);  // 180°
    assert_true(std::abs(counts_to_rad(199111, kInnerCountsPerRad) - kInnerMax) < 1e-5);
    assert_int_equal(rad_to_counts(1e9, kInnerCountsPerRad), kMaxCounts);  // saturates to 22 bits
    assert_int_equal(rad_to_counts(-1e9, kInnerCountsPerRad), -kMaxCounts);
    assert_int_equal(rad_to_counts(std::nan(""), kInnerCountsPerRad), 0);
    StrainCalibration c;
    assert_true(c.to_torque(2048) == 0.0);
    assert_true(std::abs(c.to_torque(3072) - 0.5) < 1e-12);
    assert_int_equal(c.to_raw(0.5), 3072);
    assert_int_equal(c.to_raw(7.0), 4095);
    assert_int_equal(c.to_raw(-7.0), 0);
    StrainCalibration custom{2000.0, 0.001};
    assert_true(std::abs(custom.to_torque(2100) - 0.1) < 1e-12);
    assert_int_equal(custom.to_raw(custom.to_torque(1234)), 1234);
    // breakaway: motor runs ahead of 2.5 x the secondary encoder
    assert_false(breakaway(100000, 40000, 9500));
    assert_true(breakaway(110000, 40000, 9500));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ids_and_groups),        cmocka_unit_test(wake_get_set_hi_vectors),
        cmocka_unit_test(property_reply_forms),  cmocka_unit_test(position_reply_forms),
        cmocka_unit_test(packed_torque_vector),  cmocka_unit_test(request_parsing),
        cmocka_unit_test(property_tables_by_version), cmocka_unit_test(conversions),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
