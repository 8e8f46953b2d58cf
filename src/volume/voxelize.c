/* Voxelization by parity counting: Nooruddin and Turk, "Simplification and
 * Repair of Polygonal Models Using Volumetric Techniques", IEEE TVCG 9(2), 2003,
 * section 3.1 (the paper's ref. [3]).
 *
 * Parallel rays run through the voxel centres along each axis. Along a ray the
 * crossings with the triangles are sorted, and a voxel is inside for that
 * direction when an odd number of crossings lies before it (and, so that a ray
 * leaking through a hole votes for nothing, an odd number after it). A voxel is
 * inside when the majority of the directions say so, which keeps meshes with
 * small holes solid. Exactly coincident crossings of the same orientation
 * (a duplicated triangle or shell) are counted once.
 *
 * The rays are found scanline-style: each triangle is projected onto the plane
 * of the rays and only the ray lattice points it covers are visited. Vertices
 * are snapped to a fixed-point lattice (1/4096 voxel) so that the 2-D edge
 * functions are exact 64-bit integers; with a top-left tie rule (equivalent to
 * moving every ray by -(eps, eps^2) in the ray plane, and every voxel centre by
 * -eps along the ray) a ray through a shared edge or vertex is counted by
 * exactly one triangle, and an axis-aligned box [a, b] keeps the voxels whose
 * centres c satisfy a < c <= b in every direction.
 *
 * Voxels that a triangle passes through are added (surface voxels, unless
 * disabled) with the triangle/box overlap test of Schwarz and Seidel, "Fast
 * Parallel Surface and Solid Voxelization on GPUs", SIGGRAPH Asia 2010 (the
 * separating axis theorem with per-triangle precomputed offsets), so thin parts
 * thinner than a voxel are never lost between the rays. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "volume/volume_internal.h"

#define FIX_BITS 12
#define FIX_ONE ((int64_t)1 << FIX_BITS)
/* Vertices may lie this far (voxels) from the grid origin; keeps every edge
 * function product below 2^61. */
#define FIX_COORD_LIMIT 98304.0

#define VOTE_MASK 0x03u
#define SURFACE_BIT 0x80u

typedef struct crossing {
    double depth;        /* along the ray axis, voxel units */
    uint32_t ray;        /* iu + dims_u * iv in the ray plane */
    int32_t orientation; /* +1 where the surface normal points along +axis, -1 against */
} crossing;

typedef struct crossing_list {
    crossing *items;
    size_t count, capacity;
} crossing_list;

typedef struct voxelizer {
    int32_t dims[3];
    size_t strides[3];
    const uint32_t *triangles;
    uint32_t triangle_count;
    int64_t *fixed; /* snapped voxel coordinates, 3 per vertex */
    uint8_t *votes;
    crossing_list crossings[3]; /* one per ray direction */
    crossing *sorted;
    size_t sorted_capacity;
    uint32_t *ray_start;
    size_t ray_start_capacity;
} voxelizer;

static int64_t floor_div_fix(int64_t x)
{
    return x >= 0 ? x / FIX_ONE : -((-x + FIX_ONE - 1) / FIX_ONE);
}

static int64_t ceil_div_fix(int64_t x)
{
    return -floor_div_fix(-x);
}

/* floor() for values well inside the int64 range, without a libm call. */
static int64_t floor_to_int(double x)
{
    int64_t i = (int64_t)x;
    return i - (x < (double)i);
}

static int64_t ceil_to_int(double x)
{
    int64_t i = (int64_t)x;
    return i + (x > (double)i);
}

static int crossing_push(crossing_list *list, double depth, uint32_t ray, int32_t orientation)
{
    if (list->count == list->capacity) {
        size_t capacity = list->capacity ? 2 * list->capacity : 4096;
        crossing *items = realloc(list->items, capacity * sizeof *items);
        if (!items)
            return -1;
        list->items = items;
        list->capacity = capacity;
    }
    list->items[list->count++] = (crossing){depth, ray, orientation};
    return 0;
}

/* Lexicographic order of snapped points. */
static int point_less(const int64_t *p, const int64_t *q)
{
    if (p[0] != q[0])
        return p[0] < q[0];
    if (p[1] != q[1])
        return p[1] < q[1];
    return p[2] < q[2];
}

