#include "protocol.h"

#include <string.h>

#include "crc16.h"
#include "pgm.h"

namespace proto {

namespace {

constexpr uint32_t INT32_MIN_BITS = 0x80000000UL;
constexpr uint32_t INT32_MAX_BITS = 0x7FFFFFFFUL;
constexpr uint32_t UINT32_MAX_ = 0xFFFFFFFFUL;

#define U(name, lo, hi) {name, Kind::Unsigned, (lo), (hi)}
#define I32(name) {name, Kind::Signed, INT32_MIN_BITS, INT32_MAX_BITS}
#define O(name, lo, hi) {name, Kind::Optional, (lo), (hi)}
#define X(name, hi) {name, Kind::Hex, 0, (hi)}
#define W(name, len) {name, Kind::Word, 1, (len)}

// protocol/messages.py MESSAGE_SET (with SIDE_RANGES_SPEC appended in the side ranger set),
// field by field, in wire order.
const FieldSpec FIELDS[] PROGMEM = {
    // H (0..4)
    W("firmware", 16), W("version", 16), U("protocol", 1, 255), X("msgset", 0xFFFF),
    U("boot", 0, 65535),
    // S (5..12)
    U("t_ms", 0, UINT32_MAX_), O("left_mm", 20, 4000), O("front_mm", 20, 4000),
    O("right_mm", 20, 4000), O("heading_decideg", 0, 3599), I32("enc_left"), I32("enc_right"),
    X("flags", 0xFF),
    // P (13..14)
    U("token", 0, 65535), U("t_ms", 0, UINT32_MAX_),
    // E (15..16)
    W("code", 12), I32("value"),
    // V (17..20)
    W("host", 16), W("version", 16), U("protocol", 1, 255), X("msgset", 0xFFFF),
    // M (21..23)
    U("ack", 0, 65535), U("s1_us", 1000, 2000), U("s2_us", 1000, 2000),
    // X: no fields
    // I (24)
    U("token", 0, 65535),
    // C (25..26)
    W("key", 12), I32("value"),
#if UGV_SIDE_RANGERS
    // R (27..29), the side ranger set only
    U("t_ms", 0, UINT32_MAX_), O("side_left_mm", 20, 4000), O("side_right_mm", 20, 4000),
#endif
};

#undef U
#undef I32
#undef O
#undef X
#undef W

const MessageSpec MESSAGES[MESSAGE_COUNT] PROGMEM = {
    {'H', Sender::Firmware, 0, 5},  {'S', Sender::Firmware, 5, 8}, {'P', Sender::Firmware, 13, 2},
    {'E', Sender::Firmware, 15, 2}, {'V', Sender::Host, 17, 4},    {'M', Sender::Host, 21, 3},
    {'X', Sender::Host, 24, 0},     {'I', Sender::Host, 24, 1},    {'C', Sender::Host, 25, 2},
#if UGV_SIDE_RANGERS
    {'R', Sender::Firmware, 27, 3},
#endif
};

const FieldSpec SEQ_FIELD = {"seq", Kind::Unsigned, 0, 65535};

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_hex_digit(char c) { return is_digit(c) || (c >= 'A' && c <= 'F'); }
bool is_word_char(char c) {
    return is_digit(c) || (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '.' ||
           c == '_' || c == '-';
}

uint8_t hex_digits(uint32_t hi) {
    uint8_t n = 1;
    while (hi >>= 4) ++n;
    return n;
}

// A canonical unsigned decimal: 1+ digits, no leading zero unless "0" alone, fits 32 bits.
bool parse_decimal(const char* s, size_t n, uint32_t& out) {
    if (n == 0 || (n > 1 && s[0] == '0')) return false;
    uint32_t v = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!is_digit(s[i])) return false;
        const uint8_t d = static_cast<uint8_t>(s[i] - '0');
        if (v > (UINT32_MAX_ - d) / 10) return false;
        v = v * 10 + d;
    }
    out = v;
    return true;
}

bool parse_unsigned(const FieldSpec& f, const char* s, size_t n, Message& m, uint8_t k) {
    uint32_t v = 0;
    if (!parse_decimal(s, n, v) || v < f.lo || v > f.hi) return false;
    m.value[k] = v;
    return true;
}

// fields.py FieldSpec.parse: the one canonical spelling, in range, or false (Reason::Field).
bool parse_field(const FieldSpec& f, const char* s, size_t n, Message& m, uint8_t k) {
    switch (f.kind) {
        case Kind::Word: {
            if (n < f.lo || n > f.hi) return false;
            for (size_t i = 0; i < n; ++i)
                if (!is_word_char(s[i])) return false;
            if (m.word_count >= MAX_WORDS || n > MAX_WORD_LEN) return false;
            memcpy(m.words[m.word_count], s, n);
            m.words[m.word_count][n] = '\0';
            m.value[k] = m.word_count++;
            return true;
        }
        case Kind::Hex: {
            if (n != hex_digits(f.hi)) return false;
            uint32_t v = 0;
            for (size_t i = 0; i < n; ++i) {
                if (!is_hex_digit(s[i])) return false;
                v = (v << 4) | static_cast<uint32_t>(is_digit(s[i]) ? s[i] - '0' : s[i] - 'A' + 10);
            }
            if (v > f.hi) return false;
            m.value[k] = v;
            return true;
        }
        case Kind::Signed: {
            uint32_t magnitude = 0;
            if (n > 0 && s[0] == '-') {
                if (!parse_decimal(s + 1, n - 1, magnitude) || magnitude == 0) return false;
                if (magnitude > 0x80000000UL) return false;
                const int32_t v = static_cast<int32_t>(0u - magnitude);
                if (v < static_cast<int32_t>(f.lo)) return false;
                m.set_i(k, v);
                return true;
            }
            if (!parse_decimal(s, n, magnitude) || magnitude > INT32_MAX_BITS) return false;
            const int32_t v = static_cast<int32_t>(magnitude);
            if (v < static_cast<int32_t>(f.lo) || v > static_cast<int32_t>(f.hi)) return false;
            m.set_i(k, v);
            return true;
        }
        case Kind::Optional:
            if (n == 1 && s[0] == '-') {
                m.set_none(k);
                m.value[k] = 0;
                return true;
            }
            return parse_unsigned(f, s, n, m, k);  // otherwise an unsigned value
        case Kind::Unsigned:
            return parse_unsigned(f, s, n, m, k);
    }
    return false;
}

// A bounded text builder: stops writing when full and remembers that it overflowed.
class Writer {
   public:
    Writer(char* out, size_t cap) : out_(out), cap_(cap) {}
    void put(char c) {
        if (n_ < cap_) out_[n_++] = c; else ok_ = false;
    }
    void put(const char* s) {
        while (*s) put(*s++);
    }
    void put_u32(uint32_t v) {
        char digits[10];
        uint8_t n = 0;
        // 16-bit divisions where the value allows: much cheaper on the AVR.
        while (v > 0xFFFFu) {
            digits[n++] = static_cast<char>('0' + v % 10);
            v /= 10;
        }
        uint16_t w = static_cast<uint16_t>(v);
        do {
            digits[n++] = static_cast<char>('0' + w % 10);
            w /= 10;
        } while (w);
        while (n) put(digits[--n]);
    }
    void put_hex(uint32_t v, uint8_t digits) {
        while (digits) {
            const uint8_t d = (v >> (4 * --digits)) & 0xF;
            put(static_cast<char>(d < 10 ? '0' + d : 'A' + d - 10));
        }
    }
    size_t size() const { return n_; }
    bool ok() const { return ok_; }
    char* data() { return out_; }

