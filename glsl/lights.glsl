// lights.glsl: the scene's lights, distant and spot (DESIGN "[[light]]"), as uniforms.
//
// Conventions: every vector returned points FROM the shaded point TOWARD the light (L), unit length.
// The scene's `direction` is the direction the light TRAVELS, so a distant light's L = -direction.
// Energy: hp_light_radiance() = colour x intensity (x the spot's cone factor); it multiplies both
// the diffuse and the specular terms. Linear light throughout. No distance falloff (the thesis'
// RenderMan lights had none either; `intensity` is the light's scale at any distance).
//
// Spot cone (full cone angle c, penumbra width p, both degrees, as in the scene file): with
// a = angle between the spot axis and the ray from the light to the point,
//   cone(a) = smoothstep(cos(c/2), cos(max(c/2 - p, 0)), cos a)
// i.e. full light inside c/2 - p, none outside c/2, a smooth (C1) edge between; p = 0 is a hard edge.
//
// Filled by hairpass.shading.set_uniforms(); numpy twin: hairpass.shading.light_dir / light_radiance.
#ifndef HP_LIGHTS_GLSL
#define HP_LIGHTS_GLSL

#ifndef HP_MAX_LIGHTS
#define HP_MAX_LIGHTS 16
#endif

#define HP_LIGHT_DISTANT 0
#define HP_LIGHT_SPOT 1

uniform int hp_n_lights;                      // lights in use, <= HP_MAX_LIGHTS
uniform int hp_light_type[HP_MAX_LIGHTS];     // HP_LIGHT_DISTANT or HP_LIGHT_SPOT
uniform vec3 hp_light_to[HP_MAX_LIGHTS];      // distant: unit vector toward the light (-direction)
uniform vec3 hp_light_position[HP_MAX_LIGHTS];// spot: where the light is (world)
uniform vec3 hp_light_axis[HP_MAX_LIGHTS];    // spot: unit direction the light travels
uniform vec3 hp_light_colour[HP_MAX_LIGHTS];  // colour x intensity, linear RGB
uniform vec2 hp_light_cone[HP_MAX_LIGHTS];    // spot: (cos outer half-angle, cos inner half-angle)

// Unit vector from P toward light i.
vec3 hp_light_dir(int i, vec3 P) {
    if (hp_light_type[i] == HP_LIGHT_SPOT) {
        vec3 d = hp_light_position[i] - P;
        float n = length(d);
        return n > 0.0 ? d / n : -hp_light_axis[i];
    }
    return hp_light_to[i];
}

// The spot's cone factor in [0, 1] for the light ray arriving along -L; 1 for a distant light.
float hp_light_cone_factor(int i, vec3 L) {
    if (hp_light_type[i] != HP_LIGHT_SPOT) return 1.0;
    float c = dot(-L, hp_light_axis[i]);
    vec2 k = hp_light_cone[i];
    if (k.y - k.x <= 1e-7) return c >= k.x ? 1.0 : 0.0;
    return smoothstep(k.x, k.y, c);
}

// Colour x intensity arriving at P from light i (cone included), given L = hp_light_dir(i, P).
vec3 hp_light_radiance(int i, vec3 P, vec3 L) {
    return hp_light_colour[i] * hp_light_cone_factor(i, L);
}

#endif
