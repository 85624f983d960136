// shadow_lookup.glsl: the fraction of light `light`'s energy reaching a world point: 1 lit, 0 in shadow.
//
//     float hp_visibility(int light, vec3 world_pos, bool is_hair)                  at a point
//     float hp_visibility_area(int light, vec3 P, bool is_hair, vec3 dPdx, vec3 dPdy)  over a pixel's footprint
//     float hp_visibility_size(int light, vec3 P, bool is_hair, float size)            over a receiver `size` across
//
// Bound by hairpass.shadow.ShadowMaps.bind(program, first_unit) (two texture units; uniforms hp_shadow_*).
// Every mode shares the same filter and bias:
//
// * Filter: a tent of radius hp_shadow_f[l].z texels (1: bilinear) over the texels round the point,
//   each texel's visibility evaluated at the point's depth (percentage-closer filtering, Reeves 1987,
//   applied to deep maps as Lokovic & Veach 2000 §5 do), widened to the receiver's footprint in the map
//   (hp_visibility_area, hp_visibility_size; see hp_visibility_box): a pixel's shadow is the average
//   over what the pixel sees, not one point's, so it neither aliases nor depends on where the texel
//   grid falls.
// * Bias against self-shadow acne: the depth looked up is the point's, moved toward the light by
//   bias x the world size of a texel at that depth (hp_shadow_f[l].x for hair, .y for skin). A hair
//   ribbon faces the light, so it has one depth across its width; along it, its depth changes by at most
//   about a texel per texel for a hair at 45 degrees, and the filter reads a texel either side: 1.5
//   texels covers that without the shadow visibly leaving its caster (it moves a hair-width at most at
//   the usual map sizes). The skin (any slope to the light) gets more.
// * Modes (hp_shadow_i[l].x): 0 none, 1 deep shadow map (piecewise-linear V per texel, nodes in the
//   pool), 2 depth map (z-depth method: 1 if nearer than the nearest occluder), 3 deep opacity map
//   (Yuksel & Keyser 2008: optical depth in 4 layers past the nearest hair, V = exp(-tau)).
// Points outside a map (or behind a spot light) are lit.
#ifndef HP_SHADOW_MAX_LIGHTS
#define HP_SHADOW_MAX_LIGHTS 8
#endif

uniform usampler2D hp_shadow_index;   // RG32UI atlas: each light's res x res texels from row hp_shadow_i.z
uniform usampler2D hp_shadow_pool;    // RGBA32UI, 4 nodes a texel: deep nodes (depth23 << 9 | step << 8 | value8), opacity layers
uniform int hp_shadow_count;
uniform mat4 hp_shadow_M[HP_SHADOW_MAX_LIGHTS];      // world -> (xc, yc, depth, w)
uniform ivec4 hp_shadow_i[HP_SHADOW_MAX_LIGHTS];     // mode, resolution, atlas row, pool base
uniform vec4 hp_shadow_z[HP_SHADOW_MAX_LIGHTS];      // zmin, 1 / (zmax - zmin), texel0, texel1
uniform vec4 hp_shadow_f[HP_SHADOW_MAX_LIGHTS];      // bias hair, bias skin (texels), filter radius, -
uniform vec4 hp_shadow_layers[HP_SHADOW_MAX_LIGHTS]; // opacity: where each layer ends, past the front

uniform uint hp_shadow_pool_bits;     // the pool's rows are 1 << this texels wide (shifts, not divisions)

// the texel holding nodes 4 q .. 4 q + 3
uvec4 hp_shadow_nodes4(uint q) {
    return texelFetch(hp_shadow_pool, ivec2(int(q & ((1u << hp_shadow_pool_bits) - 1u)),
                                            int(q >> hp_shadow_pool_bits)), 0);
}

// deep: V at quantised depth zq (23-bit units) in one texel's nodes (depth23 << 9 | step << 8 | value8):
// 1 before the first node, the last one's value past it; linear between nodes, except up to a step
// node, where V holds the previous node's value. The nodes are read 4 to a fetch, front to back until
// one lies deeper than zq (a texel holds ~4 nodes at the usual tolerance: one or two fetches).
float hp_shadow_deep(uvec2 e, float zq) {
    uint off = e.x, cnt = e.y;
    if (cnt == 0u) return 1.0;
    uint a = 0u, b = 0u;
    bool before = true, found = false;
    for (uint q = off >> 2u; q <= (off + cnt - 1u) >> 2u && !found; ++q) {
        uvec4 g = hp_shadow_nodes4(q);
        for (int j = 0; j < 4; ++j) {
            uint i = 4u * q + uint(j);
            if (i < off || i >= off + cnt || found) continue;
            if (float(g[j] >> 9) > zq) {
                b = g[j];
                found = true;
            } else {
                a = g[j];
                before = false;
            }
        }
    }
    if (before) return 1.0;
    float va = float(a & 255u) / 255.0;
    if (!found || (b & 256u) != 0u) return va;
    float za = float(a >> 9), zb = float(b >> 9);
    return mix(va, float(b & 255u) / 255.0, (zq - za) / (zb - za));
}

