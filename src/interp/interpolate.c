/* Mid-frames from tracked motion: section 4 of Xu, Yamasaki and Aizawa,
 * "Frame Rate Up-conversion in Time-Varying Mesh by Motion Information".
 *
 * - Vertex binding: every vertex of mesh t1 takes the segment of its nearest
 *   reference point (the reference body deformed to t1), found through a
 *   uniform grid of the points.
 * - Motion of segment i from t1 to t2: T_i(t2) o T_i(t1)^-1, with T_i the
 *   forward kinematics of Eq. 1 (body.c).
 * - MF_INTERP_LINEAR is the paper's Eq. 3, x(s) = (1 - s) x1 + s x2.
 *   MF_INTERP_RIGID (default) builds the intermediate pose instead: each
 *   segment's global rotation is slerped (a limb's as swing of its bone and
 *   twist about it, see swing_twist_slerp), the torso translation lerped,
 *   and forward kinematics chains every joint through its parent, so a
 *   turning limb follows its arc and keeps its length (the chord of a 90
 *   degree turn is 29% shorter at s = 0.5).
 * - End-point correction (beyond the paper, refine.c computes it): the
 *   fraction s of a vertex's offset d at t2 is added at s, turned on the
 *   rigid path by R(s) R(1)^-1 (the vertex's blended rotation at s against
 *   its rotation at t2) so the offset stays fixed to the limb; on the chord
 *   it is s d, i.e. Eq. 3 towards the corrected end point x2 + d.
 * - Joint blending (beyond the paper): a vertex near the boundary between its
 *   segment and an adjacent one blends the two motions with a smoothstep
 *   weight that reaches 1/2 on the boundary, so triangles across a joint
 *   neither tear nor fold.
 *
 * Why dual-quaternion skinning (Kavan et al. 2008) rather than linear blend
 * skinning for the joint blend: the blended vertices are not only those next
 * to the joint centre but the whole ring of the limb's cross-section at the
 * boundary (a radius of several voxels), and between two tracked frames an
 * elbow or knee may bend by 90 degrees or the forearm twist about its axis.
 * Both transforms map the joint to the same place, so their relative motion
 * is a rotation about the joint; LBS averages the two rotated positions on
 * the chord and pulls the ring towards the joint by 1 - cos(theta / 2)
 * (29% at 90 degrees; a twist collapses it: the candy wrapper). DQS blends
 * the rotations themselves, so the ring keeps its distance from the joint.
 * With only two transforms per vertex DQS costs a few more multiplications
 * and needs no care for antipodal quaternions beyond one sign test. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "interp/interp_internal.h"

/* ---------------------------------------------------------------- timing */

#define TIMING_MAX_TERM ((uint64_t)1 << 31)
#define TIMING_FPS_SCALE 1000000.0

static uint64_t gcd_u64(uint64_t a, uint64_t b)
{
    while (b) {
        uint64_t r = a % b;
        a = b;
        b = r;
    }
    return a;
}

void mf_timing_from_factor(uint32_t factor, mf_timing *out_timing)
{
    assert(factor >= 1 && out_timing);
    out_timing->step_num = 1;
    out_timing->step_den = factor;
}

mf_status mf_timing_from_fps(double fps_in, double fps_out, mf_timing *out_timing, mf_error *err)
{
    assert(out_timing);
    if (!(fps_in > 0 && fps_in <= 1000) || !(fps_out > 0 && fps_out <= 1000))
        return mf__error_set(err, MF_ERROR_INVALID, "frame rates must lie in (0, 1000], not %g -> %g",
                             fps_in, fps_out);
    uint64_t num = (uint64_t)llround(fps_in * TIMING_FPS_SCALE);
    uint64_t den = (uint64_t)llround(fps_out * TIMING_FPS_SCALE);
    if (num == 0 || den == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "frame rates below 1e-6 fps: %g -> %g", fps_in, fps_out);
    uint64_t g = gcd_u64(num, den);
    num /= g;
    den /= g;
    /* Keeps k * num within 64 bits in mf_timing_locate's split product. */
    while (num > TIMING_MAX_TERM || den > TIMING_MAX_TERM) {
        num = (num + 1) / 2;
        den = (den + 1) / 2;
    }
    out_timing->step_num = num;
    out_timing->step_den = den;
    return MF_OK;
}

/* floor(a * num / den) and its remainder, without overflowing 64 bits for
 * num, den <= 2^31: a * num = (q * den + r) * num. */
static uint64_t scaled_floor(uint64_t a, uint64_t num, uint64_t den, uint64_t *out_remainder)
{
    uint64_t q = a / den, r = a % den;
    uint64_t rn = r * num;
    if (out_remainder)
        *out_remainder = rn % den;
    return q * num + rn / den;
}

