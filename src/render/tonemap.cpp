#include "raytracer/render/tonemap.h"

namespace rt {

Float toneMap(Float v, ToneMapping curve) {
    switch (curve) {
    case ToneMapping::Linear: return v;
    case ToneMapping::Reinhard: return v / (1 + v);
    case ToneMapping::Exponential: return 1 - std::exp(-v);
    case ToneMapping::Aces: {
        // Narkowicz 2015, "ACES Filmic Tone Mapping Curve".
        const Float a = Float(2.51), b = Float(0.03), c = Float(2.43), d = Float(0.59), e = Float(0.14);
        return (v * (a * v + b)) / (v * (c * v + d) + e);
    }
    }
    return v;
}

Float applyGamma(Float v, const RenderSettings &settings) {
    v = clamp(v, 0, 1);
    if (settings.srgb) {
        // IEC 61966-2-1 sRGB encoding.
        return v <= Float(0.0031308) ? Float(12.92) * v : Float(1.055) * std::pow(v, Float(1) / Float(2.4)) - Float(0.055);
    }
    if (settings.gamma == 1) return v;
    return std::pow(v, 1 / settings.gamma);
}

uint8_t quantize(Float v) {
    // Truncation is floor here: v is clamped to [0, 1] first (NaN -> 0).
    v = v > 0 ? std::min(v, Float(1)) : Float(0);
    return uint8_t(int(Float(255.999) * v));
}

Rgb8Image toDisplayImage(const RgbImage &radiance, const RenderSettings &settings, bool toneMapped) {
    Rgb8Image out;
    out.width = radiance.width;
    out.height = radiance.height;
    out.pixels.resize(radiance.pixels.size());
    const bool plain = !toneMapped || (settings.toneMapping == ToneMapping::Linear && !settings.srgb &&
                                       settings.gamma == 1);
    if (plain) {
        // Linear, gamma 1 (the coursework default): exposure and clamp only.
        const Float exposure = toneMapped ? settings.exposure : 1;
        for (size_t i = 0; i < radiance.pixels.size(); ++i) out.pixels[i] = quantize(exposure * radiance.pixels[i]);
        return out;
    }
    for (size_t i = 0; i < radiance.pixels.size(); ++i) {
        Float v = Float(radiance.pixels[i]);
        if (toneMapped) v = applyGamma(toneMap(settings.exposure * v, settings.toneMapping), settings);
        out.pixels[i] = quantize(v);
    }
    return out;
}

}  // namespace rt
