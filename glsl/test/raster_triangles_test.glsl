#version 430
// in: (aL, aR), (bL, bR) — one quad of a triangle strip a sample, pixels; out: (pixels the walk gave,
// the largest |sum k v - centre| over them, the least weight, the largest |sum k - 1|). Every pixel the
// walk gives is counted into hp_counts (hp_count_w pixels a row) from hp_clip_lo to hp_clip_hi.
#define HP_IN 2
#define HP_OUT 1
#include "test/harness.glsl"
#include "raster_triangles.glsl"
layout(std430, binding = 2) buffer HpTestCounts { uint hp_counts[]; };
uniform ivec2 hp_clip_lo;
uniform ivec2 hp_clip_hi;
uniform int hp_count_w;
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hp_test_n) return;
    vec4 a = hp_input(i, 0), b = hp_input(i, 1);
    HpWalk walk = hp_walk_begin(a.xy, a.zw, b.xy, b.zw, hp_clip_lo, hp_clip_hi);
    ivec2 px;
    vec4 k;
    float n = 0.0, err = 0.0, least = 1.0, sum_err = 0.0;
    while (hp_walk_next(walk, px, k)) {
        atomicAdd(hp_counts[(px.y - hp_clip_lo.y) * hp_count_w + (px.x - hp_clip_lo.x)], 1u);
        vec2 at = k.x * a.xy + k.y * a.zw + k.z * b.xy + k.w * b.zw;
        err = max(err, length(at - (vec2(px) + 0.5)));
        least = min(least, min(min(k.x, k.y), min(k.z, k.w)));
        sum_err = max(sum_err, abs(k.x + k.y + k.z + k.w - 1.0));
        n += 1.0;
    }
    hp_output(i, 0, vec4(n, err, least, sum_err));
}
