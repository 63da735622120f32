// quad.vert: instanced screen rectangles (pixels, y down) with texture coordinates, each
// with its own colour, mode and colour map, so that a frame's text is one draw call.
#version 330 core
layout(location = 0) in vec4 a_rect;  // x0, y0, x1, y1
layout(location = 1) in vec4 a_uv;    // u0, v0, u1, v1
layout(location = 2) in vec4 a_color;
layout(location = 3) in vec4 a_mode;  // mode, colour map (row of u_luts), -, -
uniform vec2 u_fb;
out vec2 v_uv;
flat out vec4 v_color;
flat out ivec2 v_mode;
void main()
{
    bool right = (gl_VertexID & 1) != 0, bottom = (gl_VertexID & 2) != 0;
    vec2 c = vec2(right ? a_rect.z : a_rect.x, bottom ? a_rect.w : a_rect.y);
    v_uv = vec2(right ? a_uv.z : a_uv.x, bottom ? a_uv.w : a_uv.y);
    v_color = a_color;
    v_mode = ivec2(a_mode.xy + 0.5);
    gl_Position = vec4(2.0 * c.x / u_fb.x - 1.0, 1.0 - 2.0 * c.y / u_fb.y, 0.0, 1.0);
}