/* Whether a point exactly on edge P->Q of a counter-clockwise triangle counts as
 * inside: the top-left rule for rays moved by -(eps, eps^2), i.e. the edge's
 * outward normal (dv, -du) points to +u, or along +v when it has no u part. */
static int64_t edge_bias(int64_t du, int64_t dv)
{
    return (dv > 0 || (dv == 0 && du < 0)) ? 1 : 0;
}

static int64_t min3(int64_t a, int64_t b, int64_t c)
{
    int64_t m = a < b ? a : b;
    return m < c ? m : c;
}

static int64_t max3(int64_t a, int64_t b, int64_t c)
{
    int64_t m = a > b ? a : b;
    return m > c ? m : c;
}

/* Appends the crossings of one triangle with the rays along axis a. The
 * vertices come in canonical (lexicographic) order, so that a duplicated
 * triangle (any index rotation or vertex copy) yields bit-identical depths and
 * can be recognised; flips: parity of the permutation that sorted them. */
static int rasterize_triangle(voxelizer *vx, const int64_t *const sorted[3], int flips, int a)
{
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    const int64_t *p[3] = {sorted[0], sorted[1], sorted[2]};
    int64_t iu0 = ceil_div_fix(min3(p[0][u], p[1][u], p[2][u]));
    int64_t iu1 = floor_div_fix(max3(p[0][u], p[1][u], p[2][u]));
    int64_t iv0 = ceil_div_fix(min3(p[0][v], p[1][v], p[2][v]));
    int64_t iv1 = floor_div_fix(max3(p[0][v], p[1][v], p[2][v]));
    if (iu0 < 0)
        iu0 = 0;
    if (iv0 < 0)
        iv0 = 0;
    if (iu1 > vx->dims[u] - 1)
        iu1 = vx->dims[u] - 1;
    if (iv1 > vx->dims[v] - 1)
        iv1 = vx->dims[v] - 1;
    if (iu0 > iu1 || iv0 > iv1)
        return 0; /* covers no ray */
    int64_t area = (p[1][u] - p[0][u]) * (p[2][v] - p[0][v]) - (p[1][v] - p[0][v]) * (p[2][u] - p[0][u]);
    if (area == 0)
        return 0; /* seen edge-on: a ray moved by (eps, eps^2) misses it */
    int32_t orientation = ((area > 0) == (flips % 2 == 0)) ? 1 : -1;
    if (area < 0) {
        const int64_t *tmp = p[1];
        p[1] = p[2];
        p[2] = tmp;
        area = -area;
    }
    crossing_list *list = &vx->crossings[a];

    /* Edge k runs from p[k] to p[k+1]; its function is the barycentric weight
     * of the opposite vertex p[k+2]. */
    int64_t du[3], dv[3], bias[3], row[3];
    const int64_t pu = iu0 * FIX_ONE, pv = iv0 * FIX_ONE;
    for (int k = 0; k < 3; k++) {
        const int64_t *from = p[k], *to = p[(k + 1) % 3];
        du[k] = to[u] - from[u];
        dv[k] = to[v] - from[v];
        bias[k] = edge_bias(du[k], dv[k]);
        row[k] = du[k] * (pv - from[v]) - dv[k] * (pu - from[u]);
    }
    const double depth0 = (double)p[0][a];
    const double depth1 = (double)(p[1][a] - p[0][a]), depth2 = (double)(p[2][a] - p[0][a]);
    const double inv_area = 1.0 / (double)area;
    for (int64_t iv = iv0; iv <= iv1; iv++) {
        int64_t e0 = row[0], e1 = row[1], e2 = row[2];
        for (int64_t iu = iu0; iu <= iu1; iu++) {
            if (e0 + bias[0] > 0 && e1 + bias[1] > 0 && e2 + bias[2] > 0) {
                /* weight of p[1] is edge 2 (p[2] -> p[0]), of p[2] edge 0 (p[0] -> p[1]) */
                double depth = (depth0 + ((double)e2 * depth1 + (double)e0 * depth2) * inv_area) / (double)FIX_ONE;
                uint32_t ray = (uint32_t)(iu + (int64_t)vx->dims[u] * iv);
                if (crossing_push(list, depth, ray, orientation) != 0)
                    return -1;
            }
            e0 -= dv[0] * FIX_ONE;
            e1 -= dv[1] * FIX_ONE;
            e2 -= dv[2] * FIX_ONE;
        }
        row[0] += du[0] * FIX_ONE;
        row[1] += du[1] * FIX_ONE;
        row[2] += du[2] * FIX_ONE;
    }
    return 0;
}

