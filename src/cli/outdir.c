/* outdir.c: the output folder's manifest, --force that removes only what it lists, and the
 * folder's lock.  Every walk goes through folder descriptors opened with O_NOFOLLOW, so no
 * symbolic link inside the folder is ever followed, read or removed through. */
#define _GNU_SOURCE /* fallocate */
#include "outdir.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "clock.h"

#define MANIFEST_TMP ".rupert-manifest.tmp"
#define MANIFEST_RESERVE (256 * 1024) /* bytes the lock file keeps for the manifest */

/* --- sorted lists of relative paths ---------------------------------------------------- */

typedef struct list {
    char **v;
    size_t n, cap;
    bool failed;
} list;

static void list_add(list *l, const char *s)
{
    if (l->failed)
        return;
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 64;
        char **v = realloc(l->v, cap * sizeof *v);
        if (!v) {
            l->failed = true;
            return;
        }
        l->v = v, l->cap = cap;
    }
    if (!(l->v[l->n] = strdup(s)))
        l->failed = true;
    else
        l->n++;
}

static void free_strings(char **v, size_t n)
{
    for (size_t k = 0; k < n; k++)
        free(v[k]);
    free(v);
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

static void list_sort(list *l)
{
    if (l->n)
        qsort(l->v, l->n, sizeof *l->v, cmp_str);
}

static bool has(char *const *v, size_t n, const char *s)
{
    return n && bsearch(&s, v, n, sizeof *v, cmp_str) != NULL;
}

/* --- scanning ------------------------------------------------------------------------------ */

static bool bookkeeping(const char *rel)
{
    return !strcmp(rel, OUTDIR_MANIFEST) || !strcmp(rel, OUTDIR_LOCK) || !strcmp(rel, MANIFEST_TMP);
}

/* Every entry under the folder fd, relative paths: folders end in '/', and anything that is
 * neither a regular file nor a folder (a symbolic link, a FIFO) ends in '@', which no
 * manifest line can match.  The bookkeeping files are left out. */
static err_code scan(int fd, const char *prefix, list *out, err_t *e)
{
    int dup_fd = dup(fd);
    DIR *dp = dup_fd >= 0 ? fdopendir(dup_fd) : NULL;
    if (!dp) {
        if (dup_fd >= 0)
            close(dup_fd);
        return err_set(e, ERR_IO, "cannot list the folder %s: %s", prefix[0] ? prefix : ".", strerror(errno));
    }
    err_code rc = ERR_OK;
    struct dirent *de;
    while (!rc && (de = readdir(dp))) {
        if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, ".."))
            continue;
        size_t len = strlen(prefix) + strlen(de->d_name) + 2;
        char *rel = malloc(len);
        if (!rel) {
            rc = err_set(e, ERR_NOMEM, "cannot list a folder");
            break;
        }
        snprintf(rel, len, "%s%s", prefix, de->d_name);
        struct stat sb;
        if (bookkeeping(rel)) {
            free(rel);
            continue;
        }
        if (fstatat(fd, de->d_name, &sb, AT_SYMLINK_NOFOLLOW) != 0) {
            free(rel);
            continue; /* gone since readdir */
        }
        if (S_ISDIR(sb.st_mode)) {
            strcat(rel, "/");
            list_add(out, rel);
            int sub = openat(fd, de->d_name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
            if (sub >= 0) {
                rc = scan(sub, rel, out, e);
                close(sub);
            }
        } else {
            if (!S_ISREG(sb.st_mode))
                strcat(rel, "@");
            list_add(out, rel);
        }
        free(rel);
    }
    closedir(dp);
    if (!rc && out->failed)
        rc = err_set(e, ERR_NOMEM, "cannot list a folder");
    return rc;
}

/* A manifest line is a path inside the folder: relative, no empty, "." or ".." part. */
static bool inside(const char *p)
{
    if (!p[0] || p[0] == '/')
        return false;
    const char *s = p;
    while (*s) {
        const char *q = strchr(s, '/');
        size_t n = q ? (size_t)(q - s) : strlen(s);
        if (n == 0 || (n == 1 && s[0] == '.') || (n == 2 && s[0] == '.' && s[1] == '.'))
            return false;
        if (!q)
            break;
        s = q + 1;
    }
    return true;
}

