// shadow_frame.glsl: a shadow map's frame, as the build passes see it (hairpass/shadow/lightspace.py).
// hp_sm_M maps world -> (xc, yc, depth, w): texel = (xc / w * 0.5 + 0.5) * res; depth is linear, along
// the light's axis, in world units; w is 1 (distant) or the depth (spot).
uniform mat4 hp_sm_M;
uniform float hp_sm_res;
uniform float hp_sm_zmin;    // the depth range of the map: depth -> NDC z
uniform float hp_sm_zmax;
uniform vec2 hp_sm_texel;    // world size of a texel at depth d: texel.x + texel.y * d

float hp_sm_ndc_z(float depth) {
    return 2.0 * (depth - hp_sm_zmin) / (hp_sm_zmax - hp_sm_zmin) - 1.0;
}
