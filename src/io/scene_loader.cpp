#include "raytracer/io/scene_loader.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "raytracer/core/error.h"
#include "raytracer/core/input_file.h"
#include "raytracer/io/json_reader.h"
#include "raytracer/io/obj_loader.h"

namespace rt {

namespace fs = std::filesystem;

namespace {

std::string joinNames(const std::vector<std::string> &names) {
    std::string s;
    for (size_t i = 0; i < names.size(); ++i) s += (i ? ", \"" : "\"") + names[i] + "\"";
    return s;
}

// Picks a value from one explicit table of names (Tungsten's factory style);
// an unknown name lists the known ones.
template <typename T>
T lookupName(JsonObject &object, const std::string &key, const std::string &fallback,
             const std::vector<std::pair<std::string, T>> &table) {
    std::string name = object.string(key, fallback);
    std::vector<std::string> names;
    for (const auto &entry : table) {
        if (entry.first == name) return entry.second;
        names.push_back(entry.first);
    }
    std::string hint;
    std::string close = closestKey(name, names);
    if (!close.empty()) hint = " (did you mean \"" + close + "\"?)";
    object.fail(key, "unknown " + key + " \"" + name + "\"" + hint + "; known: " + joinNames(names));
}

// Radii up to 1e19: the intersection tests square them, and a float past
// ~1.8e19 squared is infinite (a sphere of radius 1e20 would vanish).
const Limits kRadiusLimits{0, Float(1e19), true, false};

class SceneLoader {
public:
    SceneLoader(std::string file, std::string baseDirectory, std::string linkDirectory)
        : baseDirectory_(std::move(baseDirectory)), linkDirectory_(std::move(linkDirectory)) {
        diagnostics_.file = std::move(file);
    }

    Scene load(const nlohmann::json &document) {
        scene_.sourceFiles.push_back(diagnostics_.file);
        JsonObject root(document, "", diagnostics_);
        scene_.settings.mode = lookupName<RenderMode>(
            root, "rendermode", "phong",
            {{"binary", RenderMode::Binary}, {"phong", RenderMode::Phong}, {"pathtracing", RenderMode::PathTracing}});
        scene_.settings.maxBounces = root.integer("nbounces", 8, Limits::between(0, 1000));
        JsonObject camera = root.object("camera");
        loadCamera(camera);
        JsonObject sceneObject = root.object("scene");
        scene_.settings.background = sceneObject.vec3("backgroundcolor", Color(0), Limits::nonNegative());
        scene_.settings.ambient = sceneObject.vec3("ambientlight", Color(0), Limits::nonNegative());
        for (JsonObject &light : sceneObject.objectArray("lightsources")) loadLight(light);
        if (!sceneObject.has("shapes")) sceneObject.fail("shapes", "missing required key");
        for (JsonObject &shape : sceneObject.objectArray("shapes")) loadShape(shape);
        sceneObject.warnUnknownKeys();
        root.warnUnknownKeys();
        if (scene_.materials.empty()) scene_.materials.push_back(Material());
        if (scene_.settings.mode == RenderMode::PathTracing) preparePathTracing(sceneObject);
        scene_.build();
        return std::move(scene_);
    }

private:
    // In pathtracing mode an arealight is a visible, opaque, black,
    // one-sided emitter: two triangles wound so that their geometric normal
    // is normalize(u x v), with emission = intensity.
    void preparePathTracing(JsonObject &sceneObject) {
        for (Light &light : scene_.lights) {
            auto *area = std::get_if<AreaLight>(&light);
            if (!area) continue;
            area->firstTriangle = int(scene_.triangles.size());
            Material emitter;
            emitter.kd = 0;
            emitter.ks = 0;
            emitter.emission = area->intensity;
            int material = addMaterial(emitter);
            Vec3 c00 = area->pointAt(0, 0), c10 = area->pointAt(1, 0), c11 = area->pointAt(1, 1),
                 c01 = area->pointAt(0, 1);
            for (const auto &corners : {std::array<Vec3, 3>{c00, c10, c11}, std::array<Vec3, 3>{c00, c11, c01}}) {
                scene_.triangles.push_back(TriangleGeometry::fromVertices(corners[0], corners[1], corners[2]));
                TriangleShading shading;
                shading.material = material;
                scene_.triangleShading.push_back(shading);
            }
        }
        if (!isBlack(scene_.settings.ambient))
            sceneObject.warnAt("ambientlight", "ignored in pathtracing mode (it is a phong term)");
        for (size_t i = 0; i < scene_.materials.size(); ++i) {
            const Material &m = scene_.materials[i];
            bool usesLobes = !m.isRefractive && !m.hasSubsurface();
            // The lobes reflect at most m + (1 - m)(kd + ks): a full metal
            // (no diffuse lobe, F90 = 1) never creates energy.
            if (usesLobes && m.metallic < 1 && m.kd + m.ks > Float(1) + Float(1e-6)) {
                const std::string origin = i < materialOrigins_.size() ? materialOrigins_[i] : "";
                char sum[32];
                std::snprintf(sum, sizeof(sum), "%g", double(m.kd + m.ks));
                warn(diagnostics_.file + ": " + (origin.empty() ? std::string("a material") : origin) +
                     ": kd + ks = " + sum +
                     " > 1, which creates energy in pathtracing mode" +
                     (origin.find(".mtl") != std::string::npos ? " (an MTL's Kd and non-zero Ks mean kd = ks = 1)" : ""));
            }
        }
    }

