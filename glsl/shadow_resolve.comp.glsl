#version 430
// shadow_resolve.comp.glsl: one texel's fragments -> its compressed visibility function V(z).
//
// Visibility (Lokovic & Veach 2000 §3): each of the texel's 16 samples has its transmittance
// T_s(z) = prod over the fragments covering s nearer than z of (1 - alpha); the texel's V(z) is their
// mean (a box prefilter over the texel). Between fragments V is constant; the fragments at one
// (quantised) depth make one step of V: the vertices (z, V before), (z, V after). The skin is opaque:
// V drops to 0 at its depth.
//
// Input: the texel's linked list of fragments (shadow_deep.frag.glsl). A list may be any length: it is
// taken in batches of the HP_SM_BATCH nearest fragments not yet taken, a selection by (depth,
// alpha|mask): fragments that tie on both are the same to V (the same depth, opacity and coverage), so
// which of them a batch takes does not matter, only how many, and the result does not depend on the
// order the raster's atomics linked them in. A batch is the first HP_SM_BATCH fragments not yet taken
// as the list gives them, put in order by rank (each one's place is the count of those before it, ties
// by their place in the batch: the same loops on every SIMD lane, no data-dependent shifting), and
// then, for a longer list, the rest inserted where nearer than the batch's last (which drops out). The
// next batch starts past the last one's last key: of the fragments equal to it, it skips as many as
// were taken (the first met), so a run of equal keys may straddle batches. Two words a key, not three
// (the fragment's index is not kept): fewer per-lane stores in the walk and the sort.
//
// Texels are taken in tiles of HP_SM_TILE x HP_SM_TILE (the software rasteriser draws tile by tile, so a
// tile's fragments lie together in the arrays: the tile's lists stay in cache).
//
// Output: a texel's nodes are kept in a local array of HP_SM_LOCAL and then given exactly that much of a
// scratch pool (atomicAdd); shadow_compact.comp.glsl then moves every texel's nodes into texel order. A
// texel with more is only counted (counts = (OVERFLOW, n)); the host runs this shader again on those
// texels alone, compiled with HP_SM_SECOND_PASS = 1, when the exact count is known and the nodes go straight into
// the scratch pool. Past the pool's capacity nothing is written, and the host sees the total and runs
// again with a larger pool: nothing is ever truncated.
//
// Node = depth23 << 9 | step << 8 | value8. Between a node and the next, V is linear, unless the next is
// a step node: then V holds the node's value up to the step's depth and jumps there. V is 1 before the
// first node and the last node's value past it. A step of V after a flat run is so one node, not two.
//
// Compression (§4): V is replaced by a piecewise-linear V' (with steps) with |V' - V| <= eps
// everywhere, built left to right. A segment starts at a node; each input vertex narrows the window of
// slopes that keep the segment within eps of every vertex it spans (slopes <= 0: V' never increases);
// when the window empties, the segment ends at the last vertex that fitted: if holding the start's value
// fitted every vertex (slope 0 in the window) and the vertex that failed is a jump at that depth, the
// segment and its jump are one step node; otherwise the segment ends with the window's middle slope and
// a new one starts there. Before the first node a segment holding V = 1 is implied (a flat one only). A
// flat last segment needs no end node. Between vertices both functions are linear, so the error at the
// vertices bounds it everywhere. Depths are quantised to 23 bits over the map's range and values to 8
// bits BEFORE compression, which then runs with eps - 0.5/255 so that the stored nodes, rounded, are
// within eps of the quantised V.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer HpSmHeads { uint hp_sm_heads[]; };
layout(std430, binding = 1) readonly buffer HpSmNext { uint hp_sm_next[]; };
layout(std430, binding = 2) buffer HpSmAlloc { uint hp_sm_allocated; };
layout(std430, binding = 3) readonly buffer HpSmDepth { float hp_sm_depth[]; };
layout(std430, binding = 4) readonly buffer HpSmAlphaMask { uint hp_sm_alpha_mask[]; };
layout(std430, binding = 5) writeonly buffer HpSmPool { uint hp_sm_pool[]; };
layout(std430, binding = 6) buffer HpSmOut { uvec2 hp_sm_out[]; };   // scratch offset, nodes
layout(std430, binding = 7) readonly buffer HpSmRedo { uint hp_sm_redo[]; };  // second pass: its texels

