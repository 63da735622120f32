/* test_outfile.c: text outputs report the file and the reason when they cannot be written,
 * including a write that fails only when the buffer is flushed; folders made with their
 * parents. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "outfile.h"
#include "testlib.h"

static void fill(FILE *f, size_t bytes)
{
    for (size_t k = 0; k < bytes; k += 10)
        fputs("1.2345678\n", f);
}

int main(void)
{
    err_t e = {0};
    char path[] = "/tmp/rupert-outfile-XXXXXX";
    int fd = mkstemp(path);
    t_check(fd >= 0, "a temporary file is made", "%s", path);
    if (fd >= 0)
        close(fd);
    FILE *f = outfile_open(path, &e);
    fill(f, 100000);
    t_check(outfile_close(f, path, &e) == ERR_OK, "a table written to a file closes without error", "%s", e.msg);
    remove(path);

    e = (err_t){0};
    const char *missing = "/nonexistent-rupert-dir/table.csv";
    t_check(outfile_open(missing, &e) == NULL && e.code == ERR_IO && strstr(e.msg, missing),
            "a file in a missing folder fails with ERR_IO naming it", "%s", e.msg);

    /* /dev/full takes every open and fails every write with ENOSPC. */
    const size_t sizes[2] = {100, 100000}; /* flushed only at the close; flushed on the way */
    for (int k = 0; k < 2; k++) {
        e = (err_t){0};
        f = outfile_open("/dev/full", &e);
        if (!t_check(f != NULL, "/dev/full opens", "%s", e.msg))
            continue;
        fill(f, sizes[k]);
        err_code rc = outfile_close(f, "/dev/full", &e);
        t_check(rc == ERR_DISK_FULL && e.code == ERR_DISK_FULL && strstr(e.msg, "/dev/full") &&
                    strstr(e.msg, "is full"),
                "a write that fails on a full disk is an ERR_DISK_FULL naming the file and the disk",
                "%zu bytes: %s", sizes[k], e.msg);
    }
    t_check(outfile_close(NULL, "none", &e) == ERR_OK, "closing no file is no error", " ");

    /* outfile_mkdirs: every missing parent, an existing folder again, a name too long. */
    const char *dir = t_tmpdir("outfile");
    if (t_check(dir != NULL, "a temporary folder is made", " ")) {
        char deep[1400];
        snprintf(deep, sizeof deep, "%s/a/b/c", dir);
        struct stat sb;
        e = (err_t){0};
        t_check(outfile_mkdirs(deep, &e) == ERR_OK && stat(deep, &sb) == 0 && S_ISDIR(sb.st_mode),
                "outfile_mkdirs makes a folder and its missing parents", "%s", e.msg);
        t_check(outfile_mkdirs(deep, &e) == ERR_OK, "an existing folder is no error", "%s", e.msg);
        snprintf(deep, sizeof deep, "%s/%s", dir, "f");
        fclose(fopen(deep, "w"));
        char under[1500];
        snprintf(under, sizeof under, "%s/g", deep);
        e = (err_t){0};
        t_check(outfile_mkdirs(under, &e) == ERR_IO && strstr(e.msg, deep),
                "a folder under a file is ERR_IO naming it", "%s", e.msg);
        /* A name longer than the folder buffer: refused, never cut to a shorter folder. */
        char longname[1300];
        int n = snprintf(longname, sizeof longname, "%s/", dir);
        memset(longname + n, 'x', sizeof longname - (size_t)n - 1);
        longname[sizeof longname - 1] = '\0';
        for (size_t k = (size_t)n + 200; k < sizeof longname - 1; k += 200)
            longname[k] = '/';
        e = (err_t){0};
        char cut[1024];
        memcpy(cut, longname, sizeof cut - 1);
        cut[sizeof cut - 1] = '\0';
        t_check(outfile_mkdirs(longname, &e) == ERR_IO && stat(cut, &sb) != 0,
                "a folder name over 1023 bytes is ERR_IO, and no folder of its first 1023 bytes is made",
                "%s", e.msg);
    }
    return t_done();
}