uint64_t mf_timing_output_count(const mf_timing *timing, uint64_t input_count)
{
    assert(timing && timing->step_num > 0 && timing->step_den > 0);
    if (input_count == 0)
        return 0;
    /* The last output k satisfies k * num / den <= input_count - 1. */
    return scaled_floor(input_count - 1, timing->step_den, timing->step_num, NULL) + 1;
}

void mf_timing_locate(const mf_timing *timing, uint64_t output_index, uint64_t *out_input,
                      double *out_fraction, int *out_is_input)
{
    assert(timing && timing->step_num > 0 && timing->step_den > 0);
    uint64_t remainder = 0;
    uint64_t input = scaled_floor(output_index, timing->step_num, timing->step_den, &remainder);
    if (out_input)
        *out_input = input;
    if (out_fraction)
        *out_fraction = (double)remainder / (double)timing->step_den;
    if (out_is_input)
        *out_is_input = remainder == 0;
}

/* ------------------------------------------------ nearest reference point */

/* Reference points bucketed in a uniform grid (compressed rows: the points
 * of cell c are sorted[cell_start[c] .. cell_start[c + 1])). */
typedef struct point_grid {
    double origin[3];
    double cell_size;
    int32_t dims[3];
    uint32_t *cell_start;
    uint16_t *cell_labels; /* per cell: bit s set when it holds a point of segment s */
    double *points; /* 3 per point, in cell order */
    uint8_t *labels;
} point_grid;

static void point_grid_release(point_grid *grid)
{
    free(grid->cell_start);
    free(grid->cell_labels);
    free(grid->points);
    free(grid->labels);
    memset(grid, 0, sizeof *grid);
}

/* About this many points per occupied cell. */
#define POINTS_PER_CELL 8.0
#define MAX_GRID_CELLS ((size_t)1 << 24)

/* Cells of edge `cell` over the box from lo, at most MAX_GRID_CELLS of them. */
static void set_cells(point_grid *grid, const double lo[3], const double hi[3], double cell)
{
    for (;;) {
        size_t cells = 1;
        for (int a = 0; a < 3; a++) {
            grid->dims[a] = (int32_t)floor((hi[a] - lo[a]) / cell) + 1;
            cells *= (size_t)grid->dims[a];
        }
        if (cells <= MAX_GRID_CELLS)
            break;
        cell *= 1.5;
    }
    grid->cell_size = cell;
    memcpy(grid->origin, lo, sizeof grid->origin);
}

static size_t cell_total(const point_grid *grid)
{
    return (size_t)grid->dims[0] * (size_t)grid->dims[1] * (size_t)grid->dims[2];
}

static int32_t cell_coordinate(const point_grid *grid, const double p[3], int axis)
{
    double c = floor((p[axis] - grid->origin[axis]) / grid->cell_size);
    if (c < 0)
        return 0;
    if (c > grid->dims[axis] - 1)
        return grid->dims[axis] - 1;
    return (int32_t)c;
}

static size_t cell_index(const point_grid *grid, int32_t x, int32_t y, int32_t z)
{
    return (size_t)x + (size_t)grid->dims[0] * ((size_t)y + (size_t)grid->dims[1] * (size_t)z);
}

/* Counts the points of every cell into cell_start[c + 1] (cell_start zeroed,
 * cells + 1 entries) and records each point's cell; returns the number of
 * occupied cells. */
static size_t count_cells(point_grid *grid, const double *points, size_t count, uint32_t *cell_of)
{
    size_t occupied = 0;
    for (size_t i = 0; i < count; i++) {
        const double *p = points + 3 * i;
        size_t c = cell_index(grid, cell_coordinate(grid, p, 0), cell_coordinate(grid, p, 1),
                              cell_coordinate(grid, p, 2));
        cell_of[i] = (uint32_t)c;
        occupied += grid->cell_start[c + 1]++ == 0;
    }
    return occupied;
}

static mf_status grid_out_of_memory(point_grid *grid, uint32_t *cell_of, size_t count, mf_error *err)
{
    free(cell_of);
    point_grid_release(grid);
    return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for a grid of %zu reference points", count);
}

/* The cell size: first from the box as if the points filled it, then,
 * since a body fills a small part of its box (arms out, legs apart), once
 * more from the points per occupied cell actually found. */
