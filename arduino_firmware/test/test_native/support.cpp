#include "support.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace {

std::string unescape(const std::string& text) {
    std::string out;
    for (size_t i = 0; i < text.size();) {
        const char c = text[i];
        if (c != '\\') {
            out += c;
            ++i;
        } else if (text[i + 1] == 'x') {
            out += static_cast<char>(std::stoi(text.substr(i + 2, 2), nullptr, 16));
            i += 4;
        } else {
            const char e = text[i + 1];
            out += e == 't' ? '\t' : e == 'r' ? '\r' : e == 'n' ? '\n' : '\\';
            i += 2;
        }
    }
    return out;
}

}  // namespace

std::vector<GoldenVector> load_golden_vectors(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read golden vectors at " + path);
    std::vector<GoldenVector> out;
    std::string row;
    int number = 0;
    while (std::getline(in, row)) {
        ++number;
        if (row.find_first_not_of(" \t\r") == std::string::npos || row[0] == '#') continue;
        const size_t a = row.find('\t'), b = row.find('\t', a + 1);
        if (a == std::string::npos || b == std::string::npos || row.find('\t', b + 1) != std::string::npos)
            throw std::runtime_error("vectors.txt:" + std::to_string(number) + ": not 3 columns");
        const std::string kind = row.substr(0, a);
        if (kind != "ok" && kind != "err")
            throw std::runtime_error("vectors.txt:" + std::to_string(number) + ": bad kind");
        out.push_back({number, kind == "ok", unescape(row.substr(a + 1, b - a - 1)), row.substr(b + 1)});
    }
    return out;
}
