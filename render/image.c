/* image.c: libpng input and output, and the pixel metric of the golden tests. */
#include "image.h"

#include <png.h>
#include <zlib.h>

#include <errno.h>
#include <setjmp.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static render_status image_fail(render_error *e, render_status code, const char *path,
                                const char *what)
{
    e->code = code;
    snprintf(e->msg, sizeof e->msg, "%s: %s", path, what);
    return code;
}

/* ---------------------------------------------------------------------------------------- */
/* Frames: a PNG encoder of its own                                                          */

/* zlib at level 1 with Z_RLE spends most of a frame's 20 ms in its Huffman coder.  Frames
 * take the same stream structure (the Sub filter, then runs as matches at distance 1,
 * dynamic Huffman blocks) from a coder that does only that: the file decodes to the same
 * pixels, about as small, in a fraction of the time. */

typedef struct bitw {
    uint8_t *p;                  /* next byte */
    uint64_t acc;
    int n;                       /* bits in acc */
} bitw;

/* Appends n <= 16 bits; at most 56 bits may be pending before a bits_drain. */
static inline void bits_add(bitw *b, uint32_t v, int n)
{
    b->acc |= (uint64_t)v << b->n;
    b->n += n;
}

/* Moves the whole bytes of acc out (8 bytes stored, the whole ones kept: little-endian, as
 * deflate's bit order wants; the buffer has room past the end). */
static inline void bits_drain(bitw *b)
{
    memcpy(b->p, &b->acc, 8);
    b->p += b->n >> 3;
    b->acc = (b->n >> 3) == 8 ? 0 : b->acc >> (b->n & ~7);
    b->n &= 7;
}

static inline void bits_put(bitw *b, uint32_t v, int n)
{
    bits_add(b, v, n);
    bits_drain(b);
}

static void bits_flush(bitw *b)
{
    while (b->n > 0) {
        *b->p++ = (uint8_t)b->acc;
        b->acc >>= 8;
        b->n -= 8;
    }
    b->n = 0;
    b->acc = 0;
}

typedef struct hsym {
    uint32_t f;
    int i;
} hsym;

static int hsym_cmp(const void *a, const void *b)
{
    const hsym *x = a, *y = b;
    return x->f != y->f ? (x->f < y->f ? -1 : 1) : x->i - y->i;
}

/* Huffman code lengths for n (<= 320) symbols of the given frequencies, none longer than
 * limit (frequencies are halved until the code fits).  At least two symbols get a length. */
static void huff_lengths(const uint32_t *freq_in, int n, int limit, uint8_t *len)
{
    uint32_t freq[320];
    for (int i = 0; i < n; i++)
        freq[i] = freq_in[i];
    for (;;) {
        int used = 0;
        for (int i = 0; i < n; i++)
            used += freq[i] > 0;
        for (int i = 0; used < 2 && i < n; i++)
            if (!freq[i])
                freq[i] = 1, used++;
        hsym leaf[320];
        int m = 0;
        for (int i = 0; i < n; i++)
            if (freq[i])
                leaf[m++] = (hsym){freq[i], i};
        qsort(leaf, (size_t)m, sizeof *leaf, hsym_cmp);
        /* two queues: the sorted leaves, and the internal nodes in the order made */
        uint32_t nf[320];
        int parent[640]; /* leaves 0..m-1 (sorted order), internal nodes m.. */
        int li = 0, ni = 0, nn = 0;
        for (int k = 0; k < m - 1; k++) {
            int pick[2];
            for (int t = 0; t < 2; t++) {
                if (li < m && (ni >= nn || leaf[li].f <= nf[ni]))
                    pick[t] = li++;
                else
                    pick[t] = m + ni++;
            }
            uint32_t fa = pick[0] < m ? leaf[pick[0]].f : nf[pick[0] - m];
            uint32_t fb = pick[1] < m ? leaf[pick[1]].f : nf[pick[1] - m];
            nf[nn] = fa + fb;
            parent[pick[0]] = parent[pick[1]] = m + nn;
            nn++;
        }
        /* depths: internal nodes were made in order, the root last */
        int depth[640];
        depth[m + nn - 1] = 0;
        for (int k = m + nn - 2; k >= m; k--)
            depth[k] = depth[parent[k]] + 1;
        int maxl = 0;
        memset(len, 0, (size_t)n);
        for (int k = 0; k < m; k++) {
            int l = depth[parent[k]] + 1;
            len[leaf[k].i] = (uint8_t)l;
            maxl = l > maxl ? l : maxl;
        }
        if (maxl <= limit)
            return;
        for (int i = 0; i < n; i++)
            freq[i] = freq[i] ? (freq[i] + 1) / 2 : 0;
    }
}

