/* bench.c: render_bench: a synthetic case-2-size frame rendered and encoded, timed. */
#include "render.h"

#include "image.h"
#include "movie.h"
#include "status.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median_of(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Deterministic generator (xorshift64*), so every run draws the same frame. */
static double rnd(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return (double)((*s * 2685821657736338717ull) >> 11) * 0x1.0p-53;
}

/* A residual-stress-like field on the 60 mm plate: radial profile, a hole at the centre,
 * rippled by a wave of phase ph. */
static void fill_field(float *v, const render_grid *g, double ph)
{
    for (int k = 0; k < g->rows; k++)
        for (int i = 0; i < g->cols; i++) {
            double x = g->x0 + g->a * (i + 0.5 * ((k + g->row0_parity) & 1)), y = g->y0 + g->h * k;
            double r = hypot(x, y) / 0.03;
            double s = 0.02 * (1 - 2 * r * r) + 0.004 * sin(60 * r - ph) * exp(-2 * r);
            v[(size_t)k * (size_t)g->cols + (size_t)i] = r < 0.05 ? NAN : (float)(s * 2500 * 3108 * 3108);
        }
}

render_status render_bench(const render_bench_options *o, render_bench_result *res,
                           render_error *e)
{
    render_bench_options opt = o ? *o : (render_bench_options){0};
    int w = opt.width ? opt.width : 1920, h = opt.height ? opt.height : 1080;
    int nframes = opt.frames > 0 ? opt.frames : 15;
    int nmovie = opt.movie_frames > 0 ? opt.movie_frames : 120;
    memset(res, 0, sizeof *res);

    const double a = 1e-4, pitch = sqrt(3) / 2 * a, rho_cr2 = 2500.0 * 3111.7 * 3111.7;
    render_grid g = {.cols = 601, .rows = 694, .a = a, .h = pitch, .x0 = -0.03,
                     .y0 = -0.5 * 693 * pitch, .row0_parity = 0};
    size_t n = (size_t)g.cols * (size_t)g.rows;
    const size_t nseg = 100000;
    float *field = malloc(n * sizeof *field);
    render_segment *seg = malloc(nseg * sizeof *seg);
    render_label labels[10];
    if (!field || !seg) {
        free(field);
        free(seg);
        return render_fail(e, RENDER_NOMEM, "bench: out of memory");
    }
    fill_field(field, &g, 0);
    uint64_t s = 0x9e3779b97f4a7c15ull;
    for (size_t k = 0; k < nseg; k++) { /* bonds between random neighbouring nodes */
        int i = (int)(rnd(&s) * (g.cols - 1)), r = (int)(rnd(&s) * (g.rows - 1));
        int d = (int)(rnd(&s) * 3);
        double x = g.x0 + a * (i + 0.5 * (r & 1)), y = g.y0 + pitch * r;
        double ang = d * M_PI / 3;
        /* a broken bond is drawn across the bond, on the shared edge of its two cells */
        double mx = x + 0.5 * a * cos(ang), my = y + 0.5 * a * sin(ang);
        double tx = -sin(ang) * a / (2 * sqrt(3)), ty = cos(ang) * a / (2 * sqrt(3));
        seg[k] = (render_segment){(float)(mx - tx), (float)(my - ty), (float)(mx + tx),
                                  (float)(my + ty)};
    }
    for (int k = 0; k < 10; k++)
        labels[k] = (render_label){(float)(-0.02 + 0.004 * k), 0.01f, k + 1};
    render_frame f = {
        .grid = g,
        .field = {.values = field, .scale = rho_cr2, .label = "\xcf\x83\xe2\x82\x81 / \xcf\x81 c\xe1\xb5\xa3\xc2\xb2",
                  .cmap = RENDER_CMAP_COOLWARM},
        .broken = seg, .n_broken = nseg, .breaking = seg, .n_breaking = 20,
        .labels = labels, .n_labels = 10,
        .fronts = true, .r_l = 0.02, .r_s = 0.012, .show_time = true, .t_norm = 0.26};

    render_ctx *r = NULL;
    render_image img = {0};
    double *times = calloc((size_t)nframes, sizeof *times);
    double t0 = render_now_ms();
    render_status st = times ? render_create(&r, &(render_options){.width = w, .height = h,
                                                                    .backend = opt.backend}, e)
                             : RENDER_NOMEM;
    res->create_ms = render_now_ms() - t0;
    if (st == RENDER_OK)
        st = render_image_alloc(&img, w, h, e);
    double p0[RENDER_PROF_PARTS] = {0}, p1[RENDER_PROF_PARTS];
    double draw_cpu = render_clock_ms(CLOCK_PROCESS_CPUTIME_ID);
    if (st == RENDER_OK)
        render_profile(r, p0);
    /* Every timed frame draws all its broken bonds: the list's order changes past the
     * breaking ones (the same set, the same image), so it never extends the last frame's
     * list, which the renderer would only add to. */
    for (int k = 0; k < nframes && st == RENDER_OK; k++) {
        render_segment tmp = seg[20];
        seg[20] = seg[nseg - 1];
        seg[nseg - 1] = tmp;
        t0 = render_now_ms();
        st = render_draw(r, &f, &img, e);
        times[k] = render_now_ms() - t0;
    }
    draw_cpu = (render_clock_ms(CLOCK_PROCESS_CPUTIME_ID) - draw_cpu) / nframes;
    if (st == RENDER_OK) {
        render_profile(r, p1);
        for (int q = 0; q < RENDER_PROF_PARTS && q < 4; q++)
            res->part_ms[q] = (p1[q] - p0[q]) / nframes;
        res->ms_per_frame_median = median_of(times, nframes);
        res->ms_per_frame_min = times[0];
    }

    /* Frames as in a run: each one's list extends the last frame's by 1,000 bonds. */
    for (int k = 0; k < nframes && st == RENDER_OK; k++) {
        f.n_broken = nseg - (size_t)(nframes - 1 - k) * 1000;
        t0 = render_now_ms();
        st = render_draw(r, &f, &img, e);
        times[k] = render_now_ms() - t0;
    }
    f.n_broken = nseg;
    if (st == RENDER_OK)
        res->ms_per_frame_growing = median_of(times, nframes);

    /* The frame as a PNG frame file, at the stream's settings. */
    char tmp[64] = "";
    snprintf(tmp, sizeof tmp, "/tmp/rupert-bench-%ld.png", (long)getpid());
    for (int k = 0; k < nframes && st == RENDER_OK; k++) {
        t0 = render_now_ms();
        st = image_write_png(tmp, &img, RENDER_PNG_FRAME_LEVEL, e);
        times[k] = render_now_ms() - t0;
    }
    if (st == RENDER_OK) {
        FILE *pf = fopen(tmp, "rb");
        if (pf && fseek(pf, 0, SEEK_END) == 0)
            res->png_bytes = (double)ftell(pf);
        if (pf)
            fclose(pf);
        res->png_ms = median_of(times, nframes);
    }
    remove(tmp);

    /* Encoding: frames that change (the wave, the fronts, the clock), encode time only. */
    const char *path = opt.mp4_path;
    if (!path) {
        snprintf(tmp, sizeof tmp, "/tmp/rupert-bench-%ld.mp4", (long)getpid());
        path = tmp;
    }
    movie *m = NULL;
    if (st == RENDER_OK)
        st = movie_open(&m, path, w, h, &(movie_options){.fps = 30, .crf = RENDER_CRF_DEFAULT, .preset = opt.preset}, e);
    double enc = 0, loop_cpu = render_clock_ms(CLOCK_PROCESS_CPUTIME_ID);
    double gen_cpu = 0; /* making the synthetic fields, not part of the encoder's CPU */
    for (int k = 0; k < nmovie && st == RENDER_OK; k++) {
        double c0 = render_clock_ms(CLOCK_THREAD_CPUTIME_ID);
        fill_field(field, &g, 0.3 * k);
        gen_cpu += render_clock_ms(CLOCK_THREAD_CPUTIME_ID) - c0;
        f.r_l = 0.002 + 0.0002 * k;
        f.r_s = 0.6 * f.r_l;
        f.t_norm = 0.01 * k;
        st = render_draw(r, &f, &img, e);
        t0 = render_now_ms();
        if (st == RENDER_OK)
            st = movie_write(m, img.rgb, e);
        enc += render_now_ms() - t0;
    }
    t0 = render_now_ms();
    render_status cst = movie_close(m, st == RENDER_OK ? e : NULL);
    enc += render_now_ms() - t0;
    loop_cpu = render_clock_ms(CLOCK_PROCESS_CPUTIME_ID) - loop_cpu;
    if (st == RENDER_OK)
        st = cst;
    if (st == RENDER_OK) {
        res->encode_cpu_ms = (loop_cpu - gen_cpu) / nmovie - draw_cpu;
        res->encode_ms_per_frame = enc / nmovie;
        res->encode_fps = 1e3 * nmovie / enc;
    }
    if (!opt.mp4_path)
        remove(tmp);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    res->peak_rss_kb = ru.ru_maxrss;
    res->nodes = (int)n;
    res->segments = (int)nseg;
    render_image_free(&img);
    render_destroy(r);
    free(times);
    free(field);
    free(seg);
    return st;
}
