/* Order statistics: the nearest-rank percentile (the p-th percentile is the
 * smallest value with at least p percent of the values at or below it), as
 * `midframe eval`, the surface comparison (mf_surface_compare's 95th
 * percentiles) and the benches report it; found by selection, not sorting. */
#include <assert.h>
#include <math.h>
#include <stddef.h>

#include "midframe.h"

/* The k-th smallest of values (0-based), reordering them: Wirth's
 * selection ("Algorithms + Data Structures = Programs", 1976). No NaNs. */
static double select_kth(double *values, size_t count, size_t kth)
{
    ptrdiff_t lo = 0, hi = (ptrdiff_t)count - 1, k = (ptrdiff_t)kth;
    while (lo < hi) {
        double pivot = values[k];
        ptrdiff_t i = lo, j = hi;
        do {
            while (values[i] < pivot)
                i++;
            while (pivot < values[j])
                j--;
            if (i <= j) {
                double t = values[i];
                values[i] = values[j];
                values[j] = t;
                i++;
                j--;
            }
        } while (i <= j);
        if (j < k)
            lo = i;
        if (k < i)
            hi = j;
    }
    return values[k];
}

double mf_percentile(double *values, size_t count, double fraction)
{
    assert(values && count >= 1 && fraction >= 0 && fraction <= 1);
    size_t rank = (size_t)ceil(fraction * (double)count);
    return select_kth(values, count, rank > 0 ? rank - 1 : 0);
}