static mf_status point_grid_build(point_grid *grid, const double *points, const uint8_t *labels,
                                  size_t count, mf_error *err)
{
    memset(grid, 0, sizeof *grid);
    if (count > UINT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "too many reference points (%zu)", count);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < count; i++) {
        for (int a = 0; a < 3; a++) {
            double v = points[3 * i + a];
            if (!isfinite(v))
                return mf__error_set(err, MF_ERROR_INVALID, "reference point %zu is not finite", i);
            lo[a] = fmin(lo[a], v);
            hi[a] = fmax(hi[a], v);
        }
    }
    double longest = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    if (!(longest > 0))
        longest = 1.0;
    double volume = 1;
    for (int a = 0; a < 3; a++)
        volume *= fmax(hi[a] - lo[a], longest * 1e-3);
    set_cells(grid, lo, hi, cbrt(POINTS_PER_CELL * volume / (double)count));
    uint32_t *cell_of = malloc(count * sizeof *cell_of);
    grid->cell_start = calloc(cell_total(grid) + 1, sizeof *grid->cell_start);
    if (!cell_of || !grid->cell_start)
        return grid_out_of_memory(grid, cell_of, count, err);
    size_t occupied = count_cells(grid, points, count, cell_of);
    double per_cell = (double)count / (double)occupied;
    if (per_cell > 2 * POINTS_PER_CELL) {
        free(grid->cell_start);
        set_cells(grid, lo, hi, grid->cell_size * cbrt(POINTS_PER_CELL / per_cell));
        grid->cell_start = calloc(cell_total(grid) + 1, sizeof *grid->cell_start);
        if (!grid->cell_start)
            return grid_out_of_memory(grid, cell_of, count, err);
        count_cells(grid, points, count, cell_of);
    }
    size_t cells = cell_total(grid);
    for (size_t c = 0; c < cells; c++)
        grid->cell_start[c + 1] += grid->cell_start[c];
    /* Counting sort, stable, so the search order and ties are deterministic. */
    uint32_t *fill = malloc(cells * sizeof *fill);
    grid->points = malloc(3 * count * sizeof *grid->points);
    grid->labels = malloc(count);
    grid->cell_labels = calloc(cells, sizeof *grid->cell_labels);
    if (!fill || !grid->points || !grid->labels || !grid->cell_labels) {
        free(fill);
        return grid_out_of_memory(grid, cell_of, count, err);
    }
    memcpy(fill, grid->cell_start, cells * sizeof *fill);
    for (size_t i = 0; i < count; i++) {
        uint32_t slot = fill[cell_of[i]]++;
        memcpy(grid->points + 3 * (size_t)slot, points + 3 * i, 3 * sizeof(double));
        grid->labels[slot] = labels[i];
        grid->cell_labels[cell_of[i]] |= (uint16_t)(1u << labels[i]);
    }
    free(fill);
    free(cell_of);
    return MF_OK;
}

typedef struct nearest_hit {
    int found;
    uint8_t label;
    double distance_squared;
} nearest_hit;

static void scan_cell(const point_grid *grid, size_t cell, const double q[3], uint32_t label_mask,
                      nearest_hit *best)
{
    if (!(grid->cell_labels[cell] & label_mask))
        return;
    for (uint32_t i = grid->cell_start[cell]; i < grid->cell_start[cell + 1]; i++) {
        if (!(label_mask & (1u << grid->labels[i])))
            continue;
        const double *p = grid->points + 3 * (size_t)i;
        double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
        double d2 = dx * dx + dy * dy + dz * dz;
        if (!best->found || d2 < best->distance_squared) {
            best->found = 1;
            best->distance_squared = d2;
            best->label = grid->labels[i];
        }
    }
}

/* How far from q the nearest point outside the searched box of cells
 * [centre - r, centre + r] can be: the distance to the box's nearest face,
 * leaving out faces at the grid's border (nothing lies beyond them);
 * INFINITY once the box covers the whole grid. */
static double unsearched_distance(const point_grid *grid, const double q[3], const int32_t centre[3], int32_t r)
{
    double bound = INFINITY;
    for (int a = 0; a < 3; a++) {
        if (centre[a] - r > 0)
            bound = fmin(bound, q[a] - (grid->origin[a] + (double)(centre[a] - r) * grid->cell_size));
        if (centre[a] + r < grid->dims[a] - 1)
            bound = fmin(bound, grid->origin[a] + (double)(centre[a] + r + 1) * grid->cell_size - q[a]);
    }
    return bound;
}

/* Nearest point whose label is in label_mask and no farther than max_distance
 * (INFINITY: no limit): rings of cells around the query's cell, until no
 * point outside the searched box can be closer than the best one found. */
static nearest_hit point_grid_nearest(const point_grid *grid, const double q[3], uint32_t label_mask,
                                      double max_distance)
{
    nearest_hit best = {0, 0, INFINITY};
    int32_t centre[3];
    for (int a = 0; a < 3; a++)
        centre[a] = cell_coordinate(grid, q, a);
    for (int32_t r = 0;; r++) {
        int32_t lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = centre[a] - r < 0 ? 0 : centre[a] - r;
            hi[a] = centre[a] + r > grid->dims[a] - 1 ? grid->dims[a] - 1 : centre[a] + r;
        }
        for (int32_t z = lo[2]; z <= hi[2]; z++) {
            int z_edge = z == centre[2] - r || z == centre[2] + r;
            for (int32_t y = lo[1]; y <= hi[1]; y++) {
                int y_edge = y == centre[1] - r || y == centre[1] + r;
                if (z_edge || y_edge) {
                    for (int32_t x = lo[0]; x <= hi[0]; x++)
                        scan_cell(grid, cell_index(grid, x, y, z), q, label_mask, &best);
                } else {
                    /* Inside the ring's shell only the two x faces are new. */
                    if (centre[0] - r >= 0)
                        scan_cell(grid, cell_index(grid, centre[0] - r, y, z), q, label_mask, &best);
                    if (r > 0 && centre[0] + r <= grid->dims[0] - 1)
                        scan_cell(grid, cell_index(grid, centre[0] + r, y, z), q, label_mask, &best);
                }
            }
        }
        double reach = unsearched_distance(grid, q, centre, r);
        if (reach == INFINITY || reach > max_distance)
            break;
        if (best.found && best.distance_squared <= reach * reach)
            break;
    }
    if (best.found && best.distance_squared > max_distance * max_distance)
        best.found = 0;
    return best;
}

