/* Morton (Z-order) codes and their sort, shared by the surface index's
 * build (metrics.c: triangles in Morton order, split where the codes' highest
 * bit differs) and
 * the refinement's query order (refine.c). Internal to the library. */
#include <string.h>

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

/* Stable LSD radix sort of (code, triangle) pairs by code, a byte at a
 * time; ties keep their order (ascending triangle ids). scratch_*: as long. */
void mf__morton_sort(uint64_t *codes, uint32_t *ids, size_t count, uint64_t *scratch_codes, uint32_t *scratch_ids)
{
    size_t histogram[8][256];
    memset(histogram, 0, sizeof histogram);
    for (size_t i = 0; i < count; i++)
        for (int byte = 0; byte < 8; byte++)
            histogram[byte][(codes[i] >> (8 * byte)) & 0xFF]++;
    uint64_t *from_codes = codes, *to_codes = scratch_codes;
    uint32_t *from_ids = ids, *to_ids = scratch_ids;
    for (int byte = 0; byte < 8; byte++) {
        int shift = 8 * byte;
        if (histogram[byte][(codes[0] >> shift) & 0xFF] == count)
            continue; /* every code has this byte: the order stays */
        size_t start[256], sum = 0;
        for (int b = 0; b < 256; b++) {
            start[b] = sum;
            sum += histogram[byte][b];
        }
        for (size_t i = 0; i < count; i++) {
            size_t to = start[(from_codes[i] >> shift) & 0xFF]++;
            to_codes[to] = from_codes[i];
            to_ids[to] = from_ids[i];
        }
        uint64_t *swap_codes = from_codes;
        from_codes = to_codes;
        to_codes = swap_codes;
        uint32_t *swap_ids = from_ids;
        from_ids = to_ids;
        to_ids = swap_ids;
    }
    if (from_codes != codes) {
        memcpy(codes, from_codes, count * sizeof *codes);
        memcpy(ids, from_ids, count * sizeof *ids);
    }
}

