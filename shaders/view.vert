// view.vert: one rectangle (pixels, y down) covering a view; the fragment shader does the work.
#version 330 core
uniform vec4 u_rect;   // x0, y0, x1, y1 in framebuffer pixels, y down
uniform vec2 u_fb;     // framebuffer size, pixels
void main()
{
    vec2 c = vec2((gl_VertexID & 1) != 0 ? u_rect.z : u_rect.x,
                  (gl_VertexID & 2) != 0 ? u_rect.w : u_rect.y);
    gl_Position = vec4(2.0 * c.x / u_fb.x - 1.0, 1.0 - 2.0 * c.y / u_fb.y, 0.0, 1.0);
}