uniform sampler2D hp_sm_skin;   // skin depth (R32F), 1e30 where there is none
uniform int hp_sm_has_skin;
uniform int hp_sm_ires;
uniform int hp_sm_row0;         // first row of the band being resolved
uniform int hp_sm_rows;
uniform float hp_sm_zmin;
uniform float hp_sm_zscale;     // 1 / (zmax - zmin)
uniform float hp_sm_eps;        // compression tolerance in V, already less the value quantum's half
uniform uint hp_sm_capacity;    // nodes the scratch pool holds
uniform uint hp_sm_n_redo;

#define HP_SM_END 0xFFFFFFFFu
#define HP_SM_OVERFLOW 0xFFFFFFFFu
#define HP_SM_ZQ 8388607.0

// the compressor's state: the open segment starts at (c_z, c_w), slopes [c_lo, c_hi] keep it within
// eps of every vertex up to l_z, the furthest that fitted
float c_z, c_w, c_lo, c_hi, l_z;
uint o_base, o_n;
uint o_local[HP_SM_LOCAL + 1];

// a node, if ``e``: written without a branch in the first pass (a node not kept goes to the next free
// slot, which the next node overwrites; past HP_SM_LOCAL into the last slot, counted only)
void emit(bool e, float z, float w, uint step) {
    uint node = (uint(z) << 9) | (step << 8) | uint(clamp(w, 0.0, 1.0) * 255.0 + 0.5);
#if HP_SM_SECOND_PASS
    if (e && o_base + o_n < hp_sm_capacity) hp_sm_pool[o_base + o_n] = node;
#else
    o_local[min(o_n, uint(HP_SM_LOCAL))] = node;
#endif
    o_n += e ? 1u : 0u;
}

void begin(float z, float w) {
    c_z = z; c_w = w; l_z = z;
    c_lo = -1e30; c_hi = 0.0;
}

void feed(float z, float v) {
    // straight-line: every case's outcome by selects, one emit per pass, no branch but the loop's
    // (llvmpipe runs both sides of a branch on its SIMD lanes)
    bool live = true;
    for (int pass = 0; pass < 2 && live; ++pass) {
        bool at_start = z <= c_z;   // at the segment's own start: only a jump can reach it
        float dz = z - c_z;
        float lo = max(c_lo, (max(v - hp_sm_eps, 0.0) - c_w) / dz);
        float hi = min(c_hi, (v + hp_sm_eps - c_w) / dz);
        bool fits = !at_start && lo <= hi;
        bool e = !fits && !(at_start && abs(v - c_w) <= hp_sm_eps);
        bool held = c_hi == 0.0;
        float vw = min(v, c_w);
        // the end node: at the vertex (a jump, or nothing fitted), or at the last vertex that fitted
        bool at_vertex = at_start || (held ? (l_z == z || l_z <= c_z) : l_z <= c_z);
        float m = c_lo > -1e29 ? 0.5 * (c_lo + c_hi) : c_hi;
        float ez = at_start ? c_z : (at_vertex ? z : l_z);
        float ew = at_vertex ? vw : (held ? c_w : c_w + m * (l_z - c_z));
        uint estep = (at_start || (held && (l_z == z || l_z > c_z))) ? 1u : 0u;
        emit(e, ez, ew, estep);
        // fitted: the window narrowed; a node: a new segment from it; else unchanged
        c_lo = fits ? lo : (e ? -1e30 : c_lo);
        c_hi = fits ? hi : (e ? 0.0 : c_hi);
        l_z = fits ? z : (e ? ez : l_z);
        c_z = e ? ez : c_z;
        c_w = e ? ew : c_w;
        live = e && !at_vertex;
    }
}

