// seg.vert: one instanced quad per segment, a_seg in the plate frame (m), width in pixels.
#version 330 core
layout(location = 0) in vec4 a_seg;  // x0, y0, x1, y1
uniform vec3 u_pix;          // plate x, y at framebuffer pixel (0, 0) (y up), metres per pixel
uniform vec2 u_fb;           // framebuffer size, pixels
uniform float u_width;       // pixels
void main()
{
    vec2 p0 = (a_seg.xy - u_pix.xy) / u_pix.z;
    vec2 p1 = (a_seg.zw - u_pix.xy) / u_pix.z;
    vec2 dv = p1 - p0;
    float len = length(dv);
    vec2 t = len > 1e-6 ? dv / len : vec2(1.0, 0.0);
    vec2 n = vec2(-t.y, t.x);
    float hw = 0.5 * u_width;
    vec2 q = ((gl_VertexID & 1) != 0 ? p1 + t * hw : p0 - t * hw)
           + n * ((gl_VertexID & 2) != 0 ? hw : -hw);
    gl_Position = vec4(2.0 * q / u_fb - 1.0, 0.0, 1.0);
}
