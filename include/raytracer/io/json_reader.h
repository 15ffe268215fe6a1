// Reads JSON scene values through one helper that knows each value's path,
// so every error names where it is ("scene.shapes[3].radius: expected a
// number, got string \"0.2\""), and keys nobody asked for are reported.
#pragma once

#include <memory>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "raytracer/core/math.h"

namespace rt {

// Shared by all readers of one file: its name (for messages) and the unknown
// keys already warned about (each is reported once).
struct JsonDiagnostics {
    std::string file;
    std::set<std::string> warned;
};

// Parses JSON text; a syntax error throws InputError "FILE:LINE:COLUMN: ...".
nlohmann::json parseJson(const std::string &text, const std::string &file);

// Suggests the candidate closest to `key` (edit distance <= 2, or a
// case-insensitive match), or "" when none is close.
std::string closestKey(const std::string &key, const std::vector<std::string> &candidates);

// Lower and upper limits checked by the number readers.
struct Limits {
    Float lo = -kInfinity;
    Float hi = kInfinity;
    bool loExclusive = false;
    bool hiExclusive = false;
    static Limits any() { return {}; }
    static Limits positive() { return {0, kInfinity, true, false}; }
    static Limits nonNegative() { return {0, kInfinity, false, false}; }
    static Limits unit() { return {0, 1, false, false}; }
    static Limits between(Float lo, Float hi) { return {lo, hi, false, false}; }
};

class JsonObject {
public:
    // Throws InputError unless `node` is an object.
    JsonObject(const nlohmann::json &node, std::string path, JsonDiagnostics &diagnostics);
    ~JsonObject();
    JsonObject(JsonObject &&) noexcept;
    JsonObject(const JsonObject &) = delete;
    JsonObject &operator=(const JsonObject &) = delete;

    const std::string &path() const { return path_; }
    std::string pathOf(const std::string &key) const;
    // Declares `key` as known and says whether it is present.
    bool has(const std::string &key);

    Float number(const std::string &key, Limits limits = Limits::any());
    Float number(const std::string &key, Float fallback, Limits limits = Limits::any());
    int integer(const std::string &key, Limits limits = Limits::any());
    int integer(const std::string &key, int fallback, Limits limits = Limits::any());
    bool boolean(const std::string &key, bool fallback);
    std::string string(const std::string &key);
    std::string string(const std::string &key, const std::string &fallback);
    Vec3 vec3(const std::string &key, Limits limits = Limits::any());
    Vec3 vec3(const std::string &key, const Vec3 &fallback, Limits limits = Limits::any());
    // A colour given as [r, g, b] or as one number for all three channels.
    Color colorOrScalar(const std::string &key, const Color &fallback, Limits limits = Limits::any());
    Vec2 vec2(const std::string &key, const Vec2 &fallback);
    JsonObject object(const std::string &key);
    std::vector<JsonObject> objectArray(const std::string &key);
    // The raw value (nullptr when absent); marks the key known.
    const nlohmann::json *raw(const std::string &key);

    // Throws InputError "PATH: MESSAGE" for this object or one of its keys.
    [[noreturn]] void fail(const std::string &key, const std::string &message) const;
    void warnAt(const std::string &key, const std::string &message) const;

    // Warns once per unknown key, with a "did you mean" hint among the keys
    // that were asked for.
    void warnUnknownKeys();

private:
    const nlohmann::json &required(const std::string &key);
    Float checkedNumber(const nlohmann::json &value, const std::string &key, Limits limits) const;

    const nlohmann::json *node_;
    std::string path_;
    JsonDiagnostics *diagnostics_;
    std::vector<std::string> known_;
};

// "string \"0.2\"", "number 3", "an array of 2 values", ...: how a wrong
// value is described in an error.
std::string describeJson(const nlohmann::json &value);

}  // namespace rt
