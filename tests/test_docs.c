/* test_docs.c: the documentation's references resolve: every link to a section of
 * docs/model.md names a heading there, the study is cited, and no bare "MODEL §n" is left. */
#include "testlib.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>

static const char *docs[] = {"README.md",           "docs/accuracy.md", "docs/analysis.md", "docs/crack-faces.md",
                             "docs/energy.md",      "docs/model.md",    "docs/output.md",   "docs/paper.md",
                             "docs/performance.md", "docs/plotting.md", "docs/rendering.md", "docs/scenes.md"};
#define NDOCS (int)(sizeof docs / sizeof docs[0])

/* The anchor a Markdown renderer gives a heading: lower case, letters, digits, '-' and
 * spaces kept, spaces as '-'. */
static void slug(const char *h, size_t n, char *out, size_t cap)
{
    size_t k = 0;
    for (size_t i = 0; i < n && k + 1 < cap; i++) {
        unsigned char c = (unsigned char)h[i];
        if (isalnum(c) || c == '-')
            out[k++] = (char)tolower(c);
        else if (c == ' ')
            out[k++] = '-';
    }
    out[k] = 0;
}

static char model[1 << 17], anchors[1 << 14];

static void collect_anchors(void)
{
    model[0] = 0;
    t_read_src("docs/model.md", model, sizeof model);
    anchors[0] = 0;
    for (const char *l = model; *l;) {
        const char *e = strchr(l, '\n');
        size_t n = e ? (size_t)(e - l) : strlen(l);
        if (*l == '#') {
            const char *h = l;
            while (*h == '#')
                h++;
            while (*h == ' ')
                h++;
            char s[256];
            slug(h, n - (size_t)(h - l), s, sizeof s);
            strncat(anchors, " ", sizeof anchors - strlen(anchors) - 1);
            strncat(anchors, s, sizeof anchors - strlen(anchors) - 1);
            strncat(anchors, " ", sizeof anchors - strlen(anchors) - 1);
        }
        l += n + (e != NULL);
    }
}

int main(void)
{
    collect_anchors();
    t_check(strstr(anchors, " 3c-crack-faces-two-readings ") != NULL, "docs/model.md's headings are read",
            "%.80s", anchors);
    int links = 0, bad = 0, bare = 0;
    char first_bad[300] = "", first_bare[300] = "";
    static char text[1 << 18];
    for (int d = 0; d < NDOCS; d++) {
        text[0] = 0;
        t_read_src(docs[d], text, sizeof text);
        t_check(text[0] != 0, "the document is there", "%s", docs[d]);
        for (const char *p = text; (p = strstr(p, "model.md#")); p += 9) {
            const char *a = p + 9;
            size_t n = strcspn(a, ")> \n");
            char want[256];
            snprintf(want, sizeof want, " %.*s ", (int)n, a);
            links++;
            if (!strstr(anchors, want) && !bad++)
                snprintf(first_bad, sizeof first_bad, "%s: %.*s", docs[d], (int)n, a);
        }
        if (strstr(text, "MODEL §") && !bare++)
            snprintf(first_bare, sizeof first_bare, "%s", docs[d]);
    }
    t_check(links >= 20 && bad == 0, "every link to a section of docs/model.md names one of its headings",
            "%d links, %d unresolved (%s)", links, bad, first_bad);
    t_check(bare == 0, "no document cites a bare \"MODEL §n\"", "%d documents (%s)", bare, first_bare);
    static char both[1 << 18];
    both[0] = 0;
    t_read_src("README.md", both, sizeof both);
    t_check(strstr(both, "arXiv:2602.20443") && strstr(model, "arXiv:2602.20443") &&
                strstr(model, "Dynamic fragmentation of residually") && strstr(model, "Dawara and Viswanathan"),
            "README.md and docs/model.md cite the study (Dawara and Viswanathan, arXiv:2602.20443)", "%s", "");
    return t_done();
}
