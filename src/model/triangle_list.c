/* The triangle list shared by the mesh readers (ply.c, off.c) and the
 * marching-cubes extractor: one growable array of index triples, grown by
 * the library's one rule (mf__array_grow), at most UINT32_MAX triangles. */
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "model/triangle_list.h"

mf_status mf__triangle_list_reserve(mf__triangle_list *list, size_t capacity)
{
    if (capacity <= list->capacity)
        return MF_OK;
    size_t bytes;
    if (mf__mul_size(capacity, 3 * sizeof *list->indices, &bytes))
        return MF_ERROR_NOMEM;
    uint32_t *grown = realloc(list->indices, bytes);
    if (!grown)
        return MF_ERROR_NOMEM;
    list->indices = grown;
    list->capacity = capacity;
    return MF_OK;
}

mf_status mf__triangle_list_push(mf__triangle_list *list, uint32_t a, uint32_t b, uint32_t c)
{
    if (list->count >= UINT32_MAX)
        return MF_ERROR_LIMIT;
    if (mf__array_grow((void **)&list->indices, &list->capacity, list->count + 1, 3 * sizeof *list->indices))
        return MF_ERROR_NOMEM;
    uint32_t *t = list->indices + 3 * list->count++;
    t[0] = a;
    t[1] = b;
    t[2] = c;
    return MF_OK;
}

void mf__triangle_list_give(mf__triangle_list *list, mf_mesh *mesh)
{
    if (list->count == 0)
        return;
    free(mesh->triangles);
    mesh->triangles = list->indices;
    mesh->triangle_count = (uint32_t)list->count;
    memset(list, 0, sizeof *list);
}

void mf__triangle_list_free(mf__triangle_list *list)
{
    free(list->indices);
    memset(list, 0, sizeof *list);
}
