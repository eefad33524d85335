// The wire protocol v1 (protocol/SPEC.md) in C++: the message table, decode and encode of
// one line. No heap, no String: a Message is a fixed-size value and every buffer is bounded.
// The same table and rules as the Python reference (protocol/messages.py, fields.py,
// codec.py); the native tests replay every golden vector of protocol/vectors.txt through it.
// The message set is the base one, or with the side rangers (config.h UGV_SIDE_RANGERS) the
// side ranger set: the base set with R appended (SPEC.md section 2), as protocol.BASE and
// protocol.WITH_SIDE_RANGERS.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "config.h"

namespace proto {

constexpr uint8_t MAX_LINE_BYTES = 80;                 // longest line, terminator included
constexpr uint8_t MAX_CONTENT = MAX_LINE_BYTES - 1;    // bytes before the LF (CR not counted)
constexpr uint8_t PROTOCOL_VERSION = 1;
// CRC-16 of the message-set signature: EA40 for the base set, 85D8 with the side rangers.
constexpr uint16_t MESSAGE_SET_HASH = UGV_SIDE_RANGERS ? 0x85D8 : 0xEA40;
constexpr uint8_t MAX_FIELDS = 8;                      // S has the most fields (after seq)
constexpr uint8_t MAX_WORDS = 2;                       // H and V carry two words
constexpr uint8_t MAX_WORD_LEN = 16;

// Why a line was rejected, in the order the checks run (SPEC.md section 3).
enum class Reason : uint8_t {
    Ok = 0,
    Overlong,
    Nul,
    NonAscii,
    Control,
    Framing,
    Crc,
    UnknownType,
    FieldCount,
    Field,
    Direction,
};
constexpr uint8_t REASON_COUNT = 11;

// The code of a reason as in the golden vectors ("overlong", "crc", ...); "ok" for Ok.
const char* reason_code(Reason reason);

enum class Kind : uint8_t { Unsigned, Signed, Optional, Hex, Word };
enum class Sender : uint8_t { Firmware, Host };

struct FieldSpec {
    char name[16];
    Kind kind;
    uint32_t lo;  // Signed: the int32 bit pattern; Word: the minimum length
    uint32_t hi;  // Signed: the int32 bit pattern; Word: the maximum length
};

struct MessageSpec {
    char type;
    Sender sender;
    uint8_t first_field;  // index into the field table
    uint8_t field_count;  // fields after seq
};

constexpr uint8_t MESSAGE_COUNT = UGV_SIDE_RANGERS ? 10 : 9;
// Copies of the table entries (the table lives in flash on the AVR). False if out of range.
bool message_spec(uint8_t index, MessageSpec& out);
bool message_spec_by_type(char type, MessageSpec& out);
FieldSpec field_spec(const MessageSpec& message, uint8_t k);

// One decoded or to-be-encoded message. value[k] holds field k (after seq): unsigned and hex
// values as is, signed values as their int32 bit pattern, a word as its slot in words[].
struct Message {
    char type = 0;
    uint16_t seq = 0;
    uint8_t none_mask = 0;  // bit k: optional field k is "-" (no reading)
    uint8_t word_count = 0;
    uint32_t value[MAX_FIELDS] = {};
    char words[MAX_WORDS][MAX_WORD_LEN + 1] = {};

    uint32_t u(uint8_t k) const { return value[k]; }
    int32_t i(uint8_t k) const { return static_cast<int32_t>(value[k]); }
    bool is_none(uint8_t k) const { return (none_mask >> k) & 1u; }
    const char* word(uint8_t k) const { return words[value[k] % MAX_WORDS]; }

    void set_u(uint8_t k, uint32_t v) { value[k] = v; }
    void set_i(uint8_t k, int32_t v) { value[k] = static_cast<uint32_t>(v); }
    void set_none(uint8_t k) { none_mask = static_cast<uint8_t>(none_mask | (1u << k)); }
    // Words are stored in the order they are set; false if there is no slot or it is too long.
    bool set_word(uint8_t k, const char* text);
};

// Decode one line without its LF (and without a CR before it: a CR left in is a control
// character). `line` may hold any bytes, NUL included. Returns Reason::Ok and fills `out`, or
// the reason the line is bad. Never returns Direction: the receiver decides that.
Reason decode(const char* line, size_t n, Message& out);

// Encode `m` (its type, seq and fields) as a full line with its LF into `out`. Returns the
// length, or 0 if a field does not fit its range or the buffer is too small.
size_t encode(const Message& m, char* out, size_t cap);

// "TYPE seq=n name=text ..." as in protocol/vectors.py describe(); returns the length or 0.
size_t describe(const Message& m, char* out, size_t cap);

// The message-set signature ("v1;H=firmware:w1..16,...") whose CRC is MESSAGE_SET_HASH.
size_t message_set_signature(char* out, size_t cap);

}  // namespace proto
