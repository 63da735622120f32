/* scene_impl.h: what the parts of the scene reader share (src/scene.c and scene_tree.c,
 * scene_schema.c, scene_check.c, scene_write.c): the document tree, the schema table's rows
 * and the walk's record of where each key stood.  Private to those files; the rest of rupert
 * uses scene.h.  Implements docs/scenes.md. */
#ifndef RUPERT_SCENE_IMPL_H
#define RUPERT_SCENE_IMPL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "scene.h"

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

/* Room in the walk's tables: the schema (scene_schema.c) checks that it fits. */
#define SCENE_MAX_KEYS 320
#define SCENE_MAX_SECS 32

typedef struct achunk {
    struct achunk *next;
    max_align_t data[];
} achunk;

typedef struct arena {
    achunk *head;
    size_t bytes;
} arena;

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

typedef struct chain {
    const char *real[MAX_BASE_DEPTH + 1];
    int n;
} chain;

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

typedef struct loc {
    const char *file; /* NULL: not given */
    int line;
} loc;

typedef struct walk {
    scene_t *s;
    err_t *e;
    const char *top; /* the scene's own file name */
    loc key[SCENE_MAX_KEYS];
    loc sec[SCENE_MAX_SECS];
    loc flaw[SCENE_MAX_FLAWS]; /* where each flaw of the list is */
} walk;

/* The schema (scene_schema.c): one row per key, one per section, the threshold's three
 * alternative keys. */
extern const keydef scene_keys[];
extern const secdef scene_sections[];
extern const char *const scene_alt_keys[];
extern const int scene_nkeys, scene_nsecs;

#define OFF(f) offsetof(scene_t, f)
#define SZ(f) sizeof(((scene_t *)0)->f)

/* scene_tree.c: the arena, the tree, files, base files and --set. */
void *scene_aalloc(arena *A, size_t n);
void scene_afree(arena *A);
const char *scene_describe(const node *n, char *buf, size_t size);
void scene_join_path(char *out, size_t size, const char *prefix, const char *key);
err_code scene_read_text(loader *L, const char *path, char **text, size_t *len, int *err_no);
err_code scene_load_tree(loader *L, const char *text, size_t len, const char *file, chain *ch,
                          node **out);
err_code scene_apply_set(loader *L, node *root, const char *arg, int index);
err_code scene_nomem(loader *L);

/* scene_schema.c: rows by path, sections, names, defaults. */
int scene_find_key(const char *path);
int scene_find_section(const char *path);
bool scene_is_alt_key(const char *path);
void scene_parent_of(const char *path, char *out, size_t size);
bool scene_section_on(const scene_t *s, int si);
const char *scene_word_of(const char *const *w, int k);
void scene_set_str(char *dst, size_t size, const char *src);
const char *scene_unit_of(const keydef *k);

/* scene.c: the walk, and the suggestion for an unknown key. */
int scene_lower_eq(const char *a, const char *b);
err_code scene_unknown_key(walk *w, const node *n, const char *path, const char *prefix);

/* scene_check.c: where a key stood, the error at it, the whole-scene checks. */
loc scene_where(const walk *w, const scene_t *s, const char *path);
err_code scene_validate_walk(const walk *w, const scene_t *s, err_t *e);
err_code scene_fail(const walk *w, const scene_t *s, err_t *e, err_code code, const char *key,
                     const char *fmt, ...) __attribute__((format(printf, 6, 7)));

/* scene_write.c: one key's value as YAML. */
void scene_write_value(FILE *f, const scene_t *s, const keydef *k);

#endif
