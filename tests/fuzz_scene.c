/* fuzz_scene.c: libFuzzer target for the scene loader, with a round-trip oracle. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scene.h"

/* Overrides picked by the input's first byte, so the --set paths are exercised on every
 * kind of scene the fuzzer builds. */
static const char *const fixed_sets[] = {
    "render.width=640",           "prestress.eps0=0.001", "render.window=[0,0,1e-3,1e-3]",
    "impact=false",               "dynamics.t_end=0.5",   "output.snapshot_times=[0.1, 0.2]",
    "render.range=[-1, 1]",       "name=fuzz-run",        "fracture.crack_faces=free",
    "render.layers.fronts=false", "lattice.a=",           "bad",
};
#define NFIXED (sizeof fixed_sets / sizeof fixed_sets[0])

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *text = (const char *)data;
    const char *sets[2];
    int nsets = 0;
    char tail[256];
    if (size > 0 && data[0] % 3 == 0)
        sets[nsets++] = fixed_sets[data[size - 1] % NFIXED];
    /* A last line with '=' in it is also an override, so --set values get fuzzed too. */
    const char *nl = memchr(text, '\n', size);
    if (nl) {
        const char *last = text + size;
        while (last > text && last[-1] != '\n')
            last--;
        size_t n = (size_t)(text + size - last);
        if (n > 0 && n < sizeof tail && memchr(last, '=', n) && !memchr(last, '\0', n)) {
            memcpy(tail, last, n);
            tail[n] = '\0';
            sets[nsets++] = tail;
        }
    }

    scene_t s;
    err_t e;
    if (scene_load_text(&s, text, size, "fuzz.yaml", sets, nsets, &e) != ERR_OK) {
        if (e.code == ERR_OK || e.msg[0] == '\0')
            abort(); /* an error must say what it is */
        return 0;
    }
    /* A scene that loads must write YAML that loads back to the same struct. */
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f)
        return 0;
    scene_write_yaml(&s, f);
    fclose(f);
    scene_t r;
    err_code rc = scene_load_text(&r, buf, len, "fuzz.yaml", NULL, 0, &e);
    if (rc != ERR_OK || !scene_equal(&s, &r)) {
        fprintf(stderr, "round trip failed: %s\n%s", rc ? e.msg : "the scene read back differs", buf);
        abort();
    }
    free(buf);
    return 0;
}
