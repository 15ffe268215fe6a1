// JSON scene file -> Scene (SCENE_FORMAT.md). Loading is validation: any
// problem throws InputError naming the file and the JSON path.
#pragma once

#include <string>

#include "raytracer/scene/scene.h"

namespace rt {

// Loads and builds (BVH included) the scene in `path` ("-": standard input).
// Relative mesh and texture paths resolve against the scene file's folder
// (for a symlink: the real file's folder, then the link's), then the current
// directory.
Scene loadScene(const std::string &path);

// The same from JSON text; `file` names it in messages, `baseDirectory` and
// then `linkDirectory` (if not empty) resolve relative paths.
Scene loadSceneFromString(const std::string &text, const std::string &file, const std::string &baseDirectory,
                          const std::string &linkDirectory = "");

}  // namespace rt
