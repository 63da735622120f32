/* scene.c: reads a scene (YAML, base files, --set overrides) into a checked scene_t. */
#include "scene.h"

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

/* Bounds that keep a hostile or mistaken file from costing more than it is worth. */
#define MAX_DEPTH 16          /* nesting of YAML collections */
#define MAX_BASE_DEPTH 16     /* chain of base files */
#define MAX_FILE_BYTES (1 << 20)
#define ARENA_LIMIT (64u << 20)
#define PATH_LEN 192          /* longest dotted key path we look at */

/* Enumerations are written through an int: the walk is table-driven. */
_Static_assert(sizeof(plate_shape) == sizeof(int), "enum size");
_Static_assert(sizeof(profile_kind) == sizeof(int), "enum size");
_Static_assert(sizeof(plane_t) == sizeof(int), "enum size");

/* ---------------------------------------------------------------------------------------
 * Arena: every node and string of one load lives here and is freed at once, so that no
 * error path can leak. */

typedef struct achunk {
    struct achunk *next;
    max_align_t data[];
} achunk;

typedef struct arena {
    achunk *head;
    size_t bytes;
} arena;

static void *aalloc(arena *A, size_t n)
{
    if (n > ARENA_LIMIT || A->bytes + n > ARENA_LIMIT)
        return NULL;
    achunk *c = calloc(1, sizeof *c + n);
    if (!c)
        return NULL;
    c->next = A->head;
    A->head = c;
    A->bytes += n;
    return c->data;
}

static char *astrndup(arena *A, const char *s, size_t n)
{
    char *d = aalloc(A, n + 1);
    if (d) {
        memcpy(d, s, n);
        d[n] = '\0';
    }
    return d;
}

static void afree(arena *A)
{
    while (A->head) {
        achunk *c = A->head;
        A->head = c->next;
        free(c);
    }
    A->bytes = 0;
}

/* ---------------------------------------------------------------------------------------
 * The document tree: what libyaml saw, with the file and line of every node. */

typedef enum { N_NULL, N_SCALAR, N_SEQ, N_MAP } nkind;

typedef struct node {
    nkind kind;
    bool quoted;      /* scalar written in quotes or as a block: a string, never a number */
    int line;         /* 1-based line of the value */
    const char *file; /* file it came from, or "--set" */
    char *text;       /* scalar text (NUL-terminated, len bytes) */
    size_t len;
    char *key;        /* key when the node is a mapping value */
    int key_line;
    struct node *first, *last, *next; /* children of a sequence or mapping */
    int count;
} node;

typedef struct loader {
    arena A;
    err_t *e;
    size_t nodes;
} loader;

static err_code nomem(loader *L) { return err_set(L->e, ERR_NOMEM, "out of memory reading the scene"); }

static node *new_node(loader *L, nkind kind, const char *file, int line)
{
    if (++L->nodes > 200000)
        return NULL;
    node *n = aalloc(&L->A, sizeof *n);
    if (n) {
        n->kind = kind;
        n->file = file;
        n->line = line;
        n->key_line = line;
    }
    return n;
}

static void append(node *parent, node *child)
{
    child->next = NULL;
    if (parent->last)
        parent->last->next = child;
    else
        parent->first = child;
    parent->last = child;
    parent->count++;
}

static node *child(const node *map, const char *key)
{
    if (!map || map->kind != N_MAP)
        return NULL;
    for (node *c = map->first; c; c = c->next)
        if (strcmp(c->key, key) == 0)
            return c;
    return NULL;
}

/* Replaces old (a child of map) by repl, keeping its place and key. */
static void replace_child(node *map, node *old, node *repl)
{
    node *prev = NULL;
    for (node *c = map->first; c; prev = c, c = c->next)
        if (c == old) {
            repl->key = old->key;
            repl->key_line = old->key_line;
            repl->next = old->next;
            if (prev)
                prev->next = repl;
            else
                map->first = repl;
            if (map->last == old)
                map->last = repl;
            return;
        }
}

static void remove_child(node *map, node *old)
{
    node *prev = NULL;
    for (node *c = map->first; c; prev = c, c = c->next)
        if (c == old) {
            if (prev)
                prev->next = c->next;
            else
                map->first = c->next;
            if (map->last == c)
                map->last = prev;
            map->count--;
            return;
        }
}

/* A short description of what a value is, for "got ..." in messages. */
static const char *describe(const node *n, char *buf, size_t size)
{
    switch (n->kind) {
    case N_NULL: return "nothing";
    case N_SEQ: return "a list";
    case N_MAP: return "a mapping";
    default: break;
    }
    if (n->len > 40)
        snprintf(buf, size, "'%.37s...'", n->text);
    else
        snprintf(buf, size, "'%s'", n->text);
    return buf;
}

/* ---------------------------------------------------------------------------------------
 * YAML events to tree. */

typedef struct pctx {
    loader *L;
    yaml_parser_t *p;
    const char *file;
} pctx;

static err_code syntax_error(pctx *c)
{
    yaml_parser_t *p = c->p;
    if (p->error == YAML_MEMORY_ERROR)
        return nomem(c->L);
    int line = (int)p->problem_mark.line + 1;
    return err_set_at(c->L->e, ERR_SCENE_SYNTAX, c->file, line, "",
                      "YAML syntax error: %s%s%s; expected well-formed YAML "
                      "(indentation with spaces, 'key: value', lists as [a, b] or '- a')",
                      p->problem ? p->problem : "unreadable input", p->context ? ", " : "",
                      p->context ? p->context : "");
}

static err_code next_event(pctx *c, yaml_event_t *ev)
{
    if (!yaml_parser_parse(c->p, ev))
        return syntax_error(c);
    return ERR_OK;
}

static bool is_null_word(const char *t, size_t n)
{
    return n == 0 || (n == 1 && t[0] == '~') || (n == 4 && (!memcmp(t, "null", 4) ||
                                                            !memcmp(t, "Null", 4) ||
                                                            !memcmp(t, "NULL", 4)));
}

static void join_path(char *out, size_t size, const char *prefix, const char *key)
{
    if (prefix && prefix[0])
        snprintf(out, size, "%s.%s", prefix, key);
    else
        snprintf(out, size, "%s", key);
}

/* Consumes ev (already read) and everything nested in it. */
static err_code parse_node(pctx *c, yaml_event_t *ev, int depth, const char *path, node **out)
{
    loader *L = c->L;
    int line = (int)ev->start_mark.line + 1;
    err_code rc = ERR_OK;
    node *n = NULL;

    if (depth > MAX_DEPTH) {
        yaml_event_delete(ev);
        return err_set_at(L->e, ERR_SCENE_STRUCTURE, c->file, line, path,
                          "nesting deeper than %d levels; expected a scene's flat sections",
                          MAX_DEPTH);
    }
    /* Tags: the core schema's own are honoured (!!str makes a string of 0.02), any other
     * would be silently ignored, so it is refused. */
    const char *tag = ev->type == YAML_SCALAR_EVENT           ? (const char *)ev->data.scalar.tag
                      : ev->type == YAML_SEQUENCE_START_EVENT ? (const char *)ev->data.sequence_start.tag
                      : ev->type == YAML_MAPPING_START_EVENT  ? (const char *)ev->data.mapping_start.tag
                                                              : NULL;
    static const char *const core_tags[] = {"tag:yaml.org,2002:str", "tag:yaml.org,2002:int",
                                            "tag:yaml.org,2002:float", "tag:yaml.org,2002:bool",
                                            "tag:yaml.org,2002:null", "tag:yaml.org,2002:seq",
                                            "tag:yaml.org,2002:map", NULL};
    bool tag_ok = !tag || !strcmp(tag, "!");
    for (int k = 0; !tag_ok && core_tags[k]; k++)
        tag_ok = !strcmp(tag, core_tags[k]);
    if (!tag_ok) {
        char t[64];
        snprintf(t, sizeof t, "%s", tag);
        yaml_event_delete(ev);
        return err_set_at(L->e, ERR_SCENE_TYPE, c->file, line, path,
                          "unknown tag '%s'; expected no tag, or one of YAML's core tags (!!str, !!int, "
                          "!!float, !!bool, !!null)", t);
    }
    bool str_tag = tag && !strcmp(tag, "tag:yaml.org,2002:str");
    switch (ev->type) {
    case YAML_SCALAR_EVENT: {
        const char *t = (const char *)ev->data.scalar.value;
        size_t len = ev->data.scalar.length;
        bool plain = ev->data.scalar.style == YAML_PLAIN_SCALAR_STYLE && !str_tag;
        n = new_node(L, plain && is_null_word(t, len) ? N_NULL : N_SCALAR, c->file, line);
        if (n && n->kind == N_SCALAR) {
            n->text = astrndup(&L->A, t, len);
            n->len = len;
            n->quoted = !plain;
            if (!n->text)
                n = NULL;
        }
        yaml_event_delete(ev);
        if (!n)
            return nomem(L);
        break;
    }
    case YAML_SEQUENCE_START_EVENT:
        yaml_event_delete(ev);
        if (!(n = new_node(L, N_SEQ, c->file, line)))
            return nomem(L);
        for (;;) {
            yaml_event_t ch;
            if ((rc = next_event(c, &ch)))
                return rc;
            if (ch.type == YAML_SEQUENCE_END_EVENT) {
                yaml_event_delete(&ch);
                break;
            }
            node *k;
            if ((rc = parse_node(c, &ch, depth + 1, path, &k)))
                return rc;
            append(n, k);
        }
        break;
    case YAML_MAPPING_START_EVENT:
        yaml_event_delete(ev);
        if (!(n = new_node(L, N_MAP, c->file, line)))
            return nomem(L);
        for (;;) {
            yaml_event_t kev, vev;
            if ((rc = next_event(c, &kev)))
                return rc;
            if (kev.type == YAML_MAPPING_END_EVENT) {
                yaml_event_delete(&kev);
                break;
            }
            int kline = (int)kev.start_mark.line + 1;
            if (kev.type != YAML_SCALAR_EVENT) {
                bool alias = kev.type == YAML_ALIAS_EVENT;
                yaml_event_delete(&kev);
                return err_set_at(L->e, alias ? ERR_SCENE_SYNTAX : ERR_SCENE_STRUCTURE, c->file,
                                  kline, path, "a key must be a plain word; expected 'key: value'");
            }
            char *key = astrndup(&L->A, (const char *)kev.data.scalar.value,
                                 kev.data.scalar.length);
            yaml_event_delete(&kev);
            if (!key)
                return nomem(L);
            char sub[PATH_LEN];
            join_path(sub, sizeof sub, path, key);
            if ((rc = next_event(c, &vev)))
                return rc;
            node *v;
            if ((rc = parse_node(c, &vev, depth + 1, sub, &v)))
                return rc;
            const node *dup = child(n, key);
            if (dup)
                return err_set_at(L->e, ERR_SCENE_DUPLICATE_KEY, c->file, kline, sub,
                                  "key given twice (first on line %d); expected each key once",
                                  dup->key_line);
            v->key = key;
            v->key_line = kline;
            append(n, v);
        }
        break;
    case YAML_ALIAS_EVENT:
        yaml_event_delete(ev);
        return err_set_at(L->e, ERR_SCENE_SYNTAX, c->file, line, path,
                          "YAML aliases (*name) are not supported; expected the value written out");
    default:
        yaml_event_delete(ev);
        return err_set_at(L->e, ERR_SCENE_SYNTAX, c->file, line, path, "unexpected YAML event");
    }
    *out = n;
    return ERR_OK;
}