    void loadCamera(JsonObject &c) {
        std::string type = lookupName<std::string>(c, "type", "pinhole",
                                                   {{"pinhole", "pinhole"}, {"thinlens", "thinlens"}});
        CameraDescription d;
        d.width = c.integer("width", Limits::between(1, 32768));
        d.height = c.integer("height", Limits::between(1, 32768));
        if (double(d.width) * double(d.height) > double(1 << 28))
            c.fail("", "image of " + std::to_string(d.width) + "x" + std::to_string(d.height) + " pixels is too large");
        d.position = c.vec3("position");
        d.lookAt = c.vec3("lookAt");
        d.up = c.vec3("upVector");
        d.verticalFovDegrees = c.number("fov", Limits{0, 180, true, true});
        d.exposure = c.number("exposure", 1, Limits::nonNegative());
        d.aperture = c.number("aperture", 0, Limits::nonNegative());
        d.focusDistance = c.number("focusdistance", -1, Limits::positive());
        if (type == "thinlens" && !c.has("aperture"))
            c.warnAt("aperture", "thinlens camera without an aperture renders as a pinhole");
        Vec3 forward = d.lookAt - d.position;
        if (!(length(forward) > 0)) c.fail("lookAt", "must differ from position");
        if (!(length(cross(d.up, forward)) > Float(1e-6) * length(d.up) * length(forward)))
            c.fail("upVector", "must not be zero or parallel to the view direction");

        RenderSettings &s = scene_.settings;
        s.exposure = d.exposure;
        s.toneMapping = lookupName<ToneMapping>(c, "tonemapping", "linear",
                                                {{"linear", ToneMapping::Linear},
                                                 {"reinhard", ToneMapping::Reinhard},
                                                 {"exponential", ToneMapping::Exponential},
                                                 {"aces", ToneMapping::Aces}});
        if (const nlohmann::json *gamma = c.raw("gamma")) {
            if (gamma->is_string()) {
                if (gamma->get<std::string>() != "srgb")
                    c.fail("gamma", "expected a number > 0 or \"srgb\", got " + describeJson(*gamma));
                s.srgb = true;
            } else {
                s.gamma = c.number("gamma", 1, Limits::positive());
            }
        }
        c.warnUnknownKeys();
        scene_.camera = Camera(d);
    }

