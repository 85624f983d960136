// shadow_coverage.glsl: which of a texel's 16 samples (a regular 4 x 4 grid) a ribbon covers.
// `across` is the texel centre's signed distance from the ribbon's centre line along `normal`, in
// texels; a sample at offset o lies at across + dot(o, normal). Bit j * 4 + i is sample (i, j).
uint hp_sm_coverage(float across, vec2 normal, float half_width) {
    uint mask = 0u;
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            vec2 o = (vec2(float(i), float(j)) + 0.5) * 0.25 - 0.5;
            if (abs(across + dot(o, normal)) < half_width) mask |= 1u << uint(j * 4 + i);
        }
    }
    return mask;
}
