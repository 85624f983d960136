#version 430
// render_resolve.comp.glsl: sort each pixel's fragment list by distance and blend it front to back
// into every pass with the same weights (DESIGN pass table, docs/render.md), an A-buffer (Carpenter
// 1984) over the 32 points of hairpass/render/subsamples.py (a bit each in a fragment's mask M):
//   T_s                      the light still reaching point s past the nearer fragments (1 at first)
//   w_i = a_i mean_{s in M_i} T_s       a_i the fragment's exact area of the pixel x its opacity o_i
//   then T_s *= 1 - min(32 a_i / k_i, o_i) for s in M_i (k_i = |M_i|): the fragment's area spread over
//   its k_i points; where they cannot hold it all (32 a_i / k_i > o_i), what is left spreads over the
//   pixel's other points. So the mean of T drops by exactly w_i: A = 1 - mean_s T_s
//   A = sum w_i,   RGB = sum_i w_i sum_l (diffuse_il colour_i + specular_il) V_il,   pass_X = sum_i w_i X_i,
// V_il the light's visibility over the pixel's footprint at the fragment (hp_visibility_size).
// A fragment whose mask is empty (a hair too thin to hold a point) is taken as spread evenly over the
// pixel: w_i = a_i mean_s T_s, and every T_s is multiplied by 1 - a_i (the uncorrelated blend).
// One fragment alone in a pixel keeps its exact area; fragments on the same part of a pixel hide each
// other, fragments side by side add up (where 1 - prod(1 - a) would treat them as uncorrelated); the
// masks say only where a fragment lies, the areas how much of the pixel it takes, so a mask that
// holds more points than its area (a thin hair) closes each of them only partly. HP_OPAQUE (every
// hair's opacity is 1, the host checks) skips the opacity's lookup.
// Shading is deferred to here: a node carries only (distance, hair, v|alpha), so a pixel shades
// only the fragments it sees and the pool stays 16 bytes a fragment. What is the same all along a hair
// (its colours after the noise, variation and colour map; its shift offset; the diffuse and ks maps'
// factors) was computed once per hair on the host (hairpass.shading.per_hair) and is read here.
//
// Fragments behind the point where the transmittance falls to hp_min_transmittance ([render]
// min_transmittance, default 1e-3; 0 blends every one) add less than that to any pass and are skipped.
//
// Order: the key (distance bits, hair id, packed v|alpha, node) is a total order. Its first three
// words are the fragment's content, so fragments sort by content alone; the node index (the order
// the rasteriser or the atomics appended them, which varies run to run on a GPU) only breaks ties
// between fragments identical in all three, which blend to the same pixel in either order. Lists
// longer than HP_KEYS are done in several passes, each taking the HP_KEYS smallest keys after the
// last one blended: any depth complexity, no drop.
//
// Speed (llvmpipe runs 8 invocations in the lanes of one SIMD register and executes every branch a
// lane takes for all 8, masked): the sorted keys live in registers, i.e. every index into them is a
// constant after the macros below unroll the loops (a local array indexed dynamically is scratch
// memory there, read and written lane by lane, which cost more than all the shading); lights
// without a shadow map (HP_SHADOWED, a bit per light) skip the shadow lookup at compile time, and
// absent shading maps are compiled out (HP_MAP_FLAGS, hair_shading.glsl).
//
// Named groups and the layers on request (hairpass/render/passes.py Layout, each compiled in only when
// asked for, at the channel its define gives): HP_GROUP_SHADING shades each fragment with its group's
// lobes (hair.group, from the hair texture); HP_C_LIT accumulates per light the shadowed terms the beauty
// is the sum of, sum w diffuse colour V and sum w specular V; HP_C_CRYPTO each group's sum of w (its
// Cryptomatte coverage, ranked on the host); HP_C_MOTION sum w (screen position on the next frame - now),
// pixels; HP_C_GROUP_LIT the lit terms of the groups that ask for their own (slot HP_LIT_SLOTS[group]).
layout(local_size_x = 8, local_size_y = 8) in;

#include "render_hair.glsl"
#include "hair_shading.glsl"
#include "shadow_lookup.glsl"

#define HP_SUBSAMPLES 32   // points in a mask (hairpass/render/subsamples.py COUNT)