/* One YAML document to a tree; an empty document is a null root. */
static err_code parse_doc(loader *L, const char *text, size_t len, const char *file, node **root)
{
    yaml_parser_t p;
    yaml_event_t ev;
    err_code rc;
    if (!yaml_parser_initialize(&p))
        return nomem(L);
    yaml_parser_set_input_string(&p, (const unsigned char *)text, len);
    pctx c = {L, &p, file};
    *root = NULL;
    if ((rc = next_event(&c, &ev)))
        goto done;
    yaml_event_delete(&ev); /* stream start */
    if ((rc = next_event(&c, &ev)))
        goto done;
    if (ev.type == YAML_STREAM_END_EVENT) {
        yaml_event_delete(&ev);
        if (!(*root = new_node(L, N_NULL, file, 1)))
            rc = nomem(L);
        goto done;
    }
    yaml_event_delete(&ev); /* document start */
    if ((rc = next_event(&c, &ev)) || (rc = parse_node(&c, &ev, 0, "", root)))
        goto done;
    if ((rc = next_event(&c, &ev)))
        goto done;
    yaml_event_delete(&ev); /* document end */
    if ((rc = next_event(&c, &ev)))
        goto done;
    if (ev.type != YAML_STREAM_END_EVENT)
        rc = err_set_at(L->e, ERR_SCENE_SYNTAX, file, (int)ev.start_mark.line + 1, "",
                        "a second YAML document starts here; expected one document per scene");
    yaml_event_delete(&ev);
done:
    yaml_parser_delete(&p);
    return rc;
}

/* ---------------------------------------------------------------------------------------
 * The schema. */

typedef enum { T_DOUBLE, T_INT, T_U64, T_BOOL, T_ENUM, T_WORD, T_STRING, T_TIMES, T_RANGE, T_WINDOW, T_FLAWS } ktype;
/* F_ALT: one of the threshold's three alternative keys (checked only when it is the one
 * given; the others are derived, toughness.h). */
enum { F_REQ = 1, F_LO_OPEN = 2, F_HI_OPEN = 4, F_EVEN = 8, F_NORANGE = 16, F_ALT = 32 };

/* One row per key: the parser, the defaults, the range checks, the YAML writer and the key
 * tables of docs/scenes.md all read it (scene_key_doc writes a row as docs/scenes.md shows
 * it, and test_scene fails when the two disagree).  Adding a key is one row here, its
 * field in scene_t, and its use. */
typedef struct keydef {
    const char *path;         /* dotted key path */
    ktype type;
    size_t off, size;         /* the scene_t field it fills */
    const char *const *words; /* T_ENUM: index = value; T_WORD: allowed words */
    double lo, hi;            /* T_DOUBLE, T_INT: the range, closed unless flags open it */
    unsigned flags;
    const char *unit;         /* unit as docs show it, "-" for none */
    const char *def;          /* default as YAML text; NULL: required, or not set */
    const char *shown;        /* the default as docs show it, when not def itself */
    const char *note;         /* appended to the range text: checks beyond [lo, hi] */
    const char *meaning;      /* what the key does */
} keydef;

typedef struct secdef {
    const char *path;
    long on_off; /* offset of the section's `on` flag, -1 when the section is always on */
} secdef;

static const char *const w_plane[] = {"strain", "stress", NULL};
static const char *const w_shape[] = {"square", "disk", NULL};
static const char *const w_profile[] = {"study", "uniform", "power", "erfc", NULL};
static const char *const w_solver[] = {"pcg-mg", "pcg-jacobi", "cg", NULL};
static const char *const w_measure[] = {"total", "elastic", NULL};
static const char *const w_faces[] = {"free", "study", NULL};
static const char *const w_field[] = {"sigma_max", "sigma_min", "u_mag", "speed", "fragment", NULL};
static const char *const w_cmap[] = {"auto", "viridis", "inferno", "coolwarm", NULL};
static const char *const w_gl[] = {"osmesa", "egl", NULL};
static const char *const w_preset[] = {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium",
                                       "slow", "slower", "veryslow", NULL};

#define OFF(f) offsetof(scene_t, f)
#define SZ(f) sizeof(((scene_t *)0)->f)
#define K(p, t, f) .path = p, .type = t, .off = OFF(f), .size = SZ(f)
#define INF INFINITY

