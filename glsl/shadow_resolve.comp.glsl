#version 430
// shadow_resolve.comp.glsl: one texel's fragment list -> its compressed visibility function V(z).
//
// Visibility (Lokovic & Veach 2000 §3): each of the texel's 16 samples has its transmittance
// T_s(z) = prod over the fragments covering s nearer than z of (1 - alpha); the texel's V(z) is their
// mean (a box prefilter over the texel). Taking the fragments in depth order, each one is a step of V:
// the vertices (z, V before) and (z, V after). The skin is opaque: V drops to 0 at its depth.
//
// Sorting: a texel's list may be any length, so it is consumed in batches of the HP_SM_BATCH nearest
// fragments not yet taken (a selection by (depth, index), exact for ties), never truncated.
//
// Output: a texel's nodes are kept in a local array of HP_SM_LOCAL and then given exactly that much of
// the pool (atomicAdd). A texel with more is only counted (counts = (OVERFLOW, n)); the host runs this
// shader again on those texels alone with hp_sm_second_pass = 1, when the exact count is known and the
// nodes go straight into the pool. Past the pool's capacity nothing is written, and the host sees the
// total and runs again with a larger pool: nothing is ever truncated.
//
// Compression (§4): V is replaced by a piecewise-linear V' with |V' - V| <= eps everywhere, built left
// to right. A segment starts at an emitted vertex; each input vertex narrows the window of slopes that
// keep the segment within eps of every vertex it spans (slopes <= 0: V' never increases); when the
// window empties, the segment ends at the last vertex that fitted, with the window's middle slope, and
// a new one starts there. Between vertices both functions are linear, so the error at the vertices
// bounds it everywhere. Depths are quantised to 24 bits over the map's range and values to 8 bits
// BEFORE compression, which then runs with eps - 0.5/255 so that the stored nodes, rounded, are within
// eps of the quantised V. Node = depth24 << 8 | value8.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer HpSmHeads { uint hp_sm_heads[]; };
layout(std430, binding = 1) readonly buffer HpSmNext { uint hp_sm_next[]; };
layout(std430, binding = 2) buffer HpSmAlloc { uint hp_sm_allocated; };
layout(std430, binding = 3) readonly buffer HpSmDepth { float hp_sm_depth[]; };
layout(std430, binding = 4) readonly buffer HpSmAlphaMask { uint hp_sm_alpha_mask[]; };
layout(std430, binding = 5) writeonly buffer HpSmPool { uint hp_sm_pool[]; };
layout(std430, binding = 6) buffer HpSmCounts { uvec2 hp_sm_counts[]; };   // pool offset, nodes
layout(std430, binding = 7) readonly buffer HpSmRedo { uint hp_sm_redo[]; };  // second pass: its texels

uniform sampler2D hp_sm_skin;   // skin depth (R32F), 1e30 where there is none
uniform int hp_sm_has_skin;
uniform int hp_sm_ires;
uniform int hp_sm_row0;         // first row of the band being resolved
uniform int hp_sm_rows;
uniform float hp_sm_zmin;
uniform float hp_sm_zscale;     // 1 / (zmax - zmin)
uniform float hp_sm_eps;        // compression tolerance in V, already less the value quantum's half
uniform uint hp_sm_capacity;    // nodes the pool holds
uniform int hp_sm_second_pass;
uniform uint hp_sm_n_redo;

#define HP_SM_END 0xFFFFFFFFu
#define HP_SM_OVERFLOW 0xFFFFFFFFu
#define HP_SM_ZQ 16777215.0

// the compressor's state: the open segment starts at (c_z, c_w), slopes [c_lo, c_hi] keep it within
// eps of every vertex up to l_z, the furthest that fitted
float c_z, c_w, c_lo, c_hi, l_z;
bool c_started;
uint o_base, o_n;
uint o_local[HP_SM_LOCAL];

void emit(float z, float w) {
    uint node = (uint(z) << 8) | uint(clamp(w, 0.0, 1.0) * 255.0 + 0.5);
    if (hp_sm_second_pass != 0) {
        if (o_base + o_n < hp_sm_capacity) hp_sm_pool[o_base + o_n] = node;
    } else if (o_n < uint(HP_SM_LOCAL)) {
        o_local[o_n] = node;
    }
    o_n += 1u;
}

void start(float z, float w) {
    c_z = z; c_w = w; l_z = z;
    c_lo = -1e30; c_hi = 0.0;
    emit(z, w);
}

void feed(float z, float v) {
    if (!c_started) {
        c_started = true;
        start(z, v);
        return;
    }
    for (int pass = 0; pass < 2; ++pass) {
        if (z <= c_z) {   // at the segment's own start: only a jump can reach it
            if (abs(v - c_w) <= hp_sm_eps) return;
            start(c_z, min(v, c_w));
            return;
        }
        float dz = z - c_z;
        // the band is clipped at 0 so that no segment ends below it (clamping an end afterwards would
        // tilt the whole segment out of its band)
        float lo = max(c_lo, (max(v - hp_sm_eps, 0.0) - c_w) / dz);
        float hi = min(c_hi, (v + hp_sm_eps - c_w) / dz);
        if (lo <= hi) {
            c_lo = lo; c_hi = hi; l_z = z;
            return;
        }
        if (l_z <= c_z) {   // nothing fitted since the start (rounding): go straight to the vertex
            start(z, min(v, c_w));
            return;
        }
        float m = c_lo > -1e29 ? 0.5 * (c_lo + c_hi) : c_hi;
        start(l_z, c_w + m * (l_z - c_z));
    }
}

