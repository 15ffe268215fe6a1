#include "raytracer/core/error.h"

#include <cstdio>

namespace rt {

namespace {
void printWarning(const std::string &message) {
    std::fprintf(stderr, "raytracer: warning: %s\n", message.c_str());
}
WarningSink gSink = printWarning;
}  // namespace

void setWarningSink(WarningSink sink) { gSink = sink ? sink : printWarning; }
void warn(const std::string &message) { gSink(message); }

}  // namespace rt
