// The C++ codec against the golden vectors and the spec's worked examples.
#include <cstdio>
#include <cstring>
#include <string>

#include "crc16.h"
#include "doctest_include.h"
#include "line_reader.h"
#include "protocol.h"
#include "support.h"

namespace {

std::string describe(const proto::Message& m) {
    char out[256];
    const size_t n = proto::describe(m, out, sizeof out);
    return std::string(out, n);
}

std::string encode(const proto::Message& m) {
    char out[proto::MAX_LINE_BYTES];
    const size_t n = proto::encode(m, out, sizeof out);
    return std::string(out, n);
}

uint16_t crc_bitwise(const std::string& s) {  // SPEC.md section 1, bit by bit
    uint16_t crc = 0xFFFF;
    for (unsigned char b : s) {
        crc ^= uint16_t(b << 8);
        for (int i = 0; i < 8; ++i) crc = (crc & 0x8000) ? uint16_t((crc << 1) ^ 0x1021) : uint16_t(crc << 1);
    }
    return crc;
}

}  // namespace

TEST_CASE("every golden vector decodes as in Python") {
    const auto vectors = load_golden_vectors(g_vectors_path);
    REQUIRE(vectors.size() >= 90);
    int ok = 0, err = 0;
    for (const auto& v : vectors) {
        proto::Message m;
        const proto::Reason r = proto::decode(v.line.data(), v.line.size(), m);
        const std::string where = "vectors.txt:" + std::to_string(v.number);
        if (v.valid) {
            CHECK_MESSAGE(r == proto::Reason::Ok, where, " got ", proto::reason_code(r));
            CHECK_MESSAGE(describe(m) == v.expected, where);
            // and back: the one canonical spelling, byte for byte
            CHECK_MESSAGE(encode(m) == v.line + "\n", where);
            ++ok;
        } else {
            CHECK_MESSAGE(std::string(proto::reason_code(r)) == v.expected, where);
            ++err;
        }
    }
    std::printf("golden vectors replayed: %d (%d ok, %d err)\n", ok + err, ok, err);
}

TEST_CASE("CRC-16/CCITT-FALSE: check value and the spec's worked example") {
    CHECK(crc16::compute("123456789", 9) == 0x29B1);
    CHECK(crc16::compute("I,7,42", 6) == 0xFE5E);
    const char* steps[] = {"I", "I,", "I,7", "I,7,", "I,7,4", "I,7,42"};
    const uint16_t after[] = {0x381D, 0x4FB5, 0x4A9F, 0x9360, 0xA50D, 0xFE5E};
    for (int i = 0; i < 6; ++i) CHECK(crc16::compute(steps[i], std::strlen(steps[i])) == after[i]);
    std::string all;
    for (int b = 0; b < 256; ++b) all += char(b);
    CHECK(crc16::compute(all.data(), all.size()) == crc_bitwise(all));
}

TEST_CASE("the C++ message table hashes to the protocol's EA40, or 85D8 with the side pair") {
    char sig[1024];
    const size_t n = proto::message_set_signature(sig, sizeof sig);
    REQUIRE(n > 0);
    const std::string signature(sig, n);
    CHECK(signature.substr(0, 3) == "v1;");
    CHECK(crc16::compute(sig, n) == proto::MESSAGE_SET_HASH);
    CHECK(proto::PROTOCOL_VERSION == 1);
    // SPEC.md section 4: the side ranger set is the base signature with R appended.
    const std::string r = ";R=t_ms:u0..4294967295,side_left_mm:o20..4000,side_right_mm:o20..4000";
    const std::string base = signature.substr(0, signature.size() - (UGV_SIDE_RANGERS ? r.size() : 0));
    CHECK(crc16::compute(base.data(), base.size()) == 0xEA40);
#if UGV_SIDE_RANGERS
    CHECK(proto::MESSAGE_SET_HASH == 0x85D8);
    CHECK(signature.substr(base.size()) == r);
#else
    CHECK(proto::MESSAGE_SET_HASH == 0xEA40);
    CHECK(signature.find(";R=") == std::string::npos);
#endif
}

