#version 430
// shadow_deep.frag.glsl: every hair fragment seen from the light, appended to its texel's list
// (Lokovic & Veach 2000 §3): depth, opacity and the mask of the texel's 16 samples it covers.
// The list is resolved, sorted and compressed by shadow_resolve.comp.glsl. Fragments past the
// pool's capacity are counted but not stored: the host sees the count and builds again, larger.
layout(early_fragment_tests) in;

#include "shadow_coverage.glsl"

// a fragment is three words in three arrays (each array may reach the driver's storage-block limit)
layout(std430, binding = 0) buffer HpSmHeads { uint hp_sm_heads[]; };
layout(std430, binding = 1) writeonly buffer HpSmNext { uint hp_sm_next[]; };
layout(std430, binding = 2) buffer HpSmCount { uint hp_sm_count; };
layout(std430, binding = 3) writeonly buffer HpSmDepth { float hp_sm_depth[]; };
layout(std430, binding = 4) writeonly buffer HpSmAlphaMask { uint hp_sm_alpha_mask[]; };   // alpha16 | mask16

uniform uint hp_sm_capacity;
uniform int hp_sm_ires;
uniform int hp_sm_row0;   // the band of rows being drawn (scissored): heads are indexed from its start

noperspective in float v_across;
noperspective in float v_half;
noperspective in vec2 v_normal;
noperspective in float v_alpha;
noperspective in float v_depth;

void main() {
    uint mask = hp_sm_coverage(v_across, v_normal, v_half);
    uint a = uint(clamp(v_alpha, 0.0, 1.0) * 65535.0 + 0.5);
    if (mask == 0u || a == 0u) discard;
    uint idx = atomicAdd(hp_sm_count, 1u);
    if (idx >= hp_sm_capacity) return;
    ivec2 p = ivec2(gl_FragCoord.xy);
    uint texel = uint((p.y - hp_sm_row0) * hp_sm_ires + p.x);
    hp_sm_depth[idx] = v_depth;
    hp_sm_alpha_mask[idx] = (a << 16) | mask;
    hp_sm_next[idx] = atomicExchange(hp_sm_heads[texel], idx);
}
