// fronts.frag: wave fronts, circles of radius c_l t and c_s t about the impact point.
#version 330 core
uniform vec3 u_pix;          // plate x, y at framebuffer pixel (0, 0) (y up), metres per pixel
uniform vec2 u_center;       // impact point, plate frame, m
uniform vec2 u_radii;        // r_l, r_s, m (<= 0: off)
uniform float u_halfwidth;   // half line width, pixels
uniform vec3 u_color_l, u_color_s;
out vec4 o_color;
void main()
{
    vec2 p = u_pix.xy + gl_FragCoord.xy * u_pix.z;
    float d = length(p - u_center) / u_pix.z;
    float dl = u_radii.x > 0.0 ? abs(d - u_radii.x / u_pix.z) : 1e9;
    float ds = u_radii.y > 0.0 ? abs(d - u_radii.y / u_pix.z) : 1e9;
    if (dl <= u_halfwidth && dl <= ds)
        o_color = vec4(u_color_l, 1.0);
    else if (ds <= u_halfwidth)
        o_color = vec4(u_color_s, 1.0);
    else
        discard;
}
