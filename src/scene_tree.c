/* scene_tree.c: a scene file as a tree: libyaml events to nodes with their file and line, base
 * files merged under the child, --set overrides (docs/scenes.md, Base files and overrides). */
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
 * Arena: every node and string of one load lives here and is freed at once, so that no
 * error path can leak. */

void *scene_aalloc(arena *A, size_t n)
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
    char *d = scene_aalloc(A, n + 1);
    if (d) {
        memcpy(d, s, n);
        d[n] = '\0';
    }
    return d;
}

void scene_afree(arena *A)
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

err_code scene_nomem(loader *L) { return err_set(L->e, ERR_NOMEM, "out of memory reading the scene"); }

static node *new_node(loader *L, nkind kind, const char *file, int line)
{
    if (++L->nodes > 200000)
        return NULL;
    node *n = scene_aalloc(&L->A, sizeof *n);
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
const char *scene_describe(const node *n, char *buf, size_t size)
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
        return scene_nomem(c->L);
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

void scene_join_path(char *out, size_t size, const char *prefix, const char *key)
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
            return scene_nomem(L);
        break;
    }
    case YAML_SEQUENCE_START_EVENT:
        yaml_event_delete(ev);
        if (!(n = new_node(L, N_SEQ, c->file, line)))
            return scene_nomem(L);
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
            return scene_nomem(L);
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
                return scene_nomem(L);
            char sub[PATH_LEN];
            scene_join_path(sub, sizeof sub, path, key);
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
        return scene_nomem(L);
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
            rc = scene_nomem(L);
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
 * Files, base inheritance, overrides. */

err_code scene_read_text(loader *L, const char *path, char **text, size_t *len, int *err_no)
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
    char *buf = scene_aalloc(&L->A, MAX_FILE_BYTES + 1);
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
                return scene_nomem(L);
            replace_child(root, sc, m);
            sc = m;
        }
        if (!sc) {
            if (!(sc = new_node(L, N_MAP, v->file, v->key_line)))
                return scene_nomem(L);
            if (!(sc->key = astrndup(&L->A, "scene", 5)))
                return scene_nomem(L);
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
        scene_join_path(path, sizeof path, "fracture", c->key);
        if (!scene_is_alt_key(path))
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
        any = any || child(sf, scene_alt_keys[q] + strlen("fracture.")) != NULL;
    for (int q = 0; any && q < 3; q++) {
        node *o = child(df, scene_alt_keys[q] + strlen("fracture."));
        if (o)
            remove_child(df, o);
    }
}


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
    char *path = scene_aalloc(&L->A, dl + b->len + 1);
    if (!path)
        return scene_nomem(L);
    memcpy(path, file, dl);
    memcpy(path + dl, b->text, b->len + 1);

    char *real = scene_aalloc(&L->A, PATH_MAX);
    if (!real)
        return scene_nomem(L);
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
    err_code rc = scene_read_text(L, path, &text, &len, &en);
    if (rc == ERR_NOMEM)
        return scene_nomem(L);
    if (rc)
        return err_set_at(e, ERR_SCENE_IO, b->file, b->line, "base",
                          "cannot read base scene '%s' (%s); expected a YAML file under %d bytes",
                          path, en == EINVAL ? "not a regular file" : strerror(en), MAX_FILE_BYTES);
    ch->real[ch->n++] = real;
    node *base;
    rc = scene_load_tree(L, text, len, path, ch, &base);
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

err_code scene_load_tree(loader *L, const char *text, size_t len, const char *file, chain *ch,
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

err_code scene_apply_set(loader *L, node *root, const char *arg, int index)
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
    int ki = scene_find_key(path), si = scene_find_section(path);
    if (ki < 0 && si < 0) {
        node fake = {.file = "--set", .line = index, .key_line = index};
        walk w = {.e = e};
        char up[PATH_LEN];
        scene_parent_of(path, up, sizeof up);
        return scene_unknown_key(&w, &fake, path, scene_find_section(up) >= 0 ? up : "");
    }

    const char *val = eq + 1;
    node *v;
    if (ki >= 0 && scene_keys[ki].type == T_STRING) {
        /* Text is taken as written: "Case 2: fast" must not turn into a mapping. */
        if (!(v = new_node(L, N_SCALAR, "--set", index)) || !(v->text = astrndup(&L->A, val, strlen(val))))
            return scene_nomem(L);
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
                         (scene_lower_eq(c->text, "false") || scene_lower_eq(c->text, "off") || scene_lower_eq(c->text, "no") ||
                          scene_lower_eq(c->text, "true") || scene_lower_eq(c->text, "on") || scene_lower_eq(c->text, "yes"));
        if (!c || c->kind == N_NULL || is_switch) {
            node *m = new_node(L, N_MAP, "--set", index);
            if (!m)
                return scene_nomem(L);
            if (c) {
                replace_child(cur, c, m);
            } else {
                if (!(m->key = astrndup(&L->A, part, strlen(part))))
                    return scene_nomem(L);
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
    if (scene_is_alt_key(key)) /* --set fracture.G_c=... replaces the eps_b a file gave */
        for (int q = 0; q < 3; q++) {
            node *o = strcmp(scene_alt_keys[q], key) ? child(cur, scene_alt_keys[q] + strlen("fracture.")) : NULL;
            if (o)
                remove_child(cur, o);
        }
    node *old = child(cur, part);
    if (old) {
        replace_child(cur, old, v);
        v->key_line = index;
    } else {
        if (!(v->key = astrndup(&L->A, part, strlen(part))))
            return scene_nomem(L);
        append(cur, v);
    }
    return ERR_OK;
}