/* ------------------------------------------------------------- binding */

/* Segments that share a joint with a segment: its parent and its children. */
static uint32_t adjacent_mask(int segment)
{
    uint32_t mask = 0;
    int parent = mf_segment_parent(segment);
    if (parent >= 0)
        mask |= 1u << parent;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        if (mf_segment_parent(s) == segment)
            mask |= 1u << s;
    }
    return mask;
}

static double smoothstep(double t)
{
    if (t <= 0)
        return 0;
    if (t >= 1)
        return 1;
    return t * t * (3 - 2 * t);
}

void mf_binding_free(mf_binding *binding)
{
    if (!binding)
        return;
    free(binding->segments);
    free(binding->partners);
    free(binding->partner_weights);
    free(binding);
}

static mf_status binding_allocate(uint32_t vertex_count, mf_binding **out_binding, mf_error *err)
{
    mf_binding *binding = calloc(1, sizeof *binding);
    if (binding) {
        binding->vertex_count = vertex_count;
        binding->segments = malloc((size_t)vertex_count + 1);
        binding->partners = malloc((size_t)vertex_count + 1);
        binding->partner_weights = malloc(((size_t)vertex_count + 1) * sizeof(float));
    }
    if (!binding || !binding->segments || !binding->partners || !binding->partner_weights) {
        mf_binding_free(binding);
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory binding %u vertices", vertex_count);
    }
    *out_binding = binding;
    return MF_OK;
}

/* The boundary between two labelled solids, seen from a point on the side of
 * segment a: its distance to b's points minus its distance to a's points. For
 * dense point sets such as voxels this is the distance to the boundary (the
 * nearest a point lies under the vertex, the nearest b point across the
 * boundary), and it is 0 on the boundary from either side, so the weights of
 * the two sides meet at 1/2 there. */
static void bind_vertex(const point_grid *grid, const double q[3], double blend_width, uint8_t *out_segment,
                        uint8_t *out_partner, float *out_weight)
{
    nearest_hit own = point_grid_nearest(grid, q, 0xFFFFFFFFu, INFINITY);
    assert(own.found);
    *out_segment = own.label;
    *out_partner = own.label;
    *out_weight = 0;
    if (!(blend_width > 0))
        return;
    double own_distance = sqrt(own.distance_squared);
    nearest_hit other = point_grid_nearest(grid, q, adjacent_mask(own.label), own_distance + blend_width);
    if (!other.found)
        return;
    double to_boundary = sqrt(other.distance_squared) - own_distance;
    if (to_boundary >= blend_width)
        return;
    *out_partner = other.label;
    *out_weight = (float)(0.5 * (1.0 - smoothstep(to_boundary / blend_width)));
}

mf_status mf_binding_compute(const mf_mesh *mesh, const double *points, const uint8_t *labels,
                             size_t point_count, const mf_binding_options *options,
                             mf_binding **out_binding, mf_error *err)
{
    assert(mesh && out_binding && (point_count == 0 || (points && labels)));
    *out_binding = NULL;
    double blend_width = options ? options->blend_width : 0.0;
    if (point_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "no reference points to bind the mesh to");
    if (!(blend_width >= 0) || !isfinite(blend_width))
        return mf__error_set(err, MF_ERROR_INVALID, "blend width must be finite and >= 0, not %g", blend_width);
    for (size_t i = 0; i < point_count; i++) {
        if (labels[i] >= MF_SEGMENT_COUNT)
            return mf__error_set(err, MF_ERROR_INVALID, "reference point %zu has segment %u (expected 0..%d)", i,
                                 labels[i], MF_SEGMENT_COUNT - 1);
    }
    point_grid grid;
    mf_status status = point_grid_build(&grid, points, labels, point_count, err);
    if (status != MF_OK)
        return status;
    mf_binding *binding = NULL;
    status = binding_allocate(mesh->vertex_count, &binding, err);
    if (status != MF_OK) {
        point_grid_release(&grid);
        return status;
    }
    const long long vertex_count = (long long)mesh->vertex_count;
    /* Small meshes bind faster than a team of threads starts. */
#pragma omp parallel for schedule(dynamic, 256) if (vertex_count > 2048)
    for (long long v = 0; v < vertex_count; v++) {
        const float *p = mesh->positions + 3 * v;
        const double q[3] = {p[0], p[1], p[2]};
        bind_vertex(&grid, q, blend_width, &binding->segments[v], &binding->partners[v],
                    &binding->partner_weights[v]);
    }
    point_grid_release(&grid);
    *out_binding = binding;
    return MF_OK;
}

