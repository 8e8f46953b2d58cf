/* Order statistics: the nearest-rank percentile (the p-th percentile is the
 * smallest value with at least p percent of the values at or below it), as
 * `midframe eval` and the benches report the 95th percentile of per-frame
 * figures. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>

#include "midframe.h"

static int compare_doubles(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

double mf_percentile(double *values, size_t count, double fraction)
{
    assert(values && count >= 1 && fraction >= 0 && fraction <= 1);
    qsort(values, count, sizeof *values, compare_doubles);
    size_t rank = (size_t)ceil(fraction * (double)count);
    return values[rank > 0 ? rank - 1 : 0];
}
