#version 330 core
// Lambert fragment shader for harness.camera (replaces pyrender's PBR mesh.frag).
// colour = albedo * (ambient + sum_i sun_i * max(n . -d_i, 0) * lit_i), clipped
// to [0, 1]: a linear camera, no gamma. Alpha carries the segmentation code
// (material.emissive_factor.r: 1 on the pad's top face, 0 elsewhere), so one
// pass gives both the image and the pad mask. emissive_factor.g > 0 (the
// ground) multiplies the albedo by the same texture sampled 7.3x coarser and
// rotated (normalised by emissive_factor.b = 1 / its mean), so a tiled ground
// does not show its period from altitude.
struct DirectionalLight {
    vec3 color;
    float intensity;
    vec3 direction;
#ifdef DIRECTIONAL_LIGHT_SHADOWS
    sampler2D shadow_map;
    mat4 light_matrix;
#endif
};

struct Material {
    vec3 emissive_factor;
#ifdef USE_METALLIC_MATERIAL
    vec4 base_color_factor;
#endif
#ifdef HAS_BASE_COLOR_TEX
    sampler2D base_color_texture;
#endif
};

uniform Material material;
uniform DirectionalLight directional_lights[MAX_DIRECTIONAL_LIGHTS];
uniform int n_directional_lights;
uniform vec3 ambient_light;

in vec3 frag_position;
in vec3 frag_normal;
in vec2 uv_0;

out vec4 frag_color;

void main()
{
    vec4 albedo = vec4(1.0);
#ifdef USE_METALLIC_MATERIAL
    albedo = material.base_color_factor;
#endif
#ifdef HAS_BASE_COLOR_TEX
    albedo = albedo * texture(material.base_color_texture, uv_0);
    if (material.emissive_factor.g > 0.0) {
        vec2 uv_macro = mat2(0.112, -0.083, 0.083, 0.112) * uv_0 + vec2(0.31, 0.57);
        vec3 macro = texture(material.base_color_texture, uv_macro).rgb;
        float m = dot(macro, vec3(0.3333)) * material.emissive_factor.b;
        albedo.rgb *= mix(1.0, clamp(m, 0.4, 1.6), material.emissive_factor.g);
    }
#endif
    vec3 n = normalize(frag_normal);
    vec3 light = ambient_light;
    for (int i = 0; i < MAX_DIRECTIONAL_LIGHTS; i++) {
        if (i >= n_directional_lights) {
            break;
        }
        float nl = max(dot(n, -directional_lights[i].direction), 0.0);
        float lit = 1.0;
#ifdef DIRECTIONAL_LIGHT_SHADOWS
        vec4 pc = directional_lights[i].light_matrix * vec4(frag_position, 1.0);
        vec3 lc = pc.xyz / pc.w * 0.5 + 0.5;
        float bias = max(0.002 * (1.0 - nl), 0.0004);
        if (lc.z <= 1.0 && texture(directional_lights[i].shadow_map, lc.xy).r < lc.z - bias) {
            lit = 0.0;
        }
#endif
        light += directional_lights[i].color * directional_lights[i].intensity * nl * lit;
    }
    frag_color = vec4(clamp(albedo.rgb * light, 0.0, 1.0), material.emissive_factor.r);
}