/* ------------------------------------------------------- interpolation */

/* A rigid motion as a unit dual quaternion: real part the rotation q, dual
 * part (1/2) t q, so blending and normalising gives Kavan's DQS. */
typedef struct dual_quat {
    double real[4];
    double dual[4];
} dual_quat;

/* A rigid motion as rotation quaternion, matrix and translation. */
typedef struct rigid_motion {
    double rotation[4];
    double matrix[9];
    double translation[3];
    dual_quat dq;
} rigid_motion;

static void dual_quat_from_motion(const double rotation[4], const double translation[3], dual_quat *out)
{
    const double t[4] = {0, translation[0], translation[1], translation[2]};
    memcpy(out->real, rotation, sizeof out->real);
    mf_quat_multiply(out->dual, t, rotation);
    for (int i = 0; i < 4; i++)
        out->dual[i] *= 0.5;
}

/* Applies a blend w_a A + w_b B of two unit dual quaternions to a point. */
static void dual_quat_blend_apply(const dual_quat *a, double weight_a, const dual_quat *b, double weight_b,
                                  const double point[3], double out[3])
{
    double dot = a->real[0] * b->real[0] + a->real[1] * b->real[1] + a->real[2] * b->real[2] +
                 a->real[3] * b->real[3];
    if (dot < 0)
        weight_b = -weight_b; /* q and -q are the same rotation: blend along the short way */
    double real[4], dual[4];
    for (int i = 0; i < 4; i++) {
        real[i] = weight_a * a->real[i] + weight_b * b->real[i];
        dual[i] = weight_a * a->dual[i] + weight_b * b->dual[i];
    }
    double norm = sqrt(real[0] * real[0] + real[1] * real[1] + real[2] * real[2] + real[3] * real[3]);
    assert(norm > 0); /* weights are at most 1/2 apart from 1/2, so never opposite */
    for (int i = 0; i < 4; i++) {
        real[i] /= norm;
        dual[i] /= norm;
    }
    /* translation = 2 dual conj(real) (vector part) */
    double conj[4], t[4];
    mf_quat_conjugate(conj, real);
    mf_quat_multiply(t, dual, conj);
    double rotated[3];
    mf_quat_rotate(real, point, rotated);
    for (int i = 0; i < 3; i++)
        out[i] = rotated[i] + 2.0 * t[i + 1];
}

/* The motion taking segment `segment` from pose `from` to pose `to`:
 * T(to) o T(from)^-1. */
static void segment_motion(const mf_rig *rest, const mf_pose *from, const mf_pose *to, int segment,
                           rigid_motion *out)
{
    double r_from[9], t_from[3], r_to[9], t_to[3];
    mf_pose_segment_transform(rest, from, segment, r_from, t_from);
    mf_pose_segment_transform(rest, to, segment, r_to, t_to);
    double q_from[4], q_to[4], q_from_inverse[4];
    memcpy(q_from, from->rotations[segment], sizeof q_from);
    memcpy(q_to, to->rotations[segment], sizeof q_to);
    mf_quat_normalize(q_from);
    mf_quat_normalize(q_to);
    mf_quat_conjugate(q_from_inverse, q_from);
    mf_quat_multiply(out->rotation, q_to, q_from_inverse);
    mf_quat_normalize(out->rotation);
    double r_from_t[9], moved_origin[3];
    mf_mat3_transpose(r_from_t, r_from);
    mf_mat3_multiply(out->matrix, r_to, r_from_t);
    mf_mat3_apply(out->matrix, t_from, moved_origin);
    mf_v3_sub(out->translation, t_to, moved_origin);
    dual_quat_from_motion(out->rotation, out->translation, &out->dq);
}

/* The rest direction of a limb's bone: from its joint to its only child's
 * joint or to its end. 0 for the torso (several children) and for a
 * segment whose end the rig does not give. */
static int rest_bone(const mf_rig *rest, int segment, double out_direction[3])
{
    const double *joint = rest->joints[segment];
    const double *far = NULL;
    int children = 0;
    for (int child = 0; child < MF_SEGMENT_COUNT; child++) {
        if (mf_segment_parent(child) == segment) {
            far = rest->joints[child];
            children++;
        }
    }
    for (int end = 0; end < MF_END_COUNT; end++) {
        if (mf_end_segment(end) == segment && rest->has_end[end]) {
            far = rest->ends[end];
            children++;
        }
    }
    if (children != 1 || segment == MF_SEGMENT_TORSO)
        return 0;
    mf_v3_sub(out_direction, far, joint);
    return mf_v3_normalize(out_direction) > 0;
}

