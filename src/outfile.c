/* outfile.c: text files written with their errors reported. */
#define _XOPEN_SOURCE 700
#include "outfile.h"

#include <errno.h>
#include <ftw.h>
#include <libgen.h>
#include <limits.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

FILE *outfile_open(const char *path, err_t *e)
{
    FILE *f = fopen(path, "w");
    if (!f)
        err_set(e, ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return f;
}

err_code outfile_close(FILE *f, const char *path, err_t *e)
{
    if (!f)
        return ERR_OK;
    bool failed = ferror(f) != 0;
    errno = 0;
    bool closed = fclose(f) == 0; /* flushes the rest, which fails again on a full disk */
    if (failed || !closed) {
        int err = errno;
        struct stat sb;
        if (stat(path, &sb) == 0 && S_ISREG(sb.st_mode))
            unlink(path); /* a file cut short, never a device such as /dev/full */
        if (err == ENOSPC || err == EDQUOT) {
            char what[1200];
            snprintf(what, sizeof what, "%s could not be written, and is not left cut short", path);
            return outfile_disk_full(path, e, what);
        }
        return err_set(e, ERR_IO, "cannot write %s: %s; it is not left cut short", path,
                       err ? strerror(err) : "a write failed");
    }
    return ERR_OK;
}

/* The nearest existing folder of path, resolved. */
static bool existing_dir(const char *path, char *out, size_t cap)
{
    char buf[PATH_MAX];
    snprintf(buf, sizeof buf, "%s", path[0] ? path : ".");
    for (int k = 0; k < 256; k++) {
        struct stat sb;
        if (stat(buf, &sb) == 0 && S_ISDIR(sb.st_mode)) {
            char real[PATH_MAX];
            if (!realpath(buf, real))
                return false;
            snprintf(out, cap, "%s", real);
            return true;
        }
        char *slash = strrchr(buf, '/');
        if (!slash)
            snprintf(buf, sizeof buf, ".");
        else if (slash == buf)
            buf[1] = '\0';
        else
            *slash = '\0';
    }
    return false;
}

void outfile_disk(const char *path, char *mount, size_t cap)
{
    char dir[PATH_MAX];
    struct stat sb, up;
    if (!existing_dir(path, dir, sizeof dir) || stat(dir, &sb) != 0) {
        snprintf(mount, cap, "%s", path);
        return;
    }
    /* Up the tree while the parent is on the same device. */
    while (strcmp(dir, "/") != 0) {
        char parent[PATH_MAX];
        snprintf(parent, sizeof parent, "%s", dir);
        char *slash = strrchr(parent, '/');
        if (slash == parent)
            parent[1] = '\0';
        else if (slash)
            *slash = '\0';
        if (stat(parent, &up) != 0 || up.st_dev != sb.st_dev)
            break;
        snprintf(dir, sizeof dir, "%s", parent);
    }
    snprintf(mount, cap, "%s", dir);
}

long long outfile_disk_free(const char *path)
{
    char dir[PATH_MAX];
    struct statvfs v;
    if (!existing_dir(path, dir, sizeof dir) || statvfs(dir, &v) != 0)
        return -1;
    return (long long)v.f_bavail * (long long)v.f_frsize;
}

err_code outfile_disk_full(const char *path, err_t *e, const char *what)
{
    char mount[PATH_MAX];
    outfile_disk(path, mount, sizeof mount);
    long long avail = outfile_disk_free(path);
    if (avail >= 0)
        return err_set(e, ERR_DISK_FULL, "the disk at %s is full (%.2f MB free): %s", mount, avail / 1e6, what);
    return err_set(e, ERR_DISK_FULL, "the disk at %s is full: %s", mount, what);
}

static long long tree_bytes;
static int add_bytes(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)p, (void)ftw;
    if (flag == FTW_F)
        tree_bytes += (long long)sb->st_size;
    return 0;
}

/* Bytes of the files under dir. */
static long long folder_bytes(const char *dir)
{
    tree_bytes = 0;
    nftw(dir, add_bytes, 16, FTW_PHYS);
    return tree_bytes;
}

err_code outfile_disk_check(const char *path, err_t *e)
{
    if (e->code != ERR_IO && e->code != ERR_HDF5 && e->code != ERR_PLOT && e->code != ERR_VIDEO)
        return e->code;
    long long avail = outfile_disk_free(path);
    if (avail < 0 || avail >= OUTFILE_DISK_LOW)
        return e->code;
    char what[sizeof e->msg + 160];
    snprintf(what, sizeof what, "%s (%s holds %.2f MB written; each file in it is whole)", e->msg, path,
             folder_bytes(path) / 1e6);
    return outfile_disk_full(path, e, what);
}

err_code outfile_mkdirs(const char *path, err_t *e)
{
    char tmp[1024];
    if (snprintf(tmp, sizeof tmp, "%s", path) >= (int)sizeof tmp) /* a cut name is another folder */
        return err_set(e, ERR_IO, "cannot create folder %.64s...: its name is over %zu bytes", path,
                       sizeof tmp - 1);
    for (char *p = tmp + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            if (mkdir(tmp, 0777) != 0 && errno != EEXIST)
                return err_set(e, ERR_IO, "cannot create folder %s: %s", tmp, strerror(errno));
            *p = '/';
        }
    if (mkdir(tmp, 0777) != 0 && errno != EEXIST)
        return err_set(e, ERR_IO, "cannot create folder %s: %s", tmp, strerror(errno));
    return ERR_OK;
}
