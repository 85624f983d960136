// shadow_append.glsl: a deep-shadow fragment's samples and its append to its texel's list, shared by
// the ribbon's fragment shader (shadow_deep.frag.glsl) and the compute rasteriser
// (shadow_deep_raster.comp.glsl); see the fragment shader for the regions and the lists.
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

// The fragment of texel p (GL pixel coordinates of the map) of a ribbon: v_* as shadow_ribbon.vert.glsl
// hands them; nothing is stored where it covers no sample.
void hp_sm_append(ivec2 p, float v_across, float v_half, vec2 v_normal, float v_alpha, float v_depth) {
    uint mask = hp_sm_coverage(v_across, v_normal, v_half);
    uint a = uint(clamp(v_alpha, 0.0, 1.0) * 65535.0 + 0.5);
    if (mask == 0u || a == 0u) return;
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