/* Canonical codes of the lengths, bit-reversed for deflate's order. */
static void huff_codes(const uint8_t *len, int n, uint16_t *code)
{
    int count[16] = {0}, next[16];
    for (int i = 0; i < n; i++)
        count[len[i]]++;
    count[0] = 0;
    int c = 0;
    for (int l = 1; l < 16; l++) {
        c = (c + count[l - 1]) << 1;
        next[l] = c;
    }
    for (int i = 0; i < n; i++) {
        if (!len[i])
            continue;
        unsigned v = (unsigned)next[len[i]]++, r = 0;
        for (int k = 0; k < len[i]; k++)
            r = (r << 1) | ((v >> k) & 1);
        code[i] = (uint16_t)r;
    }
}

static const uint16_t len_base[29] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27,
                                      31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195,
                                      227, 258};
static const uint8_t len_extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2,
                                      3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};

/* One dynamic block of tokens (a literal byte, or 256 + a match length at distance 1). */
static void deflate_block(bitw *b, const uint16_t *tok, size_t nt, bool last,
                          const uint8_t *len_sym)
{
    uint32_t freq[286] = {0};
    for (size_t k = 0; k < nt; k++)
        freq[tok[k] < 256 ? tok[k] : 257 + len_sym[tok[k] - 256]]++;
    freq[256] = 1;
    uint8_t ll[286 + 2];
    huff_lengths(freq, 286, 15, ll);
    int hlit = 286;
    while (hlit > 257 && !ll[hlit - 1])
        hlit--;
    ll[hlit] = 1, ll[hlit + 1] = 1; /* two distance codes of one bit: distance 1 is code 0 */
    uint32_t cf[19] = {0};
    for (int i = 0; i < hlit + 2; i++)
        cf[ll[i]]++;
    uint8_t cl[19];
    huff_lengths(cf, 19, 7, cl);
    uint16_t cc[19], lc[286];
    huff_codes(cl, 19, cc);
    huff_codes(ll, hlit, lc);
    static const uint8_t order[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2,
                                      14, 1, 15};
    int hclen = 19;
    while (hclen > 4 && !cl[order[hclen - 1]])
        hclen--;
    bits_put(b, last ? 1 : 0, 1);
    bits_put(b, 2, 2); /* dynamic Huffman */
    bits_put(b, (uint32_t)(hlit - 257), 5);
    bits_put(b, 1, 5); /* two distance codes */
    bits_put(b, (uint32_t)(hclen - 4), 4);
    for (int i = 0; i < hclen; i++)
        bits_put(b, cl[order[i]], 3);
    for (int i = 0; i < hlit + 2; i++)
        bits_put(b, cc[ll[i]], cl[ll[i]]);
    for (size_t k = 0; k < nt; k++) {
        unsigned t = tok[k];
        if (t < 256) { /* at most 15 bits: three fit before a drain */
            bits_add(b, lc[t], ll[t]);
            if (k + 2 < nt && tok[k + 1] < 256 && tok[k + 2] < 256) {
                bits_add(b, lc[tok[k + 1]], ll[tok[k + 1]]);
                bits_add(b, lc[tok[k + 2]], ll[tok[k + 2]]);
                k += 2;
            }
            bits_drain(b);
        } else { /* length code, extra bits, distance code 0 (distance 1): at most 21 bits */
            unsigned L = t - 256, s = len_sym[L];
            bits_add(b, lc[257 + s], ll[257 + s]);
            bits_add(b, L - len_base[s], len_extra[s]);
            bits_add(b, 0, 1);
            bits_drain(b);
        }
    }
    bits_put(b, lc[256], ll[256]);
}