void finish() {
    // a flat last segment is the last node's value held: no node
    float m = c_lo > -1e29 ? 0.5 * (c_lo + c_hi) : c_hi;
    emit(l_z > c_z && c_hi < 0.0, l_z, c_w + m * (l_z - c_z), 0u);
}

float quantise_v(float v) {
    return floor(v * 255.0 + 0.5) / 255.0;
}

// the selection's order: depth, then alpha|mask (a tie on both is the same to V); every key's two
// words are read once, when the list is walked, and compared in registers
bool before(float za, uint aa, float zb, uint ab) {
    return za < zb || (za == zb && aa < ab);
}

float bz[HP_SM_BATCH], sz[HP_SM_BATCH];   // a batch as walked / in order
uint ba[HP_SM_BATCH], sa[HP_SM_BATCH];

// the walked entries [0, n) into order: each one's rank is the count of those before it, equal keys
// by their place in the batch (so the ranks are distinct). Every lane runs the same loops, so no lane
// waits on another's data-dependent insertion.
void rank_sort(int n) {
    for (int i = 0; i < n; ++i) {
        float zi = bz[i];
        uint ai = ba[i];
        int r = 0;
        for (int j = 0; j < n; ++j) {
            float zj = bz[j];
            uint aj = ba[j];
            r += (before(zj, aj, zi, ai) || (zj == zi && aj == ai && j < i)) ? 1 : 0;
        }
        r = min(r, n - 1);
        sz[r] = zi;
        sa[r] = ai;
    }
}

