/* xdmf.h: XDMF sidecars, the small XML files through which ParaView opens rupert's HDF5
 * files (docs/output.md, "ParaView").  A sidecar holds no data: it describes the nodes of
 * the .h5 file as a point cloud and points into it for every field.
 *
 * Both ParaView readers of XDMF read what xdmf_write writes: the XDMF 2 reader
 * (XDMFReader) and the Xdmf3 readers (Xdmf3ReaderS, Xdmf3ReaderT).  The geometry is the
 * [n, 2] view /lattice/xy (XY): the Xdmf3 readers crash on the two-array X_Y form. */
#ifndef RUPERT_XDMF_H
#define RUPERT_XDMF_H

#include "error.h"

/* Writes the sidecar xmf_path for h5path:
 *   - run.h5: one grid per snapshot in a temporal collection (time value tn, 2 t c_r / L),
 *     with every node-length dataset of the snapshot group as a nodal attribute (the bond
 *     arrays, of length 3n, and the restart state in state/ are left out);
 *   - static.h5: one grid with the node-length datasets of /static;
 *   - analysis.h5 (no /lattice): one grid per table that has positions (the [n, 2] view
 *     xy_mm, in mm), its points the table's rows, every column a nodal attribute.
 * The nodes of run.h5 and static.h5 sit at their reference positions, Polyvertex cells over /lattice/node_id.  The
 * h5 file is named relative to the xmf when both sit in one folder, so the pair can be
 * moved together. */
err_code xdmf_write(const char *h5path, const char *xmf_path, err_t *e);

/* The same, beside the file: "dir/run.h5" gets "dir/run.xmf". */
err_code xdmf_write_beside(const char *h5path, err_t *e);

#endif
