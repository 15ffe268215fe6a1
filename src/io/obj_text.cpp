// Text shared by the OBJ and MTL checks (see obj_validation.h): files read
// whole, lines split as tinyobjloader splits them, blank-separated tokens and
// numbers in the grammar tinyobjloader reads.
#include "raytracer/core/input_file.h"
#include "raytracer/io/obj_validation.h"

#include <tiny_obj_loader.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

#include "raytracer/core/error.h"

namespace rt::obj_detail {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string &file, int line, const std::string &reason) {
    throw InputError(file + ":" + std::to_string(line) + ": " + reason);
}

std::string quote(std::string_view s) { return "'" + std::string(s) + "'"; }

std::string readTextFile(const std::string &path, const std::string &context, const std::string &what) {
    std::error_code ec;
    fs::file_status status = fs::status(path, ec);
    std::string prefix = context.empty() ? path + ": " : context;
    std::string subject = context.empty() ? "cannot open " + what : "cannot open " + what + " " + quote(path);
    if (!fs::exists(status)) throw InputError(prefix + subject + ": no such file");
    if (fs::is_directory(status)) throw InputError(prefix + subject + ": it is a directory");
    try {
        checkInputFile(path);
    } catch (const InputError &e) {
        throw InputError(prefix + subject + ": " + std::string(e.what()).substr(path.size() + 2));
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(prefix + subject + ": " + std::strerror(errno));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw InputError(prefix + "error while reading " + what + " " + quote(path));
    return text;
}

// Splits exactly like tinyobjloader's safeGetline ("\n", "\r\n" or a lone
// "\r" end a line), so line k here is line k there. A '#' that starts a
// token begins a comment; tinyobjloader would read "f 1 2 3 # x" as a broken
// face and "map_Kd a.png # x" as the file "a.png # x". `*cleaned` receives
// what tinyobjloader should parse: every line without its comment, ended by
// "\n"; the lines' views point into it.
std::vector<SourceLine> splitLines(const std::string &text, const std::string &path, std::string *cleaned) {
    std::vector<SourceLine> lines;
    // Each line keeps at most its own length plus one "\n", so the text
    // never reallocates and the views stay valid.
    cleaned->clear();
    cleaned->reserve(text.size() + 1);
    const char *data = text.data();
    // Windows tools may start the file with a UTF-8 byte order mark.
    size_t i = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
    int number = 0;
    while (i < text.size()) {
        ++number;
        size_t remaining = text.size() - i;
        const void *newline = std::memchr(data + i, '\n', remaining);
        size_t end = newline ? size_t(static_cast<const char *>(newline) - data) : text.size();
        if (const void *cr = std::memchr(data + i, '\r', end - i)) end = size_t(static_cast<const char *>(cr) - data);
        std::string_view line(data + i, end - i);
        if (std::memchr(line.data(), '\0', line.size()))
            fail(path, number, "unexpected NUL byte (is this a text file?)");
        for (size_t k = line.find('#'); k != std::string_view::npos; k = line.find('#', k + 1)) {
            if (k == 0 || line[k - 1] == ' ' || line[k - 1] == '\t') {
                line = line.substr(0, k);
                break;
            }
        }
        size_t start = cleaned->size();
        cleaned->append(line);
        cleaned->push_back('\n');
        lines.push_back({number, std::string_view(cleaned->data() + start, line.size())});
        i = end + 1;
        if (end < text.size() && text[end] == '\r' && i < text.size() && text[i] == '\n') ++i;
    }
    return lines;
}

// `tokens` is cleared first; its capacity is reused from line to line.
void tokensOf(std::string_view line, std::vector<std::string_view> &tokens) {
    tokens.clear();
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > start) tokens.push_back(line.substr(start, i - start));
    }
}

std::vector<std::string_view> tokensOf(std::string_view line) {
    std::vector<std::string_view> tokens;
    tokensOf(line, tokens);
    return tokens;
}

// The first blank-separated word of a line.
std::string_view firstToken(std::string_view line) {
    size_t i = 0;
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    return line.substr(start, i - start);
}