float hp_shadow_opacity(int l, uvec2 e, uint texel, float z) {
    float front = uintBitsToFloat(e.x), skin = uintBitsToFloat(e.y);
    if (z >= skin) return 0.0;
    if (z <= front) return 1.0;
    uvec4 layers = hp_shadow_nodes4((uint(hp_shadow_i[l].w) >> 2u) + texel);   // the pool's base: a texel
    vec4 ends = hp_shadow_layers[l];
    float tau = 0.0, start = 0.0, dz = z - front;
    for (int k = 0; k < 4; ++k) {
        float t = uintBitsToFloat(layers[k]);
        float end = ends[k];
        if (dz < end || k == 3) {
            tau += t * clamp((dz - start) / max(end - start, 1e-20), 0.0, 1.0);
            break;
        }
        tau += t;
        start = end;
    }
    return exp(-tau);
}

float hp_shadow_texel(int l, int mode, ivec2 p, float z, float zq) {
    int res = hp_shadow_i[l].y;
    if (p.x < 0 || p.y < 0 || p.x >= res || p.y >= res) return 1.0;
    uvec2 e = texelFetch(hp_shadow_index, ivec2(p.x, p.y + hp_shadow_i[l].z), 0).rg;
    if (mode == 1) return hp_shadow_deep(e, zq);
    if (mode == 2) return z <= uintBitsToFloat(e.x) ? 1.0 : 0.0;
    return hp_shadow_opacity(l, e, uint(p.y * res + p.x), z);
}

#ifndef HP_SHADOW_MAX_FOOTPRINT
#define HP_SHADOW_MAX_FOOTPRINT 64.0  // texels: a larger footprint is cut to this half-width
#endif
#ifndef HP_SHADOW_TAPS
#define HP_SHADOW_TAPS 10             // texels read a side at most: a wider filter reads every s-th (cost bound)
#endif

// The visibility averaged over a receiver's footprint: `extent` the half-extents h, in texels, of the
// axis-aligned box round the lookup point that the receiver's pixel covers in the map (the way
// RenderMan's shadow() filters over a micropolygon's area). The filter along each axis is a tent of
// radius R = sqrt(r^2 + 2 h^2), r = hp_shadow_f.z: the variance of the box convolved with the tent of
// radius r (h^2 / 3 + r^2 / 6), so as wide as the footprint demands and no wider, and at h = 0 the
// reconstruction tent itself (bilinear at r = 1). A tent reads 2R texels a side where the box
// convolved with the tent would read 2 (h + r).
float hp_visibility_box(int light, vec3 world_pos, float bias, vec2 extent, vec2 slope) {
    if (light < 0 || light >= hp_shadow_count) return 1.0;
    int mode = hp_shadow_i[light].x;
    if (mode == 0) return 1.0;
    vec4 c = hp_shadow_M[light] * vec4(world_pos, 1.0);
    if (c.w <= 1e-9) return 1.0;
    float res = float(hp_shadow_i[light].y);
    vec2 uv = c.xy / c.w * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
    vec4 zz = hp_shadow_z[light];
    vec4 f = hp_shadow_f[light];
    float z = c.z - bias * (zz.z + zz.w * c.z);
    float zq = clamp((z - zz.x) * zz.y, 0.0, 1.0) * 8388607.0;   // deep.Z_LEVELS
    vec2 pt = uv * res - 0.5;   // texel centres at integers
    float r = f.z;
    if (r <= 0.0) return z < zz.x ? 1.0 : hp_shadow_texel(light, mode, ivec2(floor(pt + 0.5)), z, zq);
#ifdef HP_SHADOW_POINT
    vec2 h = vec2(0.0);   // [render] shadow_footprint = false: the tent at the point alone
    slope = vec2(0.0);
#else
    vec2 h = min(extent, vec2(HP_SHADOW_MAX_FOOTPRINT));
#endif
    vec2 R = sqrt(r * r + 2.0 * h * h);
    // a filter wider than HP_SHADOW_TAPS texels reads every s-th texel of it (s a side): a footprint
    // far larger than the map's texels is then sampled, not read whole (the cost stays bounded)
    ivec2 s = max(ivec2(1), ivec2(ceil(2.0 * R / float(HP_SHADOW_TAPS))));
    ivec2 a = ivec2(ceil(pt - R)), b = ivec2(floor(pt + R));
    float sum = 0.0, wsum = 0.0;
    // the taps in one loop, row after row (the same order, the same sums): a SIMD register's lanes run
    // as many iterations as the lane with the most taps, where two nested loops ran the most columns
    // times the most rows of any lane
    int x = a.x, y = a.y;
    float wy = 1.0 - abs(float(y) - pt.y) / R.y;
    while (y <= b.y) {
        float w = wy * (1.0 - abs(float(x) - pt.x) / R.x);
        if (wy > 0.0 && w > 0.0) {
            // the receiver's own depth at this texel (its plane, where a slope is given)
            float zt = z + dot(slope, vec2(float(x), float(y)) - pt);
            float v = zt < zz.x ? 1.0
                    : hp_shadow_texel(light, mode, ivec2(x, y), zt, clamp((zt - zz.x) * zz.y, 0.0, 1.0) * 8388607.0);
            sum += w * v;
            wsum += w;
        }
        x += s.x;
        if (x > b.x) {
            x = a.x;
            y += s.y;
            wy = 1.0 - abs(float(y) - pt.y) / R.y;
        }
    }
    return wsum > 0.0 ? sum / wsum : 1.0;
}