layout(std430, binding = 0) readonly buffer HpHeads { uint hp_heads[]; };
layout(std430, binding = 1) readonly buffer HpNodes { uvec4 hp_nodes[]; };
layout(std430, binding = 3) writeonly buffer HpOut { float hp_out[]; };
layout(std430, binding = 4) readonly buffer HpMasks { uint hp_masks[]; };

uniform ivec4 hp_tile;    // x0, y0, width, height
uniform uint hp_row_step; // the rows of groups taken in the order r * step mod rows (oit.row_step)
uniform float hp_min_transmittance;   // stop once less than this much light gets through ([render])
uniform float hp_pixel_angle;         // 1 / focal_px: a pixel's size at distance 1 (the shadow lookup's footprint)

// output channels of one pixel (hairpass/render/passes.py keeps the same table)
#define HP_C_BEAUTY 0
#define HP_C_COLOUR 4
#define HP_C_DEPTH 7
#define HP_C_TANGENT 8
#define HP_C_POSITION 11
#define HP_C_NORMAL 14
#define HP_C_V 17
#define HP_C_SHADING 18   // shift offset, diffuse-map factor, ks-map factor (the `shading` layer)
#define HP_C_LIGHT 21     // + 7 l: diffuse rgb, specular rgb, shadow
#ifndef HP_CHANNELS
#define HP_CHANNELS (21 + 7 * HP_NLIGHTS)
#endif
#ifndef HP_NGROUPS
#define HP_NGROUPS 1
#endif

#ifdef HP_C_MOTION
uniform mat4 hp_view_proj;
uniform vec2 hp_resolution;
// a world point's window position, pixels (y up: GL's, Nuke's); w <= 0 (behind the eye): none
bool hp_window(vec3 P, out vec2 px) {
    vec4 c = hp_view_proj * vec4(P, 1.0);
    px = (c.xy / c.w * 0.5 + 0.5) * hp_resolution;
    return c.w > 1e-6;
}
#endif

#ifndef HP_SHADOWED
#define HP_SHADOWED 0xFFFF   // a bit per light that has a shadow map
#endif

// keys sorted per pass: [render] batch rounded up to a multiple of 8 (the unrolled groups below);
// one more slot, always empty, so that the shift below reads a constant index in range
#define HP_KEYS (((HP_BATCH + 7) / 8) * 8)
#define HP_EMPTY 0xFFFFFFFFu

// key a < key b, lexicographically on (distance bits, hair, v|alpha, node)
#define HP_KEY_LT(ad, ah, az, an, bd, bh, bz, bn) \
    ((ad) < (bd) || ((ad) == (bd) && ((ah) < (bh) || ((ah) == (bh) && \
     ((az) < (bz) || ((az) == (bz) && (an) < (bn)))))))
// the key (d, h, z, n) takes slot i if it is smaller than the key there, which moves on in its stead
#define HP_INSERT(i) { \
    bool lt = HP_KEY_LT(d, h, z, n, kd[i], kh[i], kz[i], kn[i]); \
    uint td = kd[i], th = kh[i], tz = kz[i], tn = kn[i]; \
    kd[i] = lt ? d : td; kh[i] = lt ? h : th; kz[i] = lt ? z : tz; kn[i] = lt ? n : tn; \
    d = lt ? td : d; h = lt ? th : h; z = lt ? tz : z; n = lt ? tn : n; }
#define HP_INSERT8(i) HP_INSERT(i) HP_INSERT(i + 1) HP_INSERT(i + 2) HP_INSERT(i + 3) \
    HP_INSERT(i + 4) HP_INSERT(i + 5) HP_INSERT(i + 6) HP_INSERT(i + 7)
#define HP_SHIFT8(i) kn[i] = kn[i + 1]; kn[i + 1] = kn[i + 2]; kn[i + 2] = kn[i + 3]; kn[i + 3] = kn[i + 4]; \
    kn[i + 4] = kn[i + 5]; kn[i + 5] = kn[i + 6]; kn[i + 6] = kn[i + 7]; kn[i + 7] = kn[i + 8];
#define HP_CLEAR8(i) kd[i] = kd[i + 1] = kd[i + 2] = kd[i + 3] = kd[i + 4] = kd[i + 5] = kd[i + 6] = kd[i + 7] = HP_EMPTY; \
    kh[i] = kh[i + 1] = kh[i + 2] = kh[i + 3] = kh[i + 4] = kh[i + 5] = kh[i + 6] = kh[i + 7] = HP_EMPTY; \
    kz[i] = kz[i + 1] = kz[i + 2] = kz[i + 3] = kz[i + 4] = kz[i + 5] = kz[i + 6] = kz[i + 7] = HP_EMPTY; \
    kn[i] = kn[i + 1] = kn[i + 2] = kn[i + 3] = kn[i + 4] = kn[i + 5] = kn[i + 6] = kn[i + 7] = HP_EMPTY;

