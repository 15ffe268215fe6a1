#include "raytracer/io/json_reader.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include <nlohmann/json.hpp>

#include "raytracer/core/error.h"

namespace rt {

using nlohmann::json;

namespace {
// "FILE:LINE:COLUMN" of the 1-based byte offset `byte` of `text`.
std::string textLocation(const std::string &text, const std::string &file, size_t byte) {
    byte = std::min(byte, text.size());
    size_t line = 1, column = 1;
    for (size_t i = 0; i + 1 < byte; ++i) {
        if (text[i] == '\n') {
            ++line;
            column = 1;
        } else {
            ++column;
        }
    }
    return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

// Bytes a terminal would garble (a binary file given as the scene): \xNN.
std::string printable(const std::string &text) {
    std::string out;
    for (unsigned char c : text) {
        if (c >= 0x20 && c < 0x7f) {
            out += char(c);
        } else {
            char buffer[8];
            std::snprintf(buffer, sizeof(buffer), "\\x%02X", c);
            out += buffer;
        }
    }
    return out;
}

// Warns about every key that appears twice in one object of a valid JSON
// text (nlohmann keeps the last one silently), at its line and column.
void warnDuplicateKeys(const std::string &text, const std::string &file) {
    std::vector<std::vector<std::string>> objects;  // keys seen, per open object
    std::vector<bool> isObject;                     // per open bracket
    for (size_t i = 0; i < text.size(); ++i) {
        char c = text[i];
        if (c == '{' || c == '[') {
            isObject.push_back(c == '{');
            if (c == '{') objects.emplace_back();
        } else if (c == '}' || c == ']') {
            if (!isObject.empty() && isObject.back()) objects.pop_back();
            if (!isObject.empty()) isObject.pop_back();
        } else if (c == '"') {
            const size_t start = i;
            for (++i; i < text.size() && text[i] != '"'; ++i)
                if (text[i] == '\\') ++i;
            size_t next = text.find_first_not_of(" \t\r\n", i + 1);
            bool isKey = next != std::string::npos && text[next] == ':' && !isObject.empty() && isObject.back();
            if (!isKey) continue;
            std::string key = text.substr(start + 1, i - start - 1);
            std::vector<std::string> &seen = objects.back();
            if (std::find(seen.begin(), seen.end(), key) != seen.end())
                warn(textLocation(text, file, start + 1) + ": duplicate key \"" + printable(key) +
                     "\"; the last one is used");
            else
                seen.push_back(key);
        }
    }
}
// Scenes nest a few levels; far deeper text is a generated or damaged file,
// refused before nlohmann builds (and later frees) a million nested values.
constexpr size_t kMaxJsonDepth = 1000;

void checkNesting(const std::string &text, const std::string &file) {
    size_t depth = 0;
    for (size_t i = 0; i < text.size(); ++i) {
        char c = text[i];
        if (c == '"') {
            for (++i; i < text.size() && text[i] != '"'; ++i)
                if (text[i] == '\\') ++i;
        } else if (c == '{' || c == '[') {
            if (++depth > kMaxJsonDepth)
                throw InputError(textLocation(text, file, i + 1) + ": JSON nested more than " +
                                 std::to_string(kMaxJsonDepth) + " levels deep");
        } else if ((c == '}' || c == ']') && depth > 0) {
            --depth;
        }
    }
}
}  // namespace

json parseJson(const std::string &text, const std::string &file) {
    checkNesting(text, file);
    try {
        json document = json::parse(text);
        warnDuplicateKeys(text, file);
        return document;
    } catch (const json::out_of_range &e) {
        // A number too large for a double ("number overflow parsing '1e999'"):
        // nlohmann gives no position, so find the literal.
        std::string what = e.what();
        size_t open = what.find('\''), close = what.rfind('\'');
        size_t at = std::string::npos;
        if (open != std::string::npos && close > open) at = text.find(what.substr(open + 1, close - open - 1));
        std::string where = at == std::string::npos ? file : textLocation(text, file, at + 1);
        size_t colon = what.find("] ");
        throw InputError(where + ": JSON error: " + (colon == std::string::npos ? what : what.substr(colon + 2)));
    } catch (const json::parse_error &e) {
        std::string what = e.what();
        // Keep nlohmann's explanation, drop its own "[json.exception...]
        // parse error at line L, column C: " prefix.
        size_t colon = what.find(": ");
        std::string reason = colon == std::string::npos ? what : what.substr(colon + 2);
        if (text.find_first_not_of(" \t\r\n") == std::string::npos) reason = "the file is empty";
        throw InputError(textLocation(text, file, size_t(e.byte)) + ": JSON syntax error: " + printable(reason));
    }
}

namespace {

size_t editDistance(const std::string &a, const std::string &b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diagonal = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            size_t above = row[j];
            bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

std::string formatNumber(double v) {
    // The shortest of 6 or 9 digits that gives the same float back: a limit
    // of Float(1e19) reads "1e+19", not "9.99999998e+18".
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%.6g", v);
    if (float(std::strtod(buffer, nullptr)) == float(v)) return buffer;
    std::snprintf(buffer, sizeof(buffer), "%.9g", v);
    return buffer;
}

std::string describeLimits(const Limits &l) {
    if (l.lo == 0 && l.hi == kInfinity) return l.loExclusive ? "a number > 0" : "a number >= 0";
    if (l.hi == kInfinity) return "a number " + std::string(l.loExclusive ? "> " : ">= ") + formatNumber(l.lo);
    if (l.lo == -kInfinity) return "a number " + std::string(l.hiExclusive ? "< " : "<= ") + formatNumber(l.hi);
    return "a number in " + std::string(l.loExclusive ? "(" : "[") + formatNumber(l.lo) + ", " +
           formatNumber(l.hi) + (l.hiExclusive ? ")" : "]");
}

bool withinLimits(Float v, const Limits &l) {
    if (l.loExclusive ? !(v > l.lo) : !(v >= l.lo)) return false;
    if (l.hiExclusive ? !(v < l.hi) : !(v <= l.hi)) return false;
    return true;
}

}  // namespace

std::string closestKey(const std::string &key, const std::vector<std::string> &candidates) {
    std::string best;
    size_t bestDistance = 3;
    for (const std::string &c : candidates) {
        size_t d = editDistance(key, c);
        if (d < bestDistance) {
            bestDistance = d;
            best = c;
        }
    }
    return best;
}

std::string describeJson(const json &value) {
    switch (value.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return std::string("boolean ") + (value.get<bool>() ? "true" : "false");
    case json::value_t::string: {
        std::string s = value.dump();
        if (s.size() > 40) s = s.substr(0, 37) + "...\"";
        return "string " + s;
    }
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "number " + formatNumber(value.get<double>());
    case json::value_t::array: return "an array of " + std::to_string(value.size()) + " values";
    case json::value_t::object: return "an object";
    default: return "an unsupported value";
    }
}

JsonObject::JsonObject(const json &node, std::string path, JsonDiagnostics &diagnostics)
    : node_(&node), path_(std::move(path)), diagnostics_(&diagnostics) {
    if (!node.is_object())
        throw InputError(diagnostics.file + ": " + (path_.empty() ? std::string("the top level") : path_) +
                         ": expected an object, got " + describeJson(node));
}

JsonObject::~JsonObject() = default;
JsonObject::JsonObject(JsonObject &&) noexcept = default;

std::string JsonObject::pathOf(const std::string &key) const { return path_.empty() ? key : path_ + "." + key; }

void JsonObject::fail(const std::string &key, const std::string &message) const {
    throw InputError(diagnostics_->file + ": " + (key.empty() ? path_ : pathOf(key)) + ": " + message);
}

void JsonObject::warnAt(const std::string &key, const std::string &message) const {
    warn(diagnostics_->file + ": " + (key.empty() ? path_ : pathOf(key)) + ": " + message);
}

bool JsonObject::has(const std::string &key) {
    if (std::find(known_.begin(), known_.end(), key) == known_.end()) known_.push_back(key);
    return node_->contains(key);
}

const json *JsonObject::raw(const std::string &key) {
    if (!has(key)) return nullptr;
    return &(*node_)[key];
}

const json &JsonObject::required(const std::string &key) {
    const json *value = raw(key);
    if (!value) fail(key, "missing required key");
    return *value;
}

Float JsonObject::checkedNumber(const json &value, const std::string &key, Limits limits) const {
    if (!value.is_number()) fail(key, "expected a number, got " + describeJson(value));
    double v = value.get<double>();
    if (!std::isfinite(v) || !std::isfinite(Float(v))) fail(key, "expected a finite number, got " + formatNumber(v));
    if (!withinLimits(Float(v), limits)) fail(key, "expected " + describeLimits(limits) + ", got " + formatNumber(v));
    return Float(v);
}

Float JsonObject::number(const std::string &key, Limits limits) {
    return checkedNumber(required(key), key, limits);
}

Float JsonObject::number(const std::string &key, Float fallback, Limits limits) {
    const json *value = raw(key);
    return value ? checkedNumber(*value, key, limits) : fallback;
}

int JsonObject::integer(const std::string &key, Limits limits) {
    const json &value = required(key);
    Float v = checkedNumber(value, key, limits);
    if (v != std::floor(v) || std::abs(v) > Float(1e9))
        fail(key, "expected an integer, got " + describeJson(value));
    return int(v);
}

int JsonObject::integer(const std::string &key, int fallback, Limits limits) {
    return has(key) ? integer(key, limits) : fallback;
}

bool JsonObject::boolean(const std::string &key, bool fallback) {
    const json *value = raw(key);
    if (!value) return fallback;
    if (!value->is_boolean()) fail(key, "expected true or false, got " + describeJson(*value));
    return value->get<bool>();
}

std::string JsonObject::string(const std::string &key) {
    const json &value = required(key);
    if (!value.is_string()) fail(key, "expected a string, got " + describeJson(value));
    return value.get<std::string>();
}

std::string JsonObject::string(const std::string &key, const std::string &fallback) {
    return has(key) ? string(key) : fallback;
}

Vec3 JsonObject::vec3(const std::string &key, Limits limits) {
    const json &value = required(key);
    if (!value.is_array() || value.size() != 3)
        fail(key, "expected an array of 3 numbers, got " + describeJson(value));
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
        const json &element = value[size_t(i)];
        std::string elementKey = key + "[" + std::to_string(i) + "]";
        v[i] = checkedNumber(element, elementKey, limits);
    }
    return v;
}

Vec3 JsonObject::vec3(const std::string &key, const Vec3 &fallback, Limits limits) {
    return has(key) ? vec3(key, limits) : fallback;
}

Color JsonObject::colorOrScalar(const std::string &key, const Color &fallback, Limits limits) {
    const json *value = raw(key);
    if (!value) return fallback;
    if (value->is_number()) return Color(checkedNumber(*value, key, limits));
    if (!value->is_array() || value->size() != 3)
        fail(key, "expected a number or an array of 3 numbers, got " + describeJson(*value));
    return vec3(key, limits);
}

Vec2 JsonObject::vec2(const std::string &key, const Vec2 &fallback) {
    const json *value = raw(key);
    if (!value) return fallback;
    if (!value->is_array() || value->size() != 2)
        fail(key, "expected an array of 2 numbers, got " + describeJson(*value));
    return {checkedNumber((*value)[0], key + "[0]", Limits::any()),
            checkedNumber((*value)[1], key + "[1]", Limits::any())};
}

JsonObject JsonObject::object(const std::string &key) {
    return JsonObject(required(key), pathOf(key), *diagnostics_);
}

std::vector<JsonObject> JsonObject::objectArray(const std::string &key) {
    std::vector<JsonObject> result;
    const json *value = raw(key);
    if (!value) return result;
    if (!value->is_array()) fail(key, "expected an array, got " + describeJson(*value));
    for (size_t i = 0; i < value->size(); ++i)
        result.emplace_back((*value)[i], pathOf(key) + "[" + std::to_string(i) + "]", *diagnostics_);
    return result;
}

void JsonObject::warnUnknownKeys() {
    for (auto it = node_->begin(); it != node_->end(); ++it) {
        const std::string &key = it.key();
        if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
        // Once per key name and kind of object: "scene.shapes[*].colour".
        std::string family = path_;
        for (size_t open; (open = family.find('[')) != std::string::npos;) {
            size_t close = family.find(']', open);
            if (close == std::string::npos) break;
            family.replace(open, close - open + 1, "<*>");
        }
        if (!diagnostics_->warned.insert(family + "." + key).second) continue;
        std::string message = "unknown key ignored";
        std::string suggestion = closestKey(key, known_);
        if (!suggestion.empty()) message += " (did you mean \"" + suggestion + "\"?)";
        warnAt(key, message);
    }
}

}  // namespace rt