static int crossing_less(const crossing *x, const crossing *y)
{
    return x->depth < y->depth || (x->depth == y->depth && x->orientation < y->orientation);
}

/* Sorts one ray's crossings (few: insertion sort) and drops exact repeats of
 * the same orientation. Returns the new count. */
static size_t sort_ray_crossings(crossing *c, size_t n)
{
    for (size_t i = 1; i < n; i++) {
        crossing x = c[i];
        size_t j = i;
        while (j > 0 && crossing_less(&x, &c[j - 1])) {
            c[j] = c[j - 1];
            j--;
        }
        c[j] = x;
    }
    size_t kept = 0;
    for (size_t i = 0; i < n; i++) {
        if (kept > 0 && c[kept - 1].depth == c[i].depth && c[kept - 1].orientation == c[i].orientation)
            continue;
        c[kept++] = c[i];
    }
    return kept;
}

/* Adds one vote to every voxel of the ray between crossing pairs. */
static void vote_ray(voxelizer *vx, int a, uint32_t ray, const crossing *c, size_t n)
{
    if (n < 2 || n % 2 != 0)
        return; /* odd: the ray leaks through a hole, it says nothing */
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    size_t iu = ray % (uint32_t)vx->dims[u], iv = ray / (uint32_t)vx->dims[u];
    uint8_t *base = vx->votes + iu * vx->strides[u] + iv * vx->strides[v];
    const size_t stride = vx->strides[a];
    const int64_t last = vx->dims[a] - 1;
    for (size_t m = 0; m + 1 < n; m += 2) {
        /* inside: centres k with c[m] < k <= c[m+1] */
        int64_t k0 = floor_to_int(c[m].depth) + 1, k1 = floor_to_int(c[m + 1].depth);
        if (k0 < 0)
            k0 = 0;
        if (k1 > last)
            k1 = last;
        for (int64_t k = k0; k <= k1; k++)
            base[(size_t)k * stride] += 1;
    }
}

/* Grows a buffer to hold count items (keeps it when large enough); NULL
 * when out of memory, the old buffer then still owned by the caller. */
static void *reserve(void *buffer, size_t *capacity, size_t count, size_t item_size)
{
    if (count <= *capacity)
        return buffer;
    void *grown = realloc(buffer, count * item_size);
    if (grown)
        *capacity = count;
    return grown;
}

/* Sorts the crossings of the rays along axis a by ray and adds their votes. */
static mf_status vote_direction(voxelizer *vx, int a, mf_error *err)
{
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    const size_t rays = (size_t)vx->dims[u] * (size_t)vx->dims[v];
    const crossing_list *list = &vx->crossings[a];
    const size_t n = list->count;
    if (n > UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "voxelize: more than 2^32 ray crossings");
    uint32_t *starts = reserve(vx->ray_start, &vx->ray_start_capacity, rays + 1, sizeof *starts);
    if (starts)
        vx->ray_start = starts;
    crossing *sorted = starts ? reserve(vx->sorted, &vx->sorted_capacity, n ? n : 1, sizeof *sorted) : NULL;
    if (!sorted)
        return mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory for ray crossings");
    vx->sorted = sorted;
    /* Counting sort by ray. */
    uint32_t *start = vx->ray_start;
    memset(start, 0, (rays + 1) * sizeof *start);
    const crossing *items = list->items;
    for (size_t i = 0; i < n; i++)
        start[items[i].ray + 1]++;
    for (size_t r = 0; r < rays; r++)
        start[r + 1] += start[r];
    for (size_t i = 0; i < n; i++)
        vx->sorted[start[items[i].ray]++] = items[i];
    /* start[r] is now the end of ray r, i.e. the beginning of ray r + 1. */
    size_t begin = 0;
    for (size_t r = 0; r < rays; r++) {
        size_t end = start[r];
        if (end > begin) {
            size_t kept = sort_ray_crossings(vx->sorted + begin, end - begin);
            vote_ray(vx, a, (uint32_t)r, vx->sorted + begin, kept);
        }
        begin = end;
    }
    return MF_OK;
}

