/* xdmf.c: XDMF 2 sidecars for static.h5, run.h5 and analysis.h5 (docs/output.md, "ParaView"). */
#include "xdmf.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "outfile.h"
#include "snap.h"

/* The h5 file as the xmf names it: relative when both sit in one folder. */
static const char *h5_ref(const char *h5path, const char *xmf_path)
{
    const char *hs = strrchr(h5path, '/'), *xs = strrchr(xmf_path, '/');
    size_t hd = hs ? (size_t)(hs - h5path) : 0, xd = xs ? (size_t)(xs - xmf_path) : 0;
    if (hd == xd && strncmp(h5path, xmf_path, hd) == 0)
        return hs ? hs + 1 : h5path;
    return h5path;
}

static void xml_text(FILE *o, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': fputs("&amp;", o); break;
        case '<': fputs("&lt;", o); break;
        case '>': fputs("&gt;", o); break;
        case '"': fputs("&quot;", o); break;
        default: fputc(*s, o);
        }
    }
}

/* XDMF's NumberType and Precision of a snap_type; false for a type XDMF cannot name. */
static bool xdmf_type(snap_type t, const char **ntype, int *prec)
{
    switch (t) {
    case SNAP_F64: *ntype = "Float", *prec = 8; return true;
    case SNAP_F32: *ntype = "Float", *prec = 4; return true;
    case SNAP_I64: *ntype = "Int", *prec = 8; return true;
    case SNAP_I32: *ntype = "Int", *prec = 4; return true;
    case SNAP_U8: *ntype = "UChar", *prec = 1; return true;
    case SNAP_NONE: break;
    }
    return false;
}

static void item(FILE *o, const char *ref, const char *dset, const char *dims, snap_type t)
{
    const char *nt = "Float";
    int prec = 8;
    xdmf_type(t, &nt, &prec);
    fprintf(o, "        <DataItem Dimensions=\"%s\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">",
            dims, nt, prec);
    xml_text(o, ref);
    fprintf(o, ":/%s</DataItem>\n", dset);
}

/* The datasets of group (entries v) n long, one number a row, as scalars on the grid's points. */
static void scalars(FILE *o, const char *ref, const char *group, const snap_entry *v, size_t nv, size_t n,
                    const char *dims)
{
    char dset[600];
    const char *nt;
    int prec;
    for (size_t k = 0; k < nv; k++) {
        if (v[k].group || v[k].rank != 1 || v[k].len != n || !xdmf_type(v[k].type, &nt, &prec))
            continue;
        snprintf(dset, sizeof dset, "%s/%s", group, v[k].name);
        fprintf(o, "      <Attribute Name=\"");
        xml_text(o, v[k].name);
        fprintf(o, "\" AttributeType=\"Scalar\" Center=\"Node\">\n");
        item(o, ref, dset, dims, v[k].type);
        fprintf(o, "      </Attribute>\n");
    }
}

/* One grid: the nodes as Polyvertex cells at their reference positions, with the
 * node-length datasets of group as nodal scalars (subgroups are not followed). */
static err_code grid(FILE *o, const char *h5path, const char *ref, const char *gname,
                     const char *group, size_t n, const snap_info *time, err_t *e)
{
    snap_entry *v;
    size_t nv;
    err_code rc = snap_group_list(h5path, group, &v, &nv, e);
    if (rc)
        return rc;
    char dims[64];
    fprintf(o, "    <Grid Name=\"%s\" GridType=\"Uniform\">\n", gname);
    if (time)
        fprintf(o, "      <Time Value=\"%.17g\"/>\n", time->tn);
    fprintf(o, "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%zu\" NodesPerElement=\"1\">\n", n);
    snprintf(dims, sizeof dims, "%zu", n);
    item(o, ref, "lattice/node_id", dims, SNAP_I64);
    fprintf(o, "      </Topology>\n      <Geometry GeometryType=\"XY\">\n");
    snprintf(dims, sizeof dims, "%zu 2", n);
    item(o, ref, "lattice/xy", dims, SNAP_F64);
    fprintf(o, "      </Geometry>\n");
    snprintf(dims, sizeof dims, "%zu", n);
    scalars(o, ref, group, v, nv, n, dims);
    fprintf(o, "    </Grid>\n");
    free(v);
    return ERR_OK;
}

/* analysis.h5: a grid per table with positions (its [n, 2] view xy_mm), the table's
 * columns as nodal scalars, a Polyvertex cell per row (the first n of /rows). */
