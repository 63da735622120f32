/* shader.h: GLSL programs from shaders/, built in or read from a directory at run time.
 * Implements docs/rendering.md. */
#ifndef RUPERT_SHADER_H
#define RUPERT_SHADER_H

#include "render.h"

/* Compiles and links the program made of shaders/<vert> and shaders/<frag> (file names such
 * as "field.frag").  Sources come from dir when it is not NULL, else from the copies embedded
 * at build time.  A missing file or a compile or link failure returns RENDER_SHADER with the
 * file name and the compiler's log.  Needs a current context; *prog is a GL program name the
 * caller deletes. */
render_status shader_program(const char *dir, const char *vert, const char *frag,
                             unsigned *prog, render_error *e);

#endif