/* The Schwarz-Seidel edge tests of one triangle in the three axis projections:
 * projection q uses the coordinates (q, q+1) and drops axis q+2 (mod 3). The
 * voxel box with lower corner (px, py) overlaps the projected triangle when
 * its corner farthest towards each edge's inner normal is on the inner side. */
typedef struct projection_tests {
    double normal[3][3][2];
    double offset[3][3];
} projection_tests;

static int projection_overlaps(const projection_tests *pt, int q, double px, double py)
{
    for (int m = 0; m < 3; m++)
        if (pt->normal[q][m][0] * px + pt->normal[q][m][1] * py + pt->offset[q][m] < 0)
            return 0;
    return 1;
}

static void mark_voxel(voxelizer *vx, int64_t i, int64_t j, int64_t k)
{
    vx->votes[(size_t)i + (size_t)j * vx->strides[1] + (size_t)k * vx->strides[2]] |= SURFACE_BIT;
}

static int all_marked(const voxelizer *vx, const int64_t lo[3], const int64_t hi[3])
{
    for (int64_t k = lo[2]; k <= hi[2]; k++)
        for (int64_t j = lo[1]; j <= hi[1]; j++)
            for (int64_t i = lo[0]; i <= hi[0]; i++)
                if (!(vx->votes[(size_t)i + (size_t)j * vx->strides[1] + (size_t)k * vx->strides[2]] & SURFACE_BIT))
                    return 0;
    return 1;
}

/* Marks the voxels a triangle overlaps (closed voxel boxes [c - 0.5, c + 0.5]),
 * Schwarz-Seidel. Walks the voxel columns along the axis where the normal is
 * largest, and in each column only the voxels the triangle's plane crosses. */
/* The voxels whose boxes the triangle's bounding box touches, clipped to the
 * grid: [lo, hi] per axis; 0 when nothing is left. */
static int triangle_voxel_box(const voxelizer *vx, const double t[3][3], int64_t lo[3], int64_t hi[3])
{
    for (int a = 0; a < 3; a++) {
        double mn = t[0][a], mx = t[0][a];
        for (int c = 1; c < 3; c++) {
            mn = t[c][a] < mn ? t[c][a] : mn;
            mx = t[c][a] > mx ? t[c][a] : mx;
        }
        int64_t l = ceil_to_int(mn - 0.5), h = floor_to_int(mx + 0.5);
        if (l < 0)
            l = 0;
        if (h > vx->dims[a] - 1)
            h = vx->dims[a] - 1;
        if (l > h)
            return 0;
        lo[a] = l;
        hi[a] = h;
    }
    return 1;
}

/* A degenerate (segment or point) triangle: no plane, the three
 * projections alone decide. */
static void mark_degenerate_triangle(voxelizer *vx, const projection_tests *pt, const int64_t lo[3],
                                     const int64_t hi[3])
{
    int64_t idx[3];
    for (idx[2] = lo[2]; idx[2] <= hi[2]; idx[2]++)
        for (idx[1] = lo[1]; idx[1] <= hi[1]; idx[1]++)
            for (idx[0] = lo[0]; idx[0] <= hi[0]; idx[0]++) {
                int ok = 1;
                for (int q = 0; q < 3 && ok; q++)
                    ok = projection_overlaps(pt, q, (double)idx[q] - 0.5, (double)idx[(q + 1) % 3] - 0.5);
                if (ok)
                    mark_voxel(vx, idx[0], idx[1], idx[2]);
            }
}

/* A triangle with normal n, dominant axis a: along each column (b, c) only
 * the voxels near the plane are tested. */
