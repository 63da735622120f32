/* shader.c: loading, compiling and linking the GLSL programs. */
#include "shader.h"
#include "status.h"

#include <glad/gl.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct shader_builtin {
    const char *name;
    const unsigned char *src;
    size_t len;
};
extern const struct shader_builtin shader_builtins[];

static char *read_source(const char *dir, const char *name, render_error *e)
{
    if (!dir) {
        for (const struct shader_builtin *s = shader_builtins; s->name; s++)
            if (strcmp(s->name, name) == 0) {
                char *c = malloc(s->len + 1);
                if (c) {
                    memcpy(c, s->src, s->len);
                    c[s->len] = 0;
                }
                return c;
            }
        render_fail(e, RENDER_SHADER, "shader %s: not among the built-in shaders", name);
        return NULL;
    }
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "rb");
    if (!f) {
        render_fail(e, RENDER_SHADER, "shader %.400s: cannot open", path);
        return NULL;
    }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *c = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (c && fread(c, 1, (size_t)n, f) != (size_t)n) {
        free(c);
        c = NULL;
    }
    fclose(f);
    if (!c) {
        render_fail(e, RENDER_SHADER, "shader %.400s: cannot read", path);
        return NULL;
    }
    c[n] = 0;
    return c;
}

static render_status compile(const char *dir, const char *name, GLenum type, GLuint *out,
                             render_error *e)
{
    char *src = read_source(dir, name, e);
    if (!src)
        return RENDER_SHADER;
    GLuint s = glCreateShader(type);
    const char *p = src;
    glShaderSource(s, 1, &p, NULL);
    glCompileShader(s);
    free(src);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[400];
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        glDeleteShader(s);
        return render_fail(e, RENDER_SHADER, "shader %s%s%s: compile failed: %s", dir ? dir : "",
                           dir ? "/" : "", name, log);
    }
    *out = s;
    return RENDER_OK;
}

render_status shader_program(const char *dir, const char *vert, const char *frag,
                             unsigned *prog, render_error *e)
{
    GLuint vs = 0, fs = 0;
    if (compile(dir, vert, GL_VERTEX_SHADER, &vs, e) != RENDER_OK)
        return RENDER_SHADER;
    if (compile(dir, frag, GL_FRAGMENT_SHADER, &fs, e) != RENDER_OK) {
        glDeleteShader(vs);
        return RENDER_SHADER;
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, vs);
    glAttachShader(p, fs);
    glLinkProgram(p);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[400];
        glGetProgramInfoLog(p, sizeof log, NULL, log);
        glDeleteProgram(p);
        return render_fail(e, RENDER_SHADER, "shaders %s + %s: link failed: %s", vert, frag, log);
    }
    *prog = p;
    return RENDER_OK;
}