static const keydef keys[] = {
    {K("scene.name", T_STRING, name), .unit = "-", .def = "", .note = "; letters, digits, `._-`",
     .shown = "file name without extension",
     .meaning = "run name and output folder; **not inherited** from a base file"},
    {K("scene.description", T_STRING, description), .unit = "-", .def = "", .shown = "empty",
     .meaning = "one line saying what the scene is for"},
    {K("material.E", T_DOUBLE, material.E), .lo = 0, .hi = INF, .flags = F_NORANGE, .unit = "Pa",
     .def = "70e9", .note = "> 0", .meaning = "Young's modulus"},
    {K("material.nu", T_DOUBLE, material.nu), .lo = 0, .hi = INF, .flags = F_NORANGE, .unit = "-",
     .def = "0.2",
     .note = "(-1, 0.5) and `k_t >= 0`: `nu <= 1/4` (plane strain), `nu <= 1/3` (plane stress)",
     .meaning = "Poisson's ratio; outside the `k_t >= 0` range the network is unstable ([model "
                "§2](model.md#2-the-lattice))"},
    {K("material.rho", T_DOUBLE, material.rho), .lo = 0, .hi = INF, .flags = F_NORANGE,
     .unit = "kg/m^3", .def = "2500", .note = "> 0", .meaning = "density"},
    {K("material.plane", T_ENUM, material.plane), .words = w_plane, .unit = "-", .def = "strain",
     .meaning = "plane condition for the 2D Lamé constants"},
    {K("plate.shape", T_ENUM, plate.shape), .words = w_shape, .unit = "-", .def = "square",
     .meaning = "outline of the plate"},
    {K("plate.size", T_DOUBLE, plate.size), .lo = 0, .hi = INF,
     .flags = F_REQ | F_LO_OPEN | F_HI_OPEN, .unit = "m",
     .meaning = "side of the square, or diameter of the disk (`L`)"},
    {K("lattice.a", T_DOUBLE, lattice.a), .lo = 0, .hi = INF, .flags = F_REQ | F_LO_OPEN | F_HI_OPEN,
     .unit = "m", .note = ", `<= plate.size / 4`, and the lattice must fit in memory",
     .meaning = "bond spacing"},
    {K("lattice.angle", T_DOUBLE, lattice.angle_deg), .lo = -360, .hi = 360, .unit = "degrees",
     .def = "0",
     .meaning = "rotation of the lattice relative to the plate (mesh-independence studies)"},
    {K("prestress.profile", T_ENUM, prestress.profile), .words = w_profile, .unit = "-",
     .def = "study",
     .meaning = "shape of `e(r)`: `study` = `eps0 [1 - (1 - r/R)^m]`; `uniform` = `eps0`; `power` = "
                "`eps0 (r/R)^m`; `erfc` = `eps0 erfc((R - r)/width)`; all `eps0` beyond `R`"},
    {K("prestress.eps0", T_DOUBLE, prestress.eps0), .lo = -0.05, .hi = 0.05, .flags = F_REQ,
     .unit = "strain", .meaning = "maximum eigenstrain"},
    {K("prestress.m", T_DOUBLE, prestress.m), .lo = 0, .hi = 100, .flags = F_LO_OPEN, .unit = "-",
     .def = "5", .meaning = "profile exponent (`study`, `power`)"},
    {K("prestress.R_over_L", T_DOUBLE, prestress.R_over_L), .lo = 0, .hi = 100, .flags = F_LO_OPEN,
     .unit = "-", .def = "0.84", .meaning = "`R / plate.size`"},
    {K("prestress.width", T_DOUBLE, prestress.width), .lo = 0, .hi = INF, .flags = F_HI_OPEN,
     .unit = "m", .def = "0", .shown = "`plate.size / 20`", .note = " (0: the default)",
     .meaning = "width of the `erfc` profile"},
    {K("static.tol", T_DOUBLE, statics.tol), .lo = 1e-14, .hi = 1, .flags = F_HI_OPEN,
     .unit = "-", .def = "1e-10",
     .note = "; double precision reaches about 1e-13 (the rounding of the residual itself)",
     .meaning = "relative residual at which the solve stops"},
    {K("static.max_iter", T_INT, statics.max_iter), .lo = 1, .hi = 1e9, .unit = "-", .def = "20000",
     .meaning = "iteration cap"},
    {K("static.solver", T_ENUM, statics.solver), .words = w_solver, .unit = "-", .def = "pcg-mg",
     .meaning = "conjugate gradient with multigrid, Jacobi or no preconditioner"},
    {K("flaws", T_FLAWS, flaws), .unit = "m, degrees", .shown = "none",
     .note = "; each at least `a` long, inside the plate, clear of the hole; at most 64",
     .meaning = "initial flaws, straight cuts `{x, y, length, angle}` (centre from the plate "
                "centre, angle from the plate's x axis; `length` required): every bond crossing "
                "one is removed before the static stage"},
    {K("boundary.top.ux", T_DOUBLE, boundary.edge[0].ux), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along x of the top edge (plate frame)"},
    {K("boundary.top.uy", T_DOUBLE, boundary.edge[0].uy), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along y of the top edge (plate frame)"},
    {K("boundary.top.tx", T_DOUBLE, boundary.edge[0].tx), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along x of the top edge (plate frame)"},
    {K("boundary.top.ty", T_DOUBLE, boundary.edge[0].ty), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along y of the top edge (plate frame)"},
    {K("boundary.bottom.ux", T_DOUBLE, boundary.edge[1].ux), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along x of the bottom edge (plate frame)"},
    {K("boundary.bottom.uy", T_DOUBLE, boundary.edge[1].uy), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along y of the bottom edge (plate frame)"},
    {K("boundary.bottom.tx", T_DOUBLE, boundary.edge[1].tx), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along x of the bottom edge (plate frame)"},
    {K("boundary.bottom.ty", T_DOUBLE, boundary.edge[1].ty), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along y of the bottom edge (plate frame)"},
    {K("boundary.left.ux", T_DOUBLE, boundary.edge[2].ux), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along x of the left edge (plate frame)"},
    {K("boundary.left.uy", T_DOUBLE, boundary.edge[2].uy), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along y of the left edge (plate frame)"},
    {K("boundary.left.tx", T_DOUBLE, boundary.edge[2].tx), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along x of the left edge (plate frame)"},
    {K("boundary.left.ty", T_DOUBLE, boundary.edge[2].ty), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along y of the left edge (plate frame)"},
    {K("boundary.right.ux", T_DOUBLE, boundary.edge[3].ux), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along x of the right edge (plate frame)"},
    {K("boundary.right.uy", T_DOUBLE, boundary.edge[3].uy), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along y of the right edge (plate frame)"},
    {K("boundary.right.tx", T_DOUBLE, boundary.edge[3].tx), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along x of the right edge (plate frame)"},
    {K("boundary.right.ty", T_DOUBLE, boundary.edge[3].ty), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along y of the right edge (plate frame)"},
    {K("boundary.ramp", T_DOUBLE, boundary.ramp), .lo = 0, .hi = 10000, .unit = "`2 t c_r / L`",
     .def = "0", .note = "; needs `dynamics` when > 0",
     .meaning = "0: the loads act from the static stage on and stay on in the dynamic stage; > 0: none in "
                "the static stage, and the dynamic stage ramps them up linearly over this time, then holds them"},
    {K("impact.hole_diameter", T_DOUBLE, impact.hole_diameter), .lo = 0, .hi = INF,
     .flags = F_LO_OPEN | F_HI_OPEN, .unit = "m", .def = "2.4e-3",
     .note = ", `>= a`, `< plate.size - 2 a`",
     .meaning = "diameter `D_c` of the excised central hole"},
    {K("impact.udot_r", T_DOUBLE, impact.udot_r), .lo = 0, .hi = INF,
     .flags = F_REQ | F_LO_OPEN | F_HI_OPEN, .unit = "m/s", .note = ", `< c_l`",
     .meaning = "radial speed of the driven hole edge"},
    {K("fracture.eps_b", T_DOUBLE, fracture.eps_b), .lo = 0, .hi = 1,
     .flags = F_REQ | F_ALT | F_LO_OPEN | F_HI_OPEN, .unit = "strain",
     .note = "; must exceed the static network's largest bond strain (checked after the static "
             "stage); one of `eps_b`, `G_c`, `K_Ic`",
     .meaning = "breaking strain, the same at every spacing"},
    {K("fracture.G_c", T_DOUBLE, fracture.G_c), .lo = 0, .hi = INF,
     .flags = F_REQ | F_ALT | F_LO_OPEN | F_HI_OPEN, .unit = "J/m^2",
     .note = ", giving `eps_b` in (0, 1); one of `eps_b`, `G_c`, `K_Ic`",
     .meaning = "fracture energy: the threshold becomes `eps_b(a) = sqrt(G_c / (C E' a))` "
                "([model §5a](model.md#5a-the-threshold-from-a-fracture-energy))"},
    {K("fracture.K_Ic", T_DOUBLE, fracture.K_Ic), .lo = 0, .hi = INF,
     .flags = F_REQ | F_ALT | F_LO_OPEN | F_HI_OPEN, .unit = "Pa sqrt(m)",
     .note = ", giving `eps_b` in (0, 1); one of `eps_b`, `G_c`, `K_Ic`",
     .meaning = "toughness: `G_c = K_Ic^2 / E'`, `E'` of the scene's plane condition"},
    {K("fracture.measure", T_ENUM, fracture.measure), .words = w_measure, .unit = "-",
     .def = "total",
     .meaning = "strain the criterion uses: total (the study's) or elastic `eps - eps*`"},
    {K("fracture.crack_faces", T_ENUM, fracture.faces), .words = w_faces, .unit = "-", .def = "free",
     .meaning = "crack-face reading of [model §3c](model.md#3c-crack-faces-two-readings)"},
    {K("fracture.eps_b_scatter", T_DOUBLE, fracture.eps_b_scatter), .lo = 0, .hi = 1,
     .flags = F_HI_OPEN, .unit = "fraction of `eps_b`", .def = "0",
     .meaning = "relative random scatter of each bond's `eps_b`"},
    {K("fracture.seed", T_U64, fracture.seed), .unit = "-", .def = "1",
     .meaning = "seed of that scatter"},
    {K("dynamics.dt_factor", T_DOUBLE, dynamics.dt_factor), .lo = 0, .hi = 1, .flags = F_LO_OPEN,
     .unit = "-", .def = "0.45", .note = "; a `dt` at or beyond the damped Verlet limit is refused (`DT_UNSTABLE`)",
     .meaning = "`dt = dt_factor a / c_r`"},
    {K("dynamics.zeta", T_DOUBLE, dynamics.zeta), .lo = 0, .hi = 1000, .unit = "`2 c_r / L`",
     .def = "0.1", .meaning = "damping coefficient"},
    {K("dynamics.t_end", T_DOUBLE, dynamics.t_end), .lo = 0, .hi = 10000, .flags = F_LO_OPEN,
     .unit = "`2 t c_r / L`", .def = "1.2", .meaning = "end time"},
    {K("dynamics.series_every", T_INT, dynamics.series_every), .lo = 1, .hi = 1e9, .unit = "steps",
     .def = "10", .meaning = "steps between time-series rows"},
    {K("output.snapshot_every", T_DOUBLE, output.dt_snap), .lo = 0, .hi = 10000,
     .unit = "`2 t c_r / L`", .def = "0", .shown = "0 (none)",
     .meaning = "interval between snapshots"},
    {K("output.snapshot_times", T_TIMES, output.times), .lo = 0, .hi = 10000,
     .unit = "`2 t c_r / L`", .def = "[]",
     .meaning = "listed snapshot times (times after `t_end` are never reached)"},
    {K("output.static_h5", T_BOOL, output.fields_static), .unit = "-", .def = "true",
     .meaning = "write `static.h5`"},
    {K("render.width", T_INT, render.width), .lo = 16, .hi = 8192, .flags = F_EVEN, /* render_create's limit */
     .unit = "pixels", .def = "1280", .meaning = "frame width"},
    {K("render.height", T_INT, render.height), .lo = 16, .hi = 8192, .flags = F_EVEN,
     .unit = "pixels", .def = "720", .meaning = "frame height"},
    {K("render.fps", T_DOUBLE, render.fps), .lo = 0, .hi = 1000, .flags = F_LO_OPEN,
     .unit = "frames/s", .def = "10", .meaning = "movie frame rate: the 81 frames of case 2 last 8.1 s"},
    {K("render.crf", T_INT, render.crf), .lo = 0, .hi = 51, .unit = "-", .def = "20",
     .meaning = "x264 quality (lower is better; 0 is lossless)"},
    {K("render.every", T_INT, render.every), .lo = 1, .hi = 1e9, .unit = "steps", .def = "10",
     .meaning = "steps between frames"},
    {K("render.field", T_WORD, render.field), .words = w_field, .unit = "-", .def = "sigma_max",
     .meaning = "field the frames show: `sigma_max`, `sigma_min` (over `rho c_r^2`), `u_mag` = `|u|` "
                "(over `a`), `speed` = `|v|` (over `c_r`), or `fragment`: each frame's fragments as the "
                "analysis labels them (`render.layers.fragments`); `rupert render RUN_DIR --field NAME` "
                "draws any of these from the snapshots (docs/rendering.md, *Frames of a run*)"},
    {K("render.colormap", T_WORD, render.colormap), .words = w_cmap, .unit = "-", .def = "auto",
     .meaning = "colour map; `auto` resolves at load: `coolwarm` for the signed stresses, `viridis` for "
                "`fragment`, `inferno` for `u_mag` and `speed`"},
    {K("render.range", T_RANGE, render.vmin), .unit = "the field's normalised units", .def = "auto",
     .meaning = "colour range. `auto`: one range for the whole movie and every panel of the run, +- "
                "(for `u_mag` and `speed`, 0 to) the 99.5th percentile of the field's magnitude over "
                "the static state and the "
                "frames up to `2 t c_r / L = 0.3`, rounded up to two digits, written to `summary.json` "
                "(`render.range`) and under the colour bar; `per_frame`: each frame's own such range, "
                "marked \"this frame\" under its colour bar; `symlog`: a diverging symmetric-log scale "
                "out to the largest magnitude of that sample, linear within the decade below a tenth "
                "of the `auto` range; `[vmin, vmax]`: fixed (docs/rendering.md, *Colour ranges*)"},
    {K("render.layers.cracks", T_BOOL, render.cracks), .unit = "-", .def = "true",
     .meaning = "draw broken bonds"},
    {K("render.layers.fragments", T_BOOL, render.fragments), .unit = "-", .def = "false",
     .meaning = "from the first snapshot on, the fragments in place of the field, each of area >= "
                "`analysis.min_fragment_area` in its own colour as the analysis labels it, the smaller "
                "ones background; labelled again at the first frame from each snapshot on"},
    {K("render.layers.fronts", T_BOOL, render.fronts), .unit = "-", .def = "true",
     .meaning = "draw the `c_l t` and `c_s t` wave fronts"},
    {K("render.layers.labels", T_BOOL, render.labels), .unit = "-", .def = "true",
     .meaning = "time and scene labels"},
    {K("render.layers.scalebar", T_BOOL, render.scalebar), .unit = "-", .def = "true",
     .meaning = "scale bar"},
    {K("render.layers.tips", T_BOOL, render.tips), .unit = "-", .def = "false",
     .meaning = "the primary crack tips' tracks on the field, coloured by the tip's speed (viridis, "
                "0 to 1.2 c_r, keyed under the strip chart); `rupert run`'s frames only"},
    {K("render.magnify", T_DOUBLE, render.magnify), .lo = 0, .hi = 1e9, .unit = "-", .def = "0",
     .shown = "0 (undeformed)",
     .meaning = "displacement magnification: the field (or the fragments) drawn on the lattice "
                "displaced by `magnify u`"},
    {K("render.window", T_WINDOW, render.window), .unit = "m from the plate centre",
     .shown = "whole plate", .meaning = "region shown"},
    {K("render.bonds", T_BOOL, render.bonds_view), .unit = "-", .def = "false",
     .meaning = "bond-level frames: every bond of `render.window` (which it needs), intact grey, "
                "broken white, the latest breaks red, the window's breaks numbered in failure order, in "
                "place of the broken-bond layer and the fronts"},
    {K("render.png", T_BOOL, render.png), .unit = "-", .def = "true",
     .meaning = "write numbered PNG frames"},
    {K("render.mp4", T_BOOL, render.mp4), .unit = "-", .def = "true", .meaning = "write `movie.mp4`"},
    {K("render.gl", T_WORD, render.gl), .words = w_gl, .unit = "-", .def = "osmesa",
     .meaning = "OpenGL back end"},
    {K("render.preset", T_WORD, render.preset), .words = w_preset, .unit = "-", .def = "ultrafast",
     .meaning = "libx264 preset: encoder CPU against file size at the quality `render.crf` sets "
                "(docs/rendering.md)"},
    {K("render.queue_mb", T_DOUBLE, render.queue_mb), .lo = 1, .hi = 1e6, .unit = "MB",
     .def = "1024",
     .meaning = "memory for copies of the frames a run has made and the stream has not yet drawn; past "
                "half of it the engine steps on one core fewer until the stream catches up "
                "(docs/rendering.md, Streaming)"},
    {K("analysis.min_fragment_area", T_DOUBLE, analysis.min_fragment_area), .lo = 0, .hi = INF,
     .flags = F_HI_OPEN, .unit = "m^2", .def = "2e-6",
     .meaning = "fragments smaller than this are excluded from statistics"},
    {K("analysis.speed_window", T_INT, analysis.speed_window), .lo = 1, .hi = 1e6, .unit = "bonds",
     .def = "10", .meaning = "sliding window of the crack-speed estimate"},
    {K("analysis.chains", T_INT, analysis.chains), .lo = 0, .hi = SCENE_MAX_CHAINS, .unit = "-",
     .def = "4", .meaning = "longest crack chains traced"},
    {K("analysis.nc_points", T_INT, analysis.nc_points), .lo = 2, .hi = 1e6, .unit = "-",
     .def = "30", .meaning = "radii on the `N_c(r)` grid"},
    {K("analysis.plots", T_BOOL, analysis.plots), .unit = "-", .def = "true",
     .meaning = "draw the analysis plots"},
};
#define NKEYS ((int)(sizeof keys / sizeof keys[0]))
#undef K
#undef INF

static const secdef sections[] = {
    {"scene", -1},
    {"material", -1},
    {"plate", -1},
    {"lattice", -1},
    {"prestress", (long)OFF(prestress.on)},
    {"static", -1},
    {"impact", (long)OFF(impact.on)},
    {"fracture", (long)OFF(fracture.on)},
    {"dynamics", (long)OFF(dynamics.on)},
    {"output", -1},
    {"render", (long)OFF(render.on)},
    {"render.layers", -1},
    {"analysis", (long)OFF(analysis.on)},
    {"boundary", (long)OFF(boundary.on)},
    {"boundary.top", -1},
    {"boundary.bottom", -1},
    {"boundary.left", -1},
    {"boundary.right", -1},
};
#define NSECS ((int)(sizeof sections / sizeof sections[0]))

static int find_key(const char *path)
{
    for (int i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].path, path) == 0)
            return i;
    return -1;
}

static int find_section(const char *path)
{
    for (int i = 0; i < NSECS; i++)
        if (strcmp(sections[i].path, path) == 0)
            return i;
    return -1;
}

/* The threshold's three alternative keys, in tough_input order. */
static const char *const alt_keys[] = {"fracture.eps_b", "fracture.G_c", "fracture.K_Ic"};

static bool is_alt_key(const char *path)
{
    for (int q = 0; q < 3; q++)
        if (!strcmp(path, alt_keys[q]))
            return true;
    return false;
}

/* The section a key or section path belongs to ("render.layers.cracks" -> "render.layers"). */
static void parent_of(const char *path, char *out, size_t size)
{
    const char *dot = strrchr(path, '.');
    size_t n = dot ? (size_t)(dot - path) : 0;
    if (n >= size)
        n = size - 1;
    memcpy(out, path, n);
    out[n] = '\0';
}

static bool section_on(const scene_t *s, int si)
{
    if (si < 0)
        return true;
    if (sections[si].on_off < 0) {
        char up[PATH_LEN];
        parent_of(sections[si].path, up, sizeof up);
        return up[0] ? section_on(s, find_section(up)) : true;
    }
    return *(const bool *)((const char *)s + sections[si].on_off);
}

const char *scene_key(int i) { return i >= 0 && i < NKEYS ? keys[i].path : NULL; }

/* The unit for messages: empty where docs show "-". */
static const char *unit_of(const keydef *k) { return strcmp(k->unit, "-") ? k->unit : ""; }

/* A bound as docs write it: %g without the exponent's sign and padding (1e9, 1e-5). */
static void fmt_doc_number(char *buf, size_t size, double v)
{
    char t[32], *e;
    snprintf(t, sizeof t, "%g", v);
    if ((e = strchr(t, 'e'))) {
        char *d = e + 1;
        bool neg = *d == '-';
        if (*d == '+' || *d == '-')
            d++;
        while (*d == '0' && d[1])
            d++;
        snprintf(buf, size, "%.*se%s%s", (int)(e - t), t, neg ? "-" : "", d);
    } else {
        snprintf(buf, size, "%s", t);
    }
}

static const char *type_doc(ktype t)
{
    switch (t) {
    case T_DOUBLE: return "number";
    case T_INT:
    case T_U64: return "integer";
    case T_BOOL: return "boolean";
    case T_ENUM:
    case T_WORD: return "word";
    case T_STRING: return "text";
    case T_TIMES: return "list of numbers";
    case T_RANGE: return "`auto`, `per_frame`, `symlog` or `[vmin, vmax]`";
    case T_WINDOW: return "`[x0, y0, x1, y1]`";
    case T_FLAWS: return "list of mappings";
    }
    return "?";
}

int scene_key_doc(int i, char *buf, size_t size)
{
    if (i < 0 || i >= NKEYS)
        return -1;
    const keydef *k = &keys[i];
    char range[640] = "", def[160], lo[32], hi[32];
    size_t n = 0;
    switch (k->type) {
    case T_DOUBLE:
    case T_INT:
        if (k->flags & F_NORANGE)
            break;
        fmt_doc_number(lo, sizeof lo, k->lo);
        fmt_doc_number(hi, sizeof hi, k->hi);
        if (isinf(k->hi))
            n = (size_t)snprintf(range, sizeof range, "%s %s", k->flags & F_LO_OPEN ? ">" : ">=", lo);
        else
            n = (size_t)snprintf(range, sizeof range, "%c%s, %s%c", k->flags & F_LO_OPEN ? '(' : '[', lo,
                                 hi, k->flags & F_HI_OPEN ? ')' : ']');
        if (k->flags & F_EVEN)
            n += (size_t)snprintf(range + n, sizeof range - n, ", even");
        break;
    case T_U64: n = (size_t)snprintf(range, sizeof range, "[0, 2^64)"); break;
    case T_BOOL: n = (size_t)snprintf(range, sizeof range, "-"); break;
    case T_ENUM:
    case T_WORD:
        for (int w = 0; k->words[w] && n < sizeof range; w++)
            n += (size_t)snprintf(range + n, sizeof range - n, "%s`%s`", w ? ", " : "", k->words[w]);
        break;
    case T_STRING: n = (size_t)snprintf(range, sizeof range, "< %zu bytes", k->size); break;
    case T_TIMES:
        n = (size_t)snprintf(range, sizeof range, "each in [0, %g], strictly increasing, at most %d",
                             k->hi, SCENE_MAX_TIMES);
        break;
    case T_RANGE: n = (size_t)snprintf(range, sizeof range, "`vmin < vmax`"); break;
    case T_WINDOW: n = (size_t)snprintf(range, sizeof range, "`x0 < x1`, `y0 < y1`, overlapping the plate"); break;
    case T_FLAWS: n = (size_t)snprintf(range, sizeof range, "-"); break;
    }
    if (k->note && n < sizeof range)
        snprintf(range + n, sizeof range - n, "%s", k->note);
    if (k->shown)
        snprintf(def, sizeof def, "%s", k->shown);
    else if (k->flags & F_REQ)
        snprintf(def, sizeof def, "req.");
    else if (k->type == T_ENUM || k->type == T_WORD || k->type == T_TIMES || k->type == T_RANGE)
        snprintf(def, sizeof def, "`%s`", k->def);
    else
        snprintf(def, sizeof def, "%s", k->def ? k->def : "-");
    return snprintf(buf, size, "| `%s` | %s | %s | %s | %s | %s |", k->path, type_doc(k->type), k->unit,
                    def, range, k->meaning);
}

/* ---------------------------------------------------------------------------------------
 * Names. */

static const char *word_of(const char *const *w, int k)
{
    for (int i = 0; w[i]; i++)
        if (i == k)
            return w[i];
    return "?";
}
const char *scene_profile_name(profile_kind k) { return word_of(w_profile, (int)k); }
const char *scene_measure_name(strain_measure k) { return word_of(w_measure, (int)k); }
const char *scene_faces_name(crack_faces k) { return word_of(w_faces, (int)k); }
const char *scene_solver_name(solver_kind k) { return word_of(w_solver, (int)k); }
const char *scene_shape_name(plate_shape k) { return word_of(w_shape, (int)k); }
const char *scene_plane_name(plane_t k) { return word_of(w_plane, (int)k); }

/* ---------------------------------------------------------------------------------------
 * Defaults. */

static void set_str(char *dst, size_t size, const char *src)
{
    /* Zero the whole buffer: two scenes with equal strings compare equal byte for byte. */
    memset(dst, 0, size);
    snprintf(dst, size, "%s", src);
}

/* The default of one key from its row's text (numbers through strtod, as a file's are). */
static void apply_default(scene_t *s, const keydef *k)
{
    char *f = (char *)s + k->off;
    if (!k->def)
        return; /* required, or a key that is only ever set (render.window) */
    switch (k->type) {
    case T_DOUBLE: *(double *)f = strtod(k->def, NULL); break;
    case T_INT: *(int *)f = (int)strtol(k->def, NULL, 10); break;
    case T_U64: *(uint64_t *)f = (uint64_t)strtoull(k->def, NULL, 10); break;
    case T_BOOL: *(bool *)f = !strcmp(k->def, "true"); break;
    case T_ENUM:
        for (int i = 0; k->words[i]; i++)
            if (!strcmp(k->words[i], k->def))
                *(int *)f = i;
        break;
    case T_WORD:
    case T_STRING: set_str(f, k->size, k->def); break;
    case T_TIMES: s->output.n_times = 0; break; /* "[]" */
    case T_RANGE: set_str(s->render.range, sizeof s->render.range, "auto"); break;
    case T_WINDOW: break;
    case T_FLAWS: s->n_flaws = 0; break; /* none */
    }
}

void scene_defaults(scene_t *s)
{
    /* Zeroed first, padding included: two default scenes compare equal with memcmp, and
     * every section with an on flag starts off. */
    memset(s, 0, sizeof *s);
    for (int i = 0; i < NKEYS; i++)
        apply_default(s, &keys[i]);
}

/* ---------------------------------------------------------------------------------------
 * Walking the tree against the schema. */

typedef struct loc {
    const char *file; /* NULL: not given */
    int line;
} loc;

typedef struct walk {
    scene_t *s;
    err_t *e;
    const char *top; /* the scene's own file name */
    loc key[NKEYS];
    loc sec[NSECS];
    loc flaw[SCENE_MAX_FLAWS]; /* where each flaw of the list is */
} walk;

static bool valid_name(const char *t)
{
    if (!t[0] || t[0] == '.')
        return false;
    for (; *t; t++)
        if (!isalnum((unsigned char)*t) && *t != '.' && *t != '_' && *t != '-')
            return false;
    return true;
}

static int lower_eq(const char *a, const char *b)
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
                          "%s is not a finite number; expected %s", describe(n, buf, sizeof buf),
                          expected);
    return err_set_at(w->e, code, n->file, line, k->path, "got %s; expected %s",
                      describe(n, buf, sizeof buf), expected);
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
                              describe(c, buf, sizeof buf));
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
                                  "got %s; expected a finite number (%s)", describe(v, buf, sizeof buf),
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
    const keydef *k = &keys[ki];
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
                if (lower_eq(n->text, yes[i]) || lower_eq(n->text, no[i])) {
                    *(bool *)field = lower_eq(n->text, yes[i]);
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
                    set_str(field, k->size, k->words[i]);
                return ERR_OK;
            }
        char buf[64];
        return err_set_at(w->e, ERR_SCENE_CHOICE, n->file, n->line, k->path,
                          "%s is not an allowed word; expected one of: %s",
                          describe(n, buf, sizeof buf), words);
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
        set_str(field, k->size, n->text);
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
            set_str(w->s->render.range, sizeof w->s->render.range, n->text);
            w->s->render.vmin = w->s->render.vmax = 0.0;
            return ERR_OK;
        }
        double v[2];
        if ((rc = number_list(w, k, n, v, 2, 2, NULL, "auto, per_frame, symlog or [vmin, vmax]")))
            return rc;
        set_str(w->s->render.range, sizeof w->s->render.range, "fixed");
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

static err_code unknown_key(walk *w, const node *n, const char *path, const char *prefix)
{
    const char *best = NULL;
    int bd = INT_MAX;
    for (int i = 0; i < NKEYS + NSECS; i++) {
        const char *cand = i < NKEYS ? keys[i].path : sections[i - NKEYS].path;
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
    for (int i = 0; i < NKEYS + NSECS && len < sizeof list; i++) {
        const char *cand = i < NKEYS ? keys[i].path : sections[i - NKEYS].path;
        char up[PATH_LEN];
        parent_of(cand, up, sizeof up);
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
    const secdef *sd = &sections[si];
    bool *on = sd->on_off >= 0 ? (bool *)((char *)w->s + sd->on_off) : NULL;
    w->sec[si] = (loc){v->file, v->key_line};
    if (v->kind == N_MAP || v->kind == N_NULL) {
        if (on)
            *on = true;
        return v->kind == N_MAP ? walk_map(w, v, path) : ERR_OK;
    }
    if (on && v->kind == N_SCALAR && !v->quoted) {
        /* The same words as a boolean key takes. */
        if (lower_eq(v->text, "false") || lower_eq(v->text, "off") || lower_eq(v->text, "no")) {
            *on = false;
            return ERR_OK;
        }
        if (lower_eq(v->text, "true") || lower_eq(v->text, "on") || lower_eq(v->text, "yes")) {
            *on = true;
            return ERR_OK;
        }
    }
    char buf[64];
    return err_set_at(w->e, ERR_SCENE_STRUCTURE, v->file, v->line, path,
                      "'%s' is a section but holds %s; expected a mapping of its keys "
                      "(or nothing, for its defaults%s)",
                      path, describe(v, buf, sizeof buf), on ? "; false switches it off" : "");
}

static err_code walk_map(walk *w, const node *m, const char *prefix)
{
    for (const node *c = m->first; c; c = c->next) {
        char path[PATH_LEN];
        join_path(path, sizeof path, prefix, c->key);
        err_code rc;
        int si = find_section(path), ki = find_key(path);
        if (si >= 0)
            rc = walk_section(w, si, c, path);
        else if (ki >= 0)
            rc = set_value(w, ki, c);
        else
            rc = unknown_key(w, c, path, prefix);
        if (rc)
            return rc;
    }
    return ERR_OK;
}

/* ---------------------------------------------------------------------------------------
 * Validation. */

static loc where(const walk *w, const scene_t *s, const char *path)
{
    loc l = {s->path, 0};
    if (!w)
        return l;
    int ki = find_key(path), si = find_section(path);
    if (ki >= 0 && w->key[ki].file)
        return w->key[ki];
    if (si >= 0 && w->sec[si].file)
        return w->sec[si];
    /* A key not given: point at its section when that is in the file. */
    char up[PATH_LEN];
    parent_of(path, up, sizeof up);
    si = find_section(up);
    if (si >= 0 && w->sec[si].file)
        return w->sec[si];
    l.file = w->top;
    return l;
}

static err_code fail(const walk *w, const scene_t *s, err_t *e, err_code code, const char *key,
                     const char *fmt, ...) __attribute__((format(printf, 6, 7)));
static err_code fail(const walk *w, const scene_t *s, err_t *e, err_code code, const char *key,
                     const char *fmt, ...)
{
    loc l = where(w, s, key);
    va_list ap;
    va_start(ap, fmt);
    err_vset_at(e, code, l.file, l.line, key, fmt, ap);
    va_end(ap);
    return code;
}

static void fmt_bound(char *buf, size_t size, const keydef *k)
{
    char lo[32], hi[32];
    snprintf(lo, sizeof lo, "%g", k->lo);
    snprintf(hi, sizeof hi, "%g", k->hi);
    snprintf(buf, size, "%c%s, %s%c", k->flags & F_LO_OPEN ? '(' : '[', lo, hi,
             k->flags & F_HI_OPEN ? ')' : ']');
}

static bool in_range(const keydef *k, double v)
{
    if (!isfinite(v))
        return false;
    if (k->flags & F_LO_OPEN ? !(v > k->lo) : !(v >= k->lo))
        return false;
    if (k->flags & F_HI_OPEN ? !(v < k->hi) : !(v <= k->hi))
        return false;
    return true;
}

/* Whether t is well-formed UTF-8 (no overlong forms, surrogates or code points past
 * U+10FFFF), as YAML requires of scene.yaml. */
static bool utf8_valid(const char *t)
{
    const unsigned char *p = (const unsigned char *)t;
    while (*p) {
        unsigned c = *p++;
        int more = c < 0x80 ? 0 : (c & 0xE0) == 0xC0 ? 1 : (c & 0xF0) == 0xE0 ? 2 : (c & 0xF8) == 0xF0 ? 3 : -1;
        if (more < 0)
            return false;
        unsigned cp = more == 0 ? c : more == 1 ? (c & 0x1F) : more == 2 ? (c & 0x0F) : (c & 0x07);
        for (int k = 0; k < more; k++) {
            if ((*p & 0xC0) != 0x80)
                return false;
            cp = cp << 6 | (*p++ & 0x3F);
        }
        static const unsigned least[4] = {0, 0x80, 0x800, 0x10000};
        if (cp < least[more] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
            return false;
    }
    return true;
}

static err_code check_ranges(const walk *w, const scene_t *s, err_t *e)
{
    for (int i = 0; i < NKEYS; i++) {
        const keydef *k = &keys[i];
        char up[PATH_LEN], b[96];
        parent_of(k->path, up, sizeof up);
        if (!section_on(s, find_section(up)) || (k->flags & F_NORANGE) ||
            ((k->flags & F_ALT) && strcmp(k->path + strlen("fracture."),
                                          toughness_input_name(s->fracture.input)) != 0))
            continue;
        const char *f = (const char *)s + k->off;
        fmt_bound(b, sizeof b, k);
        if (k->type == T_DOUBLE || k->type == T_INT) {
            double v = k->type == T_DOUBLE ? *(const double *)f : (double)*(const int *)f;
            if (!in_range(k, v))
                return fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "%g is out of range; expected a value in %s%s%s", v, b,
                            unit_of(k)[0] ? " " : "", unit_of(k));
            if ((k->flags & F_EVEN) && ((int)v & 1))
                return fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "%g is odd; expected an even number (4:2:0 video needs even sizes)", v);
        } else if (k->type == T_TIMES) {
            if (s->output.n_times < 0 || s->output.n_times > SCENE_MAX_TIMES)
                return fail(w, s, e, ERR_SCENE_RANGE, k->path, "%d times; expected 0 to %d",
                            s->output.n_times, SCENE_MAX_TIMES);
            for (int j = 0; j < s->output.n_times; j++) {
                double t = s->output.times[j];
                if (!in_range(k, t))
                    return fail(w, s, e, ERR_SCENE_RANGE, k->path,
                                "time %g is out of range; expected times in %s %s", t, b,
                                unit_of(k));
                if (j > 0 && !(t > s->output.times[j - 1]))
                    return fail(w, s, e, ERR_SCENE_RANGE, k->path,
                                "time %g does not follow %g; expected strictly increasing times",
                                t, s->output.times[j - 1]);
            }
        } else if (k->type == T_RANGE) {
            if (!strcmp(s->render.range, "fixed") && !(isfinite(s->render.vmin) && isfinite(s->render.vmax) &&
                                           s->render.vmin < s->render.vmax))
                return fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "[%g, %g] is empty; expected vmin < vmax", s->render.vmin,
                            s->render.vmax);
        } else if (k->type == T_WINDOW) {
            const double *v = s->render.window;
            if (s->render.window_on &&
                !(isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]) && isfinite(v[3]) &&
                  v[0] < v[2] && v[1] < v[3]))
                return fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "[%g, %g, %g, %g] is empty; expected x0 < x1 and y0 < y1", v[0], v[1],
                            v[2], v[3]);
            if (s->render.window_on && !scene_window_hits_plate(s, v))
                return fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "[%g, %g, %g, %g] lies outside the plate (%s of %g m about the centre); "
                            "expected a window that overlaps it, in m from the plate centre",
                            v[0], v[1], v[2], v[3], s->plate.shape == PLATE_DISK ? "a disk" : "a square",
                            s->plate.size);
        } else if (k->type == T_ENUM) {
            int v = *(const int *)f, n = 0;
            while (k->words[n])
                n++;
            if (v < 0 || v >= n)
                return fail(w, s, e, ERR_SCENE_CHOICE, k->path, "value %d is not a known choice", v);
        } else if (k->type == T_STRING && !utf8_valid(f)) {
            return fail(w, s, e, ERR_SCENE_TYPE, k->path,
                        "the text is not valid UTF-8, which scene.yaml could not be read back from; "
                        "expected UTF-8 text");
        } else if (k->type == T_WORD) {
            bool ok = false;
            for (int j = 0; k->words[j]; j++)
                ok = ok || strcmp(f, k->words[j]) == 0;
            if (!ok)
                return fail(w, s, e, ERR_SCENE_CHOICE, k->path, "'%.32s' is not an allowed word", f);
        }
    }
    return ERR_OK;
}

static double physical_memory(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? (double)pages * (double)page : INFINITY;
}

static err_code flaw_fail(const walk *w, const scene_t *s, err_t *e, int q, const char *key,
                          const char *fmt, ...) __attribute__((format(printf, 6, 7)));
static err_code flaw_fail(const walk *w, const scene_t *s, err_t *e, int q, const char *key,
                          const char *fmt, ...)
{
    char path[64];
    snprintf(path, sizeof path, "flaws[%d].%s", q, key);
    loc l = w && w->flaw[q].file ? w->flaw[q] : (loc){s->path, 0};
    va_list ap;
    va_start(ap, fmt);
    err_vset_at(e, ERR_SCENE_RANGE, l.file, l.line, path, fmt, ap);
    va_end(ap);
    return ERR_SCENE_RANGE;
}

/* Each flaw inside the plate, at least one spacing long, clear of the hole. */
static err_code check_flaws(const walk *w, const scene_t *s, err_t *e)
{
    /* The lattice's outline reaches up to a/4 past the plate size: a flaw may end half a
     * spacing outside, so that it can cut through the outline (an edge crack). */
    double L = s->plate.size, a = s->lattice.a, tol = 1e-9 * L + 0.5 * a;
    for (int q = 0; q < s->n_flaws; q++) {
        const scene_flaw *f = &s->flaws[q];
        double th = f->angle_deg * M_PI / 180.0, h = 0.5 * f->length;
        double ex = cos(th), ey = sin(th);
        if (!(f->length >= a))
            return flaw_fail(w, s, e, q, "length",
                             "a flaw of %g m is shorter than the spacing a = %g m and may cut no "
                             "bond; expected length >= a",
                             f->length, a);
        if (!(fabs(f->angle_deg) <= 360))
            return flaw_fail(w, s, e, q, "angle", "%g degrees; expected an angle in [-360, 360]",
                             f->angle_deg);
        for (int k = -1; k <= 1; k += 2) {
            double px = f->x + k * h * ex, py = f->y + k * h * ey;
            bool out = s->plate.shape == PLATE_DISK ? hypot(px, py) > 0.5 * L + tol
                                                    : fabs(px) > 0.5 * L + tol || fabs(py) > 0.5 * L + tol;
            if (out)
                return flaw_fail(w, s, e, q, fabs(px) > 0.5 * L + tol ? "x" : "y",
                                 "the flaw's end (%g, %g) m is outside the %g m %s plate; expected "
                                 "both ends within %g m (L/2 + a/2) of the plate centre%s",
                                 px, py, L, scene_shape_name(s->plate.shape), 0.5 * L + 0.5 * a,
                                 s->plate.shape == PLATE_DISK ? "" : " in x and in y");
        }
        if (s->impact.on) {
            /* Distance from the plate centre (the hole's centre) to the segment. */
            double t = -(f->x * ex + f->y * ey);
            t = t < -h ? -h : t > h ? h : t;
            double d = hypot(f->x + t * ex, f->y + t * ey), R = 0.5 * s->impact.hole_diameter;
            if (d <= R)
                return flaw_fail(w, s, e, q, "x",
                                 "the flaw passes %g m from the plate centre, inside the hole of "
                                 "radius %g m; expected a flaw clear of impact.hole_diameter / 2",
                                 d, R);
        }
    }
    return ERR_OK;
}

static err_code check_boundary(const walk *w, const scene_t *s, err_t *e)
{
    if (!s->boundary.on)
        return ERR_OK;
    if (s->plate.shape != PLATE_SQUARE)
        return fail(w, s, e, ERR_SCENE_INCONSISTENT, "boundary",
                    "a boundary section needs a square plate (its edges top, bottom, left, "
                    "right); expected plate.shape: square");
    if (s->boundary.ramp > 0 && !s->dynamics.on)
        return fail(w, s, e, ERR_SCENE_INCONSISTENT, "boundary.ramp",
                    "boundary.ramp = %g ramps the loads in the dynamic stage, which this scene "
                    "does not have; expected a dynamics section, or ramp 0",
                    s->boundary.ramp);
    bool grip = false;
    for (int q = 0; q < 4; q++)
        grip = grip || s->boundary.edge[q].kind == EDGE_GRIP;
    if (!grip) {
        /* Tractions alone: they must balance, or there is no equilibrium (force and torque
         * of the uniform edge loads, plate frame, edges of length L at distance L/2). */
        const scene_edge *g = s->boundary.edge;
        double L = s->plate.size, sc = 0;
        double fx = 0, fy = 0, tq = 0;
        for (int q = 0; q < 4; q++) {
            double tx = g[q].kind == EDGE_TRACTION ? g[q].tx : 0, ty = g[q].kind == EDGE_TRACTION ? g[q].ty : 0;
            double cx = q == 2 ? -0.5 * L : q == 3 ? 0.5 * L : 0, cy = q == 0 ? 0.5 * L : q == 1 ? -0.5 * L : 0;
            fx += tx * L, fy += ty * L, tq += cx * ty * L - cy * tx * L;
            sc += fabs(tx * L) + fabs(ty * L);
        }
        if (fabs(fx) > 1e-12 * sc || fabs(fy) > 1e-12 * sc || fabs(tq) > 1e-12 * sc * L)
            return fail(w, s, e, ERR_SCENE_INCONSISTENT, "boundary",
                        "the tractions on a plate no grip holds do not balance (net force (%g, %g) "
                        "N/m, torque %g N): it has no equilibrium; expected opposite edges with "
                        "opposite tractions, e.g. top ty = s, bottom ty = -s",
                        fx, fy, tq);
    }
    return ERR_OK;
}

static err_code validate(const walk *w, const scene_t *s, err_t *e)
{
    err_code rc;
    if ((rc = check_ranges(w, s, e)))
        return rc;

    /* The material's own check, so its message is the one the engine gives elsewhere. */
    material_props mp;
    err_t me = {0};
    if ((rc = material_derive(&s->material, &mp, &me))) {
        loc l = where(w, s, me.key);
        return err_set_at(e, rc, l.file, l.line, me.key, "%s", me.msg);
    }

    double L = s->plate.size, a = s->lattice.a;
    if (a > L / 4)
        return fail(w, s, e, ERR_SCENE_INCONSISTENT, "lattice.a",
                    "a = %g m is coarser than a quarter of plate.size = %g m; expected a <= %g m",
                    a, L, L / 4);
    /* Nodes from the area alone (A0 = sqrt(3)/2 a^2 each): no allocation, no row scan, and
     * the boundary's few extra nodes do not change whether it fits. */
    double area = s->plate.shape == PLATE_DISK ? M_PI * L * L / 4 : L * L;
    double nodes = area / (LATTICE_SIN60 * a * a);
    double need = nodes * LATTICE_BYTES_PER_NODE, have = physical_memory();
    if (!(need < have))
        return fail(w, s, e, ERR_SCENE_TOO_LARGE, "lattice.a",
                    "a = %g m on a %g m plate makes about %.3g nodes, %.3g GB at %d bytes per "
                    "node, but the machine has %.3g GB; expected a >= %.3g m",
                    a, L, nodes, need / 1e9, LATTICE_BYTES_PER_NODE, have / 1e9,
                    sqrt(area * LATTICE_BYTES_PER_NODE / (LATTICE_SIN60 * have)));

    {
        /* Every derived constant finite and non-zero: an E of 1e308 overflows c_l^2 (and
         * writes inf), one of 1e-300 makes the wave speeds vanish. */
        derived_t d;
        derive_from(s, &mp, &d);
        double v[] = {mp.lambda, mp.mu, mp.kappa, mp.cl, mp.cs, mp.cr, d.kn, d.rho_cr2, d.omega_max,
                      mp.cl * mp.cl * s->material.rho};
        double ratio = s->material.E / s->material.rho;
        bool ok = ratio >= 1e-100 && ratio <= 1e100;
        for (size_t k = 0; k < sizeof v / sizeof v[0]; k++)
            ok = ok && isfinite(v[k]);
        ok = ok && isnormal(mp.cr) && isnormal(d.kn) && isnormal(d.omega_max) && isnormal(1.0 / d.omega_max);
        if (!ok)
            return fail(w, s, e, ERR_SCENE_RANGE, "material.E",
                        "E = %g Pa with rho = %g kg/m^3 and a = %g m gives derived constants beyond "
                        "double precision (c_l = %g m/s, k_n = %g 1/s^2, rho c_r^2 = %g Pa); expected E / rho "
                        "between 1e-100 and 1e100 m^2/s^2 (glass: 2.8e7)",
                        s->material.E, s->material.rho, a, mp.cl, d.kn, d.rho_cr2);
        if (s->dynamics.on && s->output.dt_snap > 0 && s->output.dt_snap < d.tn_per_step)
            return fail(w, s, e, ERR_SCENE_RANGE, "output.snapshot_every",
                        "a snapshot every %g (2 t c_r / L) is more than one per time step of %.6g; "
                        "expected snapshot_every >= %.6g, or 0 for none",
                        s->output.dt_snap, d.tn_per_step, d.tn_per_step);
    }

    if (s->dynamics.on) {
        /* The time step against the damped Verlet limit (docs/model.md §6), here so that the
         * refusal names the scene's line and comes before any work. */
        derived_t d;
        derive_from(s, &mp, &d);
        err_t de = {0};
        if ((rc = derive_check_dt(s, &d, &de))) {
            loc l = where(w, s, de.key);
            return err_set_at(e, rc, l.file, l.line, de.key, "%s", de.msg);
        }
    }

    if ((rc = check_flaws(w, s, e)) || (rc = check_boundary(w, s, e)))
        return rc;
    if (s->impact.on) {
        double D = s->impact.hole_diameter;
        if (!s->dynamics.on)
            return fail(w, s, e, ERR_SCENE_INCONSISTENT, "impact",
                        "an impact needs the dynamic stage; expected a 'dynamics' section too "
                        "(e.g. 'dynamics: {}' for its defaults)");
        if (D >= L - 2 * a)
            return fail(w, s, e, ERR_SCENE_HOLE_TOO_LARGE, "impact.hole_diameter",
                        "a hole of %g m leaves no plate around it in a %g m plate; expected "
                        "hole_diameter < plate.size - 2 a = %g m",
                        D, L, L - 2 * a);
        if (D < a)
            return fail(w, s, e, ERR_SCENE_RANGE, "impact.hole_diameter",
                        "a hole of %g m is smaller than the spacing a = %g m and may hold no "
                        "node to drive; expected hole_diameter >= a",
                        D, a);
        if (!(s->impact.udot_r < mp.cl))
            return fail(w, s, e, ERR_SCENE_RANGE, "impact.udot_r",
                        "a drive at %g m/s outruns the P wave; expected udot_r < c_l = %.1f m/s",
                        s->impact.udot_r, mp.cl);
    }
    if (s->render.on && s->render.bonds_view && !s->render.window_on)
        return fail(w, s, e, ERR_SCENE_INCONSISTENT, "render.bonds",
                    "the bond-level view draws every bond of a window; expected render.window too, "
                    "e.g. window: [0, 0, 2e-3, 2e-3]");
    return ERR_OK;
}

err_code scene_validate(const scene_t *s, err_t *e) { return validate(NULL, s, e); }

/* ---------------------------------------------------------------------------------------
 * Files, base inheritance, overrides. */

static err_code read_text(loader *L, const char *path, char **text, size_t *len, int *err_no)
{
    struct stat st;
    /* Before opening: opening a FIFO waits for a writer, forever. */
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode))
        return *err_no = EINVAL, ERR_SCENE_IO;
    FILE *f = fopen(path, "rb");
    if (!f)
        return *err_no = errno, ERR_SCENE_IO;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode) || st.st_size > MAX_FILE_BYTES) {
        *err_no = S_ISREG(st.st_mode) ? EFBIG : EINVAL;
        fclose(f);
        return ERR_SCENE_IO;
    }
    char *buf = aalloc(&L->A, MAX_FILE_BYTES + 1);
    if (!buf) {
        fclose(f);
        return ERR_NOMEM;
    }
    size_t n = fread(buf, 1, MAX_FILE_BYTES + 1, f);
    bool bad = ferror(f) || n > MAX_FILE_BYTES;
    fclose(f);
    if (bad)
        return *err_no = EFBIG, ERR_SCENE_IO;
    buf[n] = '\0';
    *text = buf;
    *len = n;
    return ERR_OK;
}

/* Top-level name: and description: are the same keys as scene.name and scene.description. */
static err_code normalise(loader *L, node *root)
{
    static const char *const alias[] = {"name", "description"};
    for (int i = 0; i < 2; i++) {
        node *v = child(root, alias[i]);
        if (!v)
            continue;
        node *sc = child(root, "scene");
        if (sc && sc->kind == N_NULL) {
            node *m = new_node(L, N_MAP, sc->file, sc->line);
            if (!m)
                return nomem(L);
            replace_child(root, sc, m);
            sc = m;
        }
        if (!sc) {
            if (!(sc = new_node(L, N_MAP, v->file, v->key_line)))
                return nomem(L);
            if (!(sc->key = astrndup(&L->A, "scene", 5)))
                return nomem(L);
            append(root, sc);
        }
        if (sc->kind != N_MAP)
            continue; /* the walk reports the malformed section */
        char path[32];
        snprintf(path, sizeof path, "scene.%s", alias[i]);
        const node *d = child(sc, alias[i]);
        if (d)
            return err_set_at(L->e, ERR_SCENE_DUPLICATE_KEY, v->file, v->key_line, path,
                              "given both as '%s' and as 'scene.%s' (line %d); expected one",
                              alias[i], alias[i], d->key_line);
        remove_child(root, v);
        append(sc, v);
    }
    return ERR_OK;
}

/* Overlays src on dst: mappings merge key by key, anything else replaces.  A null section
 * over a mapping keeps the mapping: null only says "on, with defaults". */
static void merge(node *dst, node *src)
{
    for (node *c = src->first, *next; c; c = next) {
        next = c->next;
        node *d = child(dst, c->key);
        if (!d)
            append(dst, c);
        else if (d->kind == N_MAP && c->kind == N_MAP)
            merge(d, c);
        else if (!(d->kind == N_MAP && c->kind == N_NULL))
            replace_child(dst, d, c);
    }
}

/* One file gives at most one of eps_b, G_c, K_Ic. */
static err_code check_alternatives(loader *L, const node *root, const char *file)
{
    const node *fr = child(root, "fracture");
    const node *first = NULL;
    for (const node *c = fr && fr->kind == N_MAP ? fr->first : NULL; c; c = c->next) {
        char path[PATH_LEN];
        join_path(path, sizeof path, "fracture", c->key);
        if (!is_alt_key(path))
            continue;
        if (first)
            return err_set_at(L->e, ERR_SCENE_INCONSISTENT, file, c->key_line, path,
                              "both fracture.%s (line %d) and fracture.%s given; expected one "
                              "of fracture.eps_b, fracture.G_c and fracture.K_Ic",
                              first->key, first->key_line, c->key);
        first = c;
    }
    return ERR_OK;
}

/* A threshold key in src's fracture section replaces whichever of the three dst gave. */
static void alt_replace(node *dst, const node *src)
{
    const node *sf = child(src, "fracture");
    node *df = child(dst, "fracture");
    if (!sf || sf->kind != N_MAP || !df || df->kind != N_MAP)
        return;
    bool any = false;
    for (int q = 0; q < 3; q++)
        any = any || child(sf, alt_keys[q] + strlen("fracture.")) != NULL;
    for (int q = 0; any && q < 3; q++) {
        node *o = child(df, alt_keys[q] + strlen("fracture."));
        if (o)
            remove_child(df, o);
    }
}

typedef struct chain {
    const char *real[MAX_BASE_DEPTH + 1];
    int n;
} chain;

static err_code load_tree(loader *L, const char *text, size_t len, const char *file, chain *ch,
                          node **out);

static err_code load_base(loader *L, node *root, node *b, const char *file, chain *ch, node **out)
{
    err_t *e = L->e;
    if (b->kind != N_SCALAR || b->len == 0)
        return err_set_at(e, ERR_SCENE_TYPE, b->file, b->line, "base",
                          "expected the path of a scene file, relative to this one");
    if (ch->n >= MAX_BASE_DEPTH)
        return err_set_at(e, ERR_SCENE_STRUCTURE, b->file, b->line, "base",
                          "base files nest deeper than %d; expected a short chain", MAX_BASE_DEPTH);
    /* Relative to the including file's folder. */
    const char *slash = strrchr(file, '/');
    size_t dl = slash && b->text[0] != '/' ? (size_t)(slash - file) + 1 : 0;
    char *path = aalloc(&L->A, dl + b->len + 1);
    if (!path)
        return nomem(L);
    memcpy(path, file, dl);
    memcpy(path + dl, b->text, b->len + 1);

    char *real = aalloc(&L->A, PATH_MAX);
    if (!real)
        return nomem(L);
    if (!realpath(path, real))
        return err_set_at(e, ERR_SCENE_IO, b->file, b->line, "base",
                          "cannot read base scene '%s' (%s); expected an existing file", path,
                          strerror(errno));
    for (int i = 0; i < ch->n; i++)
        if (strcmp(ch->real[i], real) == 0)
            return err_set_at(e, ERR_SCENE_STRUCTURE, b->file, b->line, "base",
                              "base '%s' is already being read: the base files form a cycle; "
                              "expected a chain that ends",
                              path);
    char *text;
    size_t len;
    int en = 0;
    err_code rc = read_text(L, path, &text, &len, &en);
    if (rc == ERR_NOMEM)
        return nomem(L);
    if (rc)
        return err_set_at(e, ERR_SCENE_IO, b->file, b->line, "base",
                          "cannot read base scene '%s' (%s); expected a YAML file under %d bytes",
                          path, en == EINVAL ? "not a regular file" : strerror(en), MAX_FILE_BYTES);
    ch->real[ch->n++] = real;
    node *base;
    rc = load_tree(L, text, len, path, ch, &base);
    ch->n--;
    if (rc)
        return rc;
    /* A scene names itself: its output folder must not be its base's. */
    node *sc = child(base, "scene");
    node *nm = sc ? child(sc, "name") : NULL;
    if (nm)
        remove_child(sc, nm);
    remove_child(root, b);
    alt_replace(base, root);
    merge(base, root);
    *out = base;
    return ERR_OK;
}

static err_code load_tree(loader *L, const char *text, size_t len, const char *file, chain *ch,
                          node **out)
{
    node *root;
    err_code rc = parse_doc(L, text, len, file, &root);
    if (rc)
        return rc;
    if (root->kind == N_NULL)
        root->kind = N_MAP;
    if (root->kind != N_MAP)
        return err_set_at(L->e, ERR_SCENE_STRUCTURE, file, root->line, "",
                          "the scene is not a mapping; expected sections such as 'plate:' and "
                          "'lattice:'");
    if ((rc = normalise(L, root)) || (rc = check_alternatives(L, root, file)))
        return rc;
    node *b = child(root, "base");
    if (b)
        return load_base(L, root, b, file, ch, out);
    *out = root;
    return ERR_OK;
}

static void set_lines(node *n, int line)
{
    n->line = n->key_line = line;
    for (node *c = n->first; c; c = c->next)
        set_lines(c, line);
}

static err_code apply_set(loader *L, node *root, const char *arg, int index)
{
    err_t *e = L->e;
    const char *eq = strchr(arg, '=');
    size_t kl = eq ? (size_t)(eq - arg) : strlen(arg);
    char key[PATH_LEN];
    bool ok = eq && kl > 0 && kl < sizeof key;
    if (ok) {
        memcpy(key, arg, kl);
        key[kl] = '\0';
        for (size_t i = 0; i < kl && ok; i++) {
            char c = key[i];
            ok = isalnum((unsigned char)c) || c == '_' ||
                 (c == '.' && i > 0 && i + 1 < kl && key[i + 1] != '.');
        }
    }
    if (!ok) {
        char shown[64];
        snprintf(shown, sizeof shown, "%.*s", (int)(kl < 60 ? kl : 60), arg);
        return err_set_at(e, ERR_SCENE_SET, "--set", index, shown,
                          "cannot read '%.80s'; expected KEY=VALUE with a dotted key, e.g. "
                          "render.width=640",
                          arg);
    }
    /* name= and description= are the scene section's keys, as at a file's top level. */
    char path[PATH_LEN];
    if (!strcmp(key, "name") || !strcmp(key, "description"))
        snprintf(path, sizeof path, "%s", key[0] == 'n' ? "scene.name" : "scene.description");
    else
        snprintf(path, sizeof path, "%s", key);
    int ki = find_key(path), si = find_section(path);
    if (ki < 0 && si < 0) {
        node fake = {.file = "--set", .line = index, .key_line = index};
        walk w = {.e = e};
        char up[PATH_LEN];
        parent_of(path, up, sizeof up);
        return unknown_key(&w, &fake, path, find_section(up) >= 0 ? up : "");
    }

    const char *val = eq + 1;
    node *v;
    if (ki >= 0 && keys[ki].type == T_STRING) {
        /* Text is taken as written: "Case 2: fast" must not turn into a mapping. */
        if (!(v = new_node(L, N_SCALAR, "--set", index)) || !(v->text = astrndup(&L->A, val, strlen(val))))
            return nomem(L);
        v->len = strlen(val);
        v->quoted = true;
    } else {
        err_code rc = parse_doc(L, val, strlen(val), "--set", &v);
        if (rc == ERR_NOMEM)
            return rc;
        if (rc) {
            char why[sizeof e->msg];
            snprintf(why, sizeof why, "%s", e->msg);
            return err_set_at(e, ERR_SCENE_SET, "--set", index, path,
                              "cannot read the value '%.80s' (%.200s); expected a YAML scalar "
                              "or a flow list such as [0, 0, 1e-3, 1e-3]",
                              val, why);
        }
    }
    set_lines(v, index);

    /* Walk down, creating sections: a --set can switch a section on. */
    node *cur = root;
    char *part = path, *dot;
    while ((dot = strchr(part, '.'))) {
        *dot = '\0';
        node *c = child(cur, part);
        bool is_switch = c && c->kind == N_SCALAR && !c->quoted &&
                         (lower_eq(c->text, "false") || lower_eq(c->text, "off") || lower_eq(c->text, "no") ||
                          lower_eq(c->text, "true") || lower_eq(c->text, "on") || lower_eq(c->text, "yes"));
        if (!c || c->kind == N_NULL || is_switch) {
            node *m = new_node(L, N_MAP, "--set", index);
            if (!m)
                return nomem(L);
            if (c) {
                replace_child(cur, c, m);
            } else {
                if (!(m->key = astrndup(&L->A, part, strlen(part))))
                    return nomem(L);
                append(cur, m);
            }
            c = m;
        } else if (c->kind != N_MAP) {
            *dot = '.';
            return err_set_at(e, ERR_SCENE_STRUCTURE, c->file, c->line, path,
                              "cannot set a key inside '%s', which is not a mapping; expected "
                              "that section to be a mapping",
                              part);
        }
        *dot = '.';
        cur = c;
        part = dot + 1;
    }
    if (is_alt_key(key)) /* --set fracture.G_c=... replaces the eps_b a file gave */
        for (int q = 0; q < 3; q++) {
            node *o = strcmp(alt_keys[q], key) ? child(cur, alt_keys[q] + strlen("fracture.")) : NULL;
            if (o)
                remove_child(cur, o);
        }
    node *old = child(cur, part);
    if (old) {
        replace_child(cur, old, v);
        v->key_line = index;
    } else {
        if (!(v->key = astrndup(&L->A, part, strlen(part))))
            return nomem(L);
        append(cur, v);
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
            has[c] = w->key[find_key(k[c])].file != NULL;
        }
        g->has_ux = has[0], g->has_uy = has[1];
        g->kind = has[0] || has[1] ? EDGE_GRIP : has[2] || has[3] ? EDGE_TRACTION : EDGE_FREE;
        if ((has[0] || has[1]) && (has[2] || has[3]))
            return fail(w, s, e, ERR_SCENE_INCONSISTENT, has[2] ? k[2] : k[3],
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
    const char *key = alt_keys[s->fracture.input];
    if (!(t.eps_b > 0 && t.eps_b < 1))
        return fail(w, s, e, ERR_SCENE_RANGE, key,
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
    set_str(s->name, sizeof s->name, buf[0] ? buf : "scene");
}

static err_code load_core(scene_t *s, loader *L, const char *text, size_t len, const char *name,
                          const char *const *sets, int nsets, err_t *e)
{
    chain ch = {.n = 0};
    char *real = aalloc(&L->A, PATH_MAX);
    if (!real)
        return nomem(L);
    if (!realpath(name, real))
        snprintf(real, PATH_MAX, "%s", name);
    ch.real[ch.n++] = real;

    node *root;
    err_code rc = load_tree(L, text, len, name, &ch, &root);
    for (int i = 0; !rc && i < nsets; i++)
        rc = sets[i] ? apply_set(L, root, sets[i], i + 1)
                     : err_set_at(e, ERR_SCENE_SET, "--set", i + 1, "", "empty override");
    if (rc)
        return rc;

    walk w;
    memset(&w, 0, sizeof w);
    scene_t *tmp = malloc(sizeof *tmp);
    if (!tmp)
        return nomem(L);
    scene_defaults(tmp);
    set_str(tmp->path, sizeof tmp->path, name);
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
        if (w.key[find_key(alt_keys[q])].file) {
            tmp->fracture.input = alt_kind[q];
            alt_given = true;
        }
    for (int i = 0; !rc && i < NKEYS; i++) {
        char up[PATH_LEN];
        parent_of(keys[i].path, up, sizeof up);
        if ((keys[i].flags & F_ALT) && alt_given)
            continue;
        if ((keys[i].flags & F_ALT) && !w.key[i].file && section_on(tmp, find_section(up)))
            rc = fail(&w, tmp, e, ERR_SCENE_MISSING, keys[i].path,
                      "required value missing; expected one of 'eps_b: <strain>', "
                      "'G_c: <J/m^2>' or 'K_Ic: <Pa sqrt(m)>' in section '%s'", up);
        else if ((keys[i].flags & F_REQ) && !w.key[i].file && section_on(tmp, find_section(up)))
            rc = fail(&w, tmp, e, ERR_SCENE_MISSING, keys[i].path,
                      "required value missing; expected '%s: <value>' (%s) in section '%s'",
                      strrchr(keys[i].path, '.') + 1, unit_of(&keys[i])[0] ? unit_of(&keys[i]) : "",
                      up);
    }
    if (!rc) {
        if (!w.key[find_key("scene.name")].file)
            default_name(tmp);
        if (tmp->prestress.width == 0.0)
            tmp->prestress.width = tmp->plate.size / 20;
        if (!strcmp(tmp->render.colormap, "auto")) {
            /* Signed stress fields read best on a diverging map, magnitudes on a sequential one. */
            const char *f = tmp->render.field;
            set_str(tmp->render.colormap, sizeof tmp->render.colormap,
                    !strcmp(f, "sigma_max") || !strcmp(f, "sigma_min") ? "coolwarm"
                    : !strcmp(f, "fragment")                           ? "viridis"
                                                                       : "inferno");
        }
        rc = edge_kinds(&w, tmp, e);
        if (!rc)
            rc = validate(&w, tmp, e);
        if (!rc && tmp->fracture.on && tmp->fracture.input != TOUGH_EPS_B)
            rc = derive_threshold(&w, tmp, e);
        if (!rc && tmp->fracture.on) {
            /* EPS_B_TOO_LOW is found after the static stage: it names the line then. */
            static const char *const input_key[] = {"fracture.eps_b", "fracture.G_c", "fracture.K_Ic"};
            loc l = where(&w, tmp, input_key[tmp->fracture.input]);
            set_str(tmp->threshold_at.file, sizeof tmp->threshold_at.file, l.file ? l.file : tmp->path);
            tmp->threshold_at.line = l.line;
        }
    }
    if (!rc)
        memcpy(s, tmp, sizeof *s); /* padding too: equal scenes compare equal with memcmp */
    free(tmp);
    return rc;
}

bool scene_window_hits_plate(const scene_t *s, const double w[4])
{
    double R = s->plate.size / 2;
    if (s->plate.shape == PLATE_DISK) { /* the window's point nearest the centre */
        double nx = fmin(fmax(0.0, w[0]), w[2]), ny = fmin(fmax(0.0, w[1]), w[3]);
        return nx * nx + ny * ny < R * R;
    }
    return w[0] < R && w[2] > -R && w[1] < R && w[3] > -R;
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
    afree(&L.A);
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
    err_code rc = read_text(&L, path, &text, &len, &en);
    if (rc == ERR_NOMEM)
        rc = nomem(&L);
    else if (rc)
        rc = err_set_at(e, ERR_SCENE_IO, path, 0, "",
                        "cannot read the scene (%s); expected a YAML file under %d bytes",
                        en == EINVAL ? "not a regular file" : strerror(en), MAX_FILE_BYTES);
    else
        rc = load_core(s, &L, text, len, path, sets, nsets, e);
    afree(&L.A);
    if (!rc)
        e->code = ERR_OK;
    return rc;
}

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

static void write_value(FILE *f, const scene_t *s, const keydef *k)
{
    const char *p = (const char *)s + k->off;
    char b[40];
    switch (k->type) {
    case T_DOUBLE: fmt_double(b, sizeof b, *(const double *)p); fputs(b, f); break;
    case T_INT: fprintf(f, "%d", *(const int *)p); break;
    case T_U64: fprintf(f, "%llu", (unsigned long long)*(const uint64_t *)p); break;
    case T_BOOL: fputs(*(const bool *)p ? "true" : "false", f); break;
    case T_ENUM: fputs(word_of(k->words, *(const int *)p), f); break;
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
    for (int i = 0; i < NKEYS; i++) {
        char up[PATH_LEN];
        parent_of(keys[i].path, up, sizeof up);
        if (strcmp(up, prefix) != 0)
            continue;
        if ((keys[i].flags & F_ALT) && strcmp(keys[i].path, alt_keys[s->fracture.input])) {
            /* Only the key given is written, so the text reads back as the same scene. */
            if (keys[i].off == OFF(fracture.eps_b))
                fprintf(f, "%*s# eps_b: %.6g at lattice.a, from %s\n", indent, "", s->fracture.eps_b,
                        alt_keys[s->fracture.input]);
            continue;
        }
        if (keys[i].type == T_FLAWS && s->n_flaws == 0)
            continue; /* no flaws: nothing to say, and older scenes read the same */
        if (!edge_key_given(s, keys[i].off))
            continue; /* a grip's or traction's component not given: it reads back free */
        if (keys[i].type == T_WINDOW && !s->render.window_on) {
            fprintf(f, "%*s# %s: not set (the whole plate)\n", indent, "", keys[i].path + plen + 1);
            continue;
        }
        fprintf(f, "%*s%s: ", indent, "", keys[i].path + (plen ? plen + 1 : 0));
        write_value(f, s, &keys[i]);
        fputc('\n', f);
    }
    for (int i = 0; i < NSECS; i++) {
        char up[PATH_LEN];
        parent_of(sections[i].path, up, sizeof up);
        if (strcmp(up, prefix) != 0)
            continue;
        const char *name = sections[i].path + (plen ? plen + 1 : 0);
        if (!section_on(s, i)) {
            fprintf(f, "%*s# %s: absent, so off\n", indent, "", name);
            continue;
        }
        fprintf(f, "%*s%s:\n", indent, "", name);
        write_section(f, s, sections[i].path, indent + 2);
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

/* ---------------------------------------------------------------------------------------
 * The resolved values, typed, for writers that keep types (the HDF5 attributes). */

int scene_each(const scene_t *s, int (*fn)(void *ctx, const scene_value *v), void *ctx)
{
    for (int i = 0; i < NSECS; i++) {
        if (sections[i].on_off < 0)
            continue;
        char up[PATH_LEN];
        parent_of(sections[i].path, up, sizeof up);
        if (up[0] && !section_on(s, find_section(up)))
            continue;
        scene_value v = {.path = sections[i].path, .kind = SCENE_BOOL, .flag = section_on(s, i)};
        int r = fn(ctx, &v);
        if (r)
            return r;
    }
    for (int i = 0; i < NKEYS; i++) {
        const keydef *k = &keys[i];
        char up[PATH_LEN];
        parent_of(k->path, up, sizeof up);
        if (!section_on(s, find_section(up)))
            continue;
        const char *p = (const char *)s + k->off;
        scene_value v = {.path = k->path};
        switch (k->type) {
        case T_DOUBLE: v.kind = SCENE_REAL, v.real = *(const double *)p; break;
        case T_INT: v.kind = SCENE_INT, v.integer = *(const int *)p; break;
        case T_U64: v.kind = SCENE_UINT, v.uinteger = *(const uint64_t *)p; break;
        case T_BOOL: v.kind = SCENE_BOOL, v.flag = *(const bool *)p; break;
        case T_ENUM: v.kind = SCENE_TEXT, v.text = word_of(k->words, *(const int *)p); break;
        case T_WORD:
        case T_STRING: v.kind = SCENE_TEXT, v.text = p; break;
        case T_TIMES: v.kind = SCENE_REALS, v.reals = s->output.times, v.nreals = s->output.n_times; break;
        case T_RANGE:
            if (strcmp(s->render.range, "fixed")) {
                v.kind = SCENE_TEXT, v.text = s->render.range;
            } else {
                v.kind = SCENE_REALS, v.nreals = 2;
                v.pair[0] = s->render.vmin, v.pair[1] = s->render.vmax;
                v.reals = v.pair;
            }
            break;
        case T_WINDOW:
            if (!s->render.window_on)
                continue;
            v.kind = SCENE_REALS, v.reals = s->render.window, v.nreals = 4;
            break;
        case T_FLAWS: /* x, y, length, angle of each flaw in turn */
            if (!s->n_flaws)
                continue;
            v.kind = SCENE_REALS, v.reals = &s->flaws[0].x, v.nreals = 4 * s->n_flaws;
            break;
        }
        int r = fn(ctx, &v);
        if (r)
            return r;
    }
    return 0;
}

void scene_key_text(const scene_t *s, int i, char *buf, size_t cap)
{
    if (cap == 0)
        return;
    buf[0] = '\0';
    if (i < 0 || i >= NKEYS)
        return;
    char up[PATH_LEN];
    parent_of(keys[i].path, up, sizeof up);
    if (!section_on(s, find_section(up))) {
        snprintf(buf, cap, "absent (section %s off)", up);
        return;
    }
    FILE *f = fmemopen(buf, cap, "w");
    if (!f)
        return;
    write_value(f, s, &keys[i]);
    fclose(f);
    buf[cap - 1] = '\0';
}
