/* backend.c: GL contexts from OSMesa or from EGL's Mesa surfaceless platform. */
#include "backend.h"
#include "status.h"

#include <glad/gl.h>

#include <GL/osmesa.h>
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

struct backend {
    render_backend kind;
    OSMesaContext osm;
    uint8_t osm_buf[16 * 16 * 4]; /* OSMesa wants a colour buffer; drawing goes to FBOs */
    EGLDisplay dpy;
    EGLContext egl;
};

/* GL entry points are process-wide (glad globals): loading is serialised, and the EGL
 * display, shared by every EGL backend, is terminated with the last one. */
static pthread_mutex_t backend_lock = PTHREAD_MUTEX_INITIALIZER;
static int egl_users;


void *backend_proc(backend *b, const char *name)
{
    if (b->kind == RENDER_BACKEND_OSMESA)
        return (void *)OSMesaGetProcAddress(name);
    return (void *)eglGetProcAddress(name);
}

static GLADapiproc load_proc(void *user, const char *name)
{
    return (GLADapiproc)backend_proc(user, name);
}

static render_status load_gl(backend *b, render_error *e)
{
    pthread_mutex_lock(&backend_lock);
    int version = gladLoadGLUserPtr(load_proc, b);
    pthread_mutex_unlock(&backend_lock);
    if (!version)
        return render_fail(e, RENDER_BACKEND, "%s: cannot load the GL 3.3 entry points",
                    render_backend_name(b->kind));
    if (GLAD_VERSION_MAJOR(version) * 10 + GLAD_VERSION_MINOR(version) < 33)
        return render_fail(e, RENDER_BACKEND, "%s: GL %d.%d context, 3.3 core needed",
                    render_backend_name(b->kind), GLAD_VERSION_MAJOR(version),
                    GLAD_VERSION_MINOR(version));
    return RENDER_OK;
}

static render_status create_osmesa(backend *b, render_error *e)
{
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0,
                           OSMESA_STENCIL_BITS, 0, OSMESA_ACCUM_BITS, 0,
                           OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    b->osm = OSMesaCreateContextAttribs(attribs, NULL);
    if (!b->osm)
        return render_fail(e, RENDER_BACKEND, "osmesa: OSMesaCreateContextAttribs (3.3 core) failed");
    return backend_make_current(b, e);
}

static render_status create_egl(backend *b, render_error *e)
{
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (!get_display)
        return render_fail(e, RENDER_BACKEND, "egl: eglGetPlatformDisplayEXT is not available");
    b->dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    if (b->dpy == EGL_NO_DISPLAY)
        return render_fail(e, RENDER_BACKEND, "egl: no display on the Mesa surfaceless platform");
    pthread_mutex_lock(&backend_lock);
    EGLint major, minor;
    EGLBoolean ok = eglInitialize(b->dpy, &major, &minor);
    if (ok)
        egl_users++;
    pthread_mutex_unlock(&backend_lock);
    if (!ok) {
        b->dpy = EGL_NO_DISPLAY;
        return render_fail(e, RENDER_BACKEND, "egl: eglInitialize failed (0x%x)", eglGetError());
    }
    if (!eglBindAPI(EGL_OPENGL_API))
        return render_fail(e, RENDER_BACKEND, "egl: eglBindAPI(EGL_OPENGL_API) failed (0x%x)",
                    eglGetError());
    const EGLint cfg_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0,
                                  EGL_NONE};
    EGLConfig cfg = NULL;
    EGLint ncfg = 0;
    if (!eglChooseConfig(b->dpy, cfg_attribs, &cfg, 1, &ncfg) || ncfg < 1)
        cfg = NULL; /* EGL_KHR_no_config_context */
    const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    b->egl = eglCreateContext(b->dpy, cfg, EGL_NO_CONTEXT, ctx_attribs);
    if (b->egl == EGL_NO_CONTEXT)
        return render_fail(e, RENDER_BACKEND, "egl: eglCreateContext (3.3 core) failed (0x%x)",
                    eglGetError());
    return backend_make_current(b, e);
}

render_status backend_create(backend **out, render_backend kind, render_error *e)
{
    *out = NULL;
    backend *b = calloc(1, sizeof *b);
    if (!b)
        return render_fail(e, RENDER_NOMEM, "backend: out of memory");
    b->kind = kind;
    b->dpy = EGL_NO_DISPLAY;
    b->egl = EGL_NO_CONTEXT;
    render_status st;
    if (kind == RENDER_BACKEND_OSMESA)
        st = create_osmesa(b, e);
    else if (kind == RENDER_BACKEND_EGL)
        st = create_egl(b, e);
    else
        st = render_fail(e, RENDER_ARG, "backend: unknown backend %d", (int)kind);
    if (st == RENDER_OK)
        st = load_gl(b, e);
    if (st != RENDER_OK) {
        backend_destroy(b);
        return st;
    }
    *out = b;
    return RENDER_OK;
}

render_status backend_make_current(backend *b, render_error *e)
{
    if (b->kind == RENDER_BACKEND_OSMESA) {
        if (!OSMesaMakeCurrent(b->osm, b->osm_buf, GL_UNSIGNED_BYTE, 16, 16))
            return render_fail(e, RENDER_BACKEND, "osmesa: OSMesaMakeCurrent failed");
    } else if (!eglMakeCurrent(b->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, b->egl)) {
        return render_fail(e, RENDER_BACKEND, "egl: eglMakeCurrent without a surface failed (0x%x)",
                    eglGetError());
    }
    return RENDER_OK;
}

void backend_read_pixels(backend *b, int width, int height, uint8_t *rgba)
{
    (void)b;
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
}

void backend_destroy(backend *b)
{
    if (!b)
        return;
    if (b->osm) {
        OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);
        OSMesaDestroyContext(b->osm);
    }
    if (b->dpy != EGL_NO_DISPLAY) {
        eglMakeCurrent(b->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (b->egl != EGL_NO_CONTEXT)
            eglDestroyContext(b->dpy, b->egl);
        pthread_mutex_lock(&backend_lock);
        if (--egl_users == 0)
            eglTerminate(b->dpy);
        pthread_mutex_unlock(&backend_lock);
        eglReleaseThread();
    }
    free(b);
}
