/* test_outfile.c: text outputs report the file and the reason when they cannot be written,
 * including a write that fails only when the buffer is flushed. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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
    return t_done();
}
