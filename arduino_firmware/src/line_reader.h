// The receiving side of the serial link: bytes in, lines and outcomes out, as
// protocol/stream.py StreamDecoder does it. A bounded 80-byte buffer; a line longer than that
// is discarded up to its LF and counted once as overlong; one CR before the LF is dropped.
#pragma once

#include <stdint.h>

#include "protocol.h"

namespace proto {

class LineReader {
   public:
    enum class Event : uint8_t { None, Line, Empty, Overlong };

    // Take one byte. On Line, line()/length() hold the line without LF (and without one CR
    // before it) until the next call.
    Event feed(uint8_t byte);
    const char* line() const { return buf_; }
    uint8_t length() const { return line_len_; }
    bool ended_in_cr() const { return cr_; }

   private:
    char buf_[MAX_LINE_BYTES];
    uint8_t len_ = 0;
    uint8_t line_len_ = 0;
    bool discarding_ = false;
    bool cr_ = false;
};

// LineReader + decode + the direction check, with the counters of stream.py.
class StreamReceiver {
   public:
    enum class Result : uint8_t { Pending, Message, Empty, Bad };

    // Accept valid lines of the types `from` sends; others count as Reason::Direction.
    explicit StreamReceiver(Sender from) : from_(from) {}

    // Take one byte. On Message, `out` holds it; on Bad, reason() says why.
    Result feed(uint8_t byte, Message& out);
    Reason reason() const { return reason_; }

    uint32_t ok = 0;
    uint32_t empty = 0;
    uint32_t crlf = 0;
    uint32_t bad = 0;  // lines rejected for any reason

   private:
    Result reject(Reason reason);

    LineReader reader_;
    Sender from_;
    Reason reason_ = Reason::Ok;
};

}  // namespace proto