    void loadLight(JsonObject &l) {
        enum class Kind { Point, Area };
        Kind kind = lookupName<Kind>(l, "type", "", {{"pointlight", Kind::Point}, {"arealight", Kind::Area}});
        Vec3 position = l.vec3("position");
        Color intensity = l.vec3("intensity", Limits::nonNegative());
        if (kind == Kind::Point) {
            scene_.lights.push_back(PointLight{position, intensity});
        } else {
            AreaLight a;
            a.position = position;
            a.intensity = intensity;
            a.u = l.vec3("u");
            a.v = l.vec3("v");
            a.samples = l.integer("samples", 16, Limits::between(1, 4096));
            if (!(length(cross(a.u, a.v)) > 0)) l.fail("", "u and v must span a parallelogram (u x v is zero)");
            scene_.lights.push_back(a);
        }
        l.warnUnknownKeys();
    }

    void loadShape(JsonObject &s) {
        enum class Kind { Sphere, Cylinder, Triangle, Mesh };
        Kind kind = lookupName<Kind>(s, "type", "",
                                     {{"sphere", Kind::Sphere},
                                      {"cylinder", Kind::Cylinder},
                                      {"triangle", Kind::Triangle},
                                      {"mesh", Kind::Mesh}});
        switch (kind) {
        case Kind::Sphere: {
            Sphere sphere;
            sphere.center = s.vec3("center");
            sphere.radius = s.number("radius", kRadiusLimits);
            sphere.material = shapeMaterial(s);
            scene_.spheres.push_back(sphere);
            break;
        }
        case Kind::Cylinder: {
            Cylinder c;
            c.center = s.vec3("center");
            Vec3 axis = s.vec3("axis");
            if (!(length(axis) > 0)) s.fail("axis", "must not be the zero vector");
            c.axis = normalize(axis);
            c.radius = s.number("radius", kRadiusLimits);
            c.halfHeight = s.number("height", Limits::positive());
            c.material = shapeMaterial(s);
            scene_.cylinders.push_back(c);
            break;
        }
        case Kind::Triangle: {
            Vec3 v0 = s.vec3("v0"), v1 = s.vec3("v1"), v2 = s.vec3("v2");
            TriangleShading shading;
            shading.uv[0] = s.vec2("uv0", Vec2(0, 0));
            shading.uv[1] = s.vec2("uv1", Vec2(1, 0));
            shading.uv[2] = s.vec2("uv2", Vec2(0, 1));
            shading.material = shapeMaterial(s);
            if (isDegenerateTriangle(v0, v1, v2)) {
                s.warnAt("", "degenerate triangle (no area) skipped");
                break;
            }
            scene_.triangles.push_back(TriangleGeometry::fromVertices(v0, v1, v2));
            scene_.triangleShading.push_back(shading);
            break;
        }
        case Kind::Mesh: loadMesh(s); break;
        }
        s.warnUnknownKeys();
    }

