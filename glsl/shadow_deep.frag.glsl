#version 430
// shadow_deep.frag.glsl: every hair fragment seen from the light, appended to its texel's list
// (Lokovic & Veach 2000 §3): depth, opacity and the mask of the texel's 16 samples it covers.
// The list is resolved, sorted and compressed by shadow_resolve.comp.glsl. Fragments past the
// pool's capacity are counted but not stored: the host sees the count and builds again, larger.
//
// Slots are taken from HP_SM_REGIONS regions of the arrays, one counter each (64 bytes apart), chosen
// by the fragment's 64 x 64 tile (llvmpipe's bin: one raster thread at a time): two threads shading
// neighbouring tiles count on different cache lines and store into different ones, instead of sharing
// one counter and interleaving their stores line by line. A region that is full sends the rest to the
// shared spare part after the regions (its own counter). The lists' order is not the map's: the
// resolve sorts them (any order gives the same nodes). HP_SM_REGIONS = 0: one counter for all.
layout(early_fragment_tests) in;

#include "shadow_coverage.glsl"

// a fragment is three words in three arrays (each array may reach the driver's storage-block limit)
layout(std430, binding = 0) buffer HpSmHeads { uint hp_sm_heads[]; };
layout(std430, binding = 1) writeonly buffer HpSmNext { uint hp_sm_next[]; };
layout(std430, binding = 2) buffer HpSmCount { uint hp_sm_count[]; };   // [0] spare; region r: [16 (r + 1)]
layout(std430, binding = 3) writeonly buffer HpSmDepth { float hp_sm_depth[]; };
layout(std430, binding = 4) writeonly buffer HpSmAlphaMask { uint hp_sm_alpha_mask[]; };   // alpha16 | mask16

uniform uint hp_sm_capacity;
uniform uint hp_sm_region;   // slots per region; the spare part is [REGIONS x region, capacity)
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
    ivec2 p = ivec2(gl_FragCoord.xy);
    uint idx;
#if HP_SM_REGIONS > 0
    if (hp_sm_region > 0u) {
        uint r = uint((p.x >> 6) + (p.y >> 6) * 5) & uint(HP_SM_REGIONS - 1);
        uint local = atomicAdd(hp_sm_count[16u * (r + 1u)], 1u);
        idx = local < hp_sm_region ? r * hp_sm_region + local
                                   : uint(HP_SM_REGIONS) * hp_sm_region + atomicAdd(hp_sm_count[0], 1u);
    } else
#endif
    idx = atomicAdd(hp_sm_count[0], 1u);   // one counter (hp_sm_region = 0: small maps, a spill's redraw)
    if (idx >= hp_sm_capacity) return;
    uint texel = uint((p.y - hp_sm_row0) * hp_sm_ires + p.x);
    hp_sm_depth[idx] = v_depth;
    hp_sm_alpha_mask[idx] = (a << 16) | mask;
    hp_sm_next[idx] = atomicExchange(hp_sm_heads[texel], idx);
}