/* Reads DIR/.rupert-manifest into out (sorted); *found false when there is none. */
static err_code read_manifest(int fd, const char *dir, list *out, bool *found, err_t *e)
{
    *found = false;
    int mfd = openat(fd, OUTDIR_MANIFEST, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (mfd < 0) {
        if (errno == ENOENT)
            return ERR_OK;
        return err_set(e, ERR_OUTPUT_EXISTS, "cannot read %s/%s: %s", dir, OUTDIR_MANIFEST, strerror(errno));
    }
    FILE *f = fdopen(mfd, "r");
    if (!f) {
        close(mfd);
        return err_set(e, ERR_IO, "cannot read %s/%s: %s", dir, OUTDIR_MANIFEST, strerror(errno));
    }
    *found = true;
    char *line = NULL;
    size_t cap = 0;
    ssize_t n;
    int lineno = 0;
    err_code rc = ERR_OK;
    while (!rc && (n = getline(&line, &cap, f)) >= 0) {
        lineno++;
        if (n && line[n - 1] == '\n')
            line[--n] = '\0';
        if (!line[0] || line[0] == '#')
            continue;
        if (!inside(line))
            rc = err_set(e, ERR_OUTPUT_EXISTS,
                         "%s/%s line %d, '%.200s', is not a path inside the folder; nothing is removed",
                         dir, OUTDIR_MANIFEST, lineno, line);
        else
            list_add(out, line);
    }
    free(line);
    fclose(f);
    if (!rc && out->failed)
        rc = err_set(e, ERR_NOMEM, "cannot read %s/%s", dir, OUTDIR_MANIFEST);
    list_sort(out);
    return rc;
}

/* --- checks ------------------------------------------------------------------------------- */

/* Whether a is b or a folder holding b (both resolved). */
static bool holds(const char *a, const char *b)
{
    size_t n = strlen(a);
    if (strncmp(a, b, n) != 0)
        return false;
    return b[n] == '\0' || b[n] == '/' || (n == 1 && a[0] == '/');
}

/* The pid that holds the lock, as it wrote it into the lock file (0: not yet written). */
static long holder_pid(int fd)
{
    for (int k = 0; k < 20; k++) {
        char b[32] = "";
        ssize_t n = pread(fd, b, sizeof b - 1, 0);
        if (n > 0) {
            b[n] = '\0';
            long pid = strtol(b, NULL, 10);
            if (pid > 0)
                return pid;
        }
        usleep(10000);
    }
    return 0;
}

static err_code busy(const char *path, long pid, err_t *e)
{
    if (pid)
        return err_set(e, ERR_OUTPUT_BUSY, "output folder %s is in use by another rupert run (pid %ld); "
                       "nothing is written there", path, pid);
    return err_set(e, ERR_OUTPUT_BUSY, "output folder %s is in use by another rupert run; nothing is "
                   "written there", path);
}

/* ERR_OUTPUT_BUSY when a run holds the folder's lock; creates nothing. */
static err_code check_lock(int fd, const char *path, err_t *e)
{
    int lfd = openat(fd, OUTDIR_LOCK, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (lfd < 0)
        return ERR_OK;
    err_code rc = ERR_OK;
    if (flock(lfd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK)
        rc = busy(path, holder_pid(lfd), e);
    close(lfd); /* and with it the lock, if this took it */
    return rc;
}

/* An entry's name for a message: the '@' of the scan becomes words. */
static const char *shown(const char *rel, char *buf, size_t cap)
{
    size_t n = strlen(rel);
    if (n && rel[n - 1] == '@')
        snprintf(buf, cap, "%.*s (a symbolic link or special file)", (int)(n - 1), rel);
    else
        snprintf(buf, cap, "%s", rel);
    return buf;
}

static err_code check_fd(int fd, const char *path, const outdir_opts *o, err_t *e)
{
    char name[600];
    list ents = {0}, man = {0};
    bool found = false;
    err_code rc = scan(fd, "", &ents, e);
    if (!rc)
        rc = read_manifest(fd, path, &man, &found, e);
    list_sort(&ents);
    if (!rc && ents.n && (o->mode == OUTDIR_NEW || o->mode == OUTDIR_FORCE)) {
        const char *foreign = NULL;
        for (size_t k = 0; k < ents.n && !foreign; k++)
            if (!has(man.v, man.n, ents.v[k]))
                foreign = ents.v[k];
        if (o->mode == OUTDIR_NEW && found && !foreign)
            rc = err_set(e, ERR_OUTPUT_EXISTS, "output folder %s holds an earlier run; it is not overwritten",
                         path);
        else if (o->mode == OUTDIR_NEW)
            rc = err_set(e, ERR_OUTPUT_FOREIGN,
                         "output folder %s is not empty and holds %s%s, which no rupert run wrote; "
                         "nothing is written there%s",
                         path, shown(foreign, name, sizeof name), found ? "" : " (it has no " OUTDIR_MANIFEST ")",
                         found ? "" : ", and --force removes nothing from it");
        else if (foreign)
            rc = err_set(e, ERR_OUTPUT_FOREIGN,
                         "output folder %s holds %s, which %s; --force removes only what a rupert run "
                         "wrote, so nothing is removed: move it, or give another --out",
                         path, shown(foreign, name, sizeof name),
                         found ? "its manifest (" OUTDIR_MANIFEST ") does not list"
                               : "no rupert run wrote (the folder has no " OUTDIR_MANIFEST ")");
    }
    free_strings(ents.v, ents.n);
    free_strings(man.v, man.n);
    return rc;
}

err_code outdir_check(const char *path, const outdir_opts *o, err_t *e)
{
    size_t len = strlen(path);
    if (len == 0 || len > OUTDIR_PATH_MAX)
        return err_set(e, ERR_CLI, "the output folder path is %zu bytes long; expected 1 to %d bytes",
                       len, OUTDIR_PATH_MAX);
    struct stat sb;
    if (lstat(path, &sb) != 0) {
        if (errno != ENOENT)
            return err_set(e, ERR_IO, "cannot examine %s: %s", path, strerror(errno));
        if (o->mode == OUTDIR_CONTINUE || o->mode == OUTDIR_ADD)
            return err_set(e, o->mode == OUTDIR_CONTINUE ? ERR_RESTART : ERR_CLI,
                           "%s: no such run folder", path);
        return ERR_OK; /* made by outdir_open */
    }
    if (S_ISLNK(sb.st_mode) && stat(path, &sb) != 0)
        return err_set(e, ERR_OUTPUT_EXISTS, "%s is a symbolic link to nothing (%s); expected a folder", path,
                       strerror(errno));
    if (!S_ISDIR(sb.st_mode))
        return err_set(e, ERR_OUTPUT_EXISTS, "%s exists and is not a folder", path);
    char *real = realpath(path, NULL);
    if (!real)
        return err_set(e, ERR_IO, "cannot resolve %s: %s", path, strerror(errno));
    err_code rc = ERR_OK;
    if (strlen(real) > OUTDIR_PATH_MAX)
        rc = err_set(e, ERR_CLI, "the output folder %s resolves to a path of %zu bytes; expected at most %d",
                     path, strlen(real), OUTDIR_PATH_MAX);
    if (!rc && o->mode == OUTDIR_FORCE) {
        char *cwd = realpath(".", NULL);
        char *scene = o->scene ? realpath(o->scene, NULL) : NULL;
        if (cwd && holds(real, cwd))
            rc = err_set(e, ERR_CLI, "--force refuses the output folder %s: it is the working folder%s", path,
                         strcmp(real, cwd) ? " or holds it" : "");
        else if (scene && holds(real, scene))
            rc = err_set(e, ERR_CLI, "--force refuses the output folder %s: it holds the scene being run, %s",
                         path, o->scene);
        free(cwd), free(scene);
    }
    free(real);
    if (rc)
        return rc;
    int fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return err_set(e, ERR_IO, "cannot open the folder %s: %s", path, strerror(errno));
    rc = check_lock(fd, path, e);
    if (!rc)
        rc = check_fd(fd, path, o, e);
    close(fd);
    return rc;
}

/* --- open, lock, begin, note, close ----------------------------------------------------- */

/* mkdir -p, noting in d which folders this process made (to take back on a refusal). */
static err_code make_folders(outdir *d, const char *path, err_t *e)
{
    char *tmp = strdup(path);
    if (!tmp)
        return err_set(e, ERR_NOMEM, "cannot create %s", path);
    err_code rc = ERR_OK;
    size_t len = strlen(tmp);
    for (size_t k = 1; k <= len && !rc; k++) {
        if (tmp[k] != '/' && tmp[k] != '\0')
            continue;
        char c = tmp[k];
        tmp[k] = '\0';
        if (mkdir(tmp, 0777) == 0) {
            if (d->nmade < (int)(sizeof d->made / sizeof d->made[0]))
                d->made[d->nmade++] = strdup(tmp);
        } else if (errno != EEXIST) {
            rc = err_set(e, ERR_IO, "cannot create folder %s: %s", tmp, strerror(errno));
        }
        tmp[k] = c;
    }
    free(tmp);
    return rc;
}

static void unmake_folders(outdir *d, bool remove)
{
    while (d->nmade > 0) {
        char *p = d->made[--d->nmade];
        if (p && remove)
            rmdir(p);
        free(p);
    }
}

static int dir_fd(const outdir *d) { return open(d->path, O_RDONLY | O_DIRECTORY | O_CLOEXEC); }

static err_code take_lock(outdir *d, int dfd, err_t *e)
{
    for (int attempt = 0; attempt < 100; attempt++) {
        bool fresh = true;
        int fd = openat(dfd, OUTDIR_LOCK, O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
        if (fd < 0 && errno == EEXIST) {
            fresh = false;
            fd = openat(dfd, OUTDIR_LOCK, O_RDWR | O_NOFOLLOW | O_CLOEXEC);
        }
        if (fd < 0) {
            if (errno == ENOENT)
                continue; /* removed by its holder between the two opens */
            return err_set(e, ERR_IO, "cannot open the lock file %s/%s: %s", d->path, OUTDIR_LOCK, strerror(errno));
        }
        if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
            int err = errno;
            long pid = err == EWOULDBLOCK ? holder_pid(fd) : 0;
            close(fd);
            if (err != EWOULDBLOCK)
                return err_set(e, ERR_IO, "cannot lock %s/%s: %s", d->path, OUTDIR_LOCK, strerror(err));
            return busy(d->path, pid, e);
        }
        /* Locked; but the holder before us may have removed the file (its last act) after we
         * opened it: then the lock is on a file nobody else will open, and we try again. */
        struct stat a, b;
        if (fstat(fd, &a) != 0 || fstatat(dfd, OUTDIR_LOCK, &b, AT_SYMLINK_NOFOLLOW) != 0 || a.st_ino != b.st_ino ||
            a.st_dev != b.st_dev) {
            close(fd);
            continue;
        }
        char pid[32];
        int n = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
        if (ftruncate(fd, 0) != 0 || pwrite(fd, pid, (size_t)n, 0) != n) {
            int err = errno;
            if (fresh)
                unlinkat(dfd, OUTDIR_LOCK, 0);
            close(fd);
            return err_set(e, ERR_IO, "cannot write the lock file %s/%s: %s", d->path, OUTDIR_LOCK, strerror(err));
        }
        /* Room for the manifest on a disk that fills: blocks the lock file holds beyond its
         * size (its size stays the pid's), given back when a manifest cannot be rewritten. */
        (void)fallocate(fd, FALLOC_FL_KEEP_SIZE, 0, MANIFEST_RESERVE);
        d->lock_fd = fd;
        d->lock_made = fresh;
        return ERR_OK;
    }
    return err_set(e, ERR_OUTPUT_BUSY, "cannot take the lock of %s: it keeps being replaced", d->path);
}

static void release_lock(outdir *d)
{
    if (d->lock_fd < 0)
        return;
    int dfd = dir_fd(d);
    if (dfd >= 0) {
        unlinkat(dfd, OUTDIR_LOCK, 0); /* while still held: see take_lock */
        close(dfd);
    }
    close(d->lock_fd);
    d->lock_fd = -1;
}

static void drop(outdir *d)
{
    free_strings(d->pre, d->npre);
    free_strings(d->own, d->nown);
    free(d->path);
    d->pre = d->own = NULL;
    d->npre = d->nown = 0;
    d->path = NULL;
}

err_code outdir_open(outdir *d, const char *path, const outdir_opts *o, err_t *e)
{
    memset(d, 0, sizeof *d);
    d->lock_fd = -1;
    d->mode = o->mode;
    err_code rc = outdir_check(path, o, e);
    if (rc)
        return rc;
    if (!(d->path = strdup(path)))
        return err_set(e, ERR_NOMEM, "cannot keep the folder name");
    if ((rc = make_folders(d, path, e))) {
        unmake_folders(d, true);
        drop(d);
        return rc;
    }
    d->created = d->nmade > 0;
    int dfd = dir_fd(d);
    if (dfd < 0)
        rc = err_set(e, ERR_IO, "cannot open the folder %s: %s", path, strerror(errno));
    if (!rc)
        rc = take_lock(d, dfd, e);
    /* Again under the lock: a run that held it may have written since the first look. */
    if (!rc)
        rc = check_fd(dfd, path, o, e);
    list pre = {0}, own = {0};
    bool found;
    if (!rc)
        rc = scan(dfd, "", &pre, e);
    if (!rc)
        rc = read_manifest(dfd, path, &own, &found, e);
    if (dfd >= 0)
        close(dfd);
    list_sort(&pre);
    /* What is there and listed is ours (kept under CONTINUE, removed under FORCE); what is
     * there and not listed is someone else's, and stays out of the manifest for good. */
    static const char *const continued[] = {"run.h5", "static.h5", "summary.json", "scene.yaml", "run.xmf",
                                            "static.xmf"};
    size_t k = 0;
    for (size_t q = 0; q < pre.n; q++) {
        /* The files a continued run rewrites are its own, listed or not (a run killed
         * before its manifest named them). */
        bool claim = false;
        for (size_t c = 0; o->mode == OUTDIR_CONTINUE && c < sizeof continued / sizeof continued[0]; c++)
            claim |= !strcmp(pre.v[q], continued[c]);
        if (claim || has(own.v, own.n, pre.v[q]))
            free(pre.v[q]);
        else
            pre.v[k++] = pre.v[q];
    }
    pre.n = k;
    d->pre = pre.v, d->npre = pre.n;
    d->own = own.v, d->nown = own.n;
    if (rc) {
        outdir_close(d, false, NULL);
        return rc;
    }
    return ERR_OK;
}

/* Removes the listed entry rel under dfd: a regular file, or a folder once empty; through
 * folders opened without following links, so nothing outside is reached. */
static err_code remove_entry(int dfd, const char *dir, const char *rel, err_t *e)
{
    char *p = strdup(rel);
    if (!p)
        return err_set(e, ERR_NOMEM, "cannot remove %s/%s", dir, rel);
    size_t len = strlen(p);
    bool folder = len && p[len - 1] == '/';
    if (folder)
        p[--len] = '\0';
    int fd = dup(dfd);
    char *s = p, *slash;
    err_code rc = ERR_OK;
    while (fd >= 0 && (slash = strchr(s, '/'))) {
        *slash = '\0';
        int sub = openat(fd, s, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
        close(fd);
        fd = sub; /* a part that is no longer a real folder: the entry is not there */
        s = slash + 1;
    }
    if (fd >= 0) {
        struct stat sb;
        if (fstatat(fd, s, &sb, AT_SYMLINK_NOFOLLOW) == 0) {
            int r = 0;
            if (folder && S_ISDIR(sb.st_mode))
                r = unlinkat(fd, s, AT_REMOVEDIR);
            else if (!folder && S_ISREG(sb.st_mode))
                r = unlinkat(fd, s, 0);
            if (r != 0 && errno != ENOENT && errno != ENOTEMPTY && errno != EEXIST)
                rc = err_set(e, ERR_IO, "cannot remove %s/%s: %s", dir, rel, strerror(errno));
        }
        close(fd);
    }
    free(p);
    return rc;
}

err_code outdir_begin(outdir *d, err_t *e)
{
    if (d->began)
        return ERR_OK;
    if (d->mode == OUTDIR_FORCE && d->nown) {
        int dfd = dir_fd(d);
        if (dfd < 0)
            return err_set(e, ERR_IO, "cannot open the folder %s: %s", d->path, strerror(errno));
        err_code rc = ERR_OK;
        /* Reverse order: a folder's files before the folder. */
        for (size_t k = d->nown; k-- > 0 && !rc;)
            rc = remove_entry(dfd, d->path, d->own[k], e);
        if (!rc && unlinkat(dfd, OUTDIR_MANIFEST, 0) != 0 && errno != ENOENT)
            rc = err_set(e, ERR_IO, "cannot remove %s/%s: %s", d->path, OUTDIR_MANIFEST, strerror(errno));
        close(dfd);
        if (rc)
            return rc;
        free_strings(d->own, d->nown);
        d->own = NULL, d->nown = 0;
    }
    d->began = true;
    return outdir_note(d, true, e);
}

err_code outdir_note(outdir *d, bool now, err_t *e)
{
    if (!d->began)
        return ERR_OK;
    double t = clock_seconds();
    if (!now && t - d->last_note < 2.0)
        return ERR_OK;
    d->last_note = t;
    int dfd = dir_fd(d);
    if (dfd < 0)
        return err_set(e, ERR_IO, "cannot open the folder %s: %s", d->path, strerror(errno));
    list ents = {0};
    err_code rc = scan(dfd, "", &ents, e);
    list_sort(&ents);
    size_t k = 0;
    for (size_t q = 0; q < ents.n; q++) {
        size_t len = strlen(ents.v[q]);
        if (ents.v[q][len - 1] == '@' || has(d->pre, d->npre, ents.v[q]))
            free(ents.v[q]); /* not ours: someone else's, or a link, which rupert never makes */
        else
            ents.v[k++] = ents.v[q];
    }
    ents.n = k;
    if (!rc) {
        int fd = openat(dfd, MANIFEST_TMP, O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0666);
        FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
        if (!f) {
            if (fd >= 0)
                close(fd);
            rc = err_set(e, ERR_IO, "cannot write %s/%s: %s", d->path, MANIFEST_TMP, strerror(errno));
        } else {
            fputs("# What rupert wrote into this folder, one path a line.  rupert run --force removes\n"
                  "# these and nothing else.\n", f);
            for (size_t q = 0; q < ents.n; q++)
                fprintf(f, "%s\n", ents.v[q]);
            bool ok = !ferror(f);
            errno = 0;
            ok = fclose(f) == 0 && ok;
            if (!ok || renameat(dfd, MANIFEST_TMP, dfd, OUTDIR_MANIFEST) != 0) {
                int err = errno;
                unlinkat(dfd, MANIFEST_TMP, 0); /* never left behind: the last whole manifest stays */
                if ((err == ENOSPC || err == EDQUOT) && d->lock_fd >= 0 && !d->reserve_spent) {
                    /* The lock file's reserve goes to the manifest, once. */
                    d->reserve_spent = true;
                    (void)fallocate(d->lock_fd, FALLOC_FL_PUNCH_HOLE | FALLOC_FL_KEEP_SIZE, 0, MANIFEST_RESERVE);
                    close(dfd);
                    free_strings(ents.v, ents.n);
                    return outdir_note(d, true, e);
                }
                rc = err == ENOSPC || err == EDQUOT
                         ? err_set(e, ERR_DISK_FULL, "the disk of %s is full: its manifest %s could not be rewritten; "
                                   "the last one written stays", d->path, OUTDIR_MANIFEST)
                         : err_set(e, ERR_IO, "cannot write %s/%s: %s", d->path, OUTDIR_MANIFEST,
                                   err ? strerror(err) : "a write failed");
            }
        }
    }
    close(dfd);
    if (!rc) {
        free_strings(d->own, d->nown);
        d->own = ents.v, d->nown = ents.n;
    } else {
        free_strings(ents.v, ents.n);
    }
    return rc;
}

err_code outdir_close(outdir *d, bool keep, err_t *e)
{
    err_t ignore = {0};
    err_code rc = ERR_OK;
    if (!d->path)
        return ERR_OK;
    if (keep && d->began)
        rc = outdir_note(d, true, e ? e : &ignore);
    release_lock(d);
    unmake_folders(d, !keep && !d->began);
    drop(d);
    return rc;
}

/* --- folders a command adds to ------------------------------------------------------------- */

static outdir *tracked;
static size_t ntracked;

err_code outdir_track(const char *dir, err_t *e)
{
    for (size_t k = 0; k < ntracked; k++)
        if (!strcmp(tracked[k].path, dir))
            return ERR_OK;
    outdir *t = realloc(tracked, (ntracked + 1) * sizeof *t);
    if (!t)
        return err_set(e, ERR_NOMEM, "cannot keep the folder %s", dir);
    tracked = t;
    outdir_opts o = {.mode = OUTDIR_ADD};
    err_code rc = outdir_open(&tracked[ntracked], dir, &o, e);
    if (!rc && (rc = outdir_begin(&tracked[ntracked], e)))
        outdir_close(&tracked[ntracked], false, NULL);
    if (!rc)
        ntracked++;
    return rc;
}

void outdir_track_end(void)
{
    for (size_t k = 0; k < ntracked; k++) {
        err_t e = {0};
        if (outdir_close(&tracked[k], true, &e))
            fprintf(stderr, "rupert: warning: %s\n", e.msg);
    }
    free(tracked);
    tracked = NULL;
    ntracked = 0;
}