// HP_EACH8(M): M(0), M(8), ... up to HP_KEYS
#if HP_KEYS > 56
#define HP_EACH8(M) M(0) M(8) M(16) M(24) M(32) M(40) M(48) M(56)
#elif HP_KEYS > 48
#define HP_EACH8(M) M(0) M(8) M(16) M(24) M(32) M(40) M(48)
#elif HP_KEYS > 40
#define HP_EACH8(M) M(0) M(8) M(16) M(24) M(32) M(40)
#elif HP_KEYS > 32
#define HP_EACH8(M) M(0) M(8) M(16) M(24) M(32)
#elif HP_KEYS > 24
#define HP_EACH8(M) M(0) M(8) M(16) M(24)
#elif HP_KEYS > 16
#define HP_EACH8(M) M(0) M(8) M(16)
#elif HP_KEYS > 8
#define HP_EACH8(M) M(0) M(8)
#else
#define HP_EACH8(M) M(0)
#endif

// the general path's per-point transmittance: 32 registers, every index a constant after unrolling
#define HP_EACH_POINT(M) M(0) M(1) M(2) M(3) M(4) M(5) M(6) M(7) M(8) M(9) M(10) M(11) M(12) M(13) M(14) \
    M(15) M(16) M(17) M(18) M(19) M(20) M(21) M(22) M(23) M(24) M(25) M(26) M(27) M(28) M(29) M(30) M(31)
#define HP_T_INIT(i) float t##i = 1.0;
#define HP_T_SUM(i) if ((mask & (1u << uint(i))) != 0u) seen += t##i;
#define HP_T_PASS(i) if ((mask & (1u << uint(i))) != 0u) t##i *= keep;
#define HP_T_KEEP(i) t##i *= keep;
#define HP_T_OTHER(i) if ((mask & (1u << uint(i))) == 0u) t##i *= keep;

