/* Morton (Z-order) codes (Morton 1966), shared by the surface index's build
 * (triangles in Morton order, split where the codes' highest bit differs)
 * and the refinement's query order (refine.c); radix_sort.c sorts them.
 * Internal to the library. */

#include "base/morton.h"

/* Spreads the low 21 bits of x two bits apart (bit i goes to bit 3i). */
static uint64_t spread_bits(uint64_t x)
{
    x &= 0x1FFFFFull;
    x = (x | x << 32) & 0x001F00000000FFFFull;
    x = (x | x << 16) & 0x001F0000FF0000FFull;
    x = (x | x << 8) & 0x100F00F00F00F00Full;
    x = (x | x << 4) & 0x10C30C30C30C30C3ull;
    x = (x | x << 2) & 0x1249249249249249ull;
    return x;
}

/* The Morton code of a point: 21 bits per axis of its place in a box
 * (lo, and cells per unit along each axis). */
uint64_t mf__morton_code(const double point[3], const double lo[3], const double cells_per_unit[3])
{
    uint64_t code = 0;
    for (int k = 0; k < 3; k++) {
        double cell = (point[k] - lo[k]) * cells_per_unit[k];
        uint64_t q = cell <= 0 ? 0 : cell >= (double)(MF_MORTON_CELLS - 1) ? MF_MORTON_CELLS - 1 : (uint64_t)cell;
        code |= spread_bits(q) << (2 - k);
    }
    return code;
}
