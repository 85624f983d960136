// Shadow lookup shared by hair and skin shading. STUB until issue 6 (deep shadow maps) lands:
// every point is fully lit. Contract: the fraction of light `light` reaching `world_pos`, 1 lit, 0 shadowed.
float hp_visibility(int light, vec3 world_pos, bool is_hair) {
    return 1.0;
}