    void loadMesh(JsonObject &s) {
        std::string filename = s.string("filename");
        std::string path = resolvePath(s, "filename", filename);
        MeshTransform transform;
        if (s.has("transform")) {
            JsonObject t = s.object("transform");
            if (const nlohmann::json *scale = t.raw("scale")) {
                if (scale->is_number()) transform.scale = Vec3(t.number("scale"));
                else transform.scale = t.vec3("scale");
                if (transform.scale.x == 0 || transform.scale.y == 0 || transform.scale.z == 0)
                    t.fail("scale", "must not be zero");
            }
            if (const nlohmann::json *rotate = t.raw("rotate")) {
                if (!rotate->is_array() || rotate->size() != 4)
                    t.fail("rotate", "expected [axis_x, axis_y, axis_z, degrees], got " + describeJson(*rotate));
                Vec3 axis;
                for (int i = 0; i < 3; ++i) {
                    if (!(*rotate)[size_t(i)].is_number())
                        t.fail("rotate[" + std::to_string(i) + "]", "expected a number, got " + describeJson((*rotate)[size_t(i)]));
                    axis[i] = Float((*rotate)[size_t(i)].get<double>());
                }
                if (!(*rotate)[3].is_number()) t.fail("rotate[3]", "expected a number, got " + describeJson((*rotate)[3]));
                transform.rotateDegrees = Float((*rotate)[3].get<double>());
                if (!isFinite(axis) || !std::isfinite(transform.rotateDegrees)) t.fail("rotate", "expected finite numbers");
                if (!(length(axis) > 0)) t.fail("rotate", "the rotation axis must not be zero");
                transform.rotateAxis = normalize(axis);
            }
            transform.translate = t.vec3("translate", Vec3(0));
            t.warnUnknownKeys();
        }
        bool hasJsonMaterial = s.has("material");
        Material base = hasJsonMaterial ? readMaterial(s) : Material();

        ObjMesh mesh;
        try {
            mesh = loadObj(path);
            scene_.sourceFiles.push_back(path);
            scene_.sourceFiles.insert(scene_.sourceFiles.end(), mesh.libraries.begin(), mesh.libraries.end());
        } catch (const InputError &e) {
            // The OBJ loader names the OBJ/MTL file and line; add where in the scene it came from.
            throw InputError(std::string(e.what()) + " (" + diagnostics_.file + ": " + s.pathOf("filename") + ")");
        }
        transformMesh(&mesh, transform);

        int baseIndex = -1;
        std::map<int, int> mtlToScene;
        auto materialFor = [&](int mtl) -> int {
            if (mtl < 0 || size_t(mtl) >= mesh.materials.size()) {
                if (baseIndex < 0) {
                    if (!hasJsonMaterial) warnDefaultMaterial();
                    baseIndex = addMaterial(base, hasJsonMaterial ? s.pathOf("material") : "");
                }
                return baseIndex;
            }
            auto it = mtlToScene.find(mtl);
            if (it != mtlToScene.end()) return it->second;
            const MtlMaterial &source = mesh.materials[size_t(mtl)];
            Material merged = mergeMaterial(source, base);
            if (source.texturePath)
                merged.texture = textureIndex(locateMeshTexture(*source.texturePath, path), s, "filename",
                                              source.textureWhere);
            int index = addMaterial(merged, source.where + " (" + s.pathOf("filename") + ")");
            mtlToScene[mtl] = index;
            return index;
        };

        const uint64_t triangleLimit = uint64_t(kPrimitiveIndexMask) + 1;
        if (uint64_t(scene_.triangles.size()) + mesh.triangles.size() > triangleLimit)
            s.fail("filename", "the scene would hold " +
                                   std::to_string(uint64_t(scene_.triangles.size()) + mesh.triangles.size()) +
                                   " triangles, more than the " + std::to_string(triangleLimit) +
                                   " its triangle indices can address");
        size_t skipped = 0;
        for (const ObjMesh::Triangle &t : mesh.triangles) {
            const Vec3 &v0 = mesh.positions[t.position[0]];
            const Vec3 &v1 = mesh.positions[t.position[1]];
            const Vec3 &v2 = mesh.positions[t.position[2]];
            if (isDegenerateTriangle(v0, v1, v2)) {
                ++skipped;
                continue;
            }
            TriangleShading shading;
            shading.material = materialFor(t.material);
            shading.hasVertexNormals = t.normal[0] >= 0 && t.normal[1] >= 0 && t.normal[2] >= 0;
            bool hasUv = t.uv[0] >= 0 && t.uv[1] >= 0 && t.uv[2] >= 0;
            for (int k = 0; k < 3; ++k) {
                if (shading.hasVertexNormals) shading.normal[k] = mesh.normals[size_t(t.normal[k])];
                shading.uv[k] = hasUv ? mesh.uvs[size_t(t.uv[k])] : Vec2(0, 0);
            }
            scene_.triangles.push_back(TriangleGeometry::fromVertices(v0, v1, v2));
            scene_.triangleShading.push_back(shading);
        }
        if (skipped > 0)
            s.warnAt("filename", std::to_string(skipped) + " degenerate triangle(s) in \"" + filename + "\" skipped");
    }