/* The zlib stream of data (n bytes) into out, which holds at least 2 n + 1024 bytes;
 * returns its length. */
static size_t deflate_rle(const uint8_t *data, size_t n, uint8_t *out, uint16_t *tok,
                          size_t tok_cap)
{
    uint8_t len_sym[259];
    for (int s = 0, L = 3; L <= 258; L++) {
        while (s < 28 && L >= len_base[s + 1])
            s++;
        len_sym[L] = (uint8_t)s;
    }
    bitw b = {.p = out + 2};
    out[0] = 0x78, out[1] = 0x01;
    size_t i = 0;
    do {
        size_t nt = 0;
        while (i < n && nt < tok_cap) {
            uint8_t c = i > 0 ? data[i - 1] : (uint8_t)~data[0];
            if (i + 3 <= n && data[i] == c && data[i + 1] == c && data[i + 2] == c) {
                size_t run = 3, lim = n - i < 258 ? n - i : 258;
                uint64_t c8 = 0x0101010101010101ull * c, w;
                while (run + 8 <= lim && (memcpy(&w, data + i + run, 8), w == c8))
                    run += 8;
                while (run < lim && data[i + run] == c)
                    run++;
                tok[nt++] = (uint16_t)(256 + run);
                i += run;
                continue;
            }
            tok[nt++] = data[i++];
        }
        deflate_block(&b, tok, nt, i >= n, len_sym);
    } while (i < n);
    bits_flush(&b);
    uint32_t ad = (uint32_t)adler32(adler32(0, NULL, 0), data, (uInt)n);
    uint8_t *p = b.p;
    p[0] = (uint8_t)(ad >> 24), p[1] = (uint8_t)(ad >> 16), p[2] = (uint8_t)(ad >> 8), p[3] = (uint8_t)ad;
    return (size_t)(p + 4 - out);
}

static void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

/* Writes one chunk whose type and data are at p (4 + n bytes). */
static bool write_chunk(FILE *f, const uint8_t *p, size_t n)
{
    uint8_t len[4], crc[4];
    put_be32(len, (uint32_t)n);
    put_be32(crc, (uint32_t)crc32(crc32(0, NULL, 0), p, (uInt)(n + 4)));
    return fwrite(len, 1, 4, f) == 4 && fwrite(p, 1, n + 4, f) == n + 4 && fwrite(crc, 1, 4, f) == 4;
}

static render_status write_png_fast(const char *path, const char *tmp, const render_image *img,
                                    render_error *e)
{
    size_t w = (size_t)img->width, h = (size_t)img->height, row = 3 * w + 1, n = row * h;
    enum { TOK = 1 << 18 };
    uint8_t *filt = malloc(n);
    uint8_t *out = malloc(2 * n + 1024 + 8);
    uint16_t *tok = malloc(TOK * sizeof *tok);
    if (!filt || !out || !tok) {
        free(filt), free(out), free(tok);
        return image_fail(e, RENDER_NOMEM, path, "out of memory");
    }
    for (size_t y = 0; y < h; y++) { /* the Sub filter */
        const uint8_t *s = img->rgb + y * 3 * w;
        uint8_t *d = filt + y * row;
        d[0] = 1;
        memcpy(d + 1, s, 3);
        for (size_t x = 3; x < 3 * w; x++)
            d[1 + x] = (uint8_t)(s[x] - s[x - 3]);
    }
    memcpy(out, "IDAT", 4);
    size_t nz = deflate_rle(filt, n, out + 4, tok, TOK);
    uint8_t ihdr[4 + 13] = {'I', 'H', 'D', 'R'};
    put_be32(ihdr + 4, (uint32_t)w);
    put_be32(ihdr + 8, (uint32_t)h);
    ihdr[12] = 8, ihdr[13] = 2; /* 8-bit RGB, deflate, adaptive filters, no interlace */
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    FILE *f = fopen(tmp, "wb");
    bool ok = f && fwrite(sig, 1, 8, f) == 8 && write_chunk(f, ihdr, 13) &&
              write_chunk(f, out, nz) && write_chunk(f, (const uint8_t *)"IEND", 0);
    int err = errno;
    free(filt), free(out), free(tok);
    if (f && fclose(f) != 0 && ok)
        ok = false, err = errno;
    if (!ok) {
        remove(tmp);
        return image_fail(e, RENDER_IO, path, strerror(err));
    }
    if (rename(tmp, path) != 0) {
        remove(tmp);
        return image_fail(e, RENDER_IO, path, strerror(errno));
    }
    return RENDER_OK;
}

