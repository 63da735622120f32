// field.frag: a lattice-indexed grid of fragment ids drawn per pixel (each pixel the nearest
// node's id), or the broken-bond mask alone.  The scalar field layer is made on the CPU.
#version 330 core
uniform usampler2D u_frag;   // R32U fragment ids, same layout; 0xffffffff = none
uniform sampler2D u_mask;    // R8 framebuffer-sized coverage of the broken bonds
uniform int u_mode;          // 1: fragment ids, 2: mask only
uniform int u_mask_on;       // composite the mask over the grid
uniform vec3 u_mask_color;
uniform vec3 u_pix;          // plate x, y at framebuffer pixel (0, 0) (y up), metres per pixel
uniform vec4 u_grid;         // x0, y0, a, h (m)
uniform vec2 u_rot;          // cos, sin of the lattice angle
uniform int u_parity;        // parity of texture row 0
uniform ivec2 u_size;        // cols, rows
uniform vec3 u_bg;
out vec4 o_color;

uint node_id(ivec2 n)
{
    if (n.x < 0 || n.y < 0 || n.x >= u_size.x || n.y >= u_size.y)
        return 0xffffffffu;
    return texelFetch(u_frag, n, 0).r;
}

vec3 id_color(uint id)
{
    uint h = id * 0x9e3779b1u;
    h ^= h >> 15;
    h *= 0x85ebca77u;
    h ^= h >> 13;
    vec3 c = vec3(float(h & 255u), float((h >> 8) & 255u), float((h >> 16) & 255u)) / 255.0;
    return 0.25 + 0.7 * c;
}

vec4 with_mask(vec3 c)
{
    if (u_mask_on == 0)
        return vec4(c, 1.0);
    float m = texelFetch(u_mask, ivec2(gl_FragCoord.xy), 0).r;
    return vec4(mix(c, u_mask_color, m), 1.0);
}

void main()
{
    if (u_mode == 2) {
        float m = texelFetch(u_mask, ivec2(gl_FragCoord.xy), 0).r;
        if (m == 0.0)
            discard;
        o_color = vec4(u_mask_color, m);
        return;
    }
    vec2 p = u_pix.xy + gl_FragCoord.xy * u_pix.z;
    vec2 c = vec2(u_rot.x * p.x + u_rot.y * p.y, -u_rot.y * p.x + u_rot.x * p.y);
    float r = (c.y - u_grid.y) / u_grid.w;
    float k = floor(r);
    float f = r - k;
    int ki = int(k);
    float sk = float((ki + u_parity) & 1) * 0.5;
    float d = 0.5 - 2.0 * sk;               // shift of row k+1 relative to row k: +-1/2
    float xi = (c.x - u_grid.x) / u_grid.z - sk - d * f;
    float i = floor(xi);
    float fx = xi - i;
    int ii = int(i);
    // The containing triangle's nodes and barycentric weights (skewed unit square).
    ivec2 n0, n1, n2;
    vec3 w;
    if (d > 0.0) {
        if (fx + f <= 1.0) {
            n0 = ivec2(ii, ki); n1 = ivec2(ii + 1, ki); n2 = ivec2(ii, ki + 1);
            w = vec3(1.0 - fx - f, fx, f);
        } else {
            n0 = ivec2(ii + 1, ki); n1 = ivec2(ii + 1, ki + 1); n2 = ivec2(ii, ki + 1);
            w = vec3(1.0 - f, fx + f - 1.0, 1.0 - fx);
        }
    } else {
        if (fx >= f) {
            n0 = ivec2(ii, ki); n1 = ivec2(ii + 1, ki); n2 = ivec2(ii + 1, ki + 1);
            w = vec3(1.0 - fx, fx - f, f);
        } else {
            n0 = ivec2(ii, ki); n1 = ivec2(ii + 1, ki + 1); n2 = ivec2(ii, ki + 1);
            w = vec3(1.0 - f, fx, f - fx);
        }
    }
    ivec2 nn = (w.x >= w.y && w.x >= w.z) ? n0 : (w.y >= w.z ? n1 : n2);
    uint id = node_id(nn);
    o_color = with_mask(id == 0xffffffffu ? u_bg : id_color(id));
}
