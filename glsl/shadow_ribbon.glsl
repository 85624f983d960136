// shadow_ribbon.glsl: one vertex pair of a hair's ribbon facing the light, for the vertex shader
// (shadow_ribbon.vert.glsl) and the compute rasteriser (shadow_deep_raster.comp.glsl): the point at t on
// the cubic Bezier, its texel position, the unit normal of the projected tangent, the ribbon's half
// width with the dilation, the thin-hair opacity reduction and the linear depth (the vertex shader's
// header says why each is what it is). Needs shadow_frame.glsl, hp_sm_dilate and hp_sm_min_width.
struct HpSmVertex {
    vec2 px;        // the centre line's point, texels
    vec2 normal;    // the unit normal of the projected tangent
    float extent;   // half the drawn width + the dilation, texels
    float half_w;   // half the drawn width, texels
    float alpha;    // opacity x thin-hair reduction
    float depth;    // linear light depth, world units
    bool behind;    // behind a spot light (outside the clip volume)
};

HpSmVertex hp_sm_vertex(vec3 p0, vec3 p1, vec3 p2, vec3 p3, vec2 width, vec2 opacity, float t) {
    float s = 1.0 - t;
    vec3 P = s * s * s * p0 + 3.0 * s * s * t * p1 + 3.0 * s * t * t * p2 + t * t * t * p3;
    vec3 D = 3.0 * s * s * (p1 - p0) + 6.0 * s * t * (p2 - p1) + 3.0 * t * t * (p3 - p2);
    vec4 c = hp_sm_M * vec4(P, 1.0);
    vec4 dc = hp_sm_M * vec4(D, 0.0);
    HpSmVertex v;
    v.depth = c.z;
    v.behind = c.w <= 1e-6;
    v.px = (c.xy / c.w * 0.5 + 0.5) * hp_sm_res;
    vec2 dpx = (dc.xy * c.w - c.xy * dc.w) / (c.w * c.w) * 0.5 * hp_sm_res;
    // a hair pointing at the light has no projected tangent: any normal will do
    vec2 n = dot(dpx, dpx) > 1e-12 ? normalize(vec2(-dpx.y, dpx.x)) : vec2(1.0, 0.0);
    float texel = hp_sm_texel.x + hp_sm_texel.y * c.z;
    float w = mix(width.x, width.y, t) / texel;
    float drawn = max(w, hp_sm_min_width);
    // dilation: the outermost samples are 0.375 texel from the centre along each axis, so a texel
    // with a sample inside the ribbon has its centre within 0.375 (|n.x| + |n.y|) of the ribbon's edge
    v.extent = 0.5 * drawn + hp_sm_dilate * (abs(n.x) + abs(n.y));
    v.half_w = 0.5 * drawn;
    v.normal = n;
    v.alpha = clamp(mix(opacity.x, opacity.y, t), 0.0, 1.0) * (drawn > 0.0 ? w / drawn : 0.0);
    return v;
}
