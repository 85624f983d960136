#version 430
// shadow_probe.comp.glsl: hp_visibility_size at a list of world points and receiver sizes (tests and
// benchmarks call the very function the renderer's shaders include; size 0: at the point).
layout(local_size_x = 64) in;
#include "shadow_lookup.glsl"

layout(std430, binding = 0) readonly buffer HpProbeIn { vec4 hp_probe_points[]; };   // xyz, w: is_hair
layout(std430, binding = 1) writeonly buffer HpProbeOut { float hp_probe_v[]; };
layout(std430, binding = 2) readonly buffer HpProbeSize { float hp_probe_size[]; };   // world units across
uniform int hp_probe_light;
uniform uint hp_probe_n;

void main() {
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;   // 2D grid: > 65535 groups
    if (i >= hp_probe_n) return;
    vec4 p = hp_probe_points[i];
    hp_probe_v[i] = hp_visibility_size(hp_probe_light, p.xyz, p.w > 0.5, hp_probe_size[i]);
}
