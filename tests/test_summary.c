/* test_summary.c: summary.json sections merge without losing or mangling each other, read back
 * through the one reader of summary.json (view/result.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "result.h"
#include "summary.h"
#include "testlib.h"

static char *section(const char *name, double v)
{
    json_buf j;
    json_init(&j);
    json_obj_begin(&j, NULL);
    json_num(&j, "value", v);
    json_obj_begin(&j, "nested");
    json_int(&j, "count", 3);
    json_str(&j, "word", name);
    json_obj_end(&j);
    json_obj_end(&j);
    char *s = strdup(j.s);
    json_free(&j);
    return s;
}

int main(void)
{
    const char *dir = t_tmpdir("summary");
    if (!dir)
        return t_done();
    err_t e = {0};
    char *a = section("static", 1.5), *b = section("dynamic", 2.25);
    t_check(summary_put(dir, "static", a, &e) == ERR_OK, "a first section creates summary.json", "%s", e.msg);
    t_check(summary_put(dir, "nodes", "417094", &e) == ERR_OK, "a top-level number is added", "%s", e.msg);
    t_check(summary_put(dir, "dynamic", b, &e) == ERR_OK, "a second section is added", "%s", e.msg);
    char *first = summary_read(dir, &e);
    t_check(summary_put(dir, "dynamic", b, &e) == ERR_OK, "the same section is put again", "%s", e.msg);
    char *second = summary_read(dir, &e);
    t_check(first && second && strcmp(first, second) == 0,
            "putting a section again leaves the file byte-identical (indentation does not creep)", "%s", "");
    /* read back through the one reader of summary.json (jansson): the merge is valid JSON */
    result_t r;
    t_check(result_open(&r, dir, &e) == ERR_OK, "the merged summary.json parses", "%s", e.msg);
    t_check(result_num(&r, "static.value") == 1.5, "static.value reads back", "%g", result_num(&r, "static.value"));
    t_check(result_num(&r, "dynamic.value") == 2.25, "dynamic.value reads back", "%g", result_num(&r, "dynamic.value"));
    t_check(result_num(&r, "dynamic.nested.count") == 3, "a nested key reads back", "%g",
            result_num(&r, "dynamic.nested.count"));
    t_check(result_num(&r, "nodes") == 417094, "a top-level key reads back", "%g", result_num(&r, "nodes"));
    t_check(!result_has(&r, "analysis") && isnan(result_num(&r, "analysis.value")),
            "an absent section is reported absent", "%s", "");
    const char *w = result_str(&r, "dynamic.nested.word");
    t_check(w && !strcmp(w, "dynamic"), "a string reads back", "'%s'", w ? w : "(none)");
    t_check(!result_str(&r, "dynamic.value") && result_has(&r, "dynamic.value"), "a number is not a string", "%s", "");
    result_close(&r);
    char *c = section("static", 4.0);
    summary_put(dir, "static", c, &e);
    t_check(result_open(&r, dir, &e) == ERR_OK && result_num(&r, "static.value") == 4.0,
            "replacing a section changes its value", "%g", result_num(&r, "static.value"));
    t_check(result_num(&r, "dynamic.value") == 2.25, "replacing one section keeps the others", "%g",
            result_num(&r, "dynamic.value"));
    result_close(&r);
    /* non-finite numbers become null, still valid JSON for strict readers */
    json_buf j;
    json_init(&j);
    json_obj_begin(&j, NULL);
    json_num(&j, "x", 0.0 / 0.0);
    json_obj_end(&j);
    t_check(strstr(j.s, "null") != NULL, "NaN is written as null", "%s", j.s);
    json_free(&j);
    char path[256];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    char cmd[512];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 -c 'import json,sys; json.load(open(\"%s\"))' 2>/dev/null", path);
    if (t_have_tool("python3", "/usr/bin/python3 -c 'import json'", "the python json parse check"))
        t_check(system(cmd) == 0, "python's json module parses the merged file", "%s", path);
    unlink(path);
    /* A summary.json that is a folder: refused as no file, not read as a huge one. */
    mkdir(path, 0777);
    err_t ef = {0};
    char *none = summary_read(dir, &ef);
    t_check(!none && ef.code == ERR_IO && strstr(ef.msg, "not a regular file"),
            "summary_read refuses a summary.json that is a folder", "%s", ef.msg);
    free(none);
    rmdir(path);
    /* A folder name longer than any fixed buffer: named whole in the error, never cut. */
    char *longdir = malloc(3000);
    if (longdir) {
        snprintf(longdir, 3000, "%s/", dir);
        size_t l = strlen(longdir);
        memset(longdir + l, 'x', 2000);
        longdir[l + 2000] = '\0';
        err_t el = {0};
        none = summary_read(longdir, &el);
        t_check(!none && el.code == ERR_IO, "summary_read of a 2000-byte folder name fails cleanly", "%.80s...",
                el.msg);
        free(none);
        free(longdir);
    }
    rmdir(dir);
    free(a), free(b), free(c), free(first), free(second);
    return t_done();
}
