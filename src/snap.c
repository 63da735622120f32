/* snap.c: static.h5 and run.h5 through the HDF5 C library (schema: docs/output.md). */
#define _GNU_SOURCE /* fallocate */
#include "snap.h"
#include "chunkz.h"
#include "outfile.h"
#include "par.h"

#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <libdeflate.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define TABLE_CHUNK 4096   /* rows per chunk of /breaks and /series: appends touch one chunk */
#define FIELD_CHUNK SNAP_FIELD_CHUNK /* elements per chunk of a compressed field (128 KB of float64) */

/* An MPI build with HDF5's OpenMPI build: a snapshot's session opens the file on every rank
 * through the MPI-IO driver (snap_par_begin). */
#if defined(RUPERT_MPI) && defined(H5_HAVE_PARALLEL)
#define SNAP_MPIO 1
#endif

struct snap_file {
    hid_t fid;
    hid_t dxpl;           /* data transfer: H5P_DEFAULT, or collective MPI-IO in a session */
    hid_t breaks, series; /* open tables, or H5I_INVALID_HID until first used */
    int fd;               /* the file's descriptor (HDF5's own), -1 when unknown */
    long long reserved;   /* bytes of disk held for the file from offset 0 */
    char path[1024];
};

/* Metadata a write may add besides its data (object headers, B-tree nodes, heaps, the
 * free-space aggregators' blocks), reserved with every write. */
#define RESERVE_SLACK (512LL << 10)

/* --- one thread in HDF5 at a time -------------------------------------------------------- */

/* Debian's OpenMPI build of HDF5 is not thread-safe (H5is_library_threadsafe is false; the
 * serial build is), and a run calls it from more than one thread: run.h5's writer thread
 * (writer.h) beside the main thread's static.h5, restart reads and analysis.  So every
 * function of this file that enters HDF5 holds one process-wide lock for its whole call
 * (SNAP_LOCK; recursive, since they call each other): no two threads are ever inside HDF5
 * at once, in any file.  The deflate filter below runs inside HDF5's calls, under it. */
static pthread_mutex_t h5_mutex = PTHREAD_RECURSIVE_MUTEX_INITIALIZER_NP;
static void h5_unlock(int *held)
{
    (void)held;
    /* Nothing left on this thread's error stack (a probe such as H5Lexists on a missing
     * path leaves records there): the thread-safe build keeps one stack a thread and frees
     * no records of a thread that ends, the writer thread's. */
    H5Eclear2(H5E_DEFAULT);
    pthread_mutex_unlock(&h5_mutex);
}
#define SNAP_LOCK int snap_lock_ __attribute__((cleanup(h5_unlock), unused)) = pthread_mutex_lock(&h5_mutex)

/* --- errors ------------------------------------------------------------------------------ */

/* HDF5 prints its error stack to stderr by default; the library must not print, so the
 * stack is silenced and its innermost message is appended to the err_t instead. */
static void filters_init(void);
static void h5_quiet(void)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    filters_init();
}

typedef struct stack_msg {
    char text[256];
} stack_msg;

static herr_t stack_walk(unsigned n, const H5E_error2_t *err, void *data)
{
    stack_msg *m = data;
    if (n == 0 && err->desc)
        snprintf(m->text, sizeof m->text, "%s", err->desc);
    return 0;
}

/* Sets e, appending the HDF5 stack's most specific message, and clears the stack.  Must be
 * called right after the failing call: any later HDF5 call resets the stack. */
static err_code h5_fail(err_t *e, err_code code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static err_code h5_fail(err_t *e, err_code code, const char *fmt, ...)
{
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    stack_msg m = {{0}};
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, stack_walk, &m);
    H5Eclear2(H5E_DEFAULT);
    if (m.text[0])
        return err_set(e, code, "%s (HDF5: %s)", msg, m.text);
    return err_set(e, code, "%s", msg);
}

/* --- the deflate filter ------------------------------------------------------------------ */

/* The element size of the dataset being written (its shuffled chunks' plane count), 0 when
 * unknown: set around each write, read by the deflate filter below, under the lock. */
static size_t filter_planes;

/* HDF5's deflate filter (H5Z_FILTER_DEFLATE), done by libdeflate: forward, a chunk's stream
 * by chunkz (its noise planes stored, the rest deflated), which any zlib reads; reverse,
 * libdeflate's inflate.  Registered under deflate's own id it replaces HDF5's zlib filter in
 * this process: the files and their filter pipelines are the same, the chunks are made
 * faster (it is what HDF5's collective filtered writes of a ranks' session call, chunk by
 * chunk on each rank) and read faster. */
static size_t deflate_filter(unsigned flags, size_t cd_nelmts, const unsigned cd_values[], size_t nbytes,
                             size_t *buf_size, void **buf)
{
    static struct libdeflate_compressor *z;
    static struct libdeflate_decompressor *u;
    static int zlevel;
    if (flags & H5Z_FLAG_REVERSE) {
        if (!u && !(u = libdeflate_alloc_decompressor()))
            return 0;
        size_t cap = nbytes < 4096 ? 16384 : 4 * nbytes;
        for (;;) {
            void *out = H5allocate_memory(cap, false);
            size_t got = 0;
            if (!out)
                return 0;
            enum libdeflate_result r = libdeflate_zlib_decompress(u, *buf, nbytes, out, cap, &got);
            if (r == LIBDEFLATE_SUCCESS) {
                H5free_memory(*buf);
                *buf = out, *buf_size = cap;
                return got;
            }
            H5free_memory(out);
            if (r != LIBDEFLATE_INSUFFICIENT_SPACE || cap > ((size_t)1 << 40))
                return 0;
            cap *= 2;
        }
    }
    int level = cd_nelmts > 0 && cd_values[0] >= 1 && cd_values[0] <= 9 ? (int)cd_values[0] : 1;
    if (!z || zlevel != level) {
        libdeflate_free_compressor(z);
        if (!(z = libdeflate_alloc_compressor(level)))
            return 0;
        zlevel = level;
    }
    size_t planes = filter_planes && nbytes % filter_planes == 0 ? filter_planes : 1;
    size_t cap = chunkz_bound(nbytes);
    unsigned char *out = H5allocate_memory(cap, false);
    if (!out)
        return 0;
    size_t m = chunkz_compress(z, *buf, planes, nbytes / planes, out, cap);
    if (m == 0) {
        H5free_memory(out);
        return 0;
    }
    H5free_memory(*buf);
    *buf = out, *buf_size = cap;
    return m;
}

static void filters_init(void)
{
    static bool done;
    if (done)
        return;
    done = true;
    const H5Z_class2_t cls = {.version = H5Z_CLASS_T_VERS, .id = H5Z_FILTER_DEFLATE, .encoder_present = 1,
                              .decoder_present = 1, .name = "deflate", .filter = deflate_filter};
    H5Zregister(&cls);
}

/* --- types ------------------------------------------------------------------------------- */

static hid_t mem_type(snap_type t)
{
    switch (t) {
    case SNAP_F64: return H5T_NATIVE_DOUBLE;
    case SNAP_F32: return H5T_NATIVE_FLOAT;
    case SNAP_U8: return H5T_NATIVE_UINT8;
    case SNAP_I64: return H5T_NATIVE_INT64;
    case SNAP_I32: return H5T_NATIVE_INT32;
    case SNAP_NONE: break;
    }
    return H5I_INVALID_HID;
}

/* Little-endian file types: the files read the same on any machine. */
static hid_t file_type(snap_type t)
{
    switch (t) {
    case SNAP_F64: return H5T_IEEE_F64LE;
    case SNAP_F32: return H5T_IEEE_F32LE;
    case SNAP_U8: return H5T_STD_U8LE;
    case SNAP_I64: return H5T_STD_I64LE;
    case SNAP_I32: return H5T_STD_I32LE;
    case SNAP_NONE: break;
    }
    return H5I_INVALID_HID;
}

/* Compound types whose member names are the struct's field names, so h5py and pandas see
 * the columns by the same names as the C code.  Every field is 8 bytes: no padding, and
 * the memory layout is also the file layout. */
static hid_t break_type(void)
{
    hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(break_rec));
    H5Tinsert(t, "bond", HOFFSET(break_rec, bond), H5T_NATIVE_INT64);
    H5Tinsert(t, "i", HOFFSET(break_rec, i), H5T_NATIVE_INT64);
    H5Tinsert(t, "j", HOFFSET(break_rec, j), H5T_NATIVE_INT64);
    H5Tinsert(t, "step", HOFFSET(break_rec, step), H5T_NATIVE_INT64);
    H5Tinsert(t, "t", HOFFSET(break_rec, t), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "tn", HOFFSET(break_rec, tn), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "x", HOFFSET(break_rec, x), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "y", HOFFSET(break_rec, y), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "strain", HOFFSET(break_rec, strain), H5T_NATIVE_DOUBLE);
    return t;
}

static hid_t series_type(void)
{
    hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(series_rec));
