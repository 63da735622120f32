/* restart.h: a run's restart points: the last one of a run.h5, and whether one may continue
 * a scene, checked before anything is written.  Implements docs/output.md, Crash safety,
 * restarts, overwriting, and /snapshots/NNNNNN/state.
 *
 * A restart point is a snapshot whose state/ group is complete (its last attribute, H0,
 * written).  A scene may continue from it when it has the same physics as the run that
 * wrote it: every key of the sections material, plate, lattice, prestress, static, impact,
 * fracture and dynamics, the sections' presence included, but dynamics.t_end (a run may be
 * taken further) and dynamics.series_every (a sampling rate); output, render and analysis
 * keys may change. */
#ifndef RUPERT_RESTART_H
#define RUPERT_RESTART_H

#include <stdbool.h>
#include <stdint.h>

#include "error.h"
#include "scene.h"

/* The step of the last complete restart point of h5; ERR_RESTART when it has none. */
err_code restart_last(const char *h5, int64_t *step, err_t *e);

/* ERR_RESTART unless h5 holds a complete restart point at step of the scene's lattice, its
 * run had the scene's physics (the message names every key that differs, with both
 * values), and the scene's dynamics.t_end reaches the step. */
err_code restart_check(const char *h5, int64_t step, const scene_t *s, err_t *e);

/* Whether key path belongs to the physics a restart must keep. */
bool restart_physics_key(const char *path);

#endif
