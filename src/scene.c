/* scene.c: reads a scene (YAML, base files, --set overrides) into a checked scene_t: the walk
 * of the tree against the schema, and the load (docs/scenes.md). */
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
 * Walking the tree against the schema. */

static bool valid_name(const char *t)
{
    if (!t[0] || t[0] == '.')
        return false;
    for (; *t; t++)
        if (!isalnum((unsigned char)*t) && *t != '.' && *t != '_' && *t != '-')
            return false;
    return true;
}

int scene_lower_eq(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b))
            return 0;
    return *a == *b;
}

static void list_words(const char *const *w, char *buf, size_t size)
{
    size_t n = 0;
    buf[0] = '\0';
    for (int i = 0; w[i] && n < size; i++)
        n += (size_t)snprintf(buf + n, size - n, "%s%s", i ? ", " : "", w[i]);
}

/* Parses a number; returns 0 on success, else the error code to report. */
static err_code to_double(const node *n, double *out)
{
    if (n->kind != N_SCALAR || n->quoted || n->len == 0 || strlen(n->text) != n->len)
        return ERR_SCENE_TYPE;
    for (const char *t = n->text; *t; t++)
        if (*t == 'x' || *t == 'X' || *t == '_' || isspace((unsigned char)*t))
            return ERR_SCENE_TYPE;
    char *end;
    errno = 0;
    double d = strtod(n->text, &end);
    if (end != n->text + n->len)
        return ERR_SCENE_TYPE;
    if (!isfinite(d) || errno == ERANGE)
        return ERR_SCENE_RANGE;
    *out = d;
    return ERR_OK;
}

static err_code bad_value(walk *w, const keydef *k, const node *n, err_code code, const char *expected)
{
    char buf[64];
    int line = n->kind == N_NULL ? n->key_line : n->line;
    if (n->kind == N_NULL)
        return err_set_at(w->e, ERR_SCENE_MISSING, n->file, line, k->path,
                          "no value given; expected %s", expected);
    if (code == ERR_SCENE_RANGE)
        return err_set_at(w->e, code, n->file, line, k->path,
                          "%s is not a finite number; expected %s", scene_describe(n, buf, sizeof buf),
                          expected);
    return err_set_at(w->e, code, n->file, line, k->path, "got %s; expected %s",
                      scene_describe(n, buf, sizeof buf), expected);
}

static err_code number_list(walk *w, const keydef *k, const node *n, double *out, int want,
                            int maxn, int *count, const char *expected)
{
    if (n->kind != N_SEQ || (want > 0 && n->count != want))
        return bad_value(w, k, n, ERR_SCENE_TYPE, expected);
    if (n->count > maxn)
        return err_set_at(w->e, ERR_SCENE_RANGE, n->file, n->line, k->path,
                          "%d values given; expected at most %d", n->count, maxn);
    int i = 0;
    for (const node *c = n->first; c; c = c->next, i++) {
        err_code rc = to_double(c, &out[i]);
        if (rc)
            return bad_value(w, k, c, rc, expected);
    }
    if (count)
        *count = i;
    return ERR_OK;
}