    // The shape's `material`, or the default one (with one warning per scene
    // outside binary mode).
    int shapeMaterial(JsonObject &s) {
        if (s.has("material")) return addMaterial(readMaterial(s), s.pathOf("material"));
        warnDefaultMaterial();
        if (defaultMaterial_ < 0) defaultMaterial_ = addMaterial(Material());
        return defaultMaterial_;
    }

    void warnDefaultMaterial() {
        if (warnedDefaultMaterial_ || scene_.settings.mode == RenderMode::Binary) return;
        warnedDefaultMaterial_ = true;
        warn(diagnostics_.file + ": a shape without \"material\" uses the default material");
    }

    // `origin` says where the material was defined, for messages.
    int addMaterial(const Material &m, const std::string &origin = "") {
        scene_.materials.push_back(m);
        materialOrigins_.resize(scene_.materials.size());
        materialOrigins_.back() = origin;
        return int(scene_.materials.size() - 1);
    }

    Material readMaterial(JsonObject &shape) {
        JsonObject j = shape.object("material");
        Material m;
        m.ks = j.number("ks", m.ks, Limits::nonNegative());
        m.kd = j.number("kd", m.kd, Limits::nonNegative());
        m.specularExponent = j.number("specularexponent", m.specularExponent, Limits::nonNegative());
        m.diffuseColor = j.vec3("diffusecolor", m.diffuseColor, Limits::nonNegative());
        m.specularColor = j.vec3("specularcolor", m.specularColor, Limits::nonNegative());
        m.isReflective = j.boolean("isreflective", m.isReflective);
        m.reflectivity = j.number("reflectivity", m.reflectivity, Limits::unit());
        m.isRefractive = j.boolean("isrefractive", m.isRefractive);
        m.refractiveIndex = j.number("refractiveindex", m.refractiveIndex, Limits::positive());
        m.roughness = j.number("roughness", m.roughness, Limits::unit());
        m.metallic = j.number("metallic", m.metallic, Limits::unit());
        m.emission = j.vec3("emission", m.emission, Limits::nonNegative());
        m.opacity = j.number("opacity", m.opacity, Limits::unit());
        m.transmissionFilter = j.vec3("transmissionfilter", m.transmissionFilter, Limits::nonNegative());
        m.scaleU = j.number("scaleU", m.scaleU);
        m.scaleV = j.number("scaleV", m.scaleV);
        m.sigmaA = j.colorOrScalar("sigma_a", m.sigmaA, Limits::nonNegative());
        m.sigmaS = j.colorOrScalar("sigma_s", m.sigmaS, Limits::nonNegative());
        m.g = j.number("g", m.g, Limits{-1, 1, true, true});
        if (j.has("texture")) {
            std::string texture = j.string("texture");
            m.texture = textureIndex(resolvePath(j, "texture", texture), j, "texture");
        }
        j.warnUnknownKeys();
        return m;
    }

    // Scene folder first, then the current directory.
    std::string resolvePath(JsonObject &where, const std::string &key, const std::string &name) {
        if (name.empty()) where.fail(key, "expected a file name, got an empty string");
        fs::path p(name);
        if (p.is_absolute()) {
            if (!fs::exists(p)) where.fail(key, "file not found: \"" + name + "\"");
            return p.string();
        }
        fs::path inSceneFolder = fs::path(baseDirectory_) / p;
        std::error_code ec;
        if (fs::exists(inSceneFolder, ec)) return inSceneFolder.lexically_normal().string();
        // A symlinked scene: beside the link too.
        fs::path besideLink = fs::path(linkDirectory_) / p;
        if (!linkDirectory_.empty() && fs::exists(besideLink, ec)) return besideLink.lexically_normal().string();
        if (fs::exists(p, ec)) return p.string();
        std::string looked = "\"" + (baseDirectory_.empty() ? std::string(".") : baseDirectory_) + "\"";
        if (!linkDirectory_.empty()) looked += ", \"" + linkDirectory_ + "\" (where the scene's symlink is)";
        where.fail(key, "file not found: \"" + name + "\" (looked in " + looked + " and the current directory)");
    }

