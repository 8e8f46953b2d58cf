/* Morton (Z-order) codes of points (morton.c); sort them with
 * mf__radix_sort (base/radix_sort.h). Internal to the library. */
#ifndef MF_MORTON_H
#define MF_MORTON_H

#include <stddef.h>
#include <stdint.h>

#define MF_MORTON_CELLS (1u << 21) /* cells per axis: 21 bits each, 63 in all */

/* The Morton code of a point: its cell (clamped to [0, MF_MORTON_CELLS)) in
 * a box starting at lo, with cells_per_unit cells per mesh unit per axis. */
uint64_t mf__morton_code(const double point[3], const double lo[3], const double cells_per_unit[3]);

#endif