#define SERIES_FIELD(name, ht) H5Tinsert(t, #name, HOFFSET(series_rec, name), ht)
    SERIES_FIELD(step, H5T_NATIVE_INT64);
    SERIES_FIELD(t, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(tn, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(broken, H5T_NATIVE_INT64);
    SERIES_FIELD(U, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(U_spring, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(V, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(K, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(W_drive, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(W_damp, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(E_broken, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(W_faces, H5T_NATIVE_DOUBLE);
    SERIES_FIELD(W_edges, H5T_NATIVE_DOUBLE);
    /* F_top_x, F_top_y, F_bottom_x, ..., F_right_y: the edges' forces, member by member. */
    static const char *const side[] = {"top", "bottom", "left", "right"};
    for (int k = 0; k < 8; k++) {
        char name[32];
        snprintf(name, sizeof name, "F_%s_%c", side[k / 2], k % 2 ? 'y' : 'x');
        H5Tinsert(t, name, HOFFSET(series_rec, F_edge) + (size_t)k * sizeof(double), H5T_NATIVE_DOUBLE);
    }
    SERIES_FIELD(residual, H5T_NATIVE_DOUBLE);
#undef SERIES_FIELD
    return t;
}

/* --- paths and groups -------------------------------------------------------------------- */

/* True when every component of path exists (H5Lexists needs the parents to exist). */
static bool path_exists(hid_t loc, const char *path)
{
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", path[0] == '/' ? path + 1 : path);
    if (!buf[0])
        return true;
    for (char *p = buf;; p++) {
        if (*p == '/' || *p == '\0') {
            char c = *p;
            *p = '\0';
            if (H5Lexists(loc, buf, H5P_DEFAULT) <= 0)
                return false;
            if (c == '\0')
                return true;
            *p = c;
        }
    }
}

/* Opens group path, creating it and its parents when absent; "" and "/" are the root. */
static hid_t open_group(hid_t fid, const char *path)
{
    const char *p = path[0] == '/' ? path + 1 : path;
    if (!p[0])
        return H5Gopen2(fid, "/", H5P_DEFAULT);
    if (path_exists(fid, p))
        return H5Gopen2(fid, p, H5P_DEFAULT);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t g = H5Gcreate2(fid, p, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    return g;
}

/* --- files ------------------------------------------------------------------------------- */

static err_code file_new(snap_file **f, const char *path, hid_t fid, err_t *e)
{
    snap_file *s = calloc(1, sizeof *s);
    if (!s) {
        H5Fclose(fid);
        return err_set(e, ERR_NOMEM, "cannot allocate the HDF5 file record for %s", path);
    }
    s->fid = fid;
    s->dxpl = H5P_DEFAULT;
    s->breaks = s->series = H5I_INVALID_HID;
    snprintf(s->path, sizeof s->path, "%s", path);
    s->fd = -1;
    int *fdp = NULL;
    struct stat sb;
    if (H5Fget_vfd_handle(fid, H5P_DEFAULT, (void **)&fdp) >= 0 && fdp && fstat(*fdp, &sb) == 0) {
        s->fd = *fdp;
        s->reserved = (long long)sb.st_size;
    }
    H5Eclear2(H5E_DEFAULT);
    *f = s;
    return ERR_OK;
}

/* Holds disk space for a write of about bytes, and the metadata the next flush adds, past
 * the end of the file's address space: on a disk that cannot hold it the write is refused
 * whole, before HDF5 writes any of it, and the file stays as its last flush left it (a
 * write that ran out of disk half way would leave metadata pointing past the file's end).
 * The space is held with fallocate(FALLOC_FL_KEEP_SIZE), which leaves the file's size;
 * snap_close gives back what was not used.  Where fallocate is not supported, the free
 * space is checked instead. */
static err_code reserve(snap_file *f, long long bytes, const char *what, err_t *e)
{
    haddr_t eoa = 0;
    if (f->fd < 0 || H5Fget_eoa(f->fid, &eoa) < 0) {
        H5Eclear2(H5E_DEFAULT);
        return ERR_OK; /* cannot tell: the write itself reports */
    }
    long long want = (long long)eoa + bytes + bytes / 8 + RESERVE_SLACK;
    if (want <= f->reserved)
        return ERR_OK;
    long long grow = want - f->reserved;
    if (fallocate(f->fd, FALLOC_FL_KEEP_SIZE, (off_t)f->reserved, (off_t)grow) == 0) {
        f->reserved = want;
        return ERR_OK;
    }
    int err = errno;
    if (err == EOPNOTSUPP || err == ENOSYS) {
        long long avail = outfile_disk_free(f->path);
        if (avail < 0 || avail >= grow)
            return ERR_OK;
        err = ENOSPC;
    }
    if (err != ENOSPC && err != EDQUOT)
        return err_set(e, ERR_IO, "%s: cannot hold %.2f MB of disk for %s: %s", f->path, grow / 1e6, what,
                       strerror(err));
    char msg[1400];
    struct stat sb;
    long long size = fstat(f->fd, &sb) == 0 ? (long long)sb.st_size : -1;
    snprintf(msg, sizeof msg,
             "%s needs %.2f MB more for %s; %.2f MB of it are written, everything up to its "
             "last flush, and it opens as it is",
             f->path, grow / 1e6, what, size / 1e6);
    return outfile_disk_full(f->path, e, msg);
}

/* Gives back the disk held past the end of a closed file. */
static void release(const char *path, long long reserved)
{
    int fd = open(path, O_WRONLY);
    struct stat sb;
    if (fd < 0)
        return;
    if (fstat(fd, &sb) == 0 && reserved > (long long)sb.st_size)
        (void)fallocate(fd, FALLOC_FL_PUNCH_HOLE | FALLOC_FL_KEEP_SIZE, sb.st_size,
                        (off_t)(reserved - (long long)sb.st_size));
    close(fd);
}

/* The default (oldest compatible) file format is kept on purpose: its superblock carries no
 * "file is open for writing" mark, so a file left by a killed run opens without h5clear,
 * and ParaView's and older h5py's bundled HDF5 read it. */
err_code snap_create(snap_file **f, const char *path, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    *f = NULL;
    hid_t fid = H5Fcreate(path, H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
    if (fid < 0)
        return h5_fail(e, ERR_IO, "cannot create %s (it must not exist yet)", path);
    err_code rc = file_new(f, path, fid, e);
    if (rc == ERR_OK && (rc = reserve(*f, 0, "its header", e))) {
        H5Fclose(fid);
        free(*f);
        *f = NULL;
        unlink(path);
    }
    return rc;
}

err_code snap_open_rw(snap_file **f, const char *path, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    *f = NULL;
    hid_t fid = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
    if (fid < 0)
        return h5_fail(e, ERR_IO, "cannot open %s for writing", path);
    return file_new(f, path, fid, e);
}

err_code snap_flush(snap_file *f, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    err_code rc = reserve(f, 0, "a flush", e);
    if (rc)
        return rc;
    if (H5Fflush(f->fid, H5F_SCOPE_GLOBAL) < 0)
        return h5_fail(e, ERR_HDF5, "cannot flush %s", f->path);
    return ERR_OK;
}

err_code snap_close(snap_file *f, err_t *e)
{
    SNAP_LOCK;
    if (!f)
        return ERR_OK;
    h5_quiet();
    err_code rc = ERR_OK;
    if (H5Fflush(f->fid, H5F_SCOPE_GLOBAL) < 0)
        rc = h5_fail(e, ERR_HDF5, "cannot flush %s", f->path);
    if (f->breaks >= 0)
        H5Dclose(f->breaks);
    if (f->series >= 0)
        H5Dclose(f->series);
    if (H5Fclose(f->fid) < 0 && rc == ERR_OK)
        rc = h5_fail(e, ERR_HDF5, "cannot close %s", f->path);
    release(f->path, f->reserved);
    free(f);
    return rc;
}

err_code snap_remove(snap_file *f, const char *path, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    const char *p = path[0] == '/' ? path + 1 : path;
    if (path_exists(f->fid, p) && H5Ldelete(f->fid, p, H5P_DEFAULT) < 0)
        return h5_fail(e, ERR_HDF5, "%s: cannot remove /%s", f->path, p);
    return ERR_OK;
}

/* --- attributes -------------------------------------------------------------------------- */

/* Writes a scalar attribute on loc, replacing one of the same name. */
static err_code attr_write(snap_file *f, hid_t loc, const char *where, const char *name,
                           hid_t ftype, hid_t mtype, const void *v, err_t *e)
{
    err_code rc0 = reserve(f, (long long)H5Tget_size(ftype), "an attribute", e);
    if (rc0)
        return rc0;
    if (H5Aexists(loc, name) > 0 && H5Adelete(loc, name) < 0)
        return h5_fail(e, ERR_HDF5, "%s: cannot replace attribute %s of %s", f->path, name, where);
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(loc, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT);
    err_code rc = ERR_OK;
    if (a < 0 || H5Awrite(a, mtype, v) < 0)
        rc = h5_fail(e, ERR_HDF5, "%s: cannot write attribute %s of %s", f->path, name, where);
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
    return rc;
}

static err_code group_attr(snap_file *f, const char *group, const char *name, hid_t ftype,
                           hid_t mtype, const void *v, err_t *e)
{
    h5_quiet();
    hid_t g = open_group(f->fid, group);
    if (g < 0)
        return h5_fail(e, ERR_HDF5, "%s: cannot open or create group /%s", f->path, group);
    err_code rc = attr_write(f, g, group[0] ? group : "/", name, ftype, mtype, v, e);
    H5Gclose(g);
    return rc;
}

err_code snap_attr_f64(snap_file *f, const char *name, double v, err_t *e)
{
    SNAP_LOCK;
    return group_attr(f, "", name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, e);
}

err_code snap_attr_i64(snap_file *f, const char *name, int64_t v, err_t *e)
{
    SNAP_LOCK;
    return group_attr(f, "", name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, e);
}

err_code snap_group_attr_f64(snap_file *f, const char *group, const char *name, double v, err_t *e)
{
    SNAP_LOCK;
    return group_attr(f, group, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, e);
}

err_code snap_group_attr_i64(snap_file *f, const char *group, const char *name, int64_t v, err_t *e)
{
    SNAP_LOCK;
    return group_attr(f, group, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, e);
}

/* Variable-length UTF-8: the resolved scene is several KB, beyond what a fixed-size
 * attribute in the object header comfortably holds, and h5py reads it as a str. */
static err_code group_attr_str(snap_file *f, const char *group, const char *name, const char *v,
                               err_t *e)
{
    h5_quiet();
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    err_code rc = group_attr(f, group, name, t, t, &v, e);
    H5Tclose(t);
    return rc;
}

err_code snap_attr_str(snap_file *f, const char *name, const char *v, err_t *e)
{
    SNAP_LOCK;
    return group_attr_str(f, "", name, v, e);
}

/* HDF5 has no boolean type: h5py's convention, an int8 enum {FALSE = 0, TRUE = 1}, which
 * numpy reads as bool. */
static hid_t bool_type(void)
{
    hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
    int8_t f = 0, v = 1;
    H5Tenum_insert(t, "FALSE", &f);
    H5Tenum_insert(t, "TRUE", &v);
    return t;
}

static err_code root_attr_f64s(snap_file *f, const char *name, const double *v, int n, err_t *e)
{
    hid_t root = H5Gopen2(f->fid, "/", H5P_DEFAULT);
    if (H5Aexists(root, name) > 0)
        H5Adelete(root, name);
    hsize_t dims[1] = {(hsize_t)n};
    hid_t sp = n > 0 ? H5Screate_simple(1, dims, NULL) : H5Screate(H5S_NULL);
    hid_t a = H5Acreate2(root, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    err_code rc = ERR_OK;
    if (a < 0 || (n > 0 && H5Awrite(a, H5T_NATIVE_DOUBLE, v) < 0))
        rc = h5_fail(e, ERR_HDF5, "%s: cannot write attribute %s of /", f->path, name);
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
    H5Gclose(root);
    return rc;
}

typedef struct scene_attrs {
    snap_file *f;
    err_t *e;
    err_code rc;
} scene_attrs;

static int scene_attr(void *ctx, const scene_value *v)
{
    scene_attrs *c = ctx;
    snap_file *f = c->f;
    switch (v->kind) {
    case SCENE_REAL: c->rc = snap_attr_f64(f, v->path, v->real, c->e); break;
    case SCENE_INT: c->rc = snap_attr_i64(f, v->path, v->integer, c->e); break;
    case SCENE_UINT:
        c->rc = group_attr(f, "", v->path, H5T_STD_U64LE, H5T_NATIVE_UINT64, &v->uinteger, c->e);
        break;
    case SCENE_BOOL: {
        hid_t t = bool_type();
        int8_t b = v->flag;
        c->rc = group_attr(f, "", v->path, t, t, &b, c->e);
        H5Tclose(t);
        break;
    }
    case SCENE_TEXT: c->rc = snap_attr_str(f, v->path, v->text, c->e); break;
    case SCENE_REALS: c->rc = root_attr_f64s(f, v->path, v->reals, v->nreals, c->e); break;
    }
    return c->rc != ERR_OK;
}

err_code snap_write_scene(snap_file *f, const scene_t *s, const derived_t *d, const char *yaml,
                          err_t *e)
{
    SNAP_LOCK;
    err_code rc;
    if ((rc = snap_attr_str(f, "scene_yaml", yaml ? yaml : "", e)) ||
        (rc = snap_attr_str(f, "rupert_version", RUPERT_VERSION, e)) ||
        (rc = snap_attr_f64(f, "c_l", d->mp.cl, e)) || (rc = snap_attr_f64(f, "c_s", d->mp.cs, e)) ||
        (rc = snap_attr_f64(f, "c_r", d->mp.cr, e)) || (rc = snap_attr_f64(f, "k_n", d->kn, e)) ||
        (rc = snap_attr_f64(f, "k_t", d->kt, e)) || (rc = snap_attr_f64(f, "dt", d->dt, e)) ||
        (rc = snap_attr_f64(f, "L", s->plate.size, e)) || (rc = snap_attr_f64(f, "a", s->lattice.a, e)))
        return rc;
    scene_attrs c = {.f = f, .e = e};
    scene_each(s, scene_attr, &c);
    return c.rc;
}

/* --- units ------------------------------------------------------------------------------- */

/* The unit of each dataset rupert writes, by its name (the last component of its path):
 * the one place the files take their `units` attributes from.  "1" is a pure number (a
 * count, an id, a code, a strain, a time in 2 t c_r / L).  Names that are not listed follow
 * the analysis tables' convention of a unit suffix (_mm, _mm2, _J_per_m, ...). */
static const struct {
    const char *name, *unit;
} units[] = {
    {"x", "m"}, {"y", "m"}, {"xy", "m"}, {"node_id", "1"}, {"bond_i", "1"}, {"bond_j", "1"},
    {"bond_state0", "1"}, {"bond_state", "1"},
    {"ux", "m"}, {"uy", "m"}, {"ux_prev", "m"}, {"uy_prev", "m"}, {"vx", "m/s"}, {"vy", "m/s"},
    {"fcx", "m/s^2"}, {"fcy", "m/s^2"}, {"fex", "m/s^2"}, {"fey", "m/s^2"},
    {"sxx", "Pa"}, {"syy", "Pa"}, {"sxy", "Pa"}, {"sigma_max", "Pa"}, {"sigma_min", "Pa"},
    {"sigma_angle", "rad"}, {"eigenstrain", "1"}, {"T_star", "Pa"},
};

static const struct {
    const char *suffix, *unit;
} suffixes[] = {
    {"_mm", "mm"}, {"_mm2", "mm^2"}, {"_m", "m"}, {"_m2", "m^2"}, {"_s", "s"}, {"_J_per_m", "J/m"},
};

const char *snap_unit(const char *path)
{
    const char *name = strrchr(path, '/');
    name = name ? name + 1 : path;
    for (size_t k = 0; k < sizeof units / sizeof units[0]; k++)
        if (!strcmp(units[k].name, name))
            return units[k].unit;
    size_t len = strlen(name);
    for (size_t k = 0; k < sizeof suffixes / sizeof suffixes[0]; k++) {
        size_t sl = strlen(suffixes[k].suffix);
        if (len > sl && !strcmp(name + len - sl, suffixes[k].suffix))
            return suffixes[k].unit;
    }
    return "1";
}

/* The units of the members of /breaks and /series, in member order. */
static const char *const break_units[] = {"1", "1", "1", "1", "s", "1", "m", "m", "1"};
static const char *const series_units[] = {"1", "s", "1", "1", "J/m", "J/m", "J/m",
                                           "J/m", "J/m", "J/m", "J/m", "J/m", "J/m",
                                           "N/m", "N/m", "N/m", "N/m", "N/m", "N/m", "N/m", "N/m", "J/m"};

/* A string attribute (variable-length UTF-8) on an open object; an array when n > 1. */
static err_code obj_attr_strs(snap_file *f, hid_t loc, const char *where, const char *name,
                              const char *const *v, size_t n, err_t *e)
{
    if (H5Aexists(loc, name) > 0 && H5Adelete(loc, name) < 0)
        return h5_fail(e, ERR_HDF5, "%s: cannot replace attribute %s of %s", f->path, name, where);
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    hsize_t dims[1] = {(hsize_t)n};
    hid_t sp = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, NULL);
    hid_t a = H5Acreate2(loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    err_code rc = ERR_OK;
    if (a < 0 || H5Awrite(a, t, v) < 0)
        rc = h5_fail(e, ERR_HDF5, "%s: cannot write attribute %s of %s", f->path, name, where);
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
    return rc;
}

/* --- datasets ---------------------------------------------------------------------------- */

/* The layout of a compressed field: chunks of FIELD_CHUNK elements, each byte-shuffled (the
 * high bytes of neighbouring values, which agree, come together) and deflated at level 1,
 * the fastest.  Written whole, never filled first. */
static hid_t field_dcpl(size_t n)
{
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER);
    if (n > 0) {
        hsize_t chunk[1] = {(hsize_t)(n < FIELD_CHUNK ? n : FIELD_CHUNK)};
        H5Pset_chunk(dcpl, 1, chunk);
        H5Pset_shuffle(dcpl);
        H5Pset_deflate(dcpl, 1);
    }
    return dcpl;
}

/* Dataset path (a leading '/' or not) of n elements of type t, replacing one a restarted run wrote
 * before, with its units attribute: chunked and compressed (field_dcpl) or contiguous.
 * `held` bytes of disk (its data, for a dataset written whole) are reserved first. */
static err_code dataset_create(snap_file *f, const char *path, snap_type t, size_t n, bool compress,
                               long long held, hid_t *d, err_t *e)
{
    *d = H5I_INVALID_HID;
    const char *p = path[0] == '/' ? path + 1 : path;
    err_code rc = reserve(f, held, path, e);
    if (rc)
        return rc;
    /* A rewrite (a restarted run writing a snapshot again) replaces the dataset. */
    if (path_exists(f->fid, p) && H5Ldelete(f->fid, p, H5P_DEFAULT) < 0)
        return h5_fail(e, ERR_HDF5, "%s: cannot replace dataset /%s", f->path, p);
    hsize_t dims[1] = {(hsize_t)n};
    hid_t sp = H5Screate_simple(1, dims, NULL);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t dcpl = compress ? field_dcpl(n) : H5Pcreate(H5P_DATASET_CREATE);
    /* The data is written whole or in parts that cover it: filling it first would write it twice. */
    H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER);
    if ((*d = H5Dcreate2(f->fid, p, file_type(t), sp, lcpl, dcpl, H5P_DEFAULT)) < 0)
        rc = h5_fail(e, ERR_HDF5, "%s: cannot create dataset /%s of %zu elements", f->path, p, n);
    else {
        const char *u = snap_unit(p);
        rc = obj_attr_strs(f, *d, p, "units", &u, 1, e);
    }
    H5Pclose(dcpl);
    H5Pclose(lcpl);
    H5Sclose(sp);
    return rc;
}

err_code snap_write(snap_file *f, const char *path, snap_type t, const void *data, size_t n,
                    bool compress, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    const char *p = path[0] == '/' ? path + 1 : path;
    hid_t d;
    err_code rc = dataset_create(f, path, t, n, compress, (long long)n * (long long)H5Tget_size(file_type(t)), &d, e);
    filter_planes = H5Tget_size(file_type(t));
    if (!rc && n > 0 && H5Dwrite(d, mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
        rc = h5_fail(e, ERR_HDF5, "%s: cannot write dataset /%s", f->path, p);
    filter_planes = 0;
    if (d >= 0)
        H5Dclose(d);
    return rc;
}

/* --- snapshot fields, written in parts: each rank its own nodes ------------------------- */

struct snap_field {
    snap_file *f;
    hid_t d;
    snap_type t;
    size_t n, chunk; /* elements, and elements a chunk */
    char path[256];
};

/* Shuffles and deflates the chunks of [lo, lo + count) on every thread and hands them to
 * HDF5 whole (H5Dwrite_chunk), in a file open on one rank: what HDF5's shuffle and deflate
 * filters would store, a zlib stream that they read back, but made by chunkz (noise planes
 * stored, the rest deflated by libdeflate) and on all threads at once.  The disk each batch
 * of chunks takes is held first, at its compressed size.  lo is the first
 * element of a chunk and the range ends at a chunk's end or the dataset's; the last chunk
 * is padded with zeros to its full size, as HDF5 pads an edge chunk. */
static err_code write_chunks(snap_field *d, size_t lo, size_t count, const unsigned char *data, err_t *e)
{
    enum { BATCH = 16 };
    const size_t es = H5Tget_size(mem_type(d->t)), C = d->chunk, bytes = C * es;
    const size_t nch = (count + C - 1) / C;
    size_t bound = chunkz_bound(bytes);
    unsigned char *out = malloc(BATCH * bound);
    size_t size[BATCH];
    if (!out)
        return err_set(e, ERR_NOMEM, "%s: cannot allocate the compressed chunks of /%s", d->f->path, d->path);
    err_code rc = ERR_OK;
    for (size_t b0 = 0; b0 < nch && !rc; b0 += BATCH) {
        size_t nb = nch - b0 < BATCH ? nch - b0 : BATCH;
        int bad = 0;
#pragma omp parallel reduction(| : bad)
        {
            struct libdeflate_compressor *z = libdeflate_alloc_compressor(1);
            unsigned char *sh = malloc(bytes);
            bad |= !z || !sh;
#pragma omp for schedule(static)
            for (size_t q = 0; q < nb; q++) {
                if (!z || !sh)
                    continue;
                size_t first = (b0 + q) * C, m = count - first < C ? count - first : C;
                const unsigned char *src = data + first * es;
                /* Byte j of element i goes to j C + i: HDF5's shuffle. */
                for (size_t j = 0; j < es; j++) {
                    unsigned char *dst = sh + j * C;
                    for (size_t i = 0; i < m; i++)
                        dst[i] = src[i * es + j];
                    memset(dst + m, 0, C - m);
                }
                size[q] = chunkz_compress(z, sh, es, C, out + q * bound, bound);
                bad |= size[q] == 0;
            }
            free(sh);
            libdeflate_free_compressor(z);
        }
        if (bad) {
            rc = err_set(e, ERR_NOMEM, "%s: cannot compress the chunks of /%s", d->f->path, d->path);
            break;
        }
        /* The disk for what is written: the batch's compressed size. */
        long long held = 0;
        for (size_t q = 0; q < nb; q++)
            held += (long long)size[q];
        if ((rc = reserve(d->f, held, d->path, e)))
            break;
        for (size_t q = 0; q < nb && !rc; q++) {
            hsize_t off[1] = {(hsize_t)(lo + (b0 + q) * C)};
            if (H5Dwrite_chunk(d->d, H5P_DEFAULT, 0, off, size[q], out + q * bound) < 0)
                rc = h5_fail(e, ERR_HDF5, "%s: cannot write chunk %zu of /%s", d->f->path, (size_t)off[0] / C,
                             d->path);
        }
    }
    free(out);
    return rc;
}

err_code snap_field_create(snap_file *f, const char *path, snap_type t, size_t n, snap_field **out,
                           err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    *out = NULL;
    const char *p = path[0] == '/' ? path + 1 : path;
    snap_field *d = calloc(1, sizeof *d);
    if (!d)
        return err_set(e, ERR_NOMEM, "%s: cannot allocate the record of /%s", f->path, p);
    d->f = f, d->t = t, d->n = n;
    d->chunk = n < FIELD_CHUNK ? n : FIELD_CHUNK;
    snprintf(d->path, sizeof d->path, "%s", p);
    err_code rc = dataset_create(f, path, t, n, true, 0, &d->d, e);
    if (rc) {
        snap_field_close(d);
        return rc;
    }
    *out = d;
    return ERR_OK;
}

err_code snap_field_write(snap_field *d, size_t lo, size_t count, const void *data, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    if (d->n == 0)
        return ERR_OK;
    if (lo > d->n || count > d->n - lo)
        return err_set(e, ERR_HDF5, "%s: elements %zu to %zu are outside /%s of %zu", d->f->path, lo,
                       lo + count, d->path, d->n);
    /* Whole chunks in a file of one rank: compressed on every thread. */
    if (d->f->dxpl == H5P_DEFAULT && count > 0 && lo % d->chunk == 0 &&
        ((lo + count) % d->chunk == 0 || lo + count == d->n))
        return write_chunks(d, lo, count, data, e);
    hid_t fs = H5Dget_space(d->d);
    hsize_t start[1] = {(hsize_t)lo}, cnt[1] = {(hsize_t)(count ? count : 1)};
    hid_t ms = H5Screate_simple(1, cnt, NULL);
    if (count) {
        H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, cnt, NULL);
    } else { /* this rank's part of a collective write: nothing */
        H5Sselect_none(fs);
        H5Sselect_none(ms);
    }
    /* On one rank the part's disk, uncompressed; in a ranks' session the caller held the
     * disk of every rank's part (snap_reserve). */
    err_code rc = d->f->dxpl == H5P_DEFAULT ? reserve(d->f, (long long)(count * H5Tget_size(mem_type(d->t))), d->path, e)
                                            : ERR_OK;
    filter_planes = H5Tget_size(mem_type(d->t));
    if (!rc && H5Dwrite(d->d, mem_type(d->t), ms, fs, d->f->dxpl, data) < 0)
        rc = h5_fail(e, ERR_HDF5, "%s: cannot write elements %zu to %zu of /%s", d->f->path, lo, lo + count,
                     d->path);
    filter_planes = 0;
    H5Sclose(ms);
    H5Sclose(fs);
    return rc;
}

void snap_field_close(snap_field *d)
{
    SNAP_LOCK;
    if (!d)
        return;
    if (d->d >= 0)
        H5Dclose(d->d);
    free(d);
}

#ifdef SNAP_MPIO
/* Closes rank 0's own handle of the file (its tables first), for the ranks' session. */
static err_code detach(snap_file *f, err_t *e)
{
    err_code rc = ERR_OK;
    if (f->breaks >= 0)
        H5Dclose(f->breaks);
    if (f->series >= 0)
        H5Dclose(f->series);
    f->breaks = f->series = H5I_INVALID_HID;
    if (H5Fclose(f->fid) < 0)
        rc = h5_fail(e, ERR_HDF5, "cannot close %s for the ranks' snapshot", f->path);
    f->fid = H5I_INVALID_HID;
    f->fd = -1;
    return rc;
}

/* Opens it again on rank 0 alone, as snap_open_rw does; the disk held stays held. */
static err_code reattach(snap_file *f, err_t *e)
{
    hid_t fid = H5Fopen(f->path, H5F_ACC_RDWR, H5P_DEFAULT);
    if (fid < 0)
        return h5_fail(e, ERR_IO, "cannot open %s again after the ranks' snapshot", f->path);
    f->fid = fid;
    int *fdp = NULL;
    struct stat sb;
    if (H5Fget_vfd_handle(fid, H5P_DEFAULT, (void **)&fdp) >= 0 && fdp && fstat(*fdp, &sb) == 0) {
        f->fd = *fdp;
        if ((long long)sb.st_size > f->reserved)
            f->reserved = (long long)sb.st_size;
    }
    H5Eclear2(H5E_DEFAULT);
    return ERR_OK;
}

#endif

err_code snap_par_begin(snap_file *f, const char *path, long long bytes, snap_file **pf, err_t *e)
{
    SNAP_LOCK;
    *pf = f;
    if (par_size() < 2)
        return ERR_OK;
#ifdef SNAP_MPIO
    h5_quiet();
    err_code rc = ERR_OK;
    if (par_root() && !(rc = reserve(f, bytes, "a snapshot", e)))
        rc = detach(f, e);
    if (par_any(rc != ERR_OK)) {
        if (!rc)
            return err_set(e, ERR_RANKS, "rank 0 could not open %s for a snapshot", path);
        if (par_root() && f->fid < 0) {
            err_t e2 = {0};
            reattach(f, &e2);
        }
        return rc;
    }
    snap_file *s = calloc(1, sizeof *s);
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_fapl_mpio(fapl, MPI_COMM_WORLD, MPI_INFO_NULL);
    hid_t fid = H5Fopen(path, H5F_ACC_RDWR, fapl);
    H5Pclose(fapl);
    if (fid < 0)
        rc = h5_fail(e, ERR_IO, "cannot open %s on every rank (MPI-IO) for a snapshot", path);
    else if (!s)
        rc = err_set(e, ERR_NOMEM, "cannot allocate the HDF5 file record for %s", path);
    if (par_any(rc != ERR_OK)) {
        if (!rc)
            rc = err_set(e, ERR_RANKS, "another rank could not open %s for a snapshot", path);
        if (fid >= 0)
            H5Fclose(fid);
        free(s);
        if (par_root()) {
            err_t e2 = {0};
            reattach(f, &e2);
        }
        return rc;
    }
    s->fid = fid;
    s->breaks = s->series = H5I_INVALID_HID;
    /* Rank 0 holds the disk of every rank's writes (snap_reserve), through a descriptor of
     * its own on the file; the others hold none. */
    s->fd = par_root() ? open(path, O_RDWR) : -1;
    s->reserved = par_root() ? f->reserved : 0;
    snprintf(s->path, sizeof s->path, "%s", path);
    s->dxpl = H5Pcreate(H5P_DATASET_XFER);
    H5Pset_dxpl_mpio(s->dxpl, H5FD_MPIO_COLLECTIVE);
    *pf = s;
    return ERR_OK;
#else
    (void)bytes;
    return err_set(e, ERR_HDF5, "%s: %d ranks, but this build's HDF5 has no MPI-IO driver", path, par_size());
#endif
}

err_code snap_par_end(snap_file *f, snap_file *pf, err_t *e)
{
    SNAP_LOCK;
    if (!pf || pf == f)
        return ERR_OK;
#ifdef SNAP_MPIO
    h5_quiet();
    err_code rc = ERR_OK;
    if (pf->dxpl != H5P_DEFAULT)
        H5Pclose(pf->dxpl);
    if (H5Fclose(pf->fid) < 0)
        rc = h5_fail(e, ERR_HDF5, "cannot close %s after a snapshot", pf->path);
    if (pf->fd >= 0)
        close(pf->fd);
    if (par_root() && pf->reserved > f->reserved)
        f->reserved = pf->reserved;
    free(pf);
    if (par_root()) {
        err_t e2 = {0};
        err_code r2 = reattach(f, rc ? &e2 : e);
        if (!rc)
            rc = r2;
    }
    if (par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "another rank could not close its snapshot");
    return rc;
#else
    return err_set(e, ERR_HDF5, "%s: a ranks' session in a build whose HDF5 has no MPI-IO driver", pf->path);
#endif
}

err_code snap_reserve(snap_file *f, long long bytes, const char *what, err_t *e)
{
    SNAP_LOCK;
    return f->dxpl != H5P_DEFAULT && f->fd >= 0 ? reserve(f, bytes, what, e) : ERR_OK;
}

err_code snap_agree(snap_file *f, err_code rc, err_t *e)
{
    SNAP_LOCK;
    if (f->dxpl == H5P_DEFAULT || par_size() < 2)
        return rc;
    if (par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "another rank could not write its part of %s", f->path);
    return rc;
}

/* An [n, 2] virtual dataset at path over the 1-D datasets xsrc and ysrc of the same file
 * (snap.h).  The units come from path's name, as for every dataset. */
err_code snap_write_xy_view(snap_file *f, const char *path, const char *xsrc, const char *ysrc, size_t n,
                            err_t *e)
{
    SNAP_LOCK;
    if (n == 0)
        return ERR_OK;
    h5_quiet();
    hsize_t dims[2] = {(hsize_t)n, 2}, sdims[1] = {(hsize_t)n};
    hid_t vsp = H5Screate_simple(2, dims, NULL), ssp = H5Screate_simple(1, sdims, NULL);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const char *src[2] = {xsrc, ysrc};
    for (int c = 0; c < 2; c++) {
        hsize_t start[2] = {0, (hsize_t)c}, count[2] = {(hsize_t)n, 1};
        H5Sselect_hyperslab(vsp, H5S_SELECT_SET, start, NULL, count, NULL);
        H5Pset_virtual(dcpl, vsp, ".", src[c], ssp);
    }
    H5Sselect_all(vsp);
    err_code rc = ERR_OK;
    hid_t d = H5Dcreate2(f->fid, path, H5T_IEEE_F64LE, vsp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (d < 0) {
        rc = h5_fail(e, ERR_HDF5, "%s: cannot create the virtual dataset /%s", f->path, path);
    } else {
        const char *u = snap_unit(path);
        rc = obj_attr_strs(f, d, path, "units", &u, 1, e);
        H5Dclose(d);
    }
    H5Pclose(dcpl);
    H5Sclose(ssp);
    H5Sclose(vsp);
    return rc;
}

static const char *shape_name(plate_shape s) { return scene_shape_name(s); }

err_code snap_write_lattice(snap_file *f, const lattice_t *lat, err_t *e)
{
    SNAP_LOCK;
    /* One buffer of 3 n 8-byte values, filled and written array by array: the lattice's
     * transient cost is 24 B a node, not the 72 of every array at once. */
    size_t n = lat->n, m = n ? n : 1;
    void *buf = malloc(3 * m * sizeof(int64_t));
    double *pv = buf;
    int64_t *iv = buf;
    if (!buf)
        return err_set(e, ERR_NOMEM, "cannot allocate the lattice arrays for %s", f->path);
    err_code rc = ERR_OK;
    for (int c = 0; c < 2 && !rc; c++) { /* x, y in the plate frame */
        for (size_t i = 0; i < n; i++) {
            double px, py;
            lattice_to_plate(lat, lat->x[i], lat->y[i], &px, &py);
            pv[i] = c == 0 ? px : py;
        }
        rc = snap_write(f, c == 0 ? "lattice/x" : "lattice/y", SNAP_F64, pv, n, false, e);
    }
    for (int c = 0; c < 2 && !rc; c++) { /* each bond's first end (bond_i), second end (bond_j) */
        for (size_t i = 0; i < n; i++)
            for (int k = 0; k < 3; k++) {
                size_t b = 3 * i + (size_t)k;
                if (lat->bond[b] == BOND_ABSENT)
                    iv[b] = -1;
                else
                    iv[b] = c == 0 ? (int64_t)i : (int64_t)i + lat->row_off[lat->row_of[i]][k];
            }
        rc = snap_write(f, c == 0 ? "lattice/bond_i" : "lattice/bond_j", SNAP_I64, iv, 3 * n, true, e);
    }
    if (!rc)
        rc = snap_write(f, "lattice/bond_state0", SNAP_U8, lat->bond, 3 * n, true, e);
    if (!rc) {
        for (size_t i = 0; i < n; i++)
            iv[i] = (int64_t)i;
        rc = snap_write(f, "lattice/node_id", SNAP_I64, iv, n, true, e);
    }
    free(buf);
    if (rc || (rc = snap_write_xy_view(f, "lattice/xy", "/lattice/x", "/lattice/y", n, e)) ||
        (rc = snap_group_attr_f64(f, "lattice", "a", lat->a, e)) ||
        (rc = snap_group_attr_f64(f, "lattice", "size", lat->size, e)) ||
        (rc = snap_group_attr_f64(f, "lattice", "angle", lat->angle * 180.0 / M_PI, e)) ||
        (rc = group_attr_str(f, "lattice", "shape", shape_name(lat->shape), e)) ||
        (rc = snap_group_attr_i64(f, "lattice", "nodes", (int64_t)n, e)) ||
        (rc = snap_group_attr_i64(f, "lattice", "bonds", (int64_t)lat->nbonds, e)))
        return rc;
    return ERR_OK;
}

/* --- extendible tables ------------------------------------------------------------------- */

/* Opens table name (creating it empty when absent) into *d, once per file. */
static err_code table_open(snap_file *f, const char *name, hid_t type, hid_t *d, err_t *e)
{
    if (*d >= 0)
        return ERR_OK;
    if (path_exists(f->fid, name)) {
        *d = H5Dopen2(f->fid, name, H5P_DEFAULT);
        if (*d < 0)
            return h5_fail(e, ERR_HDF5, "%s: cannot open table /%s", f->path, name);
        return ERR_OK;
    }
    hsize_t dims[1] = {0}, maxdims[1] = {H5S_UNLIMITED}, chunk[1] = {TABLE_CHUNK};
    hid_t sp = H5Screate_simple(1, dims, maxdims);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 1, chunk);
    *d = H5Dcreate2(f->fid, name, type, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    err_code rc = ERR_OK;
    if (*d < 0)
        rc = h5_fail(e, ERR_HDF5, "%s: cannot create table /%s", f->path, name);
    else if (!strcmp(name, "breaks"))
        rc = obj_attr_strs(f, *d, name, "units", break_units, sizeof break_units / sizeof *break_units, e);
    else if (!strcmp(name, "series"))
        rc = obj_attr_strs(f, *d, name, "units", series_units, sizeof series_units / sizeof *series_units, e);
    H5Pclose(dcpl);
    H5Sclose(sp);
    return rc;
}

static err_code table_append(snap_file *f, const char *name, hid_t *d, hid_t type,
                             const void *rows, size_t n, err_t *e)
{
    char what[64];
    snprintf(what, sizeof what, "%zu rows of /%s", n, name);
    /* A new chunk is allocated whole. */
    err_code rc = reserve(f, ((long long)n + TABLE_CHUNK) * (long long)H5Tget_size(type), what, e);
    if (!rc)
        rc = table_open(f, name, type, d, e);
    if (rc || n == 0)
        return rc;
    hid_t sp = H5Dget_space(*d);
    hsize_t old[1];
    H5Sget_simple_extent_dims(sp, old, NULL);
    H5Sclose(sp);
    hsize_t now[1] = {old[0] + n}, cnt[1] = {n};
    if (H5Dset_extent(*d, now) < 0)
        return h5_fail(e, ERR_HDF5, "%s: cannot extend table /%s to %llu rows", f->path, name,
                       (unsigned long long)now[0]);
    hid_t fs = H5Dget_space(*d);
    hid_t ms = H5Screate_simple(1, cnt, NULL);
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, old, NULL, cnt, NULL);
    if (H5Dwrite(*d, type, ms, fs, H5P_DEFAULT, rows) < 0)
        rc = h5_fail(e, ERR_HDF5, "%s: cannot append %zu rows to table /%s", f->path, n, name);
    H5Sclose(ms);
    H5Sclose(fs);
    return rc;
}

/* n = 0 creates the empty table, so a run with no breaks still has its /breaks. */
err_code snap_append_breaks(snap_file *f, const break_rec *r, size_t n, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    hid_t t = break_type();
    err_code rc = table_append(f, "breaks", &f->breaks, t, r, n, e);
    H5Tclose(t);
    return rc;
}

err_code snap_append_series(snap_file *f, const series_rec *r, size_t n, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    hid_t t = series_type();
    err_code rc = table_append(f, "series", &f->series, t, r, n, e);
    H5Tclose(t);
    return rc;
}

/* Cuts the table after its last row with step <= step.  Rows are appended in step order,
 * so the cut is found by bisection on the step column, read alone. */
static err_code table_truncate(snap_file *f, const char *name, hid_t *d, hid_t type,
                               int64_t step, err_t *e)
{
    if (*d < 0 && !path_exists(f->fid, name))
        return ERR_OK;
    err_code rc = table_open(f, name, type, d, e);
    if (rc)
        return rc;
    hid_t sp = H5Dget_space(*d);
    hsize_t dims[1];
    H5Sget_simple_extent_dims(sp, dims, NULL);
    H5Sclose(sp);
    size_t rows = (size_t)dims[0];
    if (rows == 0)
        return ERR_OK;
    int64_t *steps = malloc(rows * sizeof *steps);
    if (!steps)
        return err_set(e, ERR_NOMEM, "%s: cannot read the steps of /%s", f->path, name);
    hid_t st = H5Tcreate(H5T_COMPOUND, sizeof(int64_t));
    H5Tinsert(st, "step", 0, H5T_NATIVE_INT64);
    if (H5Dread(*d, st, H5S_ALL, H5S_ALL, H5P_DEFAULT, steps) < 0)
        rc = h5_fail(e, ERR_HDF5, "%s: cannot read the step column of /%s", f->path, name);
    H5Tclose(st);
    if (!rc) {
        size_t lo = 0, hi = rows; /* first row with steps[row] > step */
        while (lo < hi) {
            size_t mid = lo + (hi - lo) / 2;
            if (steps[mid] > step)
                hi = mid;
            else
                lo = mid + 1;
        }
        hsize_t cut[1] = {lo};
        if (lo < rows && H5Dset_extent(*d, cut) < 0)
            rc = h5_fail(e, ERR_HDF5, "%s: cannot truncate /%s to %zu rows", f->path, name, lo);
    }
    free(steps);
    return rc;
}

err_code snap_truncate_breaks(snap_file *f, int64_t step, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    hid_t t = break_type();
    err_code rc = table_truncate(f, "breaks", &f->breaks, t, step, e);
    H5Tclose(t);
    return rc;
}

err_code snap_truncate_series(snap_file *f, int64_t step, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    hid_t t = series_type();
    err_code rc = table_truncate(f, "series", &f->series, t, step, e);
    H5Tclose(t);
    return rc;
}

/* --- reading ----------------------------------------------------------------------------- */

static err_code open_ro(const char *path, hid_t *fid, err_t *e)
{
    h5_quiet();
    *fid = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (*fid < 0)
        return h5_fail(e, ERR_IO, "cannot open %s as an HDF5 file", path);
    return ERR_OK;
}

/* Opens the 1-D dataset dset and gives its length. */
static err_code dset_open(hid_t fid, const char *path, const char *dset, hid_t *d, size_t *len,
                          err_t *e)
{
    const char *p = dset[0] == '/' ? dset + 1 : dset;
    if (!path_exists(fid, p))
        return err_set(e, ERR_IO, "%s has no dataset /%s", path, p);
    *d = H5Dopen2(fid, p, H5P_DEFAULT);
    if (*d < 0)
        return h5_fail(e, ERR_IO, "%s: /%s is not a dataset", path, p);
    hid_t sp = H5Dget_space(*d);
    int rank = H5Sget_simple_extent_ndims(sp);
    hsize_t dims[1] = {0};
    if (rank == 1)
        H5Sget_simple_extent_dims(sp, dims, NULL);
    H5Sclose(sp);
    if (rank != 1) {
        H5Dclose(*d);
        return err_set(e, ERR_IO, "%s: /%s has rank %d, expected a 1-D dataset", path, p, rank);
    }
    *len = (size_t)dims[0];
    return ERR_OK;
}

/* The file opened read-only and its 1-D dataset dset with its length; on failure neither
 * stays open. */
static err_code file_dset_open(const char *path, const char *dset, hid_t *fid, hid_t *d, size_t *len,
                               err_t *e)
{
    err_code rc = open_ro(path, fid, e);
    if (rc)
        return rc;
    if ((rc = dset_open(*fid, path, dset, d, len, e)))
        H5Fclose(*fid);
    return rc;
}

static err_code read_table(const char *path, const char *name, hid_t type, size_t size,
                           void **out, size_t *n, err_t *e)
{
    *out = NULL;
    *n = 0;
    hid_t fid, d;
    size_t rows;
    err_code rc = file_dset_open(path, name, &fid, &d, &rows, e);
    if (rc)
        return rc;
    /* calloc: a member the file lacks is left zero by the compound conversion. */
    void *buf = calloc(rows ? rows : 1, size);
    if (!buf)
        rc = err_set(e, ERR_NOMEM, "%s: cannot allocate %zu rows of /%s", path, rows, name);
    else if (rows && H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
        rc = h5_fail(e, ERR_IO, "%s: cannot read table /%s", path, name);
    H5Dclose(d);
    H5Fclose(fid);
    if (rc) {
        free(buf);
        return rc;
    }
    *out = buf;
    *n = rows;
    return ERR_OK;
}

err_code snap_read_breaks(const char *h5path, break_rec **out, size_t *n, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    hid_t t = break_type();
    void *p;
    err_code rc = read_table(h5path, "breaks", t, sizeof(break_rec), &p, n, e);
    H5Tclose(t);
    *out = p;
    return rc;
}

err_code snap_read_breaks_part(const char *h5path, size_t lo, size_t count, break_rec *buf, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    hid_t fid, d;
    size_t len;
    err_code rc = file_dset_open(h5path, "breaks", &fid, &d, &len, e);
    if (rc)
        return rc;
    memset(buf, 0, count * sizeof *buf); /* a member the file lacks stays zero */
    if (lo > len || count > len - lo) {
        rc = err_set(e, ERR_IO, "%s: /breaks has %zu rows, fewer than the %zu from %zu asked for", h5path,
                     len, count, lo);
    } else if (count) {
        hid_t t = break_type(), fs = H5Dget_space(d);
        hsize_t start[1] = {lo}, cnt[1] = {count};
        hid_t ms = H5Screate_simple(1, cnt, NULL);
        if (fs < 0 || ms < 0 || H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, cnt, NULL) < 0 ||
            H5Dread(d, t, ms, fs, H5P_DEFAULT, buf) < 0)
            rc = h5_fail(e, ERR_IO, "%s: cannot read rows %zu to %zu of table /breaks", h5path, lo,
                         lo + count);
        if (ms >= 0)
            H5Sclose(ms);
        if (fs >= 0)
            H5Sclose(fs);
        H5Tclose(t);
    }
    H5Dclose(d);
    H5Fclose(fid);
    return rc;
}

err_code snap_read_series(const char *h5path, series_rec **out, size_t *n, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    hid_t t = series_type();
    void *p;
    err_code rc = read_table(h5path, "series", t, sizeof(series_rec), &p, n, e);
    H5Tclose(t);
    *out = p;
    return rc;
}

/* Names of the links of a group, in name order. */
typedef struct name_list {
    char **v;
    size_t n, cap;
    bool nomem;
} name_list;

static herr_t collect_name(hid_t g, const char *name, const H5L_info_t *info, void *data)
{
    name_list *l = data;
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 16;
        char **v = realloc(l->v, cap * sizeof *v);
        if (!v) {
            l->nomem = true;
            return -1;
        }
        l->v = v, l->cap = cap;
    }
    if (!(l->v[l->n] = strdup(name))) {
        l->nomem = true;
        return -1;
    }
    l->n++;
    return 0;
}

static void names_free(name_list *l)
{
    for (size_t i = 0; i < l->n; i++)
        free(l->v[i]);
    free(l->v);
    memset(l, 0, sizeof *l);
}

static err_code list_names(hid_t g, const char *path, const char *group, name_list *l, err_t *e)
{
    memset(l, 0, sizeof *l);
    if (H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, NULL, collect_name, l) < 0) {
        bool nomem = l->nomem;
        names_free(l);
        if (nomem)
            return err_set(e, ERR_NOMEM, "%s: cannot list /%s", path, group);
        return h5_fail(e, ERR_IO, "%s: cannot list /%s", path, group);
    }
    return ERR_OK;
}

err_code snap_drop_snapshots_after(snap_file *f, int64_t step, err_t *e)
{
    SNAP_LOCK;
    h5_quiet();
    if (!path_exists(f->fid, "snapshots"))
        return ERR_OK;
    hid_t g = H5Gopen2(f->fid, "snapshots", H5P_DEFAULT);
    if (g < 0)
        return h5_fail(e, ERR_HDF5, "%s: cannot open /snapshots", f->path);
    name_list l;
    err_code rc = list_names(g, f->path, "snapshots", &l, e);
    if (!rc) {
        for (size_t k = 0; !rc && k < l.n; k++)
            if (strtoll(l.v[k], NULL, 10) > step && H5Ldelete(g, l.v[k], H5P_DEFAULT) < 0)
                rc = h5_fail(e, ERR_HDF5, "%s: cannot remove /snapshots/%s", f->path, l.v[k]);
        names_free(&l);
    }
    H5Gclose(g);
    return rc;
}

static bool attr_read(hid_t loc, const char *name, hid_t mtype, void *v)
{
    if (H5Aexists(loc, name) <= 0)
        return false;
    hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
    bool ok = a >= 0 && H5Aread(a, mtype, v) >= 0;
    if (a >= 0)
        H5Aclose(a);
    return ok;
}

static int by_step(const void *pa, const void *pb)
{
    const snap_info *a = pa, *b = pb;
    return (a->step > b->step) - (a->step < b->step);
}

/* The snapshots of an open file, sorted by step; none is not an error (static.h5). */
static err_code list_snaps(hid_t fid, const char *path, snap_info **out, size_t *n, err_t *e)
{
    *out = NULL;
    *n = 0;
    if (!path_exists(fid, "snapshots"))
        return ERR_OK;
    hid_t g = H5Gopen2(fid, "snapshots", H5P_DEFAULT);
    if (g < 0)
        return h5_fail(e, ERR_IO, "%s: /snapshots is not a group", path);
    name_list l;
    err_code rc = list_names(g, path, "snapshots", &l, e);
    if (rc) {
        H5Gclose(g);
        return rc;
    }
    snap_info *s = calloc(l.n ? l.n : 1, sizeof *s);
    if (!s)
        rc = err_set(e, ERR_NOMEM, "%s: cannot list %zu snapshots", path, l.n);
    for (size_t k = 0; !rc && k < l.n; k++) {
        hid_t sg = H5Gopen2(g, l.v[k], H5P_DEFAULT);
        if (sg < 0) {
            rc = h5_fail(e, ERR_IO, "%s: /snapshots/%s is not a group", path, l.v[k]);
            break;
        }
        /* The name is the step; the attribute, when present, is authoritative. */
        s[k].step = strtoll(l.v[k], NULL, 10);
        attr_read(sg, "step", H5T_NATIVE_INT64, &s[k].step);
        attr_read(sg, "t", H5T_NATIVE_DOUBLE, &s[k].t);
        attr_read(sg, "tn", H5T_NATIVE_DOUBLE, &s[k].tn);
        H5Gclose(sg);
    }
    H5Gclose(g);
    size_t count = l.n;
    names_free(&l);
    if (rc) {
        free(s);
        return rc;
    }
    qsort(s, count, sizeof *s, by_step);
    *out = s;
    *n = count;
    return ERR_OK;
}

err_code snap_list(const char *h5path, snap_info **out, size_t *n, err_t *e)
{
    SNAP_LOCK;
    hid_t fid;
    *out = NULL;
    *n = 0;
    err_code rc = open_ro(h5path, &fid, e);
    if (rc)
        return rc;
    rc = list_snaps(fid, h5path, out, n, e);
    H5Fclose(fid);
    return rc;
}

err_code snap_read_field(const char *h5path, int64_t step, const char *name, void *buf,
                         size_t count, err_t *e)
{
    SNAP_LOCK;
    char dset[512];
    snprintf(dset, sizeof dset, "snapshots/%06lld/%s", (long long)step, name);
    hid_t fid, d;
    size_t len;
    err_code rc = file_dset_open(h5path, dset, &fid, &d, &len, e);
    if (rc)
        return rc;
    if (len != count) {
        rc = err_set(e, ERR_IO, "%s: /%s has %zu elements, expected %zu", h5path, dset, len, count);
    } else {
        /* The caller's buffer has the dataset's own type: read it as the native twin. */
        hid_t ft = H5Dget_type(d);
        hid_t mt = H5Tget_native_type(ft, H5T_DIR_ASCEND);
        if (count && H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
            rc = h5_fail(e, ERR_IO, "%s: cannot read /%s", h5path, dset);
        H5Tclose(mt);
        H5Tclose(ft);
    }
    H5Dclose(d);
    H5Fclose(fid);
    return rc;
}

err_code snap_dataset_length(const char *h5path, const char *dset, size_t *n, err_t *e)
{
    SNAP_LOCK;
    hid_t fid, d;
    err_code rc = file_dset_open(h5path, dset, &fid, &d, n, e);
    if (rc)
        return rc;
    H5Dclose(d);
    H5Fclose(fid);
    return ERR_OK;
}

err_code snap_read(const char *h5path, const char *dset, snap_type t, void *buf, size_t n,
                   err_t *e)
{
    SNAP_LOCK;
    hid_t fid, d;
    size_t len;
    err_code rc = file_dset_open(h5path, dset, &fid, &d, &len, e);
    if (rc)
        return rc;
    if (len > n)
        rc = err_set(e, ERR_IO, "%s: /%s has %zu elements, more than the %zu the buffer holds",
                     h5path, dset[0] == '/' ? dset + 1 : dset, len, n);
    else if (len && H5Dread(d, mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
        rc = h5_fail(e, ERR_IO, "%s: cannot read /%s", h5path, dset[0] == '/' ? dset + 1 : dset);
    H5Dclose(d);
    H5Fclose(fid);
    return rc;
}

err_code snap_read_part(const char *h5path, const char *dset, snap_type t, void *buf, size_t lo,
                        size_t count, err_t *e)
{
    SNAP_LOCK;
    hid_t fid, d;
    size_t len;
    err_code rc = file_dset_open(h5path, dset, &fid, &d, &len, e);
    if (rc)
        return rc;
    const char *p = dset[0] == '/' ? dset + 1 : dset;
    if (lo > len || count > len - lo) {
        rc = err_set(e, ERR_IO, "%s: /%s has %zu elements, fewer than the %zu from %zu asked for", h5path, p, len,
                     count, lo);
    } else if (count) {
        hid_t fs = H5Dget_space(d);
        hsize_t start[1] = {lo}, cnt[1] = {count};
        hid_t ms = H5Screate_simple(1, cnt, NULL);
        if (fs < 0 || ms < 0 || H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, cnt, NULL) < 0 ||
            H5Dread(d, mem_type(t), ms, fs, H5P_DEFAULT, buf) < 0)
            rc = h5_fail(e, ERR_IO, "%s: cannot read /%s", h5path, p);
        if (ms >= 0)
            H5Sclose(ms);
        if (fs >= 0)
            H5Sclose(fs);
    }
    H5Dclose(d);
    H5Fclose(fid);
    return rc;
}

err_code snap_read_group_attr_f64(const char *h5path, const char *group, const char *name, double *v,
                                  err_t *e)
{
    SNAP_LOCK;
    hid_t fid;
    err_code rc = open_ro(h5path, &fid, e);
    if (rc)
        return rc;
    const char *where = group && group[0] ? group : ".";
    if (H5Lexists(fid, where, H5P_DEFAULT) <= 0 && strcmp(where, ".") != 0) {
        rc = err_set(e, ERR_IO, "%s has no group %s", h5path, where);
    } else if (H5Aexists_by_name(fid, where, name, H5P_DEFAULT) <= 0) {
        rc = err_set(e, ERR_IO, "%s: %s has no attribute %s", h5path, group && group[0] ? group : "the root", name);
    } else {
        hid_t a = H5Aopen_by_name(fid, where, name, H5P_DEFAULT, H5P_DEFAULT);
        if (a < 0 || H5Aread(a, H5T_NATIVE_DOUBLE, v) < 0)
            rc = h5_fail(e, ERR_IO, "%s: cannot read attribute %s of %s as a number", h5path, name,
                         group && group[0] ? group : "the root");
        if (a >= 0)
            H5Aclose(a);
    }
    H5Fclose(fid);
    return rc;
}

err_code snap_read_attr_f64(const char *h5path, const char *name, double *v, err_t *e)
{
    SNAP_LOCK;
    return snap_read_group_attr_f64(h5path, NULL, name, v, e);
}

/* Reads a string attribute, variable- or fixed-length, into a malloc'ed C string. */
static err_code attr_read_str(hid_t loc, const char *path, const char *name, char **text,
                              err_t *e)
{
    *text = NULL;
    if (H5Aexists(loc, name) <= 0)
        return err_set(e, ERR_IO, "%s has no attribute %s", path, name);
    hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
    if (a < 0)
        return h5_fail(e, ERR_IO, "%s: cannot open attribute %s", path, name);
    hid_t ft = H5Aget_type(a);
    err_code rc = ERR_OK;
    if (H5Tget_class(ft) != H5T_STRING) {
        rc = err_set(e, ERR_IO, "%s: attribute %s is not a string", path, name);
    } else if (H5Tis_variable_str(ft) > 0) {
        hid_t mt = H5Tcopy(H5T_C_S1);
        H5Tset_size(mt, H5T_VARIABLE);
        H5Tset_cset(mt, H5Tget_cset(ft));
        char *s = NULL;
        if (H5Aread(a, mt, &s) < 0)
            rc = h5_fail(e, ERR_IO, "%s: cannot read attribute %s", path, name);
        else if (!(*text = strdup(s ? s : "")))
            rc = err_set(e, ERR_NOMEM, "%s: cannot copy attribute %s", path, name);
        if (s) {
            hid_t sp = H5Screate(H5S_SCALAR);
            H5Dvlen_reclaim(mt, sp, H5P_DEFAULT, &s);
            H5Sclose(sp);
        }
        H5Tclose(mt);
    } else {
        size_t size = H5Tget_size(ft);
        hid_t mt = H5Tcopy(H5T_C_S1);
        H5Tset_size(mt, size);
        char *s = calloc(size + 1, 1);
        if (!s)
            rc = err_set(e, ERR_NOMEM, "%s: cannot allocate attribute %s", path, name);
        else if (H5Aread(a, mt, s) < 0)
            rc = h5_fail(e, ERR_IO, "%s: cannot read attribute %s", path, name);
        H5Tclose(mt);
        if (rc)
            free(s);
        else
            *text = s;
    }
    H5Tclose(ft);
    H5Aclose(a);
    return rc;
}

err_code snap_read_scene_text(const char *h5path, char **text, err_t *e)
{
    SNAP_LOCK;
    hid_t fid;
    *text = NULL;
    err_code rc = open_ro(h5path, &fid, e);
    if (rc)
        return rc;
    rc = attr_read_str(fid, h5path, "scene_yaml", text, e);
    H5Fclose(fid);
    return rc;
}

err_code snap_read_scene(const char *h5path, scene_t *s, err_t *e)
{
    SNAP_LOCK;
    char *text = NULL;
    err_code rc = snap_read_scene_text(h5path, &text, e);
    if (rc)
        return rc;
    rc = scene_load_text(s, text, strlen(text), h5path, NULL, 0, e);
    free(text);
    return rc;
}

void snap_apply_bond_state(lattice_t *lat, const uint8_t *bond_state)
{
    memcpy(lat->bond, bond_state, 3 * lat->n);
    lattice_rebuild_masks(lat);
    for (size_t i = 0; i < lat->n; i++) {
        bool has = false, all_removed = true;
        for (int d = 0; d < 6; d++) {
            long b = lattice_bond_id(lat, i, d);
            if (b < 0 || lat->bond[b] == BOND_ABSENT)
                continue;
            has = true;
            all_removed &= lat->bond[b] == BOND_REMOVED;
        }
        if (has && all_removed)
            lat->flag[i] = NODE_REMOVED;
    }
}

/* The members of a group: subgroups, and datasets with their element type and length. */
err_code snap_group_list(const char *h5path, const char *group, snap_entry **out, size_t *n,
                         err_t *e)
{
    SNAP_LOCK;
    *out = NULL;
    *n = 0;
    hid_t fid;
    err_code rc = open_ro(h5path, &fid, e);
    if (rc)
        return rc;
    const char *gp = group[0] == '/' ? group + 1 : group;
    hid_t g = path_exists(fid, gp) ? H5Gopen2(fid, gp[0] ? gp : "/", H5P_DEFAULT) : H5I_INVALID_HID;
    if (g < 0) {
        H5Eclear2(H5E_DEFAULT);
        H5Fclose(fid);
        return err_set(e, ERR_IO, "%s has no group /%s", h5path, gp);
    }
    name_list l;
    rc = list_names(g, h5path, gp, &l, e);
    H5Gclose(g);
    snap_entry *v = rc ? NULL : calloc(l.n ? l.n : 1, sizeof *v);
    if (!rc && !v)
        rc = err_set(e, ERR_NOMEM, "%s: cannot list /%s", h5path, gp);
    size_t k = 0;
    for (size_t i = 0; !rc && i < l.n; i++) {
        char path[600];
        snprintf(path, sizeof path, "%s%s%s", gp, gp[0] ? "/" : "", l.v[i]);
        H5O_info_t oi;
        if (H5Oget_info_by_name2(fid, path, &oi, H5O_INFO_BASIC, H5P_DEFAULT) < 0)
            continue;
        snap_entry *s = &v[k];
        snprintf(s->name, sizeof s->name, "%s", l.v[i]);
        if (oi.type == H5O_TYPE_GROUP) {
            s->group = true;
            k++;
            continue;
        }
        if (oi.type != H5O_TYPE_DATASET)
            continue;
        hid_t d = H5Dopen2(fid, path, H5P_DEFAULT);
        if (d < 0)
            continue;
        hid_t sp = H5Dget_space(d), ft = H5Dget_type(d);
        int rank = H5Sget_simple_extent_ndims(sp);
        hsize_t dims[2] = {0, 0};
        if (rank >= 1 && rank <= 2)
            H5Sget_simple_extent_dims(sp, dims, NULL);
        s->rank = rank;
        s->len = (size_t)dims[0];
        s->cols = rank == 2 ? (size_t)dims[1] : 1;
        H5T_class_t cls = H5Tget_class(ft);
        size_t size = H5Tget_size(ft);
        bool sgn = cls == H5T_INTEGER && H5Tget_sign(ft) == H5T_SGN_2;
        s->type = SNAP_NONE;
        if (cls == H5T_FLOAT)
            s->type = size == 8 ? SNAP_F64 : size == 4 ? SNAP_F32 : SNAP_NONE;
        else if (cls == H5T_INTEGER)
            s->type = size == 8 && sgn ? SNAP_I64 : size == 4 && sgn ? SNAP_I32 : size == 1 && !sgn ? SNAP_U8 : SNAP_NONE;
        H5Tclose(ft);
        H5Sclose(sp);
        H5Dclose(d);
        k++;
    }
    names_free(&l);
    H5Eclear2(H5E_DEFAULT);
    H5Fclose(fid);
    if (rc) {
        free(v);
        return rc;
    }
    *out = v;
    *n = k;
    return ERR_OK;
}
