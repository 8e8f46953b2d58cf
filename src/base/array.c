/* Growable arrays: capacity doubling (amortised constant time per append,
 * Knuth's dynamic tables), with the byte size checked for overflow. The one
 * growth rule behind the triangle list (model/triangle_list.c) and the
 * marching-cubes vertex buffer. */
#include <stdlib.h>

#include "base/internal.h"

int mf__array_grow(void **data, size_t *capacity, size_t needed, size_t item_size)
{
    if (needed <= *capacity)
        return 0;
    size_t next = *capacity ? *capacity : 1024;
    while (next < needed)
        next *= 2;
    size_t bytes;
    if (mf__mul_size(next, item_size, &bytes))
        return 1;
    void *grown = realloc(*data, bytes);
    if (!grown)
        return 1;
    *data = grown;
    *capacity = next;
    return 0;
}
