/* test_output_docs.c: docs/output.md says what static.h5 and run.h5 hold.  A coarse case 2
 * runs, and tests/output_schema.py reads every table of the docs' HDF5 part and walks both
 * files: each documented dataset, member and attribute is there with its type, shape and
 * unit, each one in the files is documented, and scene values keep their own types. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "run.h"
#include "scene.h"
#include "testlib.h"

int main(void)
{
    if (!t_have_tool("h5py", "/usr/bin/python3 -c 'import h5py, numpy'", "the docs-against-files walk"))
        return t_done() ? 1 : 77;
    const char *sets[] = {"lattice.a=4e-4", "render=false", "analysis=false"};
    scene_t s;
    err_t e = {0};
    if (!t_check(scene_load(&s, t_src("scenes/case2.yaml"), sets, 3, &e) == ERR_OK, "the coarse case 2 loads",
                 "%s", e.msg))
        return t_done();
    char dir[] = "/tmp/rupert-outdocs-XXXXXX";
    if (!t_check(mkdtemp(dir) != NULL, "a scratch folder", "%s", dir))
        return t_done();
    char *yaml = scene_yaml_text(&s);
    run_opts o = {.out_dir = dir, .scene_yaml = yaml};
    run_result r;
    err_code rc = run_scene(&s, &o, &r, &e);
    t_check(rc == ERR_OK, "the coarse case 2 runs", "%s", rc ? e.msg : "ok");
    run_result_free(&r);
    free(yaml);
    if (rc == ERR_OK) {
        char cmd[2048];
        snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s %s %s", t_src("tests/output_schema.py"),
                 t_src("docs/output.md"), dir);
        fflush(stdout);
        int st = system(cmd);
        t_check(st == 0, "docs/output.md and the files of the run agree in both directions (datasets, "
                         "members, attributes, types, shapes, units)", "output_schema.py exit status %d", st);
    }
    char rm[600];
    snprintf(rm, sizeof rm, "rm -rf '%s'", dir);
    if (system(rm) != 0)
        printf("note: could not remove %s\n", dir);
    return t_done();
}