void finish() {
    if (c_started && l_z > c_z) {
        float m = c_lo > -1e29 ? 0.5 * (c_lo + c_hi) : c_hi;
        emit(l_z, c_w + m * (l_z - c_z));
    }
}

float quantise_v(float v) {
    return floor(v * 255.0 + 0.5) / 255.0;
}

bool before(float za, uint ia, float zb, uint ib) {
    return za < zb || (za == zb && ia < ib);
}

void main() {
    uint local = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;   // 2D grid: > 65535 groups
    if (hp_sm_second_pass != 0) {
        if (local >= hp_sm_n_redo) return;
        local = hp_sm_redo[local];
    }
    if (local >= uint(hp_sm_rows * hp_sm_ires)) return;
    uint texel = uint(hp_sm_row0 * hp_sm_ires) + local;
    ivec2 p = ivec2(int(texel) % hp_sm_ires, int(texel) / hp_sm_ires);
    float z_skin = hp_sm_has_skin != 0 ? texelFetch(hp_sm_skin, p, 0).r : 1e30;
    bool skin = z_skin < 1e29;

    uint head = hp_sm_heads[local];   // the band's own heads
    if (head == HP_SM_END && !skin) {
        hp_sm_counts[local] = uvec2(0u, 0u);
        return;
    }
    // second pass: the first counted this texel's nodes exactly
    o_base = hp_sm_second_pass != 0 ? atomicAdd(hp_sm_allocated, hp_sm_counts[local].y) : 0u;
    o_n = 0u;
    c_started = false;

    float T[16];
    for (int s = 0; s < 16; ++s) T[s] = 1.0;
    float V = 1.0;
    float last_z = -1e30;
    uint last_i = 0u;
    bool first = true;
    float bz[HP_SM_BATCH];
    uint bi[HP_SM_BATCH];
    while (V > 0.0) {
        int bn = 0;
        for (uint q = head; q != HP_SM_END; q = hp_sm_next[q]) {
            float z = hp_sm_depth[q];
            if (skin && z >= z_skin) continue;
            if (!first && !before(last_z, last_i, z, q)) continue;
            if (bn == HP_SM_BATCH && !before(z, q, bz[bn - 1], bi[bn - 1])) continue;
            int k = bn < HP_SM_BATCH ? bn : HP_SM_BATCH - 1;   // insertion, dropping the last if full
            while (k > 0 && before(z, q, bz[k - 1], bi[k - 1])) {
                bz[k] = bz[k - 1];
                bi[k] = bi[k - 1];
                k -= 1;
            }
            bz[k] = z;
            bi[k] = q;
            if (bn < HP_SM_BATCH) bn += 1;
        }
        if (bn == 0) break;
        for (int k = 0; k < bn && V > 0.0; ++k) {
            uint am = hp_sm_alpha_mask[bi[k]];
            float keep = 1.0 - float(am >> 16) / 65535.0;
            float sum = 0.0;
            for (int s = 0; s < 16; ++s) {
                if ((am & (1u << uint(s))) != 0u) T[s] *= keep;
                sum += T[s];
            }
            float zq = floor(clamp((bz[k] - hp_sm_zmin) * hp_sm_zscale, 0.0, 1.0) * HP_SM_ZQ + 0.5);
            float Vn = quantise_v(sum / 16.0);
            if (Vn != V) {
                feed(zq, V);
                feed(zq, Vn);
            }
            V = Vn;
        }
        last_z = bz[bn - 1];
        last_i = bi[bn - 1];
        first = false;
        if (bn < HP_SM_BATCH) break;
    }
    if (skin && V > 0.0) {
        float zq = floor(clamp((z_skin - hp_sm_zmin) * hp_sm_zscale, 0.0, 1.0) * HP_SM_ZQ + 0.5);
        feed(zq, V);
        feed(zq, 0.0);
    }
    finish();
    if (hp_sm_second_pass != 0) {
        hp_sm_counts[local] = uvec2(o_base, o_n);
    } else if (o_n > uint(HP_SM_LOCAL)) {
        hp_sm_counts[local] = uvec2(HP_SM_OVERFLOW, o_n);
    } else {
        o_base = atomicAdd(hp_sm_allocated, o_n);
        for (uint k = 0u; k < o_n; ++k) {
            if (o_base + k < hp_sm_capacity) hp_sm_pool[o_base + k] = o_local[k];
        }
        hp_sm_counts[local] = uvec2(o_base, o_n);
    }
}