namespace {

// For a well-formed decimal that double cannot hold: whether it is too
// small (rather than too big), from the power of ten of its first
// significant digit.
bool isTinyDecimal(std::string_view s) {
    size_t i = (s[0] == '+' || s[0] == '-') ? 1 : 0;
    long long power = 0;
    bool significant = false;
    long long integerDigits = 0;
    for (; i < s.size() && isDigit(s[i]); ++i) {
        if (s[i] != '0') significant = true;
        if (significant) ++integerDigits;
    }
    if (significant) {
        power = integerDigits - 1;
    } else if (i < s.size() && s[i] == '.') {
        for (++i; i < s.size() && s[i] == '0'; ++i) --power;
        --power;  // the first non-zero digit after the zeros
    }
    while (i < s.size() && s[i] != 'e' && s[i] != 'E') ++i;
    long long exponent = 0;
    if (i < s.size()) {
        ++i;
        bool negative = i < s.size() && s[i] == '-';
        if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
        for (; i < s.size(); ++i) exponent = std::min(exponent * 10 + (s[i] - '0'), 1000000000LL);  // saturates
        if (negative) exponent = -exponent;
    }
    return power + exponent < 0;
}

// The decimal grammar tinyobjloader's tryParseDouble reads, and nothing
// more: it would take "1abc" as 1 and "abc" as 0 without a word. Returns
// why `s` is not a usable number, or "" with *value set. tinyobjloader
// stores floats, so values beyond float range are refused (tiny ones
// simply become 0).
std::string parseNumber(std::string_view s, double *value) {
    size_t i = 0;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    size_t digits = 0;
    while (i < s.size() && isDigit(s[i])) ++i, ++digits;
    if (i < s.size() && s[i] == '.') {
        ++i;
        while (i < s.size() && isDigit(s[i])) ++i, ++digits;
    }
    bool wellFormed = digits > 0;
    if (wellFormed && i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
        ++i;
        if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
        size_t exponentDigits = 0;
        while (i < s.size() && isDigit(s[i])) ++i, ++exponentDigits;
        wellFormed = exponentDigits > 0;
    }
    if (!wellFormed || i != s.size()) return "expected a number, got " + quote(s);
    // from_chars is independent of the locale, unlike strtod; it takes no '+'.
    const char *first = s.data() + (s[0] == '+' ? 1 : 0), *last = s.data() + s.size();
    double parsed = 0;
    std::errc ec = std::from_chars(first, last, parsed).ec;
    if (ec == std::errc::result_out_of_range) {
        if (!isTinyDecimal(s)) return "the number " + quote(s) + " is out of range";
        parsed = 0;  // below double's range: far below float's too
    } else if (ec != std::errc() || std::abs(parsed) > double(std::numeric_limits<tinyobj::real_t>::max())) {
        return "the number " + quote(s) + " is out of range";
    }
    *value = parsed;
    return "";
}

}  // namespace

// Checks that tokens[first..] are numbers and that their count is one of
// `counts`; stores them in values[] when given (room for tokens.size() - first).
void checkNumbers(const std::vector<std::string_view> &tokens, size_t first, std::initializer_list<size_t> counts,
                  const std::string &path, int line, double *values) {
    for (size_t i = first; i < tokens.size(); ++i) {
        double value = 0;
        std::string problem = parseNumber(tokens[i], &value);
        if (!problem.empty()) fail(path, line, std::string(tokens[0]) + ": " + problem);
        if (values) values[i - first] = value;
    }
    size_t found = tokens.size() - first;
    for (size_t count : counts)
        if (found == count) return;
    std::string expected;
    for (size_t count : counts) expected += (expected.empty() ? "" : " or ") + std::to_string(count);
    expected += *std::prev(counts.end()) == 1 ? " number" : " numbers";
    fail(path, line, std::string(tokens[0]) + ": expected " + expected + ", got " + std::to_string(found));
}

// The same, returning the values.
std::vector<double> numbersOf(const std::vector<std::string_view> &tokens, size_t first,
                              std::initializer_list<size_t> counts, const std::string &path, int line) {
    std::vector<double> values(tokens.size() - first);
    checkNumbers(tokens, first, counts, path, line, values.data());
    return values;
}

std::string resolveAgainst(const fs::path &folder, const std::string &name) {
    fs::path p(name);
    if (p.is_absolute() || folder.empty()) return p.lexically_normal().string();
    return (folder / p).lexically_normal().string();
}

}  // namespace rt::obj_detail
