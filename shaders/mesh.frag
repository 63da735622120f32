// mesh.frag: colour of the displaced mesh; triangles touching a node without material vanish.
#version 330 core
uniform sampler2D u_lut;
uniform int u_mode;
uniform vec2 u_map;          // t = value * u_map.x + u_map.y
in float v_value;
in float v_valid;
flat in uint v_id;
out vec4 o_color;
vec3 id_color(uint id)
{
    uint h = id * 0x9e3779b1u;
    h ^= h >> 15;
    h *= 0x85ebca77u;
    h ^= h >> 13;
    vec3 c = vec3(float(h & 255u), float((h >> 8) & 255u), float((h >> 16) & 255u)) / 255.0;
    return 0.25 + 0.7 * c;
}
void main()
{
    if (v_valid < 0.999)
        discard;
    if (u_mode == 1) {
        o_color = vec4(id_color(v_id), 1.0);
        return;
    }
    float t = clamp(v_value * u_map.x + u_map.y, 0.0, 1.0);
    o_color = vec4(texelFetch(u_lut, ivec2(int(t * 255.0 + 0.5), 0), 0).rgb, 1.0);
}
