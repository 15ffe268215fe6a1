// One render shared by the ranks of an MPI job (`mpirun -np N raytracer
// scene.json 1024 out.exr`): tiles handed out on demand by rank 0, rendered
// on every thread of every rank, merged on rank 0 into the film, written
// there. Built when CMake finds MPI (RAYTRACER_MPI); see docs/scale-out.md.
#pragma once

#include "raytracer/cli/options.h"

namespace rt {

// True when this process was started by mpirun/srun as one rank of a job
// (Open MPI / PMIx / PMI environment variables).
bool launchedAsMpiRank();

// This process's rank from the launcher's environment (0 when not a rank):
// before MPI starts, only rank 0 reports a bad command line.
int mpiRankFromEnvironment();

// True in a build with MPI support.
bool mpiAvailable();

// The whole program as one rank: returns the exit status (rank 0 prints
// errors and the summary; the other ranks stay quiet).
int runMpiRank(const CommandLine &cl);

}  // namespace rt
