// The surface description shared by every render mode. Plain data: the
// integrators decide what each field means for them (SCENE_FORMAT.md).
#pragma once

#include "raytracer/core/math.h"

namespace rt {

struct Material {
    Float kd = 1;
    Float ks = 0;
    Float specularExponent = 32;
    Color diffuseColor{Float(0.8)};
    Color specularColor{1};
    bool isReflective = false;
    Float reflectivity = 0;
    bool isRefractive = false;
    Float refractiveIndex = Float(1.5);
    // Negative until set: the default is derived from specularExponent.
    Float roughness = -1;
    Float metallic = 0;
    Color emission{0};
    Float opacity = 1;
    Color transmissionFilter{1};
    Float scaleU = 1;
    Float scaleV = 1;
    Color sigmaA{0};
    Color sigmaS{0};
    Float g = 0;
    // Index into Scene::textures, or -1 for none (then diffuseColor is used).
    int texture = -1;

    // Walter et al. 2007, Blinn-Phong exponent to microfacet roughness:
    // alpha = sqrt(2 / (n + 2)), roughness = sqrt(alpha).
    Float effectiveRoughness() const {
        if (roughness >= 0) return roughness;
        return std::sqrt(std::sqrt(Float(2) / (specularExponent + Float(2))));
    }
    bool isEmissive() const { return !isBlack(emission); }
    // sigma_s > 0: a dielectric boundary around a scattering medium.
    bool hasSubsurface() const { return maxComponent(sigmaS) > 0; }
    // A refractive or subsurface boundary is smooth unless a roughness is
    // given explicitly (the Blinn-Phong default does not apply to it):
    // r > 0 makes it a rough GGX dielectric (SCENE_FORMAT.md).
    bool hasRoughBoundary() const { return (isRefractive || hasSubsurface()) && roughness > 0; }
};

}  // namespace rt