/* flaws: a list of {x, y, length, angle}; length required, the others 0 by default. */
static err_code set_flaws(walk *w, const keydef *k, const node *n)
{
    static const char *const fk[] = {"x", "y", "length", "angle"};
    const char *expected = "a list of flaws, each {x: m, y: m, length: m, angle: degrees}";
    if (n->kind == N_NULL) {
        w->s->n_flaws = 0;
        return ERR_OK;
    }
    if (n->kind != N_SEQ)
        return bad_value(w, k, n, ERR_SCENE_TYPE, expected);
    if (n->count > SCENE_MAX_FLAWS)
        return err_set_at(w->e, ERR_SCENE_RANGE, n->file, n->line, k->path,
                          "%d flaws given; expected at most %d", n->count, SCENE_MAX_FLAWS);
    scene_flaw f[SCENE_MAX_FLAWS];
    memset(f, 0, sizeof f);
    int i = 0;
    for (const node *c = n->first; c; c = c->next, i++) {
        char path[PATH_LEN], buf[64];
        snprintf(path, sizeof path, "flaws[%d]", i);
        if (c->kind != N_MAP)
            return err_set_at(w->e, ERR_SCENE_TYPE, c->file, c->line, path,
                              "got %s; expected a flaw {x: m, y: m, length: m, angle: degrees}",
                              scene_describe(c, buf, sizeof buf));
        bool have_len = false;
        for (const node *v = c->first; v; v = v->next) {
            snprintf(path, sizeof path, "flaws[%d].%.32s", i, v->key);
            int q = 0;
            while (q < 4 && strcmp(v->key, fk[q]))
                q++;
            if (q == 4)
                return err_set_at(w->e, ERR_SCENE_UNKNOWN_KEY, v->file, v->key_line, path,
                                  "unknown key of a flaw; expected x, y, length, angle");
            double d;
            err_code rc = to_double(v, &d);
            if (rc)
                return err_set_at(w->e, v->kind == N_NULL ? ERR_SCENE_MISSING : rc, v->file,
                                  v->kind == N_NULL ? v->key_line : v->line, path,
                                  "got %s; expected a finite number (%s)", scene_describe(v, buf, sizeof buf),
                                  q == 3 ? "degrees" : "m");
            double *dst[4] = {&f[i].x, &f[i].y, &f[i].length, &f[i].angle_deg};
            *dst[q] = d;
            have_len = have_len || q == 2;
        }
        if (!have_len) {
            snprintf(path, sizeof path, "flaws[%d].length", i);
            return err_set_at(w->e, ERR_SCENE_MISSING, c->file, c->line, path,
                              "required value missing; expected 'length: <m>' in the flaw");
        }
        w->flaw[i] = (loc){c->file, c->line};
    }
    memcpy(w->s->flaws, f, sizeof f);
    w->s->n_flaws = i;
    return ERR_OK;
}