static void mark_planar_triangle(voxelizer *vx, const double t[3][3], const double n[3], int a,
                                 const projection_tests *pt, const int64_t lo[3], const int64_t hi[3])
{
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    /* Along a column (b, c) the plane n.x = plane_d spans centre +- half over
     * the column's square; a tiny slack keeps rounding conservative. */
    const double plane_d = n[0] * t[0][0] + n[1] * t[0][1] + n[2] * t[0][2];
    const double half = 0.5 * (fabs(n[b]) + fabs(n[c])) / fabs(n[a]) + 1e-9;
    int64_t idx[3];
    for (idx[c] = lo[c]; idx[c] <= hi[c]; idx[c]++) {
        for (idx[b] = lo[b]; idx[b] <= hi[b]; idx[b]++) {
            const double pb = (double)idx[b] - 0.5, pc = (double)idx[c] - 0.5;
            if (!projection_overlaps(pt, b, pb, pc))
                continue;
            double centre = (plane_d - n[b] * (double)idx[b] - n[c] * (double)idx[c]) / n[a];
            int64_t first = ceil_to_int(centre - half - 0.5), last = floor_to_int(centre + half + 0.5);
            int64_t i0 = first > lo[a] ? first : lo[a];
            int64_t i1 = last < hi[a] ? last : hi[a];
            for (idx[a] = i0; idx[a] <= i1; idx[a]++) {
                const double pa = (double)idx[a] - 0.5;
                if (projection_overlaps(pt, c, pc, pa) && projection_overlaps(pt, a, pa, pb))
                    mark_voxel(vx, idx[0], idx[1], idx[2]);
            }
        }
    }
}

static void mark_surface_triangle(voxelizer *vx, const double t[3][3])
{
    int64_t lo[3], hi[3];
    if (!triangle_voxel_box(vx, t, lo, hi))
        return;
    if (lo[0] == hi[0] && lo[1] == hi[1] && lo[2] == hi[2]) {
        mark_voxel(vx, lo[0], lo[1], lo[2]);
        return;
    }
    if ((hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1) <= 8 && all_marked(vx, lo, hi))
        return; /* a small triangle among neighbours that already marked its box */
    double e[3][3], n[3];
    for (int i = 0; i < 3; i++)
        for (int a = 0; a < 3; a++)
            e[i][a] = t[(i + 1) % 3][a] - t[i][a];
    n[0] = e[0][1] * e[1][2] - e[0][2] * e[1][1];
    n[1] = e[0][2] * e[1][0] - e[0][0] * e[1][2];
    n[2] = e[0][0] * e[1][1] - e[0][1] * e[1][0];
    projection_tests pt;
    for (int q = 0; q < 3; q++) {
        int x = q, y = (q + 1) % 3, z = (q + 2) % 3;
        double sign = n[z] >= 0 ? 1.0 : -1.0;
        for (int i = 0; i < 3; i++) {
            double nx = -e[i][y] * sign, ny = e[i][x] * sign;
            pt.normal[q][i][0] = nx;
            pt.normal[q][i][1] = ny;
            pt.offset[q][i] = -(nx * t[i][x] + ny * t[i][y]) + (nx > 0 ? nx : 0) + (ny > 0 ? ny : 0);
        }
    }
    int a = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(n[k]) > fabs(n[a]))
            a = k;
    if (n[a] == 0)
        mark_degenerate_triangle(vx, &pt, lo, hi);
    else
        mark_planar_triangle(vx, t, n, a, &pt, lo, hi);
}

/* One pass over the triangles: the crossings for every direction, and the
 * surface voxels. */
static mf_status scan_triangles(voxelizer *vx, int directions, int surface, mf_error *err)
{
    for (int a = 0; a < 3; a++)
        vx->crossings[a].count = 0;
    for (uint32_t t = 0; t < vx->triangle_count; t++) {
        const uint32_t *tri = vx->triangles + 3 * (size_t)t;
        const int64_t *p[3] = {vx->fixed + 3 * (size_t)tri[0], vx->fixed + 3 * (size_t)tri[1],
                               vx->fixed + 3 * (size_t)tri[2]};
        int flips = 0;
        for (int pass = 0; pass < 2; pass++)
            for (int i = 0; i + 1 < 3 - pass; i++)
                if (point_less(p[i + 1], p[i])) {
                    const int64_t *tmp = p[i];
                    p[i] = p[i + 1];
                    p[i + 1] = tmp;
                    flips++;
                }
        for (int a = 0; a < directions; a++)
            if (rasterize_triangle(vx, p, flips, a) != 0)
                return mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory for ray crossings");
        if (surface) {
            double corners[3][3];
            for (int c = 0; c < 3; c++)
                for (int a = 0; a < 3; a++)
                    corners[c][a] = (double)p[c][a] / (double)FIX_ONE;
            mark_surface_triangle(vx, corners);
        }
    }
    return MF_OK;
}

