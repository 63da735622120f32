// quad.vert: instanced screen rectangles (pixels, y down) with texture coordinates.
#version 330 core
layout(location = 0) in vec4 a_rect;  // x0, y0, x1, y1
layout(location = 1) in vec4 a_uv;    // u0, v0, u1, v1
uniform vec2 u_fb;
out vec2 v_uv;
void main()
{
    bool right = (gl_VertexID & 1) != 0, bottom = (gl_VertexID & 2) != 0;
    vec2 c = vec2(right ? a_rect.z : a_rect.x, bottom ? a_rect.w : a_rect.y);
    v_uv = vec2(right ? a_uv.z : a_uv.x, bottom ? a_uv.w : a_uv.y);
    gl_Position = vec4(2.0 * c.x / u_fb.x - 1.0, 1.0 - 2.0 * c.y / u_fb.y, 0.0, 1.0);
}
