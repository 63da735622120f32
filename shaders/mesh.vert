// mesh.vert: the grid as a triangle mesh displaced by magnify * u (nodes from gl_VertexID).
#version 330 core
uniform sampler2D u_field;   // R32F values, cols x rows
uniform usampler2D u_frag;   // R32U fragment ids
uniform sampler2D u_ux, u_uy;// R32F displacement, plate frame, m
uniform int u_mode;          // 0 field, 1 fragments
uniform float u_magnify;
uniform vec3 u_pix;          // plate x, y at framebuffer pixel (0, 0) (y up), metres per pixel
uniform vec2 u_fb;
uniform vec4 u_grid;         // x0, y0, a, h
uniform vec2 u_rot;          // cos, sin
uniform int u_parity;
uniform ivec2 u_size;        // cols, rows
out float v_value;
out float v_valid;
flat out uint v_id;
void main()
{
    int i = gl_VertexID % u_size.x, k = gl_VertexID / u_size.x;
    ivec2 n = ivec2(i, k);
    float s = float((k + u_parity) & 1) * 0.5;
    vec2 c = vec2(u_grid.x + u_grid.z * (float(i) + s), u_grid.y + u_grid.w * float(k));
    vec2 p = vec2(u_rot.x * c.x - u_rot.y * c.y, u_rot.y * c.x + u_rot.x * c.y);
    p += u_magnify * vec2(texelFetch(u_ux, n, 0).r, texelFetch(u_uy, n, 0).r);
    float v = texelFetch(u_field, n, 0).r;
    v_id = texelFetch(u_frag, n, 0).r;
    bool ok = u_mode == 1 ? v_id != 0xffffffffu : !isnan(v);
    v_valid = ok && !isnan(p.x) && !isnan(p.y) ? 1.0 : 0.0;
    v_value = isnan(v) ? 0.0 : v;
    vec2 q = (p - u_pix.xy) / u_pix.z;
    gl_Position = vec4(2.0 * q / u_fb - 1.0, 0.0, 1.0);
}