static mf_status snap_vertices(voxelizer *vx, const mf_mesh *mesh, const mf_grid *grid, mf_error *err)
{
    vx->fixed = malloc((size_t)mesh->vertex_count * 3 * sizeof *vx->fixed + 1);
    if (!vx->fixed)
        return mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory for %u vertices", mesh->vertex_count);
    for (uint32_t i = 0; i < mesh->vertex_count; i++) {
        for (int a = 0; a < 3; a++) {
            double w = mesh->positions[3 * (size_t)i + a];
            double vc = (w - grid->origin[a]) / grid->voxel_size - 0.5;
            if (!isfinite(vc))
                return mf__error_set(err, MF_ERROR_INVALID, "voxelize: vertex %u is not finite", i);
            if (fabs(vc) >= FIX_COORD_LIMIT)
                return mf__error_set(err, MF_ERROR_INVALID,
                                     "voxelize: vertex %u lies %.0f voxels from the grid origin (limit %.0f)", i,
                                     fabs(vc), FIX_COORD_LIMIT);
            vx->fixed[3 * (size_t)i + a] = floor_to_int(vc * (double)FIX_ONE + 0.5);
        }
    }
    return MF_OK;
}

static int list_push(uint32_t **items, size_t *count, size_t *capacity, uint32_t value)
{
    if (*count == *capacity) {
        size_t grown = *capacity ? 2 * *capacity : 4096;
        uint32_t *p = realloc(*items, grown * sizeof *p);
        if (!p)
            return -1;
        *items = p;
        *capacity = grown;
    }
    (*items)[(*count)++] = value;
    return 0;
}

/* Turns votes and surface marks into 0/1 occupancy and the occupied list. */
static mf_status finalize_occupancy(mf_volume *vol, int directions, mf_error *err)
{
    const size_t total = mf_grid_voxel_count(&vol->grid);
    uint8_t *occ = vol->occupancy;
    size_t capacity = 0;
    size_t i = 0;
    while (i < total) {
        if (i + 8 <= total) {
            uint64_t word;
            memcpy(&word, occ + i, sizeof word);
            if (word == 0) {
                i += 8;
                continue;
            }
        }
        size_t end = i + 8 < total ? i + 8 : total;
        for (; i < end; i++) {
            uint8_t b = occ[i];
            if (!b)
                continue;
            int inside = 2 * (int)(b & VOTE_MASK) > directions;
            vol->inside_count += (size_t)inside;
            if (inside || (b & SURFACE_BIT)) {
                occ[i] = 1;
                if (list_push(&vol->occupied, &vol->occupied_count, &capacity, (uint32_t)i) != 0)
                    return mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory for the voxel list");
            } else {
                occ[i] = 0;
            }
        }
    }
    return MF_OK;
}

static mf_status build_surface_list(mf_volume *vol, mf_error *err)
{
    const int32_t *d = vol->grid.dims;
    const size_t sx = 1, sy = (size_t)d[0], sz = (size_t)d[0] * (size_t)d[1];
    const uint8_t *occ = vol->occupancy;
    size_t capacity = 0;
    for (size_t n = 0; n < vol->occupied_count; n++) {
        size_t idx = vol->occupied[n];
        size_t i = idx % sy, j = (idx / sy) % (size_t)d[1], k = idx / sz;
        int on_surface = i == 0 || j == 0 || k == 0 || i + 1 == (size_t)d[0] || j + 1 == (size_t)d[1] ||
                         k + 1 == (size_t)d[2] || !occ[idx - sx] || !occ[idx + sx] || !occ[idx - sy] ||
                         !occ[idx + sy] || !occ[idx - sz] || !occ[idx + sz];
        if (on_surface && list_push(&vol->surface, &vol->surface_count, &capacity, (uint32_t)idx) != 0)
            return mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory for the surface list");
    }
    return MF_OK;
}