/* Rotation by fraction s of the way from qa to qb, split into swing and twist
 * about the bone: delta = qb qa^-1 = swing * twist, with twist about the
 * bone's direction at qa and swing turning that direction the shortest way.
 * Slerping each on its own moves the bone along the great circle from its
 * first to its last direction. This matters for tracked poses: a limb is
 * nearly a solid of revolution, so the tracker cannot see its twist and
 * picks any, and slerping the whole delta would then swing the limb off
 * the plane of its true motion midway, though both end poses are right. */
static void swing_twist_slerp(const double qa[4], const double qb[4], const double bone_rest[3], double fraction,
                              double out[4])
{
    double bone[3], inverse[4], delta[4];
    mf_quat_rotate(qa, bone_rest, bone);
    mf_quat_conjugate(inverse, qa);
    mf_quat_multiply(delta, qb, inverse);
    mf_quat_canonicalize(delta);
    const double along = delta[1] * bone[0] + delta[2] * bone[1] + delta[3] * bone[2];
    double twist[4] = {delta[0], along * bone[0], along * bone[1], along * bone[2]};
    if (twist[0] * twist[0] + along * along < 1e-24) {
        /* A half turn with no twist part: nothing to split. */
        mf_quat_identity(twist);
    }
    mf_quat_normalize(twist);
    double twist_inverse[4], swing[4];
    mf_quat_conjugate(twist_inverse, twist);
    mf_quat_multiply(swing, delta, twist_inverse);
    double identity[4], swing_s[4], twist_s[4], delta_s[4];
    mf_quat_identity(identity);
    mf_quat_slerp(swing_s, identity, swing, fraction);
    mf_quat_slerp(twist_s, identity, twist, fraction);
    mf_quat_multiply(delta_s, swing_s, twist_s);
    mf_quat_multiply(out, delta_s, qa);
    mf_quat_normalize(out);
}

/* Per segment: the torso's rotation slerped and its translation lerped; each
 * limb's rotation split into swing and twist about its bone, both slerped.
 * body.c's forward kinematics then places every joint from its parent, so
 * bones keep their lengths. */
void mf_pose_interpolate(const mf_rig *rest, const mf_pose *a, const mf_pose *b, double fraction, mf_pose *out)
{
    assert(rest && a && b && out && fraction >= 0 && fraction <= 1);
    mf_pose between;
    for (int i = 0; i < MF_SEGMENT_COUNT; i++) {
        double qa[4], qb[4], bone[3];
        memcpy(qa, a->rotations[i], sizeof qa);
        memcpy(qb, b->rotations[i], sizeof qb);
        mf_quat_normalize(qa);
        mf_quat_normalize(qb);
        if (rest_bone(rest, i, bone))
            swing_twist_slerp(qa, qb, bone, fraction, between.rotations[i]);
        else
            mf_quat_slerp(between.rotations[i], qa, qb, fraction);
    }
    mf_v3_lerp(between.translation, a->translation, b->translation, fraction);
    *out = between;
}

/* Uniform Catmull-Rom through p0 (at u = -1), 0 (u = 0), p2 (u = 1) and p3
 * (u = 2), evaluated at u in [0, 1]. */
static double catmull_rom(double p0, double p2, double p3, double u)
{
    double u2 = u * u, u3 = u2 * u;
    return 0.5 * ((p2 - p0) * u + (2 * p0 + 4 * p2 - p3) * u2 + (-p0 - 3 * p2 + p3) * u3);
}

/* delta = swing * twist, twist about the unit axis: swing's rotation vector
 * and twist's signed angle (radians, in [-pi, pi]). */
static void swing_twist_split(const double delta_in[4], const double axis[3], double out_swing[3],
                              double *out_twist)
{
    double delta[4] = {delta_in[0], delta_in[1], delta_in[2], delta_in[3]};
    mf_quat_canonicalize(delta);
    double along = delta[1] * axis[0] + delta[2] * axis[1] + delta[3] * axis[2];
    double twist[4] = {delta[0], along * axis[0], along * axis[1], along * axis[2]};
    if (twist[0] * twist[0] + along * along < 1e-24) {
        mf_quat_identity(twist);
        along = 0;
    }
    mf_quat_normalize(twist);
    *out_twist = 2.0 * atan2(along, delta[0]);
    double twist_inverse[4], swing[4];
    mf_quat_conjugate(twist_inverse, twist);
    mf_quat_multiply(swing, delta, twist_inverse);
    mf_quat_log(swing, out_swing);
}

/* The rotation at u of one segment on the spline through its rotations q[0]
 * (before, or NULL), q[1], q[2] and q[3] (after, or NULL), relative to q[1];
 * bone_rest: the limb's rest bone direction, or NULL (the torso). A missing
 * neighbour is replaced by the pair's own motion continued. */
