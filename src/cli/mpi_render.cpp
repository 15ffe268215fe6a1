#include "raytracer/cli/mpi_render.h"

#include <cstdlib>

#include "raytracer/core/error.h"

#ifdef RAYTRACER_HAVE_MPI
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

#include "raytracer/cli/film_render.h"
#include "raytracer/cli/output_file.h"
#include "raytracer/io/scene_loader.h"

// After the standard headers: included first, Open MPI's headers change how
// glibc's pthread types are declared, which LTO reports as a violation of
// the one-definition rule (std::condition_variable in CheckpointSaver).
#include <mpi.h>
#endif

namespace rt {

bool launchedAsMpiRank() {
    for (const char *name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
        if (std::getenv(name)) return true;
    return false;
}

int mpiRankFromEnvironment() {
    for (const char *name : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
        if (const char *value = std::getenv(name)) return std::atoi(value);
    return 0;
}

#ifndef RAYTRACER_HAVE_MPI

bool mpiAvailable() { return false; }

int runMpiRank(const CommandLine &) {
    throw InputError("started as an MPI rank, but this raytracer was built without MPI "
                     "(install libopenmpi-dev and rebuild; see docs/scale-out.md)");
}

#else

bool mpiAvailable() { return true; }

namespace {

// Messages between ranks. A worker asks for tiles (REQUEST: how many), gets
// a list (WORK; empty: no more), sends each batch of finished tiles
// (RESULT: packed tiles) and, once out of work with everything sent, DONE
// (rays and dropped samples).
enum Tag : int { kRequest = 1, kWork = 2, kResult = 3, kDone = 4 };

// Tiles waiting to be rendered on this rank; the render threads take them.
class TileQueue {
public:
    void push(const std::vector<int> &tiles) {
        std::lock_guard<std::mutex> lock(mutex_);
        tiles_.insert(tiles_.end(), tiles.begin(), tiles.end());
        ready_.notify_all();
    }
    void close() {
        std::lock_guard<std::mutex> lock(mutex_);
        closed_ = true;
        ready_.notify_all();
    }
    // The next tile, waiting for one; -1 once closed and empty.
    int pop() {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [&]() { return !tiles_.empty() || closed_; });
        if (tiles_.empty()) return -1;
        int t = tiles_.front();
        tiles_.pop_front();
        return t;
    }
    // Up to n tiles without waiting.
    std::vector<int> take(size_t n) {
        std::lock_guard<std::mutex> lock(mutex_);
        std::vector<int> out;
        while (out.size() < n && !tiles_.empty()) {
            out.push_back(tiles_.front());
            tiles_.pop_front();
        }
        return out;
    }
    size_t size() {
        std::lock_guard<std::mutex> lock(mutex_);
        return tiles_.size();
    }

private:
    std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<int> tiles_;
    bool closed_ = false;
};

// Finished tiles packed for sending: per tile its index, then 3 floats and
// one count per pixel.
class PackedTiles {
public:
    void add(int index, const TileBounds &b, const float *rgb, const uint32_t *samples) {
        std::lock_guard<std::mutex> lock(mutex_);
        const size_t pixels = size_t(b.pixelCount());
        append(&index, sizeof(index));
        append(rgb, pixels * 3 * sizeof(float));
        append(samples, pixels * sizeof(uint32_t));
    }
    std::vector<unsigned char> take() {
        std::lock_guard<std::mutex> lock(mutex_);
        std::vector<unsigned char> out;
        out.swap(bytes_);
        return out;
    }

private:
    void append(const void *data, size_t size) {
        const unsigned char *p = static_cast<const unsigned char *>(data);
        bytes_.insert(bytes_.end(), p, p + size);
    }
    std::mutex mutex_;
    std::vector<unsigned char> bytes_;
};

// Unpacks PackedTiles bytes into the film; false if they are malformed.
bool unpackInto(const std::vector<unsigned char> &bytes, Film *film) {
    size_t at = 0;
    std::vector<float> rgb;
    std::vector<uint32_t> samples;
    while (at < bytes.size()) {
        int index = -1;
        if (bytes.size() - at < sizeof(index)) return false;
        std::memcpy(&index, &bytes[at], sizeof(index));
        at += sizeof(index);
        if (index < 0 || index >= film->grid().tileCount()) return false;
        const size_t pixels = size_t(film->grid().tile(index).pixelCount());
        if (bytes.size() - at < pixels * 16) return false;
        rgb.resize(pixels * 3);
        samples.resize(pixels);
        std::memcpy(rgb.data(), &bytes[at], pixels * 12);
        std::memcpy(samples.data(), &bytes[at + pixels * 12], pixels * 4);
        at += pixels * 16;
        film->setTile(index, rgb.data(), samples.data());
    }
    return true;
}

// The communication thread's wait between polls when nothing happened: it
// shares a core with a render thread, so it backs off from 50 us to 4 ms
// (about 250 wake-ups a second in steady state; a request waits at most
// that long, while a tile takes far longer).
class Backoff {
public:
    void reset() { wait_ = std::chrono::microseconds(50); }
    void pause() {
        std::this_thread::sleep_for(wait_);
        wait_ = std::min(wait_ * 2, std::chrono::microseconds(4000));
    }

private:
    std::chrono::microseconds wait_{50};
};

// Whether every rank got here without an error; a rank's own error is
// printed by that rank (rank 0's also for the others' sake).
bool allRanksOk(bool ok) {
    int mine = ok ? 1 : 0, all = 0;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    return all == 1;
}

int renderAsRank(const CommandLine &cl, int rank, int ranks) {
    // Every rank loads the scene itself (from the shared file system, as the
    // command line names it); nothing is loaded twice on any rank.
    std::string error;
    Scene scene;
    std::unique_ptr<Integrator> integrator;
    std::unique_ptr<TemporaryOutput> output;
    FilmFile checkpoint;  // rank 0 with --checkpoint: what is saved and resumed
    bool resumed = false;
    try {
        if (cl.parts > 0) throw InputError("--part is for schedulers that run one process per part, not for MPI");
        if (cl.timeBudgetSeconds > 0)
            throw InputError("--time cannot be used under MPI: a time budget makes the image depend on the machines");
        scene = loadScene(cl.scenePath);
        integrator = makeIntegrator(scene);
        if (rank == 0) checkRenderMemory(cl, scene, true);
        if (rank == 0) output = std::make_unique<TemporaryOutput>(cl.outputPath, cl.outputIsDevice);
        if (rank == 0 && !cl.checkpointPath.empty()) {
            // The same checkpoint as a one-process render's: either can resume the other.
            checkpoint.kind = FilmFile::Kind::Checkpoint;
            checkpoint.identity = makeFilmIdentity(scene, cl);
            checkpoint.display = makeFilmDisplay(scene, *integrator);
            checkpoint.film = Film(TileGrid(scene.camera.width(), scene.camera.height(), RenderOptions().tileSize));
            FilmFile saved;
            if (loadCheckpoint(cl.checkpointPath, checkpoint.identity, &saved)) {
                resumed = true;
                if (saved.film.width() != checkpoint.film.width() || saved.film.height() != checkpoint.film.height())
                    throw InputError(cl.checkpointPath + ": checkpoint of another image size; delete it");
                checkpoint.film = std::move(saved.film);
                checkpoint.rays = saved.rays;
                checkpoint.badSamples = saved.badSamples;
                checkpoint.seconds = saved.seconds;
            }
        }
    } catch (const InputError &e) {
        error = e.what();
    }
    if (!allRanksOk(error.empty())) {
        // Rank 0 speaks for everyone (every rank read the same files); another
        // rank only when rank 0 had no error, naming itself.
        int rank0Failed = rank == 0 && !error.empty();
        MPI_Bcast(&rank0Failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
        if (rank == 0 && rank0Failed) std::fprintf(stderr, "raytracer: %s\n", error.c_str());
        if (rank != 0 && !rank0Failed && !error.empty())
            std::fprintf(stderr, "raytracer: rank %d: %s\n", rank, error.c_str());
        return 1;
    }

    RenderOptions options = makeRenderOptions(cl);
    const TileGrid grid(scene.camera.width(), scene.camera.height(), options.tileSize);
    const int threads = options.threads > 0 ? options.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    TileQueue queue;
    options.nextTile = [&]() { return queue.pop(); };

    if (rank != 0) {
        PackedTiles finished;
        std::atomic<bool> renderDone{false};
        RenderStatistics stats;
        std::thread renderer([&]() {
            renderTiles(scene, *integrator, options,
                        [&](int index, const TileBounds &b, const float *rgb, const uint32_t *samples) {
                            finished.add(index, b, rgb, samples);
                        },
                        &stats);
            renderDone = true;
        });
        bool requested = false, noMore = false;
        MPI_Request workRequest = MPI_REQUEST_NULL;
        std::vector<int> work(size_t(threads) * 2);
        Backoff backoff;
        for (;;) {
            bool idle = true;
            if (!noMore && !requested && queue.size() < size_t(threads)) {
                int wanted = threads;
                MPI_Send(&wanted, 1, MPI_INT, 0, kRequest, MPI_COMM_WORLD);
                MPI_Irecv(work.data(), int(work.size()), MPI_INT, 0, kWork, MPI_COMM_WORLD, &workRequest);
                requested = true;
            }
            if (requested) {
                int arrived = 0;
                MPI_Status status;
                MPI_Test(&workRequest, &arrived, &status);
                if (arrived) {
                    int count = 0;
                    MPI_Get_count(&status, MPI_INT, &count);
                    requested = false;
                    idle = false;
                    if (count == 0) {
                        noMore = true;
                        queue.close();
                    } else {
                        queue.push(std::vector<int>(work.begin(), work.begin() + count));
                    }
                }
            }
            const bool last = renderDone.load();
            std::vector<unsigned char> packed = finished.take();
            if (!packed.empty()) {
                MPI_Send(packed.data(), int(packed.size()), MPI_BYTE, 0, kResult, MPI_COMM_WORLD);
                idle = false;
            }
            if (last && noMore) break;
            if (idle) backoff.pause();
            else backoff.reset();
        }
        renderer.join();
        uint64_t counts[2] = {stats.rays, stats.badSamples};
        MPI_Send(counts, 2, MPI_UINT64_T, 0, kDone, MPI_COMM_WORLD);
        return 0;
    }

    // Rank 0: hands out tiles, renders its share, merges, writes.
    const bool checkpointing = !cl.checkpointPath.empty();
    Film &film = checkpoint.film;
    if (!checkpointing) film = Film(grid);
    std::vector<int> todo;
    for (int t = 0; t < grid.tileCount(); ++t)
        if (!film.hasTile(t)) todo.push_back(t);
    if (resumed && !cl.quiet)
        std::fprintf(stderr, "raytracer: resuming from %s: %d of %d tiles already rendered\n",
                     cl.checkpointPath.c_str(), grid.tileCount() - int(todo.size()), grid.tileCount());
    queue.push(todo);
    queue.close();
    std::mutex filmMutex;
    // SIGTERM/SIGINT (mpirun forwards them) save the checkpoint first.
    const std::atomic<bool> *stop = checkpointing ? deferStopSignals() : nullptr;
    const auto renderStart = std::chrono::steady_clock::now();
    auto snapshot = [&]() {
        FilmFile copy;
        {
            std::lock_guard<std::mutex> lock(filmMutex);
            copy = checkpoint;
        }
        copy.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - renderStart).count();
        return copy;
    };
    std::unique_ptr<CheckpointSaver> saver;
    if (checkpointing) saver = std::make_unique<CheckpointSaver>(cl.checkpointPath, cl.checkpointSeconds, stop, snapshot);
    std::atomic<bool> renderDone{false};
    RenderStatistics stats;
    const bool showProgress = !cl.quiet && ::isatty(STDERR_FILENO);
    const auto start = std::chrono::steady_clock::now();
    std::thread renderer([&]() {
        renderTiles(scene, *integrator, options,
                    [&](int index, const TileBounds &, const float *rgb, const uint32_t *samples) {
                        std::lock_guard<std::mutex> lock(filmMutex);
                        film.setTile(index, rgb, samples);
                    },
                    &stats);
        renderDone = true;
    });
    uint64_t rays = 0, bad = 0;
    int working = ranks - 1;
    std::vector<unsigned char> buffer;
    auto lastReport = start;
    std::string protocolError;
    Backoff backoff;
    while (working > 0 || !renderDone.load()) {
        if (stop && stop->load()) {
            // The other ranks are being stopped too: save what is here and go,
            // without waiting for anyone.
            output.reset();  // no temporary left behind, whatever happens next
            saver.reset();
            FilmFile last = snapshot();
            try {
                saveCheckpoint(cl.checkpointPath, last);
                std::fprintf(stderr, "raytracer: stopped by signal %d; %d of %d tiles saved in %s (run the same "
                             "command to resume)\n", stopSignal(), last.film.finishedTiles(), grid.tileCount(),
                             cl.checkpointPath.c_str());
            } catch (const InputError &e) {
                std::fprintf(stderr, "raytracer: stopped by signal %d; %s\n", stopSignal(), e.what());
            }
            std::fflush(stderr);
            // The render thread is still running: leave without unwinding.
            ::_exit(128 + stopSignal());
        }
        int flag = 0;
        MPI_Status status;
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
        if (!flag) {
            if (showProgress && std::chrono::steady_clock::now() - lastReport > std::chrono::milliseconds(100)) {
                lastReport = std::chrono::steady_clock::now();
                int finishedTiles;
                {
                    std::lock_guard<std::mutex> lock(filmMutex);
                    finishedTiles = film.finishedTiles();
                }
                double elapsed = std::chrono::duration<double>(lastReport - start).count();
                double fraction = double(finishedTiles) / double(grid.tileCount());
                std::fprintf(stderr, "\r\033[Kraytracer: %5.1f%%  %.1fs elapsed  %d ranks", 100 * fraction, elapsed,
                             ranks);
                std::fflush(stderr);
            }
            backoff.pause();
            continue;
        }
        backoff.reset();
        const int source = status.MPI_SOURCE;
        if (status.MPI_TAG == kRequest) {
            int wanted = 0;
            MPI_Recv(&wanted, 1, MPI_INT, source, kRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            std::vector<int> tiles = queue.take(size_t(std::max(0, std::min(wanted, 1 << 16))));
            MPI_Send(tiles.data(), int(tiles.size()), MPI_INT, source, kWork, MPI_COMM_WORLD);
        } else if (status.MPI_TAG == kResult) {
            int size = 0;
            MPI_Get_count(&status, MPI_BYTE, &size);
            buffer.resize(size_t(size));
            MPI_Recv(buffer.data(), size, MPI_BYTE, source, kResult, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            std::lock_guard<std::mutex> lock(filmMutex);
            if (!unpackInto(buffer, &film) && protocolError.empty())
                protocolError = "rank " + std::to_string(source) + " sent a malformed tile";
        } else if (status.MPI_TAG == kDone) {
            uint64_t counts[2];
            MPI_Recv(counts, 2, MPI_UINT64_T, source, kDone, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            rays += counts[0];
            bad += counts[1];
            --working;
        }
    }
    renderer.join();
    if (showProgress) std::fprintf(stderr, "\r\033[K");
    rays += stats.rays;
    bad += stats.badSamples;
    if (!protocolError.empty() || !film.complete()) {
        std::fprintf(stderr, "raytracer: MPI render failed: %s; no output written\n",
                     protocolError.empty() ? "tiles are missing" : protocolError.c_str());
        return 2;
    }
    const FilmIdentity identity = makeFilmIdentity(scene, cl);
    saver.reset();
    writeImageFile(output->path(), cl.format, film.image(), makeFilmDisplay(scene, *integrator), cl,
                   exrAttributes(identity, cl,
                                 checkpoint.seconds +
                                     std::chrono::duration<double>(std::chrono::steady_clock::now() - renderStart)
                                         .count()));
    output->commit();
    if (checkpointing) removeCheckpoint(cl.checkpointPath);
    if (!cl.quiet) {
        double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::fprintf(stderr,
                     "raytracer: wrote %s: %dx%d, %s, %d MPI ranks x %d threads, %.2f s, %.1f Mrays/s, %llu NaN/Inf "
                     "samples dropped\n",
                     cl.outputPath.c_str(), grid.width(), grid.height(), describeSamples(cl, stats).c_str(), ranks,
                     threads, seconds, seconds > 0 ? double(rays) / seconds * 1e-6 : 0.0,
                     static_cast<unsigned long long>(bad));
    }
    return 0;
}

}  // namespace

int runMpiRank(const CommandLine &cl) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    int status = 1;
    try {
        status = renderAsRank(cl, rank, ranks);
    } catch (const InputError &e) {
        // After the ranks agreed to render (writing the output, say): the job
        // cannot go on without this rank.
        std::fprintf(stderr, "raytracer: %s\n", e.what());
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    MPI_Finalize();
    return status;
}

#endif

}  // namespace rt
