// Errors that reach the user as one line on stderr. Each carries the place it
// refers to (a file, and a JSON path or a line number inside it).
#pragma once

#include <stdexcept>
#include <string>

namespace rt {

// Bad user input: a scene, mesh, texture or command line. The message is
// complete ("scene.json: scene.shapes[2].radius: expected a number, got ...").
class InputError : public std::runtime_error {
public:
    explicit InputError(const std::string &message) : std::runtime_error(message) {}
};

// Warnings go through one function so tests can capture them and the CLI can
// silence duplicates.
using WarningSink = void (*)(const std::string &message);
void setWarningSink(WarningSink sink);
void warn(const std::string &message);

}  // namespace rt
