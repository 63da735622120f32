/* scene_write.c: a scene as YAML, every default filled in, that loads back to the same
 * scene_t (scene.yaml of every run, rupert check). */
#include "scene_impl.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml.h>
#include "derive.h"
#include "lattice.h" /* LATTICE_BYTES_PER_NODE */

/* ---------------------------------------------------------------------------------------
 * Writing. */

/* Shortest text that reads back to the same double. */
static void fmt_double(char *buf, size_t size, double v)
{
    for (int prec = 6; prec <= 17; prec++) {
        snprintf(buf, size, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    /* A bare integer reads as a number either way; keep it short. */
}

static void write_quoted(FILE *f, const char *t)
{
    fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)t; *p; p++) {
        if (*p == '"' || *p == '\\')
            fprintf(f, "\\%c", *p);
        else if (*p == '\n')
            fputs("\\n", f);
        else if (*p == '\t')
            fputs("\\t", f);
        else if (*p < 0x20 || *p == 0x7f)
            fprintf(f, "\\x%02x", *p);
        else
            fputc(*p, f);
    }
    fputc('"', f);
}

void scene_write_value(FILE *f, const scene_t *s, const keydef *k)
{
    const char *p = (const char *)s + k->off;
    char b[40];
    switch (k->type) {
    case T_DOUBLE: fmt_double(b, sizeof b, *(const double *)p); fputs(b, f); break;
    case T_INT: fprintf(f, "%d", *(const int *)p); break;
    case T_U64: fprintf(f, "%llu", (unsigned long long)*(const uint64_t *)p); break;
    case T_BOOL: fputs(*(const bool *)p ? "true" : "false", f); break;
    case T_ENUM: fputs(scene_word_of(k->words, *(const int *)p), f); break;
    case T_WORD: fputs(p, f); break;
    case T_STRING: write_quoted(f, p); break;
    case T_TIMES:
        fputc('[', f);
        for (int i = 0; i < s->output.n_times; i++) {
            fmt_double(b, sizeof b, s->output.times[i]);
            fprintf(f, "%s%s", i ? ", " : "", b);
        }
        fputc(']', f);
        break;
    case T_RANGE:
        if (strcmp(s->render.range, "fixed")) {
            fputs(s->render.range, f);
        } else {
            fmt_double(b, sizeof b, s->render.vmin);
            fprintf(f, "[%s, ", b);
            fmt_double(b, sizeof b, s->render.vmax);
            fprintf(f, "%s]", b);
        }
        break;
    case T_FLAWS:
        fputc('[', f);
        for (int i = 0; i < s->n_flaws; i++) {
            const scene_flaw *q = &s->flaws[i];
            fprintf(f, "%s{x: ", i ? ", " : "");
            fmt_double(b, sizeof b, q->x);
            fprintf(f, "%s, y: ", b);
            fmt_double(b, sizeof b, q->y);
            fprintf(f, "%s, length: ", b);
            fmt_double(b, sizeof b, q->length);
            fprintf(f, "%s, angle: ", b);
            fmt_double(b, sizeof b, q->angle_deg);
            fprintf(f, "%s}", b);
        }
        fputc(']', f);
        break;
    case T_WINDOW:
        fputc('[', f);
        for (int i = 0; i < 4; i++) {
            fmt_double(b, sizeof b, s->render.window[i]);
            fprintf(f, "%s%s", i ? ", " : "", b);
        }
        fputc(']', f);
        break;
    }
}

/* False for a boundary edge's component that the scene did not give (a free edge, a grip's
 * free component, a grip's tx/ty or a traction's ux/uy): writing it would make it given. */
static bool edge_key_given(const scene_t *s, size_t off)
{
    for (int q = 0; q < 4; q++) {
        const scene_edge *g = &s->boundary.edge[q];
        if (off == OFF(boundary.edge[q].ux))
            return g->kind == EDGE_GRIP && g->has_ux;
        if (off == OFF(boundary.edge[q].uy))
            return g->kind == EDGE_GRIP && g->has_uy;
        if (off == OFF(boundary.edge[q].tx) || off == OFF(boundary.edge[q].ty))
            return g->kind == EDGE_TRACTION;
    }
    return true;
}

static void write_section(FILE *f, const scene_t *s, const char *prefix, int indent)
{
    size_t plen = strlen(prefix);
    for (int i = 0; i < scene_nkeys; i++) {
        char up[PATH_LEN];
        scene_parent_of(scene_keys[i].path, up, sizeof up);
        if (strcmp(up, prefix) != 0)
            continue;
        if ((scene_keys[i].flags & F_ALT) && strcmp(scene_keys[i].path, scene_alt_keys[s->fracture.input])) {
            /* Only the key given is written, so the text reads back as the same scene. */
            if (scene_keys[i].off == OFF(fracture.eps_b))
                fprintf(f, "%*s# eps_b: %.6g at lattice.a, from %s\n", indent, "", s->fracture.eps_b,
                        scene_alt_keys[s->fracture.input]);
            continue;
        }
        if (scene_keys[i].type == T_FLAWS && s->n_flaws == 0)
            continue; /* no flaws: nothing to say, and older scenes read the same */
        if (!edge_key_given(s, scene_keys[i].off))
            continue; /* a grip's or traction's component not given: it reads back free */
        if (scene_keys[i].type == T_WINDOW && !s->render.window_on) {
            fprintf(f, "%*s# %s: not set (the whole plate)\n", indent, "", scene_keys[i].path + plen + 1);
            continue;
        }
        fprintf(f, "%*s%s: ", indent, "", scene_keys[i].path + (plen ? plen + 1 : 0));
        scene_write_value(f, s, &scene_keys[i]);
        fputc('\n', f);
    }
    for (int i = 0; i < scene_nsecs; i++) {
        char up[PATH_LEN];
        scene_parent_of(scene_sections[i].path, up, sizeof up);
        if (strcmp(up, prefix) != 0)
            continue;
        const char *name = scene_sections[i].path + (plen ? plen + 1 : 0);
        if (!scene_section_on(s, i)) {
            fprintf(f, "%*s# %s: absent, so off\n", indent, "", name);
            continue;
        }
        fprintf(f, "%*s%s:\n", indent, "", name);
        write_section(f, s, scene_sections[i].path, indent + 2);
    }
}

void scene_write_yaml(const scene_t *s, void *file)
{
    FILE *f = file;
    /* The path goes into a comment: a control character in it must not end the comment. */
    fputs("# resolved scene from ", f);
    for (const char *p = s->path; *p; p++)
        fputc((unsigned char)*p < 0x20 || *p == 0x7f ? '?' : *p, f);
    fputs(": every default filled in\n", f);
    write_section(f, s, "", 0);
}

char *scene_yaml_text(const scene_t *s)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f)
        return NULL;
    scene_write_yaml(s, f);
    fclose(f);
    return buf;
}

