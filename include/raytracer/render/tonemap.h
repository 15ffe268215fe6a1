// Radiance -> display value: exposure, tone curve, gamma, 8-bit quantising
// (SCENE_FORMAT.md, "Output values").
#pragma once

#include <cstdint>

#include "raytracer/image/image.h"
#include "raytracer/scene/scene.h"

namespace rt {

Float toneMap(Float v, ToneMapping curve);
Float applyGamma(Float v, const RenderSettings &settings);
// floor(255.999 * clamp(v, 0, 1)).
uint8_t quantize(Float v);

// Radiance values -> the bytes of PPM/PNG output, for one scene.
class DisplayMapping {
public:
    // With `toneMapped` false (binary mode) values are only clamped and quantised.
    DisplayMapping(const RenderSettings &settings, bool toneMapped);
    void apply(const float *radiance, size_t count, uint8_t *out) const;

private:
    RenderSettings settings_;
    bool toneMapped_;
    bool plain_;  // linear and gamma 1: exposure and clamp only
};

// The 8-bit image written to PPM/PNG. With `toneMapped` false (binary mode)
// values are only clamped and quantised.
Rgb8Image toDisplayImage(const RgbImage &radiance, const RenderSettings &settings, bool toneMapped);

}  // namespace rt
