#include "line_reader.h"

namespace proto {

LineReader::Event LineReader::feed(uint8_t byte) {
    if (byte == '\n') {
        const bool discarded = discarding_;
        discarding_ = false;
        uint8_t n = len_;
        len_ = 0;
        if (discarded) return Event::Overlong;
        cr_ = n > 0 && buf_[n - 1] == '\r';
        if (cr_) --n;
        line_len_ = n;
        return n ? Event::Line : Event::Empty;
    }
    if (discarding_) return Event::None;
    if (len_ < MAX_LINE_BYTES) {
        buf_[len_++] = static_cast<char>(byte);
    } else {
        // An 81st byte before the LF: nothing this long can be valid (stream.py _hold).
        discarding_ = true;
        len_ = 0;
    }
    return Event::None;
}

StreamReceiver::Result StreamReceiver::reject(Reason reason) {
    reason_ = reason;
    ++bad;
    return Result::Bad;
}

StreamReceiver::Result StreamReceiver::feed(uint8_t byte, Message& out) {
    switch (reader_.feed(byte)) {
        case LineReader::Event::None:
            return Result::Pending;
        case LineReader::Event::Overlong:
            return reject(Reason::Overlong);
        case LineReader::Event::Empty:
            if (reader_.ended_in_cr()) ++crlf;
            ++empty;
            return Result::Empty;
        case LineReader::Event::Line:
            break;
    }
    if (reader_.ended_in_cr()) ++crlf;
    const Reason reason = decode(reader_.line(), reader_.length(), out);
    if (reason != Reason::Ok) return reject(reason);
    MessageSpec spec;
    message_spec_by_type(out.type, spec);
    if (spec.sender != from_) return reject(Reason::Direction);
    ++ok;
    reason_ = Reason::Ok;
    return Result::Message;
}

}  // namespace proto