   private:
    char* out_;
    size_t cap_;
    size_t n_ = 0;
    bool ok_ = true;
};

// fields.py FieldSpec.format: the canonical text, or false if the value does not fit.
bool format_field(const FieldSpec& f, const Message& m, uint8_t k, Writer& w) {
    const uint32_t v = m.value[k];
    switch (f.kind) {
        case Kind::Word: {
            const char* text = m.word(k);
            const size_t n = strlen(text);
            if (n < f.lo || n > f.hi) return false;
            for (size_t i = 0; i < n; ++i)
                if (!is_word_char(text[i])) return false;
            w.put(text);
            return true;
        }
        case Kind::Hex:
            if (v > f.hi) return false;
            w.put_hex(v, hex_digits(f.hi));
            return true;
        case Kind::Signed: {
            const int32_t s = static_cast<int32_t>(v);
            if (s < static_cast<int32_t>(f.lo) || s > static_cast<int32_t>(f.hi)) return false;
            if (s < 0) {
                w.put('-');
                w.put_u32(0u - v);
            } else {
                w.put_u32(v);
            }
            return true;
        }
        case Kind::Optional:
            if (m.is_none(k)) {
                w.put('-');
                return true;
            }
            if (v < f.lo || v > f.hi) return false;
            w.put_u32(v);
            return true;
        case Kind::Unsigned:
            if (v < f.lo || v > f.hi) return false;
            w.put_u32(v);
            return true;
    }
    return false;
}

void put_signature(const FieldSpec& f, Writer& w) {
    static const char LETTERS[] = "uioxw";  // Kind order: Unsigned Signed Optional Hex Word
    w.put(f.name);
    w.put(':');
    w.put(LETTERS[static_cast<uint8_t>(f.kind)]);
    if (f.kind == Kind::Signed) {
        w.put('-');
        w.put_u32(0u - f.lo);
        w.put("..");
        w.put_u32(f.hi);
        return;
    }
    w.put_u32(f.lo);
    w.put("..");
    w.put_u32(f.hi);
}

}  // namespace

