// quad.frag: solid rectangles, the colour-bar gradient, or text from the glyph atlas.
#version 330 core
uniform int u_mode;          // 0 solid, 1 colour map along v, 2 glyph coverage
uniform vec4 u_color;
uniform sampler2D u_lut;     // 256 x 1 colour map
uniform sampler2D u_atlas;   // R8 glyph coverage
in vec2 v_uv;
out vec4 o_color;
void main()
{
    if (u_mode == 1) {
        int k = clamp(int(v_uv.y * 255.0 + 0.5), 0, 255);
        o_color = vec4(texelFetch(u_lut, ivec2(k, 0), 0).rgb, 1.0);
    } else if (u_mode == 2) {
        ivec2 sz = textureSize(u_atlas, 0);
        float a = texelFetch(u_atlas, ivec2(v_uv * vec2(sz)), 0).r;
        o_color = vec4(u_color.rgb, u_color.a * a);
    } else {
        o_color = u_color;
    }
}
