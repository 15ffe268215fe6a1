// The whole program behind main(): parse, load, render, write. Returns the
// process exit status; every failure is one line on stderr.
#pragma once

namespace rt {

int runRaytracer(int argc, char **argv);

}  // namespace rt
