// quad.frag: solid rectangles, the colour-bar gradient, or text from the glyph atlas.
#version 330 core
uniform sampler2D u_luts;    // 256 x 4: the colour maps, one per row
uniform sampler2D u_atlas;   // R8 glyph coverage
in vec2 v_uv;
flat in vec4 v_color;
flat in ivec2 v_mode;        // 0 solid, 1 colour map along v, 2 glyph coverage; map row
out vec4 o_color;
void main()
{
    if (v_mode.x == 1) {
        int k = clamp(int(v_uv.y * 255.0 + 0.5), 0, 255);
        o_color = vec4(texelFetch(u_luts, ivec2(k, v_mode.y), 0).rgb, 1.0);
    } else if (v_mode.x == 2) {
        ivec2 sz = textureSize(u_atlas, 0);
        float a = texelFetch(u_atlas, ivec2(v_uv * vec2(sz)), 0).r;
        o_color = vec4(v_color.rgb, v_color.a * a);
    } else {
        o_color = v_color;
    }
}