static mf_status check_mesh(const mf_mesh *mesh, mf_error *err)
{
    for (size_t i = 0; i < 3 * (size_t)mesh->triangle_count; i++)
        if (mesh->triangles[i] >= mesh->vertex_count)
            return mf__error_set(err, MF_ERROR_INVALID, "voxelize: triangle %zu uses vertex %u of %u", i / 3,
                                 mesh->triangles[i], mesh->vertex_count);
    return MF_OK;
}

void mf_voxelize_options_default(mf_voxelize_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->directions = 3;
}

mf_status mf_volume_build(const mf_mesh *mesh, const mf_grid *grid, const mf_voxelize_options *options,
                          mf_volume **out_volume, mf_error *err)
{
    mf_voxelize_options defaults;
    if (!options) {
        mf_voxelize_options_default(&defaults);
        options = &defaults;
    }
    *out_volume = NULL;
    mf_status status = mf__grid_check(grid, err);
    if (status != MF_OK)
        return status;
    int directions = options->directions;
    if (directions < 1 || directions > 3)
        return mf__error_set(err, MF_ERROR_INVALID, "voxelize: %d ray directions (allowed 1 to 3)",
                             options->directions);
    status = check_mesh(mesh, err);
    if (status != MF_OK)
        return status;

    voxelizer vx;
    memset(&vx, 0, sizeof vx);
    mf_volume *vol = calloc(1, sizeof *vol);
    if (!vol)
        return mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory");
    vol->grid = *grid;
    const size_t total = mf_grid_voxel_count(grid);
    vol->occupancy = mf__volume_alloc(total, 1);
    if (!vol->occupancy) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory for %zu voxels", total);
        goto cleanup;
    }
    for (int a = 0; a < 3; a++)
        vx.dims[a] = grid->dims[a];
    vx.strides[0] = 1;
    vx.strides[1] = (size_t)grid->dims[0];
    vx.strides[2] = (size_t)grid->dims[0] * (size_t)grid->dims[1];
    vx.triangles = mesh->triangles;
    vx.triangle_count = mesh->triangle_count;
    vx.votes = vol->occupancy;
    status = snap_vertices(&vx, mesh, grid, err);
    if (status != MF_OK)
        goto cleanup;
    status = scan_triangles(&vx, directions, !options->no_surface, err);
    for (int a = 0; a < directions && status == MF_OK; a++)
        status = vote_direction(&vx, a, err);
    if (status != MF_OK)
        goto cleanup;
    status = finalize_occupancy(vol, directions, err);
    if (status != MF_OK)
        goto cleanup;
    status = build_surface_list(vol, err);

cleanup:
    free(vx.fixed);
    for (int a = 0; a < 3; a++)
        free(vx.crossings[a].items);
    free(vx.sorted);
    free(vx.ray_start);
    if (status != MF_OK) {
        mf_volume_free(vol);
        return status;
    }
    *out_volume = vol;
    return MF_OK;
}

mf_status mf__volume_from_occupancy(const mf_grid *grid, const uint8_t *occupancy, mf_volume **out_volume,
                                    mf_error *err)
{
    *out_volume = NULL;
    mf_status status = mf__grid_check(grid, err);
    if (status != MF_OK)
        return status;
    mf_volume *vol = calloc(1, sizeof *vol);
    const size_t total = mf_grid_voxel_count(grid);
    if (vol)
        vol->occupancy = mf__volume_alloc(total, 0);
    if (!vol || !vol->occupancy) {
        free(vol);
        return mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory for %zu voxels", total);
    }
    vol->grid = *grid;
    size_t capacity = 0;
    for (size_t i = 0; i < total && status == MF_OK; i++) {
        vol->occupancy[i] = occupancy[i] != 0;
        if (vol->occupancy[i] && list_push(&vol->occupied, &vol->occupied_count, &capacity, (uint32_t)i) != 0)
            status = mf__error_set(err, MF_ERROR_NOMEM, "voxelize: out of memory for the voxel list");
    }
    vol->inside_count = vol->occupied_count;
    if (status == MF_OK)
        status = build_surface_list(vol, err);
    if (status != MF_OK)
        mf_volume_free(vol);
    else
        *out_volume = vol;
    return status;
}

void mf_volume_free(mf_volume *volume)
{
    if (!volume)
        return;
    free(volume->occupancy);
    free(volume->occupied);
    free(volume->surface);
    free(volume);
}
