#version 430
// render_resolve.comp.glsl: sort each pixel's fragment list by distance and blend it front to back
// into every pass with the same weights (DESIGN pass table, docs/render.md):
//   w_i = a_i prod_{j nearer} (1 - a_j),   A = sum w_i,
//   RGB = sum_i w_i sum_l (diffuse_il colour_i + specular_il) V_il,   pass_X = sum_i w_i X_i.
// Shading is deferred to here: a node carries only (distance, hair, v, alpha), so a pixel shades
// only the fragments it sees and the pool stays 16 bytes a fragment.
//
// Fragments behind the point where the transmittance falls to hp_min_transmittance ([render]
// min_transmittance, default 1e-3; 0 blends every one) add less than that to any pass and are skipped.
//
// Order: the key (distance bits, hair id, node) is a total order that does not depend on the order
// the rasteriser appended the fragments. Lists longer than HP_BATCH are done in several passes,
// each taking the HP_BATCH nearest keys after the last one blended: any depth complexity, no drop.
layout(local_size_x = 8, local_size_y = 8) in;

#include "render_hair.glsl"
#include "hair_shading.glsl"
#include "shadow_lookup.glsl"

layout(std430, binding = 0) readonly buffer HpHeads { uint hp_heads[]; };
layout(std430, binding = 1) readonly buffer HpNodes { uvec4 hp_nodes[]; };
layout(std430, binding = 3) writeonly buffer HpOut { float hp_out[]; };

uniform ivec4 hp_tile;    // x0, y0, width, height
uniform float hp_min_transmittance;   // stop once less than this much light gets through ([render])

// output channels of one pixel (hairpass/render/passes.py keeps the same table)
#define HP_C_BEAUTY 0
#define HP_C_COLOUR 4
#define HP_C_DEPTH 7
#define HP_C_TANGENT 8
#define HP_C_POSITION 11
#define HP_C_NORMAL 14
#define HP_C_V 17
#define HP_C_LIGHT 18     // + 7 l: diffuse rgb, specular rgb, shadow
#define HP_CHANNELS (18 + 7 * HP_NLIGHTS)

bool hp_key_less(uvec3 a, uvec3 b) {
    return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.z < b.z)));
}

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    if (q.x >= hp_tile.z || q.y >= hp_tile.w) return;
    uint pix = uint(q.y * hp_tile.z + q.x);
    uint head = hp_heads[pix];

    vec4 beauty = vec4(0.0);
    vec3 colour_sum = vec3(0.0), tangent_sum = vec3(0.0), position_sum = vec3(0.0), normal_sum = vec3(0.0);
    float v_sum = 0.0, depth = 0.0;
    vec3 diffuse_sum[HP_NLIGHTS_ARRAY];
    vec3 specular_sum[HP_NLIGHTS_ARRAY];
    float shadow_sum[HP_NLIGHTS_ARRAY];
    for (int l = 0; l < HP_NLIGHTS_ARRAY; ++l) {
        diffuse_sum[l] = vec3(0.0);
        specular_sum[l] = vec3(0.0);
        shadow_sum[l] = 0.0;
    }
    float trans = 1.0;
    bool have_depth = false;

    // keys as three parallel arrays (distance bits, hair, node + 1)
    uint kd[HP_BATCH], kh[HP_BATCH], kn[HP_BATCH];
    uvec3 last = uvec3(0u);
    bool first = true;
    while (head != 0u && trans > hp_min_transmittance) {
        // the HP_BATCH smallest keys after `last`, sorted (insertion into a bounded sorted array)
        int count = 0;
        for (uint n = head; n != 0u;) {
            uvec4 node = hp_nodes[n - 1u];
            uvec3 k = uvec3(node.x, node.y, n);
            n = node.w;
            if (!first && !hp_key_less(last, k)) continue;
            int j;
            if (count < HP_BATCH) {
                j = count;
                count += 1;
            } else if (hp_key_less(k, uvec3(kd[HP_BATCH - 1], kh[HP_BATCH - 1], kn[HP_BATCH - 1]))) {
                j = HP_BATCH - 1;
            } else {
                continue;
            }
            while (j > 0 && hp_key_less(k, uvec3(kd[j - 1], kh[j - 1], kn[j - 1]))) {
                kd[j] = kd[j - 1];
                kh[j] = kh[j - 1];
                kn[j] = kn[j - 1];
                j -= 1;
            }
            kd[j] = k.x;
            kh[j] = k.y;
            kn[j] = k.z;
        }
        for (int i = 0; i < count && trans > hp_min_transmittance; ++i) {
            uvec4 node = hp_nodes[kn[i] - 1u];
            vec2 va = unpackUnorm2x16(node.z);
            float w = va.y * trans;
            trans *= 1.0 - va.y;
            if (w <= 0.0) continue;
            float v = va.x;
            HpHair h = hp_fetch_hair(node.y);
            vec3 P = hp_bezier(h.P, v);
            vec3 T = hp_bezier_tangent(h.P, v);
            HairSample s = hp_hair_sample(P, T, v, h.surface_normal, h.surface_uv, h.rand,
                                          h.root_colour, h.tip_colour);
            vec3 col = hp_hair_colour(s);
            if (!have_depth) {
                depth = uintBitsToFloat(node.x);
                have_depth = true;
            }
            beauty.a += w;
            colour_sum += w * col;
            tangent_sum += w * T;
            position_sum += w * P;
            normal_sum += w * h.surface_normal;
            v_sum += w * v;
            for (int l = 0; l < HP_NLIGHTS; ++l) {
                vec3 d, sp;
                hp_shade_hair_coloured(s, col, l, d, sp);
                float V = hp_visibility(l, P, true);
                beauty.rgb += w * (d * col + sp) * V;
                diffuse_sum[l] += w * d;
                specular_sum[l] += w * sp;
                shadow_sum[l] += w * (1.0 - V);
            }
        }
        if (count < HP_BATCH) break;
        last = uvec3(kd[HP_BATCH - 1], kh[HP_BATCH - 1], kn[HP_BATCH - 1]);
        first = false;
    }

    uint o = pix * uint(HP_CHANNELS);
    hp_out[o + 0u] = beauty.r; hp_out[o + 1u] = beauty.g; hp_out[o + 2u] = beauty.b; hp_out[o + 3u] = beauty.a;
    for (int c = 0; c < 3; ++c) {
        hp_out[o + uint(HP_C_COLOUR + c)] = colour_sum[c];
        hp_out[o + uint(HP_C_TANGENT + c)] = tangent_sum[c];
        hp_out[o + uint(HP_C_POSITION + c)] = position_sum[c];
        hp_out[o + uint(HP_C_NORMAL + c)] = normal_sum[c];
    }
    hp_out[o + uint(HP_C_DEPTH)] = depth;
    hp_out[o + uint(HP_C_V)] = v_sum;
    for (int l = 0; l < HP_NLIGHTS; ++l) {
        uint b = o + uint(HP_C_LIGHT + 7 * l);
        for (int c = 0; c < 3; ++c) {
            hp_out[b + uint(c)] = diffuse_sum[l][c];
            hp_out[b + uint(3 + c)] = specular_sum[l][c];
        }
        hp_out[b + 6u] = shadow_sum[l];
    }
}