    // An MTL's map_Kd as exporters write it: Windows separators, or an
    // absolute path from the artist's machine. Tries the path as given, with
    // '/' separators, then the bare file name beside the OBJ, in a textures/
    // folder beside it, and beside the scene; warns when it had to guess.
    std::string locateMeshTexture(const std::string &texture, const std::string &objPath) {
        std::error_code ec;
        if (fs::exists(texture, ec)) return texture;
        std::string slashes = texture;
        std::replace(slashes.begin(), slashes.end(), '\\', '/');
        if (fs::exists(slashes, ec)) return slashes;
        fs::path name = fs::path(slashes).filename();
        fs::path objFolder = fs::path(objPath).parent_path();
        for (const fs::path &candidate :
             {objFolder / name, objFolder / "textures" / name, fs::path(baseDirectory_) / name}) {
            if (fs::exists(candidate, ec)) {
                warn(diagnostics_.file + ": texture \"" + texture + "\" not found; using \"" +
                     candidate.lexically_normal().string() + "\"");
                return candidate.lexically_normal().string();
            }
        }
        return slashes;
    }

    // Each texture file is loaded once, however many materials use it.
    // `mtlWhere`: "FILE.mtl:LINE" of the map_Kd that named it, if one did.
    int textureIndex(const std::string &path, JsonObject &where, const std::string &key,
                     const std::string &mtlWhere = "") {
        std::error_code ec;
        fs::path canonical = fs::weakly_canonical(path, ec);
        std::string id = ec ? path : canonical.string();
        auto it = textureIds_.find(id);
        if (it != textureIds_.end()) return it->second;
        try {
            scene_.textures.push_back(loadTexture(path));
        } catch (const InputError &e) {
            const std::string what = mtlWhere.empty() ? e.what() : mtlWhere + ": map_Kd: " + e.what();
            throw InputError(what + " (" + diagnostics_.file + ": " + where.pathOf(key) + ")");
        }
        scene_.sourceFiles.push_back(path);
        int index = int(scene_.textures.size() - 1);
        textureIds_[id] = index;
        return index;
    }

    JsonDiagnostics diagnostics_;
    std::string baseDirectory_;
    std::string linkDirectory_;  // the folder of the symlink the scene was read through, if any
    std::vector<std::string> materialOrigins_;  // per scene_.materials entry: where it was defined
    Scene scene_;
    std::map<std::string, int> textureIds_;
    int defaultMaterial_ = -1;
    bool warnedDefaultMaterial_ = false;
};

}  // namespace

Scene loadSceneFromString(const std::string &text, const std::string &file, const std::string &baseDirectory,
                          const std::string &linkDirectory) {
    nlohmann::json document = parseJson(text, file);
    return SceneLoader(file, baseDirectory, linkDirectory).load(document);
}

Scene loadScene(const std::string &path) {
    if (path == "-") {
        // The scene on standard input; its relative paths are relative to
        // the current directory.
        std::ostringstream text;
        text << std::cin.rdbuf();
        if (std::cin.bad()) throw InputError("<stdin>: cannot read the scene from standard input");
        return loadSceneFromString(text.str(), "<stdin>", "");
    }
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, not a scene file");
    if (fs::exists(path, ec)) checkInputFile(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path + ": cannot open scene file (" + std::string(std::strerror(errno)) + ")");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw InputError(path + ": cannot read scene file");
    // Through a symlink, files are looked for beside the real file first,
    // then beside the link.
    std::string folder = fs::path(path).parent_path().string(), linkFolder;
    if (fs::is_symlink(path, ec)) {
        fs::path real = fs::canonical(path, ec);
        if (!ec) {
            linkFolder = folder;
            folder = real.parent_path().string();
        }
    }
    return loadSceneFromString(text.str(), path, folder, linkFolder);
}

}  // namespace rt
