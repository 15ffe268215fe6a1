#include "raytracer/cli/run.h"

int main(int argc, char **argv) { return rt::runRaytracer(argc, argv); }