static void smooth_rotation(const double *const q[4], const double *bone_rest, double u, double out[4])
{
    double axis[3] = {0, 0, 0}, inverse[4];
    if (bone_rest)
        mf_quat_rotate(q[1], bone_rest, axis);
    mf_quat_conjugate(inverse, q[1]);
    double vectors[4][4]; /* per input: 3 rotation-vector components and, for limbs, the twist angle */
    for (int k = 0; k < 4; k += k == 0 ? 2 : 1) {
        if (!q[k])
            continue;
        double delta[4];
        mf_quat_multiply(delta, q[k], inverse);
        mf_quat_normalize(delta);
        if (bone_rest) {
            swing_twist_split(delta, axis, vectors[k], &vectors[k][3]);
        } else {
            mf_quat_log(delta, vectors[k]);
            vectors[k][3] = 0;
        }
    }
    double at_u[4];
    for (int c = 0; c < 4; c++) {
        double p2 = vectors[2][c];
        double p0 = q[0] ? vectors[0][c] : -p2, p3 = q[3] ? vectors[3][c] : 2 * p2;
        at_u[c] = catmull_rom(p0, p2, p3, u);
    }
    double swing[4], twist[4] = {1, 0, 0, 0}, delta[4];
    mf_quat_exp(at_u, swing);
    if (bone_rest)
        mf_quat_from_axis_angle(twist, axis, at_u[3]);
    mf_quat_multiply(delta, swing, twist);
    mf_quat_multiply(out, delta, q[1]);
    mf_quat_normalize(out);
}

void mf_pose_interpolate_smooth(const mf_rig *rest, const mf_pose *before, const mf_pose *a, const mf_pose *b,
                                const mf_pose *after, double fraction, mf_pose *out)
{
    assert(rest && a && b && out && fraction >= 0 && fraction <= 1);
    if (!before && !after) {
        mf_pose_interpolate(rest, a, b, fraction, out);
        return;
    }
    if (fraction == 0 || fraction == 1) {
        *out = fraction == 0 ? *a : *b; /* exactly, though a round trip through log and exp would do */
        return;
    }
    mf_pose between;
    for (int i = 0; i < MF_SEGMENT_COUNT; i++) {
        double quats[4][4], bone[3];
        const mf_pose *poses[4] = {before, a, b, after};
        const double *q[4];
        for (int k = 0; k < 4; k++) {
            q[k] = NULL;
            if (!poses[k])
                continue;
            memcpy(quats[k], poses[k]->rotations[i], sizeof quats[k]);
            mf_quat_normalize(quats[k]);
            q[k] = quats[k];
        }
        smooth_rotation(q, rest_bone(rest, i, bone) ? bone : NULL, fraction, between.rotations[i]);
    }
    for (int c = 0; c < 3; c++) {
        double p2 = b->translation[c] - a->translation[c];
        double p0 = before ? before->translation[c] - a->translation[c] : -p2;
        double p3 = after ? after->translation[c] - a->translation[c] : 2 * p2;
        between.translation[c] = a->translation[c] + catmull_rom(p0, p2, p3, fraction);
    }
    *out = between;
}

static void move_vertex(const rigid_motion motions[MF_SEGMENT_COUNT], int segment, int partner,
                        double partner_weight, const double point[3], double out[3])
{
    if (partner_weight <= 0 || partner == segment) {
        const rigid_motion *m = &motions[segment];
        mf_mat3_apply(m->matrix, point, out);
        mf_v3_add(out, out, m->translation);
        return;
    }
    dual_quat_blend_apply(&motions[segment].dq, 1.0 - partner_weight, &motions[partner].dq, partner_weight, point,
                          out);
}

/* The rotation part of a vertex's (blended) motion, as DQS blends it. */
static void vertex_rotation(const rigid_motion motions[MF_SEGMENT_COUNT], int segment, int partner,
                            double partner_weight, double out[4])
{
    const double *a = motions[segment].rotation;
    if (partner_weight <= 0 || partner == segment) {
        memcpy(out, a, 4 * sizeof *out);
        return;
    }
    const double *b = motions[partner].rotation;
    double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    double weight_b = dot < 0 ? -partner_weight : partner_weight;
    for (int i = 0; i < 4; i++)
        out[i] = (1.0 - partner_weight) * a[i] + weight_b * b[i];
    mf_quat_normalize(out);
}

/* Each segment's motion from pose_t1 to the pose at fraction s, or (chord)
 * all the way to pose_t2. */