static err_code analysis_grids(const char *h5path, const char *xmf_path, const snap_entry *root, size_t nr,
                               err_t *e)
{
    FILE *o = outfile_open(xmf_path, e);
    if (!o)
        return ERR_IO;
    const char *ref = h5_ref(h5path, xmf_path);
    fprintf(o, "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
               "<Xdmf Version=\"2.0\">\n  <Domain>\n");
    size_t nrows = 0;
    for (size_t g = 0; g < nr; g++)
        if (!root[g].group && !strcmp(root[g].name, "rows") && root[g].rank == 1)
            nrows = root[g].len;
    err_code rc = ERR_OK;
    for (size_t g = 0; g < nr && !rc; g++) {
        if (!root[g].group)
            continue;
        snap_entry *v;
        size_t nv;
        if ((rc = snap_group_list(h5path, root[g].name, &v, &nv, e)))
            break;
        size_t n = 0;
        for (size_t k = 0; k < nv; k++)
            if (!strcmp(v[k].name, "xy_mm") && v[k].rank == 2 && v[k].cols == 2)
                n = v[k].len;
        if (n && n <= nrows) {
            char dims[64], dset[600];
            fprintf(o, "    <Grid Name=\"");
            xml_text(o, root[g].name);
            fprintf(o, "\" GridType=\"Uniform\">\n");
            /* the cells: the first n of /rows (0, 1, ..); the Xdmf3 readers make no cells
             * of a Polyvertex topology without them */
            fprintf(o, "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%zu\" NodesPerElement=\"1\">\n"
                       "        <DataItem ItemType=\"HyperSlab\" Dimensions=\"%zu\" Type=\"HyperSlab\">\n"
                       "          <DataItem Dimensions=\"3 1\" Format=\"XML\">0 1 %zu</DataItem>\n  ", n, n, n);
            snprintf(dims, sizeof dims, "%zu", nrows);
            item(o, ref, "rows", dims, SNAP_I32);
            fprintf(o, "        </DataItem>\n      </Topology>\n");
            fprintf(o, "      <Geometry GeometryType=\"XY\">\n");
            snprintf(dims, sizeof dims, "%zu 2", n);
            snprintf(dset, sizeof dset, "%s/xy_mm", root[g].name);
            item(o, ref, dset, dims, SNAP_F64);
            fprintf(o, "      </Geometry>\n");
            snprintf(dims, sizeof dims, "%zu", n);
            scalars(o, ref, root[g].name, v, nv, n, dims);
            fprintf(o, "    </Grid>\n");
        }
        free(v);
    }
    fprintf(o, "  </Domain>\n</Xdmf>\n");
    err_t ec;
    err_code crc = outfile_close(o, xmf_path, rc ? &ec : e);
    return rc ? rc : crc;
}

err_code xdmf_write(const char *h5path, const char *xmf_path, err_t *e)
{
    size_t n, nxy;
    snap_entry *root0;
    size_t nr0;
    err_code rc = snap_group_list(h5path, "", &root0, &nr0, e);
    if (rc)
        return rc;
    bool lattice = false;
    for (size_t k = 0; k < nr0; k++)
        lattice |= root0[k].group && !strcmp(root0[k].name, "lattice");
    if (!lattice) { /* analysis.h5 */
        rc = analysis_grids(h5path, xmf_path, root0, nr0, e);
        free(root0);
        return rc;
    }
    free(root0);
    rc = snap_dataset_length(h5path, "lattice/node_id", &n, e);
    if (rc)
        return rc;
    snap_entry *lv;
    size_t nl;
    if ((rc = snap_group_list(h5path, "lattice", &lv, &nl, e)))
        return rc;
    nxy = 0;
    for (size_t k = 0; k < nl; k++)
        if (!strcmp(lv[k].name, "xy") && lv[k].rank == 2 && lv[k].cols == 2)
            nxy = lv[k].len;
    free(lv);
    if (nxy != n)
        return err_set(e, ERR_IO, "%s has no [%zu, 2] dataset /lattice/xy (the point geometry "
                                  "snap_write_lattice writes)", h5path, n);
    snap_info *s;
    size_t ns;
    if ((rc = snap_list(h5path, &s, &ns, e)))
        return rc;
    FILE *o = outfile_open(xmf_path, e);
    if (!o) {
        free(s);
        return ERR_IO;
    }
    const char *ref = h5_ref(h5path, xmf_path);
    fprintf(o, "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
               "<Xdmf Version=\"2.0\">\n  <Domain>\n");
    snap_entry *root;
    size_t nr;
    bool stat = false;
    if (ns == 0 && !(rc = snap_group_list(h5path, "", &root, &nr, e))) {
        for (size_t k = 0; k < nr; k++)
            stat |= root[k].group && !strcmp(root[k].name, "static");
        free(root);
    }
    if (stat) {
        rc = grid(o, h5path, ref, "static", "static", n, NULL, e);
    } else if (!rc) {
        /* run.h5, also before its first snapshot: a collection, maybe empty */
        fprintf(o, "  <Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
        for (size_t k = 0; !rc && k < ns; k++) {
            char gname[64], group[96];
            snprintf(gname, sizeof gname, "step_%06lld", (long long)s[k].step);
            snprintf(group, sizeof group, "snapshots/%06lld", (long long)s[k].step);
            rc = grid(o, h5path, ref, gname, group, n, &s[k], e);
        }
        fprintf(o, "  </Grid>\n");
    }
    fprintf(o, "  </Domain>\n</Xdmf>\n");
    err_t ec;
    err_code crc = outfile_close(o, xmf_path, rc ? &ec : e);
    free(s);
    return rc ? rc : crc;
}

err_code xdmf_write_beside(const char *h5path, err_t *e)
{
    char xmf[1100];
    size_t len = strlen(h5path);
    if (len < 3 || strcmp(h5path + len - 3, ".h5") != 0 || len + 2 > sizeof xmf)
        return err_set(e, ERR_IO, "%s: expected a path ending in .h5 for its XDMF sidecar", h5path);
    snprintf(xmf, sizeof xmf, "%.*s.xmf", (int)(len - 3), h5path);
    return xdmf_write(h5path, xmf, e);
}