const char* reason_code(Reason reason) {
    switch (reason) {
        case Reason::Ok: return "ok";
        case Reason::Overlong: return "overlong";
        case Reason::Nul: return "nul";
        case Reason::NonAscii: return "non_ascii";
        case Reason::Control: return "control_char";
        case Reason::Framing: return "framing";
        case Reason::Crc: return "crc";
        case Reason::UnknownType: return "unknown_type";
        case Reason::FieldCount: return "field_count";
        case Reason::Field: return "field";
        case Reason::Direction: return "direction";
    }
    return "?";
}

bool message_spec(uint8_t index, MessageSpec& out) {
    if (index >= MESSAGE_COUNT) return false;
    UGV_PGM_COPY(&out, &MESSAGES[index], sizeof out);
    return true;
}

bool message_spec_by_type(char type, MessageSpec& out) {
    for (uint8_t i = 0; i < MESSAGE_COUNT; ++i) {
        message_spec(i, out);
        if (out.type == type) return true;
    }
    return false;
}

FieldSpec field_spec(const MessageSpec& message, uint8_t k) {
    FieldSpec f;
    UGV_PGM_COPY(&f, &FIELDS[message.first_field + k], sizeof f);
    return f;
}

bool Message::set_word(uint8_t k, const char* text) {
    if (word_count >= MAX_WORDS || strlen(text) > MAX_WORD_LEN) return false;
    strcpy(words[word_count], text);
    value[k] = word_count++;
    return true;
}