static void segment_motions(const mf_rig *rest, const mf_pose *pose_t1, const mf_pose *pose_t2, double fraction,
                            const mf_interpolate_options *options, mf_interp_mode mode,
                            rigid_motion out[MF_SEGMENT_COUNT])
{
    if (mode == MF_INTERP_RIGID) {
        mf_pose between;
        if (options && options->timing == MF_INTERP_TIMING_SMOOTH)
            mf_pose_interpolate_smooth(rest, options->pose_before, pose_t1, pose_t2, options->pose_after, fraction,
                                       &between);
        else
            mf_pose_interpolate(rest, pose_t1, pose_t2, fraction, &between);
        for (int i = 0; i < MF_SEGMENT_COUNT; i++)
            segment_motion(rest, pose_t1, &between, i, &out[i]);
    } else {
        for (int i = 0; i < MF_SEGMENT_COUNT; i++)
            segment_motion(rest, pose_t1, pose_t2, i, &out[i]);
    }
}

/* The share of a vertex's end-point correction reached at fraction s: on
 * the arc it turns with the vertex, from its orientation at t2 (where it
 * was measured) to the one at s. */
static void add_correction(const rigid_motion at_s[MF_SEGMENT_COUNT], const rigid_motion at_end[MF_SEGMENT_COUNT],
                           int segment, int partner, double partner_weight, double fraction, int turn,
                           const float displacement[3], double inout[3])
{
    double d[3] = {displacement[0], displacement[1], displacement[2]};
    if (turn) {
        double q_s[4], q_end[4], q_end_inverse[4], relative[4], turned[3];
        vertex_rotation(at_s, segment, partner, partner_weight, q_s);
        vertex_rotation(at_end, segment, partner, partner_weight, q_end);
        mf_quat_conjugate(q_end_inverse, q_end);
        mf_quat_multiply(relative, q_s, q_end_inverse);
        mf_quat_rotate(relative, d, turned);
        mf_v3_copy(d, turned);
    }
    for (int a = 0; a < 3; a++)
        inout[a] += fraction * d[a];
}

void mf_interpolate_positions(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                              const mf_pose *pose_t1, const mf_pose *pose_t2, double fraction,
                              const mf_interpolate_options *options, float *out_positions)
{
    mf_interpolate_positions_refined(mesh_t1, binding, rest, pose_t1, pose_t2, fraction, options, NULL,
                                     out_positions);
}

void mf_interpolate_positions_refined(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                                      const mf_pose *pose_t1, const mf_pose *pose_t2, double fraction,
                                      const mf_interpolate_options *options, const float *displacements,
                                      float *out_positions)
{
    assert(mesh_t1 && binding && rest && pose_t1 && pose_t2 && out_positions);
    assert(binding->vertex_count == mesh_t1->vertex_count);
    assert(fraction >= 0 && fraction <= 1);
    mf_interp_mode mode = options ? options->mode : MF_INTERP_RIGID;
    rigid_motion motions[MF_SEGMENT_COUNT], at_end[MF_SEGMENT_COUNT];
    memset(at_end, 0, sizeof at_end);
    segment_motions(rest, pose_t1, pose_t2, fraction, options, mode, motions);
    const int turn = displacements && mode == MF_INTERP_RIGID;
    if (turn)
        segment_motions(rest, pose_t1, pose_t2, 1.0, options, MF_INTERP_LINEAR, at_end);
    const long long vertex_count = (long long)mesh_t1->vertex_count;
    /* A few hundred nanoseconds a vertex: threads pay off on large meshes only. */
#pragma omp parallel for schedule(static) if (vertex_count > 16384)
    for (long long v = 0; v < vertex_count; v++) {
        const float *p = mesh_t1->positions + 3 * v;
        const double x1[3] = {p[0], p[1], p[2]};
        int segment = binding->segments[v], partner = binding->partners[v];
        double weight = binding->partner_weights[v];
        double moved[3];
        move_vertex(motions, segment, partner, weight, x1, moved);
        if (mode != MF_INTERP_RIGID)
            mf_v3_lerp(moved, x1, moved, fraction);
        if (displacements)
            add_correction(motions, at_end, segment, partner, weight, fraction, turn, displacements + 3 * v, moved);
        for (int a = 0; a < 3; a++)
            out_positions[3 * v + a] = (float)moved[a];
    }
}

mf_status mf_interpolate_mesh(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                              const mf_pose *pose_t1, const mf_pose *pose_t2, double fraction,
                              const mf_interpolate_options *options, mf_mesh **out_mesh,
                              mf_error *err)
{
    assert(mesh_t1 && out_mesh);
    *out_mesh = NULL;
    mf_mesh *mesh = NULL;
    mf_status status = mf_mesh_create(mesh_t1->vertex_count, mesh_t1->triangle_count, mesh_t1->colors != NULL,
                                      &mesh, err);
    if (status != MF_OK)
        return status;
    memcpy(mesh->triangles, mesh_t1->triangles, (size_t)mesh_t1->triangle_count * 3 * sizeof(uint32_t));
    if (mesh_t1->colors)
        memcpy(mesh->colors, mesh_t1->colors, (size_t)mesh_t1->vertex_count * 3);
    mf_interpolate_positions(mesh_t1, binding, rest, pose_t1, pose_t2, fraction, options, mesh->positions);
    *out_mesh = mesh;
    return MF_OK;
}