static err_code set_value(walk *w, int ki, const node *n)
{
    const keydef *k = &scene_keys[ki];
    char *field = (char *)w->s + k->off;
    char words[160];
    err_code rc;
    w->key[ki] = (loc){n->file, n->kind == N_NULL ? n->key_line : n->line};

    switch (k->type) {
    case T_DOUBLE: {
        double d;
        if ((rc = to_double(n, &d)))
            return bad_value(w, k, n, rc, "a number");
        *(double *)field = d;
        return ERR_OK;
    }
    case T_INT: {
        double d;
        if ((rc = to_double(n, &d)))
            return bad_value(w, k, n, rc, "a whole number");
        if (d != floor(d) || d < INT_MIN || d > INT_MAX)
            return bad_value(w, k, n, ERR_SCENE_TYPE, "a whole number");
        *(int *)field = (int)d;
        return ERR_OK;
    }
    case T_U64: {
        const char *t = n->kind == N_SCALAR && !n->quoted ? n->text : "";
        bool digits = t[0] != '\0';
        for (const char *p = t; *p; p++)
            digits = digits && isdigit((unsigned char)*p);
        if (!digits)
            return bad_value(w, k, n, ERR_SCENE_TYPE, "a non-negative whole number");
        errno = 0;
        unsigned long long v = strtoull(t, NULL, 10);
        if (errno == ERANGE)
            return bad_value(w, k, n, ERR_SCENE_RANGE, "a whole number below 2^64");
        *(uint64_t *)field = (uint64_t)v;
        return ERR_OK;
    }
    case T_BOOL: {
        static const char *const yes[] = {"true", "yes", "on"}, *const no[] = {"false", "no", "off"};
        if (n->kind == N_SCALAR && !n->quoted)
            for (int i = 0; i < 3; i++) {
                if (scene_lower_eq(n->text, yes[i]) || scene_lower_eq(n->text, no[i])) {
                    *(bool *)field = scene_lower_eq(n->text, yes[i]);
                    return ERR_OK;
                }
            }
        return bad_value(w, k, n, ERR_SCENE_TYPE, "true or false");
    }
    case T_ENUM:
    case T_WORD: {
        list_words(k->words, words, sizeof words);
        if (n->kind != N_SCALAR)
            return bad_value(w, k, n, ERR_SCENE_TYPE, words);
        for (int i = 0; k->words[i]; i++)
            if (strcmp(n->text, k->words[i]) == 0) {
                if (k->type == T_ENUM)
                    *(int *)field = i;
                else
                    scene_set_str(field, k->size, k->words[i]);
                return ERR_OK;
            }
        char buf[64];
        return err_set_at(w->e, ERR_SCENE_CHOICE, n->file, n->line, k->path,
                          "%s is not an allowed word; expected one of: %s",
                          scene_describe(n, buf, sizeof buf), words);
    }
    case T_STRING:
        if (n->kind != N_SCALAR)
            return bad_value(w, k, n, ERR_SCENE_TYPE, "text");
        if (n->len >= k->size || strlen(n->text) != n->len)
            return err_set_at(w->e, ERR_SCENE_RANGE, n->file, n->line, k->path,
                              "text of %zu bytes; expected at most %zu bytes without NUL", n->len,
                              k->size - 1);
        if (k->off == OFF(name) && !valid_name(n->text))
            return err_set_at(w->e, ERR_SCENE_RANGE, n->file, n->line, k->path,
                              "'%s' cannot name an output folder; expected letters, digits, "
                              "'.', '_' or '-', not starting with '.'",
                              n->text);
        scene_set_str(field, k->size, n->text);
        return ERR_OK;
    case T_TIMES: {
        double t[SCENE_MAX_TIMES];
        int cnt = 0;
        if ((rc = number_list(w, k, n, t, 0, SCENE_MAX_TIMES, &cnt,
                              "a list of normalised times, e.g. [0.11, 0.26]")))
            return rc;
        memset(w->s->output.times, 0, sizeof w->s->output.times);
        memcpy(w->s->output.times, t, (size_t)cnt * sizeof t[0]);
        w->s->output.n_times = cnt;
        return ERR_OK;
    }
    case T_RANGE: {
        if (n->kind == N_SCALAR && (!strcmp(n->text, "auto") || !strcmp(n->text, "per_frame") ||
                                    !strcmp(n->text, "symlog"))) {
            scene_set_str(w->s->render.range, sizeof w->s->render.range, n->text);
            w->s->render.vmin = w->s->render.vmax = 0.0;
            return ERR_OK;
        }
        double v[2];
        if ((rc = number_list(w, k, n, v, 2, 2, NULL, "auto, per_frame, symlog or [vmin, vmax]")))
            return rc;
        scene_set_str(w->s->render.range, sizeof w->s->render.range, "fixed");
        w->s->render.vmin = v[0];
        w->s->render.vmax = v[1];
        return ERR_OK;
    }
    case T_FLAWS:
        return set_flaws(w, k, n);
    case T_WINDOW: {
        double v[4];
        if ((rc = number_list(w, k, n, v, 4, 4, NULL, "[x0, y0, x1, y1] in m from the plate centre")))
            return rc;
        memcpy(w->s->render.window, v, sizeof v);
        w->s->render.window_on = true;
        return ERR_OK;
    }
    }
    return ERR_INTERNAL;
}

