#version 430
// shadow_compact.comp.glsl: a band's nodes from the scratch pool (in the order the resolve's atomics
// gave them out) into texel order: texel t's nodes go to [dst[t], dst[t] + n) of the band's pool, dst
// being the exclusive prefix sum of the node counts (the host's). The result is the same whatever
// order the GPU ran the resolve in.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer HpSmOut { uvec2 hp_sm_out[]; };    // scratch offset, nodes
layout(std430, binding = 1) readonly buffer HpSmDst { uint hp_sm_dst[]; };
layout(std430, binding = 2) readonly buffer HpSmScratch { uint hp_sm_scratch[]; };
layout(std430, binding = 3) writeonly buffer HpSmPool { uint hp_sm_pool[]; };

uniform uint hp_sm_n;

void main() {
    uint t = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;   // 2D grid
    if (t >= hp_sm_n) return;
    uvec2 o = hp_sm_out[t];
    uint d = hp_sm_dst[t];
    for (uint k = 0u; k < o.y; ++k) hp_sm_pool[d + k] = hp_sm_scratch[o.x + k];
}