render_status image_write_png(const char *path, const render_image *img, int level,
                              render_error *e)
{
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    if (level <= 1) /* frames */
        return write_png_fast(path, tmp, img, e);
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return image_fail(e, RENDER_IO, path, strerror(errno));
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    png_bytep *rows = malloc((size_t)img->height * sizeof *rows);
    if (!png || !info || !rows) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        fclose(f);
        remove(tmp);
        return image_fail(e, RENDER_NOMEM, path, "out of memory");
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        fclose(f);
        remove(tmp);
        return image_fail(e, RENDER_PNG, path, "libpng failed to write the image");
    }
    png_init_io(png, f);
    png_set_compression_level(png, level < 0 ? 1 : level > 9 ? 9 : level);
    if (level <= 1) /* frames: run-length matches only, several times faster than level 1 */
        png_set_compression_strategy(png, Z_RLE);
    png_set_filter(png, 0, level <= 1 ? PNG_FILTER_SUB : PNG_ALL_FILTERS);
    png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height, 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    for (int r = 0; r < img->height; r++)
        rows[r] = img->rgb + (size_t)r * (size_t)img->width * 3;
    png_set_rows(png, info, rows);
    png_write_png(png, info, PNG_TRANSFORM_IDENTITY, NULL);
    png_destroy_write_struct(&png, &info);
    free(rows);
    if (fclose(f) != 0) {
        remove(tmp);
        return image_fail(e, RENDER_IO, path, strerror(errno));
    }
    if (rename(tmp, path) != 0) {
        remove(tmp);
        return image_fail(e, RENDER_IO, path, strerror(errno));
    }
    return RENDER_OK;
}

render_status image_read_png(const char *path, render_image *img, render_error *e)
{
    memset(img, 0, sizeof *img);
    png_image pi;
    memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&pi, path))
        return image_fail(e, RENDER_PNG, path, pi.message);
    pi.format = PNG_FORMAT_RGB;
    render_status st = render_image_alloc(img, (int)pi.width, (int)pi.height, e);
    if (st != RENDER_OK) {
        png_image_free(&pi);
        return st;
    }
    if (!png_image_finish_read(&pi, NULL, img->rgb, 0, NULL)) {
        render_image_free(img);
        return image_fail(e, RENDER_PNG, path, pi.message);
    }
    return RENDER_OK;
}

void image_compare(const render_image *a, const render_image *b, int tol, image_diff_stats *st,
                   render_image *diff)
{
    memset(st, 0, sizeof *st);
    st->same_size = a->width == b->width && a->height == b->height;
    if (diff)
        memset(diff, 0, sizeof *diff);
    if (!st->same_size) {
        st->max_diff = 255;
        st->differing = (long)a->width * a->height;
        st->frac = 1;
        return;
    }
    size_t n = (size_t)a->width * (size_t)a->height;
    if (diff && render_image_alloc(diff, a->width, a->height, NULL) != RENDER_OK)
        diff = NULL;
    for (size_t p = 0; p < n; p++) {
        int m = 0;
        for (int c = 0; c < 3; c++) {
            int d = abs((int)a->rgb[3 * p + c] - (int)b->rgb[3 * p + c]);
            if (d > m)
                m = d;
            if (diff) {
                int v = d > tol ? 64 + 4 * d : 0;
                diff->rgb[3 * p + c] = (uint8_t)(v > 255 ? 255 : v);
            }
        }
        if (m > st->max_diff)
            st->max_diff = m;
        st->differing += m > tol;
    }
    st->frac = n ? (double)st->differing / (double)n : 0;
}
