// Writes a large test mesh for the ray benchmark: an icosahedron whose 20
// faces are each cut into k x k triangles (20 k^2 in all, k chosen for the
// requested count), pushed onto the unit sphere and displaced along the
// radius by a few octaves of sine waves, so the surface has detail at every
// scale. Deterministic: the same count gives the same file.
//   make_sphere_mesh TRIANGLES OUT.obj
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <vector>

namespace {

struct P {
    double x, y, z;
};
P operator+(P a, P b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
P operator*(P a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(P a, P b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
P normalized(P a) { return a * (1 / std::sqrt(dot(a, a))); }

// Radial displacement: octaves of plane waves in fixed directions.
double displacement(P p) {
    static const P kDirections[6] = {{0.8, 0.5, 0.3}, {-0.2, 0.9, 0.4}, {0.5, -0.3, 0.8},
                                     {0.7, 0.7, -0.1}, {-0.6, 0.2, 0.77}, {0.1, -0.8, 0.6}};
    double sum = 0, amplitude = 0.06, frequency = 3;
    for (int octave = 0; octave < 6; ++octave) {
        P d = normalized(kDirections[octave]);
        sum += amplitude * std::sin(frequency * dot(p, d) + octave * 1.7);
        amplitude *= 0.55;
        frequency *= 2.1;
    }
    return sum;
}

}  // namespace

int main(int argc, char **argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: %s TRIANGLES OUT.obj\n", argv[0]);
        return 2;
    }
    long target = std::atol(argv[1]);
    int k = std::max(1, int(std::lround(std::sqrt(double(target) / 20))));

    const double g = (1 + std::sqrt(5.0)) / 2;
    const P ico[12] = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                       {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    const int faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                              {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                              {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};

    // Grid points are sums of integer multiples of the corners, so a point
    // on an edge shared by two faces comes out bit-identical from both and
    // is written once.
    std::map<std::array<double, 3>, long> index;
    std::vector<P> vertices;
    std::vector<std::array<long, 3>> triangles;
    for (const auto &f : faces) {
        P a = ico[f[0]], b = ico[f[1]], c = ico[f[2]];
        auto vertex = [&](int i, int j) {
            P p = a * double(k - i - j) + b * double(i) + c * double(j);
            std::array<double, 3> key{p.x, p.y, p.z};
            auto it = index.find(key);
            if (it != index.end()) return it->second;
            P s = normalized(p);
            vertices.push_back(s * (1 + displacement(s)));
            index.emplace(key, long(vertices.size()));
            return long(vertices.size());
        };
        for (int i = 0; i < k; ++i)
            for (int j = 0; i + j < k; ++j) {
                triangles.push_back({vertex(i, j), vertex(i + 1, j), vertex(i, j + 1)});
                if (i + j + 1 < k) triangles.push_back({vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1)});
            }
    }

    std::FILE *out = std::fopen(argv[2], "w");
    if (!out) {
        std::fprintf(stderr, "make_sphere_mesh: cannot write %s\n", argv[2]);
        return 1;
    }
    std::fprintf(out, "# displaced subdivided icosahedron, %zu triangles\n", triangles.size());
    for (const P &v : vertices) std::fprintf(out, "v %.7g %.7g %.7g\n", v.x, v.y, v.z);
    for (const auto &t : triangles) std::fprintf(out, "f %ld %ld %ld\n", t[0], t[1], t[2]);
    if (std::fclose(out) != 0) {
        std::fprintf(stderr, "make_sphere_mesh: error writing %s\n", argv[2]);
        return 1;
    }
    std::printf("%s: %zu triangles\n", argv[2], triangles.size());
    return 0;
}