// codec.py decode(), check by check in the same order.
Reason decode(const char* line, size_t n, Message& out) {
    out = Message();
    if (n > MAX_CONTENT) return Reason::Overlong;
    bool nul = false, non_ascii = false, control = false;
    for (size_t i = 0; i < n; ++i) {
        const uint8_t b = static_cast<uint8_t>(line[i]);
        if (b == 0) nul = true;
        else if (b >= 0x80) non_ascii = true;
        else if (b < 0x20 || b == 0x7F) control = true;
    }
    if (nul) return Reason::Nul;
    if (non_ascii) return Reason::NonAscii;
    if (control) return Reason::Control;

    if (n < 7 || line[0] != '$' || line[n - 5] != '*') return Reason::Framing;
    uint16_t crc_text = 0;
    for (size_t i = n - 4; i < n; ++i) {
        const char c = line[i];
        if (!is_hex_digit(c)) return Reason::Framing;
        crc_text = static_cast<uint16_t>((crc_text << 4) | (is_digit(c) ? c - '0' : c - 'A' + 10));
    }
    const char* body = line + 1;
    const size_t body_n = n - 6;
    if (crc16::compute(body, body_n) != crc_text) return Reason::Crc;

    // Split the body on ','. At most 1 + 1 + MAX_FIELDS parts matter; more is a count error.
    constexpr uint8_t MAX_PARTS = MAX_FIELDS + 2;
    uint8_t start[MAX_PARTS + 1];
    uint8_t len[MAX_PARTS + 1];
    uint8_t parts = 0;
    size_t part_start = 0;
    for (size_t i = 0; i <= body_n; ++i) {
        if (i == body_n || body[i] == ',') {
            if (parts <= MAX_PARTS) {
                start[parts] = static_cast<uint8_t>(part_start);
                len[parts] = static_cast<uint8_t>(i - part_start);
            }
            if (parts < 255) ++parts;
            part_start = i + 1;
        }
    }
    MessageSpec spec;
    if (len[0] != 1 || !message_spec_by_type(body[start[0]], spec)) return Reason::UnknownType;
    if (parts != spec.field_count + 2) return Reason::FieldCount;
    for (uint8_t k = 0; k < spec.field_count; ++k) {
        const FieldSpec f = field_spec(spec, k);
        if (!parse_field(f, body + start[k + 2], len[k + 2], out, k)) return Reason::Field;
    }
    uint32_t seq = 0;
    if (!parse_decimal(body + start[1], len[1], seq) || seq > SEQ_FIELD.hi) return Reason::Field;
    out.type = spec.type;
    out.seq = static_cast<uint16_t>(seq);
    return Reason::Ok;
}

size_t encode(const Message& m, char* out, size_t cap) {
    MessageSpec spec;
    if (!message_spec_by_type(m.type, spec)) return 0;
    Writer w(out, cap);
    w.put('$');
    w.put(m.type);
    w.put(',');
    w.put_u32(m.seq);
    for (uint8_t k = 0; k < spec.field_count; ++k) {
        w.put(',');
        if (!format_field(field_spec(spec, k), m, k, w)) return 0;
    }
    if (!w.ok()) return 0;
    const uint16_t crc = crc16::compute(out + 1, w.size() - 1);
    w.put('*');
    w.put_hex(crc, 4);
    w.put('\n');
    if (!w.ok() || w.size() > MAX_LINE_BYTES) return 0;
    return w.size();
}

size_t describe(const Message& m, char* out, size_t cap) {
    MessageSpec spec;
    if (!message_spec_by_type(m.type, spec)) return 0;
    Writer w(out, cap);
    w.put(m.type);
    w.put(" seq=");
    w.put_u32(m.seq);
    for (uint8_t k = 0; k < spec.field_count; ++k) {
        const FieldSpec f = field_spec(spec, k);
        w.put(' ');
        w.put(f.name);
        w.put('=');
        if (!format_field(f, m, k, w)) return 0;
    }
    w.put('\0');
    return w.ok() ? w.size() - 1 : 0;
}

size_t message_set_signature(char* out, size_t cap) {
    Writer w(out, cap);
    w.put('v');
    w.put_u32(PROTOCOL_VERSION);
    for (uint8_t i = 0; i < MESSAGE_COUNT; ++i) {
        MessageSpec spec;
        message_spec(i, spec);
        w.put(';');
        w.put(spec.type);
        w.put('=');
        for (uint8_t k = 0; k < spec.field_count; ++k) {
            if (k) w.put(',');
            put_signature(field_spec(spec, k), w);
        }
    }
    w.put('\0');
    return w.ok() ? w.size() - 1 : 0;
}

}  // namespace proto