void main() {
    // the tile's rows of groups visited out of order: llvmpipe hands each thread one contiguous run of
    // the groups (rows), and hair is rarely spread evenly over a tile's height, so a run of rows in
    // dispatch order is a spread of rows over the tile (every pixel's result is its own: the same)
    uint row = (gl_WorkGroupID.y * hp_row_step) % gl_NumWorkGroups.y;
    ivec2 q = ivec2(gl_GlobalInvocationID.x, row * gl_WorkGroupSize.y + gl_LocalInvocationID.y);
    if (q.x >= hp_tile.z || q.y >= hp_tile.w) return;
    uint pix = uint(q.y * hp_tile.z + q.x);
    uint head = hp_heads[pix];

    vec4 beauty = vec4(0.0);
    vec3 colour_sum = vec3(0.0), tangent_sum = vec3(0.0), position_sum = vec3(0.0), normal_sum = vec3(0.0);
    vec3 shading_sum = vec3(0.0);
    float v_sum = 0.0, depth = 0.0;
    vec3 diffuse_sum[HP_NLIGHTS_ARRAY];
    vec3 specular_sum[HP_NLIGHTS_ARRAY];
    float shadow_sum[HP_NLIGHTS_ARRAY];
    for (int l = 0; l < HP_NLIGHTS_ARRAY; ++l) {
        diffuse_sum[l] = vec3(0.0);
        specular_sum[l] = vec3(0.0);
        shadow_sum[l] = 0.0;
    }
#ifdef HP_C_LIT
    vec3 lit_diffuse[HP_NLIGHTS_ARRAY], lit_specular[HP_NLIGHTS_ARRAY];
    for (int l = 0; l < HP_NLIGHTS_ARRAY; ++l) {
        lit_diffuse[l] = vec3(0.0);
        lit_specular[l] = vec3(0.0);
    }
#endif
#ifdef HP_C_CRYPTO
    float cover[HP_NGROUPS];
    for (int g = 0; g < HP_NGROUPS; ++g) cover[g] = 0.0;
#endif
#ifdef HP_C_MOTION
    vec2 motion_sum = vec2(0.0);
#endif
#ifdef HP_C_GROUP_LIT
    const int lit_slot[HP_NGROUPS] = HP_LIT_SLOTS;
    vec3 group_lit[2 * HP_NLITGROUPS * HP_NLIGHTS_ARRAY];
    for (int k = 0; k < 2 * HP_NLITGROUPS * HP_NLIGHTS_ARRAY; ++k) group_lit[k] = vec3(0.0);
#endif
    float trans = 1.0;   // mean_s T_s
    bool have_depth = false;
    HP_EACH_POINT(HP_T_INIT)

    // keys as four parallel arrays (distance bits, hair, packed v|alpha, node + 1), smallest first
    uint kd[HP_KEYS + 1], kh[HP_KEYS + 1], kz[HP_KEYS + 1], kn[HP_KEYS + 1];
    uint ld = 0u, lh = 0u, lz = 0u, ln = 0u;   // the last key of the previous pass
    bool first = true;
    while (head != 0u && trans > hp_min_transmittance) {
        // the HP_KEYS smallest keys after the last one, sorted
        HP_EACH8(HP_CLEAR8)
        kd[HP_KEYS] = HP_EMPTY; kh[HP_KEYS] = HP_EMPTY; kz[HP_KEYS] = HP_EMPTY; kn[HP_KEYS] = HP_EMPTY;
        int count = 0;
        for (uint next = head; next != 0u;) {
            uvec4 node = hp_nodes[next - 1u];
            uint d = node.x, h = node.y, z = node.z, n = next;
            next = node.w;
            if (!first && !HP_KEY_LT(ld, lh, lz, ln, d, h, z, n)) continue;
            count += 1;
            HP_EACH8(HP_INSERT8)
        }
        bool full = count >= HP_KEYS;
        if (full) {
            ld = kd[HP_KEYS - 1]; lh = kh[HP_KEYS - 1]; lz = kz[HP_KEYS - 1]; ln = kn[HP_KEYS - 1];
        }
        for (count = min(count, HP_KEYS); count > 0 && trans > hp_min_transmittance; --count) {
            uint n = kn[0];
            HP_EACH8(HP_SHIFT8)
            uvec4 node = hp_nodes[n - 1u];
            uint mask = hp_masks[n - 1u];
            vec2 va = unpackUnorm2x16(node.z);
            float k = float(bitCount(mask));
            float seen = 0.0;
            HP_EACH_POINT(HP_T_SUM)
            float w = va.y * (k > 0.0 ? seen / k : trans);
            if (w <= 0.0) continue;   // nothing of it shows: the points it covers pass no light
            float v = va.x;
            HpHair hair = hp_fetch_hair(node.y);
            // what each point passes on: its share of the fragment's area a spread over the k points,
            // q = 32 a / k, at most the opacity; no points: a spread over the whole pixel
#ifdef HP_OPAQUE
            float o = 1.0;
#else
            float o = clamp(mix(hair.opacity.x, hair.opacity.y, v), 0.0, 1.0);
#endif
            if (k > 0.0) {
                float take = min(va.y * float(HP_SUBSAMPLES) / k, o);
                float keep = 1.0 - take;
                // a mask smaller than the area (take held at o): the rest of the area over the other points
                float rest = trans * float(HP_SUBSAMPLES) - seen;   // the other points' light, summed
                float spill = w * float(HP_SUBSAMPLES) - seen * take;
                HP_EACH_POINT(HP_T_PASS)
                float other = 1.0;
                if (spill > 1e-7 * float(HP_SUBSAMPLES) && rest > 0.0) {
                    other = max(0.0, 1.0 - spill / rest);
                    keep = other;
                    HP_EACH_POINT(HP_T_OTHER)
                }
                trans = max(0.0, (seen * (1.0 - take) + rest * other) * (1.0 / float(HP_SUBSAMPLES)));
            } else {
                float keep = 1.0 - va.y;
                HP_EACH_POINT(HP_T_KEEP)
                trans *= keep;
            }
            vec3 P = hp_bezier(hair.P, v);
            vec3 T = hp_bezier_tangent(hair.P, v);
            HairSample s = hp_hair_sample(P, T, v, hair.surface_normal, hair.surface_uv, hair.rand,
                                          hair.root_colour, hair.tip_colour);
            vec3 col = mix(hair.root_colour, hair.tip_colour, v);   // shaded per hair (render_hair.glsl)
            if (!have_depth) {
                depth = uintBitsToFloat(node.x);
                have_depth = true;
            }
            beauty.a += w;
            colour_sum += w * col;
            tangent_sum += w * T;
            position_sum += w * P;
            normal_sum += w * hair.surface_normal;
            v_sum += w * v;
            // the per-hair values the shading uses (Relight re-shades with them)
            shading_sum += w * vec3(hair.shift_offset, hair.kd_factor, hair.ks_factor);
#ifdef HP_C_CRYPTO
            cover[hair.group] += w;
#endif
#ifdef HP_C_MOTION
            vec3 next[4];
            hp_fetch_next_cvs(node.y, next);
            vec2 now_px, next_px;
            if (hp_window(P, now_px) && hp_window(hp_bezier(next, v), next_px)) motion_sum += w * (next_px - now_px);
#endif
#ifdef HP_GROUP_SHADING
            HpLobes lobes = hp_group(hair.group);
#endif
#ifdef HP_C_GROUP_LIT
            int slot = lit_slot[hair.group];
#endif
            for (int l = 0; l < HP_NLIGHTS; ++l) {
                vec3 dif, sp;
#ifdef HP_GROUP_SHADING
                hp_shade_hair_lobes(s, col, l, hair.shift_offset, hair.kd_factor, hair.ks_factor, lobes, dif, sp);
#else
                hp_shade_hair_with(s, col, l, hair.shift_offset, hair.kd_factor, hair.ks_factor, dif, sp);
#endif
#if HP_SHADOWED == 0
                float V = 1.0;
#else
                float V = ((HP_SHADOWED >> l) & 1) != 0
                        ? hp_visibility_size(l, P, true, uintBitsToFloat(node.x) * hp_pixel_angle) : 1.0;
#endif
                beauty.rgb += w * (dif * col + sp) * V;
                diffuse_sum[l] += w * dif;
                specular_sum[l] += w * sp;
                shadow_sum[l] += w * (1.0 - V);
#ifdef HP_C_LIT
                lit_diffuse[l] += w * dif * col * V;
                lit_specular[l] += w * sp * V;
#endif
#ifdef HP_C_GROUP_LIT
                if (slot >= 0) {
                    group_lit[2 * (slot * HP_NLIGHTS + l)] += w * dif * col * V;
                    group_lit[2 * (slot * HP_NLIGHTS + l) + 1] += w * sp * V;
                }
#endif
            }
        }
        if (!full) break;
        first = false;
    }

    // written row 0 at the top (the EXR's order), so the host's layers need no flip
    uint o = uint((hp_tile.w - 1 - q.y) * hp_tile.z + q.x) * uint(HP_CHANNELS);
    hp_out[o + 0u] = beauty.r; hp_out[o + 1u] = beauty.g; hp_out[o + 2u] = beauty.b; hp_out[o + 3u] = beauty.a;
    for (int c = 0; c < 3; ++c) {
        hp_out[o + uint(HP_C_COLOUR + c)] = colour_sum[c];
        hp_out[o + uint(HP_C_TANGENT + c)] = tangent_sum[c];
        hp_out[o + uint(HP_C_POSITION + c)] = position_sum[c];
        hp_out[o + uint(HP_C_NORMAL + c)] = normal_sum[c];
        hp_out[o + uint(HP_C_SHADING + c)] = shading_sum[c];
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
#ifdef HP_C_LIT
        for (int c = 0; c < 3; ++c) {
            hp_out[o + uint(HP_C_LIT + 6 * l + c)] = lit_diffuse[l][c];
            hp_out[o + uint(HP_C_LIT + 6 * l + 3 + c)] = lit_specular[l][c];
        }
#endif
    }
#ifdef HP_C_CRYPTO
    for (int g = 0; g < HP_NGROUPS; ++g) hp_out[o + uint(HP_C_CRYPTO + g)] = cover[g];
#endif
#ifdef HP_C_MOTION
    hp_out[o + uint(HP_C_MOTION)] = motion_sum.x;
    hp_out[o + uint(HP_C_MOTION + 1)] = motion_sum.y;
#endif
#ifdef HP_C_GROUP_LIT
    for (int k = 0; k < 2 * HP_NLITGROUPS * HP_NLIGHTS; ++k)
        for (int c = 0; c < 3; ++c) hp_out[o + uint(HP_C_GROUP_LIT + 3 * k + c)] = group_lit[k][c];
#endif
}
