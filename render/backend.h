/* backend.h: GL context creation behind one interface (OSMesa or EGL surfaceless).
 * Implements docs/rendering.md. */
#ifndef RUPERT_BACKEND_H
#define RUPERT_BACKEND_H

#include "render.h"

typedef struct backend backend;

/* Creates a GL 3.3 core context of the given kind, makes it current on the calling thread
 * and loads the GL entry points through the backend's own GetProcAddress.  The context has
 * no usable default framebuffer: draw into an FBO.  Free with backend_destroy. */
render_status backend_create(backend **out, render_backend kind, render_error *e);
/* Makes the context current on the calling thread. */
render_status backend_make_current(backend *b, render_error *e);
/* Address of a GL entry point, or NULL (OSMesa answers non-NULL for unknown names too). */
void *backend_proc(backend *b, const char *name);
/* Reads width x height RGBA8 pixels of the bound read framebuffer, bottom row first, into
 * rgba (4 width height bytes, caller's). */
void backend_read_pixels(backend *b, int width, int height, uint8_t *rgba);
/* Releases the context; NULL is fine. */
void backend_destroy(backend *b);

#endif
