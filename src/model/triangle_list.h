/* A growable list of triangles (triangle_list.c), filled by the mesh readers
 * and the marching-cubes extractor before the mesh is made. Internal to the
 * library. */
#ifndef MF_TRIANGLE_LIST_H
#define MF_TRIANGLE_LIST_H

#include <stddef.h>
#include <stdint.h>

#include "midframe.h"

/* Zero-initialise; indices: 3 per triangle. */
typedef struct mf__triangle_list {
    uint32_t *indices;
    size_t count, capacity; /* in triangles */
} mf__triangle_list;

/* Makes room for exactly capacity triangles in all (when it has less): for a
 * count known in advance, so the reader allocates no more than it needs.
 * Returns MF_OK or MF_ERROR_NOMEM (no message: the caller names the place). */
mf_status mf__triangle_list_reserve(mf__triangle_list *list, size_t capacity);

/* Appends triangle (a, b, c). Returns MF_OK, MF_ERROR_LIMIT when the list
 * already holds UINT32_MAX triangles (the most a mesh can), or
 * MF_ERROR_NOMEM; no message, the caller names the place. */
mf_status mf__triangle_list_push(mf__triangle_list *list, uint32_t a, uint32_t b, uint32_t c);

/* Gives the triangles to mesh (replacing its own array) and empties the
 * list. An empty list leaves the mesh as it is. */
void mf__triangle_list_give(mf__triangle_list *list, mf_mesh *mesh);

/* Frees the triangles and empties the list. list: not NULL. */
void mf__triangle_list_free(mf__triangle_list *list);

#endif