// At a point (the tent filter alone).
float hp_visibility(int light, vec3 world_pos, bool is_hair) {
    if (light < 0 || light >= hp_shadow_count) return 1.0;
    return hp_visibility_box(light, world_pos, is_hair ? hp_shadow_f[light].x : hp_shadow_f[light].y, vec2(0.0),
                             vec2(0.0));
}

// Over the footprint of a receiver's pixel given by its world-space derivatives (dFdx, dFdy of the
// position): the parallelogram they span, mapped into the light's texels, bounded by a box.
float hp_visibility_area(int light, vec3 world_pos, bool is_hair, vec3 dPdx, vec3 dPdy) {
    if (light < 0 || light >= hp_shadow_count || hp_shadow_i[light].x == 0) return 1.0;
    mat4 M = hp_shadow_M[light];
    float res = float(hp_shadow_i[light].y);
    vec4 c = M * vec4(world_pos, 1.0);
    if (c.w <= 1e-9) return 1.0;
    vec4 cx = M * vec4(world_pos + dPdx, 1.0), cy = M * vec4(world_pos + dPdy, 1.0);
    vec2 p = c.xy / c.w, px = cx.xy / max(cx.w, 1e-9), py = cy.xy / max(cy.w, 1e-9);
    vec2 tx = 0.5 * res * (px - p), ty = 0.5 * res * (py - p);   // a pixel step in texels
    vec2 extent = 0.5 * (abs(tx) + abs(ty));
    // the receiver plane's depth slope per texel (Isidoro 2006): solve [tx ty] g = (dz_x, dz_y), so a
    // texel of the filter is looked up at the receiver's depth there, not at its centre's
    float det = tx.x * ty.y - tx.y * ty.x;
    vec2 slope = vec2(0.0);
    if (abs(det) > 1e-6) {
        vec2 dz = vec2(cx.z - c.z, cy.z - c.z);
        slope = vec2(dz.x * ty.y - dz.y * tx.y, dz.y * tx.x - dz.x * ty.x) / det;
        float most = 4.0 * (hp_shadow_z[light].z + hp_shadow_z[light].w * c.z);   // 4 texels of depth a texel
        slope = clamp(slope, vec2(-most), vec2(most));
    }
    // with the receiver's plane followed, its bias need only cover the map's own texel: a third of the
    // hair's (the skin's point lookups keep twice the hair's)
#ifdef HP_SHADOW_POINT
    float bias = is_hair ? hp_shadow_f[light].x : hp_shadow_f[light].y;
#else
    float bias = is_hair ? hp_shadow_f[light].x : hp_shadow_f[light].x * (1.0 / 3.0);
#endif
    return hp_visibility_box(light, world_pos, bias, extent, slope);
}

// Over a receiver of `size` world units across (a hair fragment: the pixel's size at its distance),
// the same in both directions of the map.
float hp_visibility_size(int light, vec3 world_pos, bool is_hair, float size) {
    if (light < 0 || light >= hp_shadow_count || hp_shadow_i[light].x == 0) return 1.0;
    vec4 c = hp_shadow_M[light] * vec4(world_pos, 1.0);
    vec4 zz = hp_shadow_z[light];
    float texel = zz.z + zz.w * c.z;
    return hp_visibility_box(light, world_pos, is_hair ? hp_shadow_f[light].x : hp_shadow_f[light].y,
                             vec2(0.5 * size / max(texel, 1e-20)), vec2(0.0));
}