TEST_CASE("R: the side pair's line in the side ranger set, an unknown type in the base set") {
    const std::string example = "$R,99,60000,480,-*4B1A";  // SPEC.md section 2, R
    proto::Message m;
    const proto::Reason reason = proto::decode(example.data(), example.size(), m);
#if UGV_SIDE_RANGERS
    REQUIRE(reason == proto::Reason::Ok);
    CHECK(describe(m) == "R seq=99 t_ms=60000 side_left_mm=480 side_right_mm=-");
    CHECK(encode(m) == example + "\n");

    proto::Message r;  // as Firmware::send_frame fills it
    r.type = 'R';
    r.seq = 99;
    r.set_u(0, 60000);
    r.set_u(1, 480);
    r.set_none(2);
    CHECK(encode(r) == example + "\n");
    proto::Message widest;
    widest.type = 'R';
    widest.seq = 65535;
    widest.set_u(0, 4294967295u);
    widest.set_u(1, 4000);
    widest.set_u(2, 4000);
    // protocol.codec_for(WITH_SIDE_RANGERS).encode(SideRanges(65535, 4294967295, 4000, 4000))
    CHECK(encode(widest) == "$R,65535,4294967295,4000,4000*A894\n");
    CHECK(encode(widest).size() == 35);  // SPEC.md section 6: R and S together 107 bytes at most
    widest.set_u(1, 19);  // below 20 mm
    CHECK(encode(widest).empty());
    // The host never sends R: a receiver of host lines counts it as the wrong direction.
    proto::StreamReceiver rx(proto::Sender::Host);
    proto::Message got;
    proto::StreamReceiver::Result last = proto::StreamReceiver::Result::Pending;
    for (char c : example + "\n") last = rx.feed(static_cast<uint8_t>(c), got);
    CHECK(last == proto::StreamReceiver::Result::Bad);
    CHECK(rx.reason() == proto::Reason::Direction);
#else
    CHECK(reason == proto::Reason::UnknownType);  // SPEC.md section 2: like any type of no set
    proto::Message r;
    r.type = 'R';
    CHECK(encode(r).empty());
#endif
}

TEST_CASE("encode: the firmware's own lines") {
    proto::Message h;
    h.type = 'H';
    h.seq = 0;
    h.set_word(0, "ugv-fw");
    h.set_word(1, "1.0.0");
    h.set_u(2, 1);
    h.set_u(3, 0xEA40);
    h.set_u(4, 12);
    CHECK(encode(h) == "$H,0,ugv-fw,1.0.0,1,EA40,12*93EA\n");

    proto::Message s;
    s.type = 'S';
    s.seq = 100;
    s.set_u(0, 60000);
    s.set_u(1, 850);
    s.set_u(2, 1200);
    s.set_none(3);
    s.set_u(4, 1234);
    s.set_i(5, 15000);
    s.set_i(6, -14800);
    s.set_u(7, 0);
    CHECK(encode(s) == "$S,100,60000,850,1200,-,1234,15000,-14800,00*16A4\n");

    proto::Message widest;
    widest.type = 'S';
    widest.seq = 65535;
    widest.set_u(0, 4294967295u);
    for (uint8_t k = 1; k <= 3; ++k) widest.set_u(k, 4000);
    widest.set_u(4, 3599);
    widest.set_i(5, INT32_MIN);
    widest.set_i(6, INT32_MIN);
    widest.set_u(7, 0xFF);
    CHECK(encode(widest).size() == 72);  // SPEC: the longest valid line, LF included

    proto::Message e;
    e.type = 'E';
    e.seq = 3;
    e.set_word(0, "CAL");
    e.set_i(1, INT32_MIN);
    CHECK(encode(e) == "$E,3,CAL,-2147483648*1C0B\n");

    proto::Message p;
    p.type = 'P';
    p.seq = 5;
    p.set_u(0, 42);
    p.set_u(1, 123456);
    CHECK(encode(p) == "$P,5,42,123456*0960\n");
}

TEST_CASE("encode refuses values outside their range, as fields.py format does") {
    proto::Message s;
    s.type = 'S';
    s.set_u(1, 19);  // below 20 mm
    for (uint8_t k : {2, 3}) s.set_u(k, 20);
    CHECK(encode(s).empty());
    s.set_u(1, 4001);
    CHECK(encode(s).empty());
    s.set_u(1, 20);
    s.set_u(4, 3600);
    CHECK(encode(s).empty());
    s.set_u(4, 0);
    s.set_u(7, 0x100);
    CHECK(encode(s).empty());
    s.set_u(7, 0);
    CHECK_FALSE(encode(s).empty());

    proto::Message e;
    e.type = 'E';
    e.set_word(0, "FAIL$SAFE");
    CHECK(encode(e).empty());
    proto::Message unknown;
    unknown.type = 'Z';
    CHECK(encode(unknown).empty());
    char tiny[10];
    proto::Message x;
    x.type = 'X';
    x.seq = 65535;
    CHECK(proto::encode(x, tiny, sizeof tiny) == 0);  // "$X,65535*FFBD\n" needs 14
}

TEST_CASE("round trip: decode(encode(m)) gives m back for every host command") {
    const char* lines[] = {"$M,12,11,1250,1750*6017", "$X,4*0EAF", "$I,7,42*FE5E",
                           "$C,10,MAXRANGE,3000*6423", "$V,0,ugv-pi,0.1.0,1,EA40*B440"};
    for (const char* line : lines) {
        proto::Message m;
        REQUIRE(proto::decode(line, std::strlen(line), m) == proto::Reason::Ok);
        const std::string again = encode(m);
        CHECK(again == std::string(line) + "\n");
        proto::Message m2;
        REQUIRE(proto::decode(again.data(), again.size() - 1, m2) == proto::Reason::Ok);
        CHECK(describe(m2) == describe(m));
    }
}
