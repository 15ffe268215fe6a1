#include "raytracer/render/tonemap.h"

#if defined(__SSE2__)
#include <immintrin.h>
#endif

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

DisplayMapping::DisplayMapping(const RenderSettings &settings, bool toneMapped)
    : settings_(settings),
      toneMapped_(toneMapped),
      plain_(!toneMapped ||
             (settings.toneMapping == ToneMapping::Linear && !settings.srgb && settings.gamma == 1)) {}

void DisplayMapping::apply(const float *radiance, size_t count, uint8_t *out) const {
    if (plain_) {
        // Linear, gamma 1 (the coursework default): exposure and clamp only.
        const Float exposure = toneMapped_ ? settings_.exposure : 1;
        size_t i = 0;
#if defined(__SSE2__) && !defined(RAYTRACER_DOUBLE)
        // quantize() four values at a time, bit for bit: max(v, 0) is 0 for
        // NaN as v > 0 ? ... : 0 is, and the truncating conversion is int().
        const __m128 scale = _mm_set1_ps(exposure), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
        const __m128 levels = _mm_set1_ps(255.999f);
        for (; i + 4 <= count; i += 4) {
            __m128 v = _mm_mul_ps(scale, _mm_loadu_ps(radiance + i));
            v = _mm_min_ps(_mm_max_ps(v, zero), one);
            alignas(16) int32_t q[4];
            _mm_store_si128(reinterpret_cast<__m128i *>(q), _mm_cvttps_epi32(_mm_mul_ps(levels, v)));
            for (int k = 0; k < 4; ++k) out[i + size_t(k)] = uint8_t(q[k]);
        }
#endif
        for (; i < count; ++i) out[i] = quantize(exposure * radiance[i]);
        return;
    }
    for (size_t i = 0; i < count; ++i)
        out[i] = quantize(applyGamma(toneMap(settings_.exposure * Float(radiance[i]), settings_.toneMapping), settings_));
}

Rgb8Image toDisplayImage(const RgbImage &radiance, const RenderSettings &settings, bool toneMapped) {
    Rgb8Image out;
    out.width = radiance.width;
    out.height = radiance.height;
    out.pixels.resize(radiance.pixels.size());
    DisplayMapping(settings, toneMapped).apply(radiance.pixels.data(), radiance.pixels.size(), out.pixels.data());
    return out;
}

}  // namespace rt
