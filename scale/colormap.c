/* colormap.c: the colour maps (colormap.h). */
#include "colormap.h"

#include <math.h>
#include <stdbool.h>

/* Polynomial fits (degree 6) of matplotlib's viridis and inferno, max error about 1/255. */
static const double viridis_c[7][3] = {
    {0.2777273272234177, 0.005407344544966578, 0.3340998053353061},
    {0.1050930431085774, 1.404613529898575, 1.384590162594685},
    {-0.3308618287255563, 0.214847559468213, 0.09509516302823659},
    {-4.634230498983486, -5.799100973351585, -19.33244095627987},
    {6.228269936347081, 14.17993336680509, 56.69055260068105},
    {4.776384997670288, -13.74514537774601, -65.35303263337234},
    {-5.435455855934631, 4.645852612178535, 26.3124352495832}};
static const double inferno_c[7][3] = {
    {0.0002189403691192265, 0.001651004631001012, -0.01948089843709184},
    {0.1065134194856116, 0.5639564367884091, 3.932712388889277},
    {11.60249308247187, -3.972853965665698, -15.9423941062914},
    {-41.70399613139459, 17.43639888205313, 44.35414519872813},
    {77.162935699427, -33.40235894210092, -81.80730925738993},
    {-71.31942824499214, 32.62606426397723, 73.20951985803202},
    {25.13112622477341, -12.24266895238567, -23.07032500287172}};

static double srgb_to_lin(double c)
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}
static double lin_to_srgb(double c)
{
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1 / 2.4) - 0.055;
}
static double lab_f(double t)
{
    return t > 216.0 / 24389.0 ? cbrt(t) : (24389.0 / 27.0 * t + 16) / 116;
}
static double lab_finv(double t)
{
    return t * t * t > 216.0 / 24389.0 ? t * t * t : (116 * t - 16) * 27.0 / 24389.0;
}

/* sRGB (0..255) <-> CIELAB (D65). */
static void rgb_to_lab(const double rgb[3], double lab[3])
{
    double r = srgb_to_lin(rgb[0] / 255), g = srgb_to_lin(rgb[1] / 255),
           b = srgb_to_lin(rgb[2] / 255);
    double x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    double y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    double z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    lab[0] = 116 * lab_f(y) - 16;
    lab[1] = 500 * (lab_f(x) - lab_f(y));
    lab[2] = 200 * (lab_f(y) - lab_f(z));
}
static void lab_to_rgb(const double lab[3], double rgb[3])
{
    double fy = (lab[0] + 16) / 116, fx = fy + lab[1] / 500, fz = fy - lab[2] / 200;
    double x = 0.95047 * lab_finv(fx), y = lab_finv(fy), z = 1.08883 * lab_finv(fz);
    double lin[3] = {3.2406 * x - 1.5372 * y - 0.4986 * z, -0.9689 * x + 1.8758 * y + 0.0415 * z,
                     0.0557 * x - 0.2040 * y + 1.0570 * z};
    for (int c = 0; c < 3; c++)
        rgb[c] = 255 * lin_to_srgb(lin[c] < 0 ? 0 : lin[c] > 1 ? 1 : lin[c]);
}

void scale_cmap_rgb(scale_cmap m, double t, uint8_t out[3])
{
    if (!(t >= 0))
        t = 0;
    if (t > 1)
        t = 1;
    t = round(t * 255) / 255; /* the 256-entry table */
    double rgb[3];
    if (m == SCALE_CMAP_GRAY) {
        rgb[0] = rgb[1] = rgb[2] = 255 * t;
    } else if (m == SCALE_CMAP_COOLWARM) {
        /* Moreland's cool-warm end points through a light gray, interpolated in CIELAB. */
        static const double ends[3][3] = {{59, 76, 192}, {221, 221, 221}, {180, 4, 38}};
        int k = t < 0.5 ? 0 : 1;
        double s = t < 0.5 ? 2 * t : 2 * t - 1, la[3], lb[3], l[3];
        rgb_to_lab(ends[k], la);
        rgb_to_lab(ends[k + 1], lb);
        for (int c = 0; c < 3; c++)
            l[c] = la[c] + s * (lb[c] - la[c]);
        lab_to_rgb(l, rgb);
    } else {
        /* The fit, with a linear correction pinning both ends to the published colours. */
        static const double ends[2][2][3] = {
            {{0.267004, 0.004874, 0.329415}, {0.993248, 0.906157, 0.143936}},
            {{0.001462, 0.000466, 0.013866}, {0.988362, 0.998364, 0.644924}}};
        bool inf = m == SCALE_CMAP_INFERNO;
        const double(*c)[3] = inf ? inferno_c : viridis_c;
        for (int ch = 0; ch < 3; ch++) {
            double v = c[6][ch], v1 = 0;
            for (int k = 5; k >= 0; k--)
                v = v * t + c[k][ch];
            for (int k = 0; k < 7; k++)
                v1 += c[k][ch];
            v += (ends[inf][0][ch] - c[0][ch]) * (1 - t) + (ends[inf][1][ch] - v1) * t;
            rgb[ch] = 255 * v;
        }
    }
    for (int ch = 0; ch < 3; ch++) {
        double v = round(rgb[ch]);
        out[ch] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
    }
}