void main() {
    uint id = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;   // 2D grid: > 65535 groups
    uint local;   // the texel, from the band's first
    ivec2 p;
    if (HP_SM_SECOND_PASS != 0) {
        if (id >= hp_sm_n_redo) return;
        local = hp_sm_redo[id];
        p = ivec2(int(local) % hp_sm_ires, hp_sm_row0 + int(local) / hp_sm_ires);
    } else {   // tile by tile, tiles aligned on the map's rows
        int n = HP_SM_TILE * HP_SM_TILE;
        int tiles_x = (hp_sm_ires + HP_SM_TILE - 1) / HP_SM_TILE;
        int t = int(id) / n, r = int(id) % n;
        p = ivec2((t % tiles_x) * HP_SM_TILE + r % HP_SM_TILE,
                  (hp_sm_row0 / HP_SM_TILE + t / tiles_x) * HP_SM_TILE + r / HP_SM_TILE);
        if (p.x >= hp_sm_ires || p.y < hp_sm_row0 || p.y >= hp_sm_row0 + hp_sm_rows) return;
        local = uint((p.y - hp_sm_row0) * hp_sm_ires + p.x);
    }
    float z_skin = hp_sm_has_skin != 0 ? texelFetch(hp_sm_skin, p, 0).r : 1e30;
    bool skin = z_skin < 1e29;

    uint head = hp_sm_heads[local];   // the band's own heads
    if (head == HP_SM_END && !skin) {
        hp_sm_out[local] = uvec2(0u, 0u);
        return;
    }
    // second pass: the first counted this texel's nodes exactly
    o_base = HP_SM_SECOND_PASS != 0 ? atomicAdd(hp_sm_allocated, hp_sm_out[local].y) : 0u;
    o_n = 0u;
    // the implied segment before the first node holds V = 1 from the map's near end: flat only
    begin(0.0, 1.0);
    c_lo = 0.0;

    float T[16];
    for (int s = 0; s < 16; ++s) T[s] = 1.0;
    float V = 1.0;
    float last_z = -1e30;
    uint last_a = 0u;
    int last_eq = 0;   // of the fragments equal to the last taken, how many have been taken
    bool first = true;
    float step_z = -1.0, step_v = 1.0;   // the step being gathered: its depth and the V before it
    while (V > 0.0) {
        // the fragments not yet taken, as the list gives them, up to a batch's worth
        int bn = 0;
        uint rest = HP_SM_END;   // the first entry past a full batch
        int seen_eq = 0;         // entries equal to the last taken met so far
        for (uint q = head; q != HP_SM_END; q = hp_sm_next[q]) {
            float z = hp_sm_depth[q];
            uint a = hp_sm_alpha_mask[q];
            if (skin && z >= z_skin) continue;
            bool eq = !first && z == last_z && a == last_a;
            seen_eq += eq ? 1 : 0;
            if (!first && (before(z, a, last_z, last_a) || (eq && seen_eq <= last_eq))) continue;
            if (bn == HP_SM_BATCH) {
                rest = q;
                break;
            }
            bz[bn] = z;
            ba[bn] = a;
            bn += 1;
        }
        rank_sort(bn);
        bool over = rest != HP_SM_END;
        // more than a batch: the rest of the list inserted where nearer than the batch's last, dropping it
        for (uint q = rest; q != HP_SM_END; q = hp_sm_next[q]) {
            float z = hp_sm_depth[q];
            uint a = hp_sm_alpha_mask[q];
            if (skin && z >= z_skin) continue;
            bool eq = !first && z == last_z && a == last_a;
            seen_eq += eq ? 1 : 0;
            if (!first && (before(z, a, last_z, last_a) || (eq && seen_eq <= last_eq))) continue;
            if (!before(z, a, sz[HP_SM_BATCH - 1], sa[HP_SM_BATCH - 1])) continue;
            int k = HP_SM_BATCH - 1;
            while (k > 0 && before(z, a, sz[k - 1], sa[k - 1])) {
                sz[k] = sz[k - 1];
                sa[k] = sa[k - 1];
                k -= 1;
            }
            sz[k] = z;
            sa[k] = a;
        }
        if (bn == 0) break;
        for (int k = 0; k < bn && V > 0.0; ++k) {
            uint am = sa[k];
            float keep = 1.0 - float(am >> 16) / 65535.0;
            float sum = 0.0;
            for (int s = 0; s < 16; ++s) {
                T[s] *= (am & (1u << uint(s))) != 0u ? keep : 1.0;
                sum += T[s];
            }
            float zq = floor(clamp((sz[k] - hp_sm_zmin) * hp_sm_zscale, 0.0, 1.0) * HP_SM_ZQ + 0.5);
            if (zq != step_z) {   // a new depth: the step gathered so far is complete
                if (step_z >= 0.0 && V != step_v) {
                    feed(step_z, step_v);
                    feed(step_z, V);
                }
                step_z = zq;
                step_v = V;
            }
            V = quantise_v(sum / 16.0);
        }
        // the next batch starts past this one's last: of the fragments equal to it, as many as taken
        float nz = sz[bn - 1];
        uint na = sa[bn - 1];
        int n_eq = 0;
        for (int k = 0; k < bn; ++k) n_eq += (sz[k] == nz && sa[k] == na) ? 1 : 0;
        last_eq = (!first && nz == last_z && na == last_a) ? last_eq + n_eq : n_eq;
        last_z = nz;
        last_a = na;
        first = false;
        if (!over) break;
    }
    if (step_z >= 0.0 && V != step_v) {
        feed(step_z, step_v);
        feed(step_z, V);
    }
    if (skin && V > 0.0) {
        float zq = floor(clamp((z_skin - hp_sm_zmin) * hp_sm_zscale, 0.0, 1.0) * HP_SM_ZQ + 0.5);
        feed(zq, V);
        feed(zq, 0.0);
    }
    finish();
    if (HP_SM_SECOND_PASS != 0) {
        hp_sm_out[local] = uvec2(o_base, o_n);
    } else if (o_n > uint(HP_SM_LOCAL)) {
        hp_sm_out[local] = uvec2(HP_SM_OVERFLOW, o_n);
    } else {
        o_base = o_n > 0u ? atomicAdd(hp_sm_allocated, o_n) : 0u;
        for (uint k = 0u; k < o_n; ++k) {
            if (o_base + k < hp_sm_capacity) hp_sm_pool[o_base + k] = o_local[k];
        }
        hp_sm_out[local] = uvec2(o_base, o_n);
    }
}