/* Case-insensitive edit distance, for "did you mean". */
static int distance(const char *a, const char *b)
{
    int la = (int)strlen(a), lb = (int)strlen(b);
    if (la >= PATH_LEN || lb >= PATH_LEN)
        return INT_MAX;
    int row[PATH_LEN + 1];
    for (int j = 0; j <= lb; j++)
        row[j] = j;
    for (int i = 1; i <= la; i++) {
        int diag = row[0];
        row[0] = i;
        for (int j = 1; j <= lb; j++) {
            int up = row[j];
            int cost = tolower((unsigned char)a[i - 1]) != tolower((unsigned char)b[j - 1]);
            int best = diag + cost;
            if (up + 1 < best)
                best = up + 1;
            if (row[j - 1] + 1 < best)
                best = row[j - 1] + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[lb];
}

/* Words people write for the one-letter keys, which spelling distance cannot find. */
static const char *const synonyms[][2] = {
    {"young", "material.E"},   {"modulus", "material.E"}, {"poisson", "material.nu"},
    {"density", "material.rho"}, {"spacing", "lattice.a"}, {"speed", "impact.udot_r"},
    {"velocity", "impact.udot_r"}, {"exponent", "prestress.m"},
};

err_code scene_unknown_key(walk *w, const node *n, const char *path, const char *prefix)
{
    const char *best = NULL;
    int bd = INT_MAX;
    for (int i = 0; i < scene_nkeys + scene_nsecs; i++) {
        const char *cand = i < scene_nkeys ? scene_keys[i].path : scene_sections[i - scene_nkeys].path;
        int d = distance(path, cand);
        if (d < bd)
            bd = d, best = cand;
    }
    const char *last = strrchr(path, '.');
    last = last ? last + 1 : path;
    for (size_t i = 0; i < sizeof synonyms / sizeof synonyms[0]; i++) {
        char low[PATH_LEN];
        size_t j = 0;
        for (; last[j] && j + 1 < sizeof low; j++)
            low[j] = (char)tolower((unsigned char)last[j]);
        low[j] = '\0';
        if (strstr(low, synonyms[i][0]))
            best = synonyms[i][1];
    }
    /* The section's own keys, so the message alone is enough to fix the file. */
    char list[512];
    size_t len = 0, plen = strlen(prefix);
    list[0] = '\0';
    for (int i = 0; i < scene_nkeys + scene_nsecs && len < sizeof list; i++) {
        const char *cand = i < scene_nkeys ? scene_keys[i].path : scene_sections[i - scene_nkeys].path;
        char up[PATH_LEN];
        scene_parent_of(cand, up, sizeof up);
        if (strcmp(up, prefix) == 0)
            len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", len ? ", " : "",
                                    cand + (plen ? plen + 1 : 0));
    }
    return err_set_at(w->e, ERR_SCENE_UNKNOWN_KEY, n->file, n->key_line, path,
                      "unknown key; did you mean '%s'? Keys %s%s%s: %s", best,
                      plen ? "of '" : "at the top level", prefix, plen ? "'" : "", list);
}

static err_code walk_map(walk *w, const node *m, const char *prefix);

static err_code walk_section(walk *w, int si, const node *v, const char *path)
{
    const secdef *sd = &scene_sections[si];
    bool *on = sd->on_off >= 0 ? (bool *)((char *)w->s + sd->on_off) : NULL;
    w->sec[si] = (loc){v->file, v->key_line};
    if (v->kind == N_MAP || v->kind == N_NULL) {
        if (on)
            *on = true;
        return v->kind == N_MAP ? walk_map(w, v, path) : ERR_OK;
    }
    if (on && v->kind == N_SCALAR && !v->quoted) {
        /* The same words as a boolean key takes. */
        if (scene_lower_eq(v->text, "false") || scene_lower_eq(v->text, "off") || scene_lower_eq(v->text, "no")) {
            *on = false;
            return ERR_OK;
        }
        if (scene_lower_eq(v->text, "true") || scene_lower_eq(v->text, "on") || scene_lower_eq(v->text, "yes")) {
            *on = true;
            return ERR_OK;
        }
    }
    char buf[64];
    return err_set_at(w->e, ERR_SCENE_STRUCTURE, v->file, v->line, path,
                      "'%s' is a section but holds %s; expected a mapping of its keys "
                      "(or nothing, for its defaults%s)",
                      path, scene_describe(v, buf, sizeof buf), on ? "; false switches it off" : "");
}

static err_code walk_map(walk *w, const node *m, const char *prefix)
{
    for (const node *c = m->first; c; c = c->next) {
        char path[PATH_LEN];
        scene_join_path(path, sizeof path, prefix, c->key);
        if (strchr(c->key, '.')) /* 'render.width:' would set a key of a section left off */
            return err_set_at(w->e, ERR_SCENE_STRUCTURE, c->file, c->key_line, path,
                              "'%s' holds a dot; in a scene file each level is a key of its own: "
                              "expected '%.*s:' and under it, indented, '%s:' (dotted keys are for --set)",
                              c->key, (int)(strchr(c->key, '.') - c->key), c->key, strchr(c->key, '.') + 1);
        err_code rc;
        int si = scene_find_section(path), ki = scene_find_key(path);
        if (si >= 0)
            rc = walk_section(w, si, c, path);
        else if (ki >= 0)
            rc = set_value(w, ki, c);
        else
            rc = scene_unknown_key(w, c, path, prefix);
        if (rc)
            return rc;
    }
    return ERR_OK;
}

/* Each boundary edge is a grip (ux, uy given) or a traction (tx, ty given), not both. */
static err_code edge_kinds(const walk *w, scene_t *s, err_t *e)
{
    static const char *const side[] = {"top", "bottom", "left", "right"};
    for (int q = 0; q < 4; q++) {
        scene_edge *g = &s->boundary.edge[q];
        char k[4][48];
        bool has[4];
        static const char *const comp[] = {"ux", "uy", "tx", "ty"};
        for (int c = 0; c < 4; c++) {
            snprintf(k[c], sizeof k[c], "boundary.%s.%s", side[q], comp[c]);
            has[c] = w->key[scene_find_key(k[c])].file != NULL;
        }
        g->has_ux = has[0], g->has_uy = has[1];
        g->kind = has[0] || has[1] ? EDGE_GRIP : has[2] || has[3] ? EDGE_TRACTION : EDGE_FREE;
        if ((has[0] || has[1]) && (has[2] || has[3]))
            return scene_fail(w, s, e, ERR_SCENE_INCONSISTENT, has[2] ? k[2] : k[3],
                        "boundary.%s gives both a displacement (%s) and a traction (%s); expected "
                        "either a grip {ux, uy} or a traction {tx, ty}",
                        side[q], has[0] ? "ux" : "uy", has[2] ? "tx" : "ty");
    }
    return ERR_OK;
}

toughness_t scene_toughness(const scene_t *s, const material_props *mp)
{
    double v = s->fracture.input == TOUGH_G_C   ? s->fracture.G_c
               : s->fracture.input == TOUGH_K_IC ? s->fracture.K_Ic
                                                 : s->fracture.eps_b;
    return toughness_resolve(s->fracture.input, v, mp, s->lattice.a);
}

/* eps_b at lattice.a from the G_c or K_Ic the scene gave (toughness.h). */
static err_code derive_threshold(const walk *w, scene_t *s, err_t *e)
{
    material_props mp;
    err_t me = {0};
    if (material_derive(&s->material, &mp, &me))
        return err_set(e, me.code, "%s", me.msg); /* validate has already accepted it */
    toughness_t t = scene_toughness(s, &mp);
    double v = s->fracture.input == TOUGH_G_C ? s->fracture.G_c : s->fracture.K_Ic;
    const char *key = scene_alt_keys[s->fracture.input];
    if (!(t.eps_b > 0 && t.eps_b < 1))
        return scene_fail(w, s, e, ERR_SCENE_RANGE, key,
                    "%s = %g gives a breaking strain of %g at lattice.a = %g m; expected a value "
                    "that gives a strain in (0, 1)",
                    key, v, t.eps_b, s->lattice.a);
    s->fracture.eps_b = t.eps_b;
    return ERR_OK;
}

static void default_name(scene_t *s)
{
    const char *base = strrchr(s->path, '/');
    base = base ? base + 1 : s->path;
    char buf[sizeof s->name];
    size_t n = strlen(base) < sizeof buf - 1 ? strlen(base) : sizeof buf - 1;
    memcpy(buf, base, n);
    buf[n] = '\0';
    char *ext = strrchr(buf, '.');
    if (ext && ext != buf)
        *ext = '\0';
    for (char *p = buf; *p; p++)
        if (!isalnum((unsigned char)*p) && *p != '.' && *p != '_' && *p != '-')
            *p = '_';
    if (!buf[0] || buf[0] == '.')
        buf[0] = '_';
    scene_set_str(s->name, sizeof s->name, buf[0] ? buf : "scene");
}

static err_code load_core(scene_t *s, loader *L, const char *text, size_t len, const char *name,
                          const char *const *sets, int nsets, err_t *e)
{
    chain ch = {.n = 0};
    char *real = scene_aalloc(&L->A, PATH_MAX);
    if (!real)
        return scene_nomem(L);
    if (!realpath(name, real))
        snprintf(real, PATH_MAX, "%s", name);
    ch.real[ch.n++] = real;

    node *root;
    err_code rc = scene_load_tree(L, text, len, name, &ch, &root);
    for (int i = 0; !rc && i < nsets; i++)
        rc = sets[i] ? scene_apply_set(L, root, sets[i], i + 1)
                     : err_set_at(e, ERR_SCENE_SET, "--set", i + 1, "", "empty override");
    if (rc)
        return rc;

    walk w;
    memset(&w, 0, sizeof w);
    scene_t *tmp = malloc(sizeof *tmp);
    if (!tmp)
        return scene_nomem(L);
    scene_defaults(tmp);
    scene_set_str(tmp->path, sizeof tmp->path, name);
    w.s = tmp;
    w.e = e;
    w.top = name;
    rc = walk_map(&w, root, "");

    /* Required values, in schema order, pointing at their section when it is in the file. */
    /* The threshold: the one of eps_b, G_c, K_Ic that is left after bases and overrides
     * (each replaces the others, alt_replace). */
    static const tough_input alt_kind[] = {TOUGH_EPS_B, TOUGH_G_C, TOUGH_K_IC};
    bool alt_given = false;
    for (int q = 0; q < 3; q++)
        if (w.key[scene_find_key(scene_alt_keys[q])].file) {
            tmp->fracture.input = alt_kind[q];
            alt_given = true;
        }
    for (int i = 0; !rc && i < scene_nkeys; i++) {
        char up[PATH_LEN];
        scene_parent_of(scene_keys[i].path, up, sizeof up);
        if ((scene_keys[i].flags & F_ALT) && alt_given)
            continue;
        if ((scene_keys[i].flags & F_ALT) && !w.key[i].file && scene_section_on(tmp, scene_find_section(up)))
            rc = scene_fail(&w, tmp, e, ERR_SCENE_MISSING, scene_keys[i].path,
                      "required value missing; expected one of 'eps_b: <strain>', "
                      "'G_c: <J/m^2>' or 'K_Ic: <Pa sqrt(m)>' in section '%s'", up);
        else if ((scene_keys[i].flags & F_REQ) && !w.key[i].file && scene_section_on(tmp, scene_find_section(up)))
            rc = scene_fail(&w, tmp, e, ERR_SCENE_MISSING, scene_keys[i].path,
                      "required value missing; expected '%s: <value>' (%s) in section '%s'",
                      strrchr(scene_keys[i].path, '.') + 1, scene_unit_of(&scene_keys[i])[0] ? scene_unit_of(&scene_keys[i]) : "",
                      up);
    }
    if (!rc) {
        if (!w.key[scene_find_key("scene.name")].file)
            default_name(tmp);
        if (tmp->prestress.width == 0.0)
            tmp->prestress.width = tmp->plate.size / 20;
        if (!strcmp(tmp->render.colormap, "auto")) {
            /* Signed stress fields read best on a diverging map, magnitudes on a sequential one. */
            const char *f = tmp->render.field;
            scene_set_str(tmp->render.colormap, sizeof tmp->render.colormap,
                    !strcmp(f, "sigma_max") || !strcmp(f, "sigma_min") ? "coolwarm"
                    : !strcmp(f, "fragment")                           ? "viridis"
                                                                       : "inferno");
        }
        rc = edge_kinds(&w, tmp, e);
        if (!rc)
            rc = scene_validate_walk(&w, tmp, e);
        if (!rc && tmp->fracture.on && tmp->fracture.input != TOUGH_EPS_B)
            rc = derive_threshold(&w, tmp, e);
        if (!rc && tmp->fracture.on) {
            /* EPS_B_TOO_LOW is found after the static stage: it names the line then. */
            static const char *const input_key[] = {"fracture.eps_b", "fracture.G_c", "fracture.K_Ic"};
            loc l = scene_where(&w, tmp, input_key[tmp->fracture.input]);
            scene_set_str(tmp->threshold_at.file, sizeof tmp->threshold_at.file, l.file ? l.file : tmp->path);
            tmp->threshold_at.line = l.line;
        }
    }
    if (!rc)
        memcpy(s, tmp, sizeof *s); /* padding too: equal scenes compare equal with memcmp */
    free(tmp);
    return rc;
}

double scene_plate_height(const scene_t *s)
{
    return s->plate.shape == PLATE_RECTANGLE ? s->plate.height : s->plate.size;
}

bool scene_window_hits_plate(const scene_t *s, const double w[4])
{
    double R = s->plate.size / 2, Ry = scene_plate_height(s) / 2;
    if (s->plate.shape == PLATE_DISK) { /* the window's point nearest the centre */
        double nx = fmin(fmax(0.0, w[0]), w[2]), ny = fmin(fmax(0.0, w[1]), w[3]);
        return nx * nx + ny * ny < R * R;
    }
    return w[0] < R && w[2] > -R && w[1] < Ry && w[3] > -Ry;
}

bool scene_equal(const scene_t *a, const scene_t *b)
{
    return memcmp(a, b, offsetof(scene_t, threshold_at)) == 0;
}

err_code scene_load_text(scene_t *s, const char *text, size_t len, const char *name,
                         const char *const *sets, int nsets, err_t *e)
{
    err_t local;
    if (!e)
        e = &local;
    loader L = {.e = e};
    if (!name)
        name = "<text>";
    err_code rc = load_core(s, &L, text, len, name, sets, nsets, e);
    scene_afree(&L.A);
    if (!rc)
        e->code = ERR_OK;
    return rc;
}

err_code scene_load(scene_t *s, const char *path, const char *const *sets, int nsets, err_t *e)
{
    err_t local;
    if (!e)
        e = &local;
    loader L = {.e = e};
    char *text;
    size_t len;
    int en = 0;
    err_code rc = scene_read_text(&L, path, &text, &len, &en);
    if (rc == ERR_NOMEM)
        rc = scene_nomem(&L);
    else if (rc)
        rc = err_set_at(e, ERR_SCENE_IO, path, 0, "",
                        "cannot read the scene (%s); expected a YAML file under %d bytes",
                        en == EINVAL ? "not a regular file" : strerror(en), MAX_FILE_BYTES);
    else
        rc = load_core(s, &L, text, len, path, sets, nsets, e);
    scene_afree(&L.A);
    if (!rc)
        e->code = ERR_OK;
    return rc;
}

