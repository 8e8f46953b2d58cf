/* Automatic rig: frame 0's 10 joints and 5 ends found from its mesh alone.
 *
 * 1. The body's volume (autorig_volume.c): voxels, the largest part, depth.
 * 2. Extremities: the farthest points by geodesic distance inside the body,
 *    one at a time from the body's geodesic centre (the middle of its
 *    longest path) and the extremities found so far (farthest-point
 *    sampling; Katz and Tal 2003, Xiao, Siebert and Werghi 2003 on body
 *    scans): for a person the head, the hands and the feet. A shape whose
 *    extremities do not stick out far beyond their thickness is no person.
 * 3. Which is which: by the medial tree (the legs share the path up from
 *    the crotch, the arms and the head the path down from the chest) and a
 *    prior on what a person's extremities look like (the head thicker than
 *    the hands, the legs thicker and longer than the arms, the arms alike).
 * 4. Each limb's medial path (Dijkstra weighted by 1 / depth^2) to the torso,
 *    split into straight pieces by dynamic programming (the best polyline of
 *    k chords, as in Pinocchio's bone fitting, Baran and Popovic 2007): the
 *    corners are the ankle, the knee and the hip (the hips level with each
 *    other), and the elbow; the wrist where the hand's wide cross-section
 *    narrows to the forearm's, the shoulder on the upper arm's axis, the
 *    upper arm's length from the elbow (within where the axis enters and
 *    leaves the torso). Where a limb is too straight to show its bend, the
 *    joint goes where the body's proportions put it (Drillis and Contini)
 *    and is marked unsure. The hips move across onto the thighs' axes (the
 *    paths turn in above the crotch), a bent knee to where the shin's and
 *    the thigh's axes meet (the path rounds the bend off). Legs in a skirt
 *    (a leg's path runs into a section many times deeper than the leg): the
 *    knees on the visible shins' axes and the hips above them, at the
 *    proportions' lengths.
 * 5. The neck's base where the head's path, going down from the neck's
 *    narrowest cross-section, widens into the torso; the head top and the
 *    pelvis from it and the hips; a head too short above the shoulders is
 *    none (a body cut at the neck).
 * 6. The template fit (autorig_fit.c): the rig fleshed out as capsules and
 *    tracked to the body confirms the labelling (and moves a limb it finds
 *    elsewhere); where it does not, a standard human tracked to the body
 *    along its principal axis labels the extremities again, and stands in
 *    for the limbs that have none of their own because they touch the body
 *    or each other (hands on the thighs or the hips, arms crossed, legs
 *    together, a coat), as in template embedding (Baran and Popovic 2007).
 * 7. The front from the body's cues (the feet point forward, the knees bend
 *    forward, the elbows backward), which also names left and right. */
#include <assert.h>
#include <ctype.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "track/autorig_internal.h"

#define DEFAULT_RESOLUTION 128
#define MIN_RESOLUTION 32
#define MAX_RESOLUTION 1024

static const char *const axis_names[] = {"auto", "+x", "-x", "+y", "-y", "+z", "-z"};
static const char *const cue_names[] = {"none", "given", "feet", "knees", "elbows", "face"};

int mf_axis_from_name(const char *name)
{
    assert(name);
    char lower[8];
    size_t n = strlen(name);
    if (n == 0 || n >= sizeof lower)
        return -1;
    for (size_t i = 0; i <= n; i++)
        lower[i] = (char)tolower((unsigned char)name[i]);
    if (strcmp(lower, "auto") == 0)
        return MF_AXIS_AUTO;
    const char *axis = lower;
    int sign = 1;
    if (*axis == '+' || *axis == '-') {
        sign = *axis == '-' ? -1 : 1;
        axis++;
    }
    if (axis[0] < 'x' || axis[0] > 'z' || axis[1] != '\0')
        return -1;
    return MF_AXIS_POS_X + 2 * (axis[0] - 'x') + (sign < 0);
}

const char *mf_axis_name(mf_axis axis)
{
    assert((int)axis >= MF_AXIS_AUTO && axis <= MF_AXIS_NEG_Z);
    return axis_names[axis];
}

void mf_axis_vector(mf_axis axis, double out[3])
{
    assert((int)axis >= MF_AXIS_AUTO && axis <= MF_AXIS_NEG_Z);
    mf_v3_set(out, 0, 0, 0);
    if (axis == MF_AXIS_AUTO)
        return;
    int k = axis - MF_AXIS_POS_X;
    out[k / 2] = k % 2 ? -1.0 : 1.0;
}

const char *mf_facing_cue_name(mf_facing_cue cue)
{
    assert((int)cue >= MF_FACING_CUE_NONE && cue <= MF_FACING_CUE_FACE);
    return cue_names[cue];
}

void mf_autorig_options_default(mf_autorig_options *options)
{
    assert(options);
    options->resolution = DEFAULT_RESOLUTION;
    options->up = MF_AXIS_AUTO;
    options->facing = MF_AXIS_AUTO;
}

static mf_status check_options(const mf_autorig_options *o, mf_error *err)
{
    if (o->resolution < MIN_RESOLUTION || o->resolution > MAX_RESOLUTION)
        return mf__error_set(err, MF_ERROR_INVALID, "autorig: `resolution` must be %d to %d (got %d)", MIN_RESOLUTION,
                         MAX_RESOLUTION, o->resolution);
    if ((int)o->up < MF_AXIS_AUTO || o->up > MF_AXIS_NEG_Z || (int)o->facing < MF_AXIS_AUTO ||
        o->facing > MF_AXIS_NEG_Z)
        return mf__error_set(err, MF_ERROR_INVALID, "autorig: `up` or `facing` is not an axis");
    if (o->up != MF_AXIS_AUTO && o->facing != MF_AXIS_AUTO && (o->up - 1) / 2 == (o->facing - 1) / 2)
        return mf__error_set(err, MF_ERROR_INVALID, "autorig: `facing` (%s) must not lie along `up` (%s)",
                         mf_axis_name(o->facing), mf_axis_name(o->up));
    return MF_OK;
}


/* ------------------------------------------------------------ extremities */

static void to_world(const mf__autorig_volume *v, const double voxel[3], double out[3])
{
    mf_grid_voxel_to_world(&v->grid, voxel, out);
}

/* Extremities are at least this share of the farthest one's geodesic
 * distance from the others, and this many times the torso's depth. */
#define EXTREMITY_SHARE 0.12
#define EXTREMITY_DEPTHS 1.5
/* Points a limb's path is resampled to before the polyline fit. */
#define PATH_SAMPLES 96

typedef struct limb_path {
    int count;                       /* points, from the extremity to the end of the limb */
    double points[PATH_SAMPLES][3];  /* voxel coordinates */
    double depth[PATH_SAMPLES];      /* the body's depth there */
    double length;                   /* arc length, voxels */
} limb_path;

typedef struct extremity {
    uint32_t voxel;
    double reach;        /* geodesic distance from the deepest voxel */
    double radius;       /* median depth along the limb's distal half */
    double prominence;   /* geodesic distance to the centre and the extremities before it */
} extremity;

typedef struct rig_state {
    const mf__autorig_volume *v;
    uint32_t root;                   /* the body's geodesic centre */
    float *plain, *centred;          /* geodesic and medial distances from root */
    int32_t *parent;                 /* the medial tree towards root */
    int count;
    extremity ext[MF_AUTORIG_MAX_EXTREMITIES];
    int head, hands[2], feet[2];     /* indices into ext; hands/feet not yet left/right */
    int medial;                      /* the medial tree and the extremities' radii are set */
} rig_state;

static uint32_t deepest_voxel(const mf__autorig_volume *v)
{
    uint32_t best = v->voxels[0];
    for (size_t i = 1; i < v->count; i++)
        if (v->depth[v->voxels[i]] > v->depth[best])
            best = v->voxels[i];
    return best;
}

static uint32_t farthest_voxel(const mf__autorig_volume *v, const float *dist)
{
    uint32_t best = v->voxels[0];
    for (size_t i = 1; i < v->count; i++) {
        uint32_t q = v->voxels[i];
        if (dist[q] != FLT_MAX && (dist[best] == FLT_MAX || dist[q] > dist[best]))
            best = q;
    }
    return best;
}

static float *distances_new(const mf__autorig_volume *v)
{
    size_t n = mf_grid_voxel_count(&v->grid);
    float *d = malloc(n * sizeof *d);
    if (d)
        for (size_t i = 0; i < n; i++)
            d[i] = FLT_MAX;
    return d;
}

static mf_status find_extremities(rig_state *st, mf_error *err)
{
    const mf__autorig_volume *v = st->v;
    float *to_set = distances_new(v);
    if (!to_set)
        return mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory");
    size_t n = mf_grid_voxel_count(&v->grid);
    memcpy(to_set, st->plain, n * sizeof *to_set);
    double farthest = st->plain[farthest_voxel(v, st->plain)];
    double threshold = fmax(EXTREMITY_SHARE * farthest, EXTREMITY_DEPTHS * v->depth[st->root]);
    mf_status s = MF_OK;
    st->count = 0;
    while (st->count < MF_AUTORIG_MAX_EXTREMITIES) {
        uint32_t e = farthest_voxel(v, to_set);
        if (!(to_set[e] >= threshold))
            break;
        st->ext[st->count].voxel = e;
        st->ext[st->count].reach = st->plain[e];
        st->ext[st->count].prominence = to_set[e];
        st->count++;
        s = mf__autorig_paths(v, e, 0, to_set, NULL, err);
        if (s != MF_OK)
            break;
    }
    free(to_set);
    return s;
}

/* ------------------------------------------------------------------ paths */

/* Resamples a traced path (steps points and their depths) to PATH_SAMPLES
 * points by arc length, then smooths the voxel staircase out of it. */
static void resample_path(const double (*raw)[3], const double *raw_depth, const double *arc, size_t steps,
                          limb_path *out)
{
    memset(out, 0, sizeof *out);
    out->length = arc[steps - 1];
    out->count = steps < 2 ? 1 : PATH_SAMPLES;
    size_t j = 0;
    for (int k = 0; k < out->count; k++) {
        double want = out->count > 1 ? out->length * k / (out->count - 1) : 0;
        while (j + 1 < steps - 1 && arc[j + 1] < want)
            j++;
        size_t next = j + 1 < steps ? j + 1 : j;
        double span = arc[next] - arc[j], t = span > 0 ? (want - arc[j]) / span : 0;
        t = fmin(fmax(t, 0), 1);
        mf_v3_lerp(out->points[k], raw[j], raw[next], t);
        out->depth[k] = raw_depth[j] + t * (raw_depth[next] - raw_depth[j]);
    }
    double smooth[PATH_SAMPLES][3];
    for (int k = 0; k < out->count; k++) {
        double sum[3] = {0, 0, 0};
        int used = 0;
        for (int d = -2; d <= 2; d++) {
            int i = k + d;
            if (i < 0 || i >= out->count)
                continue;
            mf_v3_add(sum, sum, out->points[i]);
            used++;
        }
        mf_v3_scale(smooth[k], sum, 1.0 / used);
    }
    for (int k = 1; k + 1 < out->count; k++)
        mf_v3_copy(out->points[k], smooth[k]);
}

/* The medial path from an extremity towards the root, stopping at voxel
 * `stop` (or at the root), resampled to PATH_SAMPLES points by arc length. */
static mf_status trace_path(const rig_state *st, uint32_t from, uint32_t stop, limb_path *out, mf_error *err)
{
    const mf__autorig_volume *v = st->v;
    size_t steps = 0;
    for (int32_t at = (int32_t)from; at >= 0; at = st->parent[at]) {
        steps++;
        if ((uint32_t)at == stop)
            break;
    }
    double(*raw)[3] = malloc(steps * sizeof *raw);
    double *raw_depth = malloc(steps * sizeof *raw_depth), *arc = malloc(steps * sizeof *arc);
    mf_status s = MF_OK;
    if (!raw || !raw_depth || !arc) {
        s = mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory for a path of %zu voxels", steps);
        goto cleanup;
    }
    size_t i = 0;
    for (int32_t at = (int32_t)from; i < steps; at = st->parent[at], i++) {
        mf__autorig_voxel_point(v, (uint32_t)at, raw[i]);
        raw_depth[i] = v->depth[at];
        arc[i] = i ? arc[i - 1] + mf_v3_distance(raw[i - 1], raw[i]) : 0;
    }
    resample_path((const double(*)[3])raw, raw_depth, arc, steps, out);
cleanup:
    free(raw);
    free(raw_depth);
    free(arc);
    return s;
}

/* The first voxel the medial paths of a and b share: where two limbs meet. */
static uint32_t meeting_voxel(const rig_state *st, uint32_t a, uint32_t b)
{
    /* Depth of each path; walk the deeper one up until both stand level. */
    size_t da = 0, db = 0;
    for (int32_t at = (int32_t)a; st->parent[at] >= 0; at = st->parent[at])
        da++;
    for (int32_t at = (int32_t)b; st->parent[at] >= 0; at = st->parent[at])
        db++;
    int32_t x = (int32_t)a, y = (int32_t)b;
    for (; da > db; da--)
        x = st->parent[x];
    for (; db > da; db--)
        y = st->parent[y];
    while (x != y) {
        x = st->parent[x];
        y = st->parent[y];
    }
    return (uint32_t)x;
}

static double median_of(double *values, int n)
{
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && values[j - 1] > values[j]; j--) {
            double t = values[j];
            values[j] = values[j - 1];
            values[j - 1] = t;
        }
    return n ? values[n / 2] : 0;
}

/* The median depth along the distal half of an extremity's path. */
static double limb_radius(const limb_path *p)
{
    double values[PATH_SAMPLES];
    int n = 0;
    for (int k = p->count / 10; k < p->count / 2; k++)
        values[n++] = p->depth[k];
    return median_of(values, n);
}

/* ---------------------------------------------------------- which is which */

static double unlike(const extremity *a, const extremity *b, double reach, double radius)
{
    return fabs(a->reach - b->reach) / reach + fabs(a->radius - b->radius) / radius;
}

/* Chooses the head and the two pairs among the first five extremities:
 * the split into a single and two pairs whose pairs are most alike; the
 * thicker pair is the legs. */
static void assign_extremities(rig_state *st)
{
    static const int pairings[3][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2}};
    double reach = 0, radius = 0;
    for (int i = 0; i < 5; i++) {
        reach = fmax(reach, st->ext[i].reach);
        radius = fmax(radius, st->ext[i].radius);
    }
    double best = DBL_MAX;
    for (int head = 0; head < 5; head++) {
        int rest[4], n = 0;
        for (int i = 0; i < 5; i++)
            if (i != head)
                rest[n++] = i;
        for (int p = 0; p < 3; p++) {
            const extremity *e = st->ext;
            int a = rest[pairings[p][0]], b = rest[pairings[p][1]], c = rest[pairings[p][2]],
                d = rest[pairings[p][3]];
            double score = unlike(&e[a], &e[b], reach, radius) + unlike(&e[c], &e[d], reach, radius);
            if (score < best) {
                best = score;
                st->head = head;
                int legs_first = e[a].radius + e[b].radius > e[c].radius + e[d].radius;
                st->feet[0] = legs_first ? a : c;
                st->feet[1] = legs_first ? b : d;
                st->hands[0] = legs_first ? c : a;
                st->hands[1] = legs_first ? d : b;
            }
        }
    }
}

/* What a person's extremities look like, as a score for one labelling:
 * the head thicker than the hands, the legs thicker than the arms and
 * reaching farther from the centre, the two arms alike. Shares of the
 * largest radius and reach; it breaks the medial tree's ties and its
 * mistakes where a hand touches a thigh (the hand's path then runs down
 * the leg). */
#define HEAD_WEIGHT 0.5
#define LEGS_WEIGHT 0.3
#define REACH_WEIGHT 0.3
#define ALIKE_WEIGHT 0.3
static double body_prior(const rig_state *st, int head, const int hands[2], int foot_a, int foot_b, double reach)
{
    const extremity *e = st->ext;
    double radius = 0;
    for (int i = 0; i < st->count && i < 5; i++)
        radius = fmax(radius, e[i].radius);
    radius = fmax(radius, 1.0);
    double head_term = (e[head].radius - fmax(e[hands[0]].radius, e[hands[1]].radius)) / radius;
    double legs_term = (e[foot_a].radius + e[foot_b].radius - e[hands[0]].radius - e[hands[1]].radius) / (2 * radius);
    double reach_term = (e[foot_a].reach + e[foot_b].reach - e[hands[0]].reach - e[hands[1]].reach) / (2 * reach);
    double arms = unlike(&e[hands[0]], &e[hands[1]], reach, radius);
    return HEAD_WEIGHT * head_term + LEGS_WEIGHT * legs_term + REACH_WEIGHT * reach_term - ALIKE_WEIGHT * arms;
}

/* Candidates for the five: the most prominent extremities. Letting in the
 * sixth and seventh (to pass over an extra object such as a ball held in
 * both hands) chose elbows and heels over hands and feet in the measured
 * cases, so only five are tried for now. */
#define MAX_CANDIDATES 5

/* The legs, the arms and the head by the medial tree: from the body's
 * centre (between the pelvis and the chest) the legs share the path up
 * from the crotch, and the arms and the head the path down from the upper
 * chest, while an arm and a leg part at once. So among the candidates, the
 * pair and trio that share the most within and the least across (with the
 * most alike arms) are the legs and the upper body; in the trio, the arms
 * are the most alike pair. Returns 0 (nothing set) when no split shares
 * more within than across. */
static int assign_by_tree(rig_state *st)
{
    int n = st->count < MAX_CANDIDATES ? st->count : MAX_CANDIDATES;
    double shared[MAX_CANDIDATES][MAX_CANDIDATES], reach = 0;
    for (int a = 0; a < n; a++) {
        reach = fmax(reach, st->ext[a].reach);
        for (int b = a + 1; b < n; b++)
            shared[a][b] = shared[b][a] = st->plain[meeting_voxel(st, st->ext[a].voxel, st->ext[b].voxel)];
    }
    double best = -DBL_MAX;
    int found = 0;
    /* Every pair (a, b) of legs and trio (c, d, e) of distinct candidates. */
    for (int a = 0; a < n; a++)
        for (int b = a + 1; b < n; b++)
            for (int c = 0; c < n; c++)
                for (int d = c + 1; d < n; d++)
                    for (int e = d + 1; e < n; e++) {
                        if (c == a || c == b || d == a || d == b || e == a || e == b)
                            continue;
                        const int trio[3] = {c, d, e};
                        double within = DBL_MAX, across = 0;
                        for (int i = 0; i < 3; i++) {
                            within = fmin(within, shared[trio[i]][trio[(i + 1) % 3]]);
                            across = fmax(across, fmax(shared[a][trio[i]], shared[b][trio[i]]));
                        }
                        for (int h = 0; h < 3; h++) {
                            int head = trio[h], hands[2] = {trio[(h + 1) % 3], trio[(h + 2) % 3]};
                            double score = (within - across + 0.5 * shared[a][b]) / reach +
                                           body_prior(st, head, hands, a, b, reach);
                            if (score > best) {
                                best = score;
                                found = 1;
                                st->feet[0] = a;
                                st->feet[1] = b;
                                st->head = head;
                                st->hands[0] = hands[0] < hands[1] ? hands[0] : hands[1];
                                st->hands[1] = hands[0] < hands[1] ? hands[1] : hands[0];
                            }
                        }
                    }
    return found;
}

/* ---------------------------------------------------------- polyline fit */

static double chord_cost(const limb_path *p, int i, int j)
{
    double axis[3];
    mf_v3_sub(axis, p->points[j], p->points[i]);
    double length2 = mf_v3_dot(axis, axis), cost = 0;
    for (int k = i + 1; k < j; k++) {
        double rel[3], closest[3], d[3];
        mf_v3_sub(rel, p->points[k], p->points[i]);
        double t = length2 > 0 ? fmin(fmax(mf_v3_dot(rel, axis) / length2, 0), 1) : 0;
        mf_v3_scale(closest, axis, t);
        mf_v3_add(closest, closest, p->points[i]);
        mf_v3_sub(d, p->points[k], closest);
        cost += mf_v3_dot(d, d);
    }
    return cost;
}

/* The best polyline of `pieces` chords through the path's points [first,
 * last] (both ends fixed): corners[0..pieces-2] receive the inner vertices'
 * indices, as indices of the path. */
static void fit_polyline(const limb_path *p, int first, int last, int pieces, int min_points, int *corners)
{
    enum { MAX_PIECES = 4 };
    assert(pieces >= 2 && pieces <= MAX_PIECES && 0 <= first && first < last && last < p->count);
    int n = last - first + 1;
    static const double none = DBL_MAX;
    double best[MAX_PIECES + 1][PATH_SAMPLES];
    int from[MAX_PIECES + 1][PATH_SAMPLES];
    double cost[PATH_SAMPLES][PATH_SAMPLES];
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++)
            cost[i][j] = chord_cost(p, first + i, first + j);
    for (int s = 0; s <= pieces; s++)
        for (int j = 0; j < n; j++) {
            best[s][j] = none;
            from[s][j] = -1;
        }
    best[0][0] = 0;
    for (int s = 1; s <= pieces; s++)
        for (int j = 1; j < n; j++)
            for (int i = 0; i + min_points <= j; i++) {
                if (best[s - 1][i] == none)
                    continue;
                double c = best[s - 1][i] + cost[i][j];
                if (c < best[s][j]) {
                    best[s][j] = c;
                    from[s][j] = i;
                }
            }
    int at = n - 1;
    for (int s = pieces; s > 1; s--) {
        at = from[s][at];
        if (at < 0)
            at = (s - 1) * (n - 1) / pieces;
        corners[s - 2] = first + at;
    }
}

/* The angle (degrees) the path turns at index k, between the chords to a and b. */
static double turn_degrees(const limb_path *p, int a, int k, int b)
{
    double u[3], w[3];
    mf_v3_sub(u, p->points[k], p->points[a]);
    mf_v3_sub(w, p->points[b], p->points[k]);
    double lu = mf_v3_length(u), lw = mf_v3_length(w);
    if (!(lu > 0 && lw > 0))
        return 0;
    double c = fmin(fmax(mf_v3_dot(u, w) / (lu * lw), -1), 1);
    return acos(c) * 180 / MF_PI;
}

/* The point at arc share t along the path, from its first point. */
static void point_at_share(const limb_path *p, double t, double out[3])
{
    double x = fmin(fmax(t, 0), 1) * (p->count - 1);
    int k = (int)floor(x);
    if (k >= p->count - 1) {
        mf_v3_copy(out, p->points[p->count - 1]);
        return;
    }
    mf_v3_lerp(out, p->points[k], p->points[k + 1], x - k);
}

/* ------------------------------------------------------------ the joints */

/* Shares of a straight limb, from the body's proportions (Drillis and
 * Contini: upper arm 0.186 H, forearm 0.146 H, hand 0.108 H; thigh 0.245 H,
 * shin 0.246 H, ankle to toe 0.11 H along the foot). */
#define WRIST_SHARE 0.22      /* of the path from the fingertip to the shoulder */
#define ELBOW_SHARE 0.44      /* of the wrist-to-shoulder path, from the wrist */
#define ANKLE_SHARE 0.18      /* of the path from the toe to the hip */
#define KNEE_SHARE 0.5        /* of the ankle-to-hip path */
/* Below these turns (degrees) a corner is not a bend of the limb. */
#define MIN_ELBOW_TURN 12.0
#define MIN_KNEE_TURN 20.0
#define MIN_ANKLE_TURN 35.0
/* The neck's base above the shoulders, and the pelvis above the hips, as
 * shares of the head's and the trunk's height. */
#define NECK_SHARE 0.145
#define HEAD_TOP_SHARE 0.9
#define PELVIS_SHARE 0.12
/* Below this share of the trunk above the shoulders, there is no head. */
#define HEADLESS_SHARE 0.45

typedef struct limb_joints {
    double end[3], middle[3], root[3]; /* wrist/ankle, elbow/knee, shoulder/hip (voxels) */
    double tip[3];                     /* the extremity: fingertip or toe */
    int end_unsure, middle_unsure;
    double bend;                       /* degrees at the middle joint */
} limb_joints;

/* The body's depth at the voxel nearest p (voxel coordinates); 0 outside
 * the body or the grid. */
static double depth_at(const mf__autorig_volume *v, const double p[3])
{
    int64_t i[3];
    for (int a = 0; a < 3; a++) {
        i[a] = (int64_t)floor(p[a] + 0.5);
        if (i[a] < 0 || i[a] >= v->grid.dims[a])
            return 0;
    }
    return v->depth[i[0] + (int64_t)v->grid.dims[0] * (i[1] + (int64_t)v->grid.dims[1] * i[2])];
}

/* The body's area (voxels) in the plane across the path at index k,
 * within `reach` voxels of the path: the limb's cross-section, sampled on a
 * half-voxel grid in the plane so that it does not depend on how the limb
 * lies in the lattice (a one-voxel slab's count swings by half along a
 * diagonal). */
#define SECTION_STEP 0.5
static double cross_section(const mf__autorig_volume *v, const limb_path *p, int k, double reach)
{
    int a = k > 1 ? k - 2 : 0, b = k + 2 < p->count ? k + 2 : p->count - 1;
    double t[3], u[3], w[3], e[3] = {0, 0, 0};
    mf_v3_sub(t, p->points[b], p->points[a]);
    if (mf_v3_normalize(t) == 0)
        return 0;
    int least = fabs(t[0]) <= fabs(t[1]) && fabs(t[0]) <= fabs(t[2]) ? 0 : fabs(t[1]) <= fabs(t[2]) ? 1 : 2;
    e[least] = 1;
    mf_v3_cross(u, t, e);
    mf_v3_normalize(u);
    mf_v3_cross(w, t, u);
    int n = (int)ceil(reach / SECTION_STEP), hits = 0;
    for (int i = -n; i <= n; i++)
        for (int j = -n; j <= n; j++) {
            double x = i * SECTION_STEP, y = j * SECTION_STEP, q[3];
            if (x * x + y * y > reach * reach)
                continue;
            for (int c = 0; c < 3; c++)
                q[c] = p->points[k][c] + x * u[c] + y * w[c];
            hits += depth_at(v, q) > 0;
        }
    return hits * SECTION_STEP * SECTION_STEP;
}

/* The wrist: where the hand's flat, wide section narrows to the forearm's
 * round one -- past the hand's widest section, the first section within
 * WRIST_SLACK of the narrowest one before the middle of the forearm (the
 * forearm tapers to the wrist, so the narrowest lies at or just above it).
 * Searched over the shares of the fingertip-to-shoulder path where a
 * palm and a wrist can be (a large hand, as CesiumMan's, reaches 0.3). */
#define WRIST_SLACK 0.1
static int find_wrist(const mf__autorig_volume *v, const limb_path *p, int shoulder)
{
    double radius = 0, area[PATH_SAMPLES];
    for (int k = 0; k <= shoulder / 2; k++)
        radius = fmax(radius, p->depth[k]);
    int lo = (int)lround(0.05 * shoulder), hi = (int)lround(0.45 * shoulder), palm = lo, narrowest = -1;
    if (hi <= lo)
        return (int)lround(WRIST_SHARE * shoulder);
    for (int k = lo; k <= hi; k++)
        area[k] = cross_section(v, p, k, 2.5 * radius + 1);
    for (int k = lo; k <= (int)lround(0.3 * shoulder); k++)
        if (area[k] > area[palm])
            palm = k;
    for (int k = palm; k <= hi; k++)
        if (narrowest < 0 || area[k] < area[narrowest])
            narrowest = k;
    for (int k = palm; k < narrowest; k++)
        if (area[k] <= (1 + WRIST_SLACK) * area[narrowest])
            return k;
    return narrowest;
}

/* Where an arm's path enters the torso: the first point past the arm's
 * first third where the body gets TORSO_DEPTHS times deeper than along the arm. */
#define TORSO_DEPTHS 1.5
static int torso_entry(const limb_path *p)
{
    double values[PATH_SAMPLES];
    int n = 0;
    for (int k = p->count / 10; k < 2 * p->count / 5; k++)
        values[n++] = p->depth[k];
    double arm = median_of(values, n);
    for (int k = 3 * p->count / 10; k < p->count; k++)
        if (p->depth[k] >= TORSO_DEPTHS * arm)
            return k;
    return p->count - 1;
}

/* The corner of the best two-chord fit of p's points [a, b], as an index of
 * p; -1 when it lies outside the middle of the span (no corner there) or
 * turns less than min_turn degrees. */
static int corner_between(const limb_path *p, int a, int b, double min_turn, double *out_turn)
{
    *out_turn = 0;
    if (b - a < 8)
        return -1;
    int at;
    fit_polyline(p, a, b, 2, 3, &at);
    double share = (double)(at - a) / (b - a);
    *out_turn = turn_degrees(p, a, at, b);
    return share >= 0.2 && share <= 0.8 && *out_turn >= min_turn ? at : -1;
}

/* The middle joint of a limb between its end (index a) and its root (b):
 * the bend, or where the proportions put it (share of the way from a) on a
 * limb too straight to show one; returns 1 for the second. */
static int place_middle(const limb_path *p, int a, int b, double share, double min_turn, double out[3],
                        double *out_turn)
{
    int at = corner_between(p, a, b, min_turn, out_turn);
    if (at >= 0) {
        mf_v3_copy(out, p->points[at]);
        return 0;
    }
    point_at_share(p, (a + share * (b - a)) / (p->count - 1), out);
    return 1;
}

/* The shoulder joint: on the upper arm's axis (the path from the elbow to
 * where it enters the torso, the last fifth left out, where the path already
 * bends in), UPPER_ARM_RATIO forearms from the elbow (the upper arm and
 * forearm of Drillis and Contini): the path of an arm by the chest enters
 * the torso at the armpit, below the joint, and the path of an arm held out
 * enters it at the joint. Kept between the axis point level with the entry
 * and, within SHOULDER_REACH arm radii beyond it, one arm's radius short of
 * where the axis leaves the body over the shoulder (the humerus' head lies
 * under the deltoid) or where it runs deep into the torso. */
#define UPPER_ARM_RATIO (0.186 / 0.146)
#define SHOULDER_REACH 2.0
static void find_shoulder(const mf__autorig_volume *v, const limb_path *p, const double elbow[3],
                          const double wrist[3], int entry, double out[3])
{
    int from = 0;
    double best = DBL_MAX;
    for (int k = 0; k <= entry; k++) {
        double d = mf_v3_distance(p->points[k], elbow);
        if (d < best) {
            best = d;
            from = k;
        }
    }
    int to = from + (int)lround(0.8 * (entry - from));
    double axis[3], radius = 0;
    mf_v3_sub(axis, p->points[to], elbow);
    if (to <= from || mf_v3_normalize(axis) == 0) {
        mf_v3_copy(out, p->points[entry]);
        return;
    }
    for (int k = from; k <= to; k++)
        radius += p->depth[k] / (to - from + 1);
    double rel[3], at[3];
    mf_v3_sub(rel, p->points[entry], elbow);
    double lo = mf_v3_dot(rel, axis), hi = lo + SHOULDER_REACH * radius;
    for (double t = lo; t < hi; t += 0.5) {
        mf_v3_scale(at, axis, t);
        mf_v3_add(at, elbow, at);
        double d = depth_at(v, at);
        if (d == 0 || d > 2 * radius) {
            hi = d == 0 ? fmax(lo, t - radius) : t;
            break;
        }
    }
    double t = fmin(fmax(UPPER_ARM_RATIO * mf_v3_distance(elbow, wrist), lo), hi);
    mf_v3_scale(at, axis, t);
    mf_v3_add(out, elbow, at);
}

static void place_arm(const mf__autorig_volume *v, const limb_path *p, limb_joints *out)
{
    int entry = torso_entry(p);
    memset(out, 0, sizeof *out);
    mf_v3_copy(out->tip, p->points[0]);
    int wrist = find_wrist(v, p, entry);
    mf_v3_copy(out->end, p->points[wrist]);
    out->middle_unsure = place_middle(p, wrist, entry, ELBOW_SHARE, MIN_ELBOW_TURN, out->middle, &out->bend);
    find_shoulder(v, p, out->middle, out->end, entry, out->root);
}

/* The hip's corner: the last of the best four-chord fit (foot, shin,
 * thigh, and the turn in towards the other leg). */
static int hip_corner(const limb_path *p)
{
    int c[3];
    fit_polyline(p, 0, p->count - 1, 4, 4, c);
    return c[2];
}

/* The index of the leg's path whose height along up is nearest `level`,
 * in its upper part (the thigh). */
static int index_at_level(const limb_path *p, const double up[3], double level)
{
    int best = p->count - 1;
    double best_d = DBL_MAX;
    for (int k = (int)lround(0.4 * (p->count - 1)); k < p->count; k++) {
        double d = fabs(mf_v3_dot(p->points[k], up) - level);
        if (d < best_d) {
            best_d = d;
            best = k;
        }
    }
    return best;
}

/* The ankle: where the foot turns into the shin, the best corner of the
 * leg's path up to index last; where the foot does not turn enough, at
 * ANKLE_SHARE of the path up to index hip (*out_unsure then set). */
static int find_ankle(const limb_path *p, int last, int hip, int *out_unsure)
{
    double turn;
    int ankle = corner_between(p, 0, last, MIN_ANKLE_TURN, &turn);
    *out_unsure = ankle < 0;
    return ankle >= 0 ? ankle : (int)lround(ANKLE_SHARE * hip);
}

/* The index in [from, to] of the path's point nearest to q (a joint placed
 * on or near the path). */
static int nearest_index(const limb_path *p, const double q[3], int from, int to)
{
    int at = from;
    for (int k = from + 1; k <= to; k++)
        if (mf_v3_distance(p->points[k], q) < mf_v3_distance(p->points[at], q))
            at = k;
    return at;
}

/* The thigh's axis at the hip: the point of the line from the knee through
 * the path's point THIGH_AXIS_SHARE of the way from the knee to the hip
 * (below where the path turns in towards the other leg) nearest to the
 * path's point at index hip. knee: the knee's position, on the path below
 * index hip. */
#define THIGH_AXIS_SHARE 0.6
static void thigh_axis_at(const limb_path *p, const double knee[3], int hip, double out[3])
{
    int at = nearest_index(p, knee, 0, hip);
    int top = at + (int)lround(THIGH_AXIS_SHARE * (hip - at));
    double axis[3], rel[3];
    mf_v3_sub(axis, p->points[top], knee);
    if (top <= at || mf_v3_normalize(axis) == 0) {
        mf_v3_copy(out, p->points[hip]);
        return;
    }
    mf_v3_sub(rel, p->points[hip], knee);
    mf_v3_scale(axis, axis, mf_v3_dot(rel, axis));
    mf_v3_add(out, knee, axis);
}

static void flatten(double out[3], const double v[3], const double u[3]);

/* The hips spread out to the thighs' axes: each leg's path turns in
 * towards the other's above the crotch (they meet in the middle of the
 * pelvis), so its point level with the hip lies inside of the joint by
 * about a thigh's radius. Only the spread across (perpendicular to up)
 * moves: along the thigh an axis tilted in a stride would turn an error
 * of the hips' height into one front to back. hips: the paths' indices. */
static void spread_hips(const limb_path legs[2], const int hips[2], const double up[3], limb_joints out[2])
{
    double across[3], d[3], axis[2][3];
    for (int i = 0; i < 2; i++)
        thigh_axis_at(&legs[i], out[i].middle, hips[i], axis[i]);
    mf_v3_sub(d, out[0].root, out[1].root);
    flatten(across, d, up);
    if (mf_v3_normalize(across) == 0)
        return;
    for (int i = 0; i < 2; i++) {
        mf_v3_sub(d, axis[i], out[i].root);
        mf_v3_scale(d, across, mf_v3_dot(d, across));
        mf_v3_add(out[i].root, out[i].root, d);
    }
}

/* The knee of a bent leg where the shin's and the thigh's axes meet: the
 * medial path rounds the bend off on its inner side, so its corner lies
 * inside the joint. The axes: chords over the shin and the thigh, a fifth of
 * each left out at the knee (the rounding) and the thigh's top left out
 * (where the path turns in towards the other leg); the middle of their
 * shortest connection, kept within the leg's radius of the corner. */
static void knee_between_axes(const limb_path *p, int ankle, int hip, double knee[3])
{
    int at = nearest_index(p, knee, ankle, hip);
    int below = (at - ankle) / 5, above = (hip - at) / 5;
    if (below < 1 || above < 1)
        return;
    const double *s0 = p->points[ankle + below], *s1 = p->points[at - below];
    const double *t0 = p->points[at + above], *t1 = p->points[at + (int)lround(THIGH_AXIS_SHARE * (hip - at))];
    double u[3], w[3], r[3];
    mf_v3_sub(u, s1, s0);
    mf_v3_sub(w, t1, t0);
    mf_v3_sub(r, s0, t0);
    double a = mf_v3_dot(u, u), b = mf_v3_dot(u, w), c = mf_v3_dot(w, w), d = mf_v3_dot(u, r), e = mf_v3_dot(w, r);
    double den = a * c - b * b;
    if (!(den > 1e-6 * a * c))
        return;
    double sc = (b * e - c * d) / den, tc = (a * e - b * d) / den, ps[3], pt[3], mid[3];
    mf_v3_scale(ps, u, sc);
    mf_v3_add(ps, ps, s0);
    mf_v3_scale(pt, w, tc);
    mf_v3_add(pt, pt, t0);
    mf_v3_lerp(mid, ps, pt, 0.5);
    if (mf_v3_distance(mid, knee) <= p->depth[at])
        mf_v3_copy(knee, mid);
}

/* A leg, with its hip at index hip of the path. */
static void place_leg(const limb_path *p, int hip, limb_joints *out)
{
    memset(out, 0, sizeof *out);
    mf_v3_copy(out->tip, p->points[0]);
    int ankle = find_ankle(p, (int)lround(0.5 * hip), hip, &out->end_unsure);
    mf_v3_copy(out->end, p->points[ankle]);
    mf_v3_copy(out->root, p->points[hip]);
    out->middle_unsure = place_middle(p, ankle, hip, KNEE_SHARE, MIN_KNEE_TURN, out->middle, &out->bend);
    if (!out->middle_unsure)
        knee_between_axes(p, ankle, hip, out->middle);
}

/* The point of a path (from its tip down) at a height along up: the first
 * crossing, interpolated; the last point when it never gets that low. */
static void point_at_height(const limb_path *p, const double up[3], double height, double out[3])
{
    for (int k = 1; k < p->count; k++) {
        double h0 = mf_v3_dot(p->points[k - 1], up), h1 = mf_v3_dot(p->points[k], up);
        if ((h0 - height) * (h1 - height) <= 0 && h0 != h1) {
            mf_v3_lerp(out, p->points[k - 1], p->points[k], (height - h0) / (h1 - h0));
            return;
        }
    }
    mf_v3_copy(out, p->points[p->count - 1]);
}

static int inside_all_along(const mf__autorig_volume *v, const double a[3], const double b[3])
{
    double length = mf_v3_distance(a, b);
    int steps = (int)ceil(2 * length) + 1;
    for (int i = 0; i <= steps; i++) {
        double q[3];
        mf_v3_lerp(q, a, b, (double)i / steps);
        if (depth_at(v, q) == 0)
            return 0;
    }
    return 1;
}

/* The crotch: going up from the feet, the first height at which the line
 * across from one leg's path to the other's runs inside the body all along
 * after it has not; NAN when the legs never stand apart (legs together, a
 * dress). */
static double crotch_level(const mf__autorig_volume *v, const limb_path legs[2], const double up[3])
{
    double lo = -DBL_MAX, hi = DBL_MAX;
    for (int i = 0; i < 2; i++) {
        double a = DBL_MAX, b = -DBL_MAX;
        for (int k = 0; k < legs[i].count; k++) {
            double h = mf_v3_dot(legs[i].points[k], up);
            a = fmin(a, h);
            b = fmax(b, h);
        }
        lo = fmax(lo, a);
        hi = fmin(hi, b);
    }
    int apart = 0;
    for (double h = lo; h <= hi; h += 0.5) {
        double a[3], b[3];
        point_at_height(&legs[0], up, h, a);
        point_at_height(&legs[1], up, h, b);
        if (!inside_all_along(v, a, b))
            apart = 1;
        else if (apart)
            return h;
    }
    return NAN;
}

/* A long skirt or coat: the leg's path runs up into a section SKIRT_DEPTHS
 * times deeper than the leg (one wide blob around both legs, where the two
 * cannot be told apart; the bare legs, a crouch, a step or a coat over the
 * hips stay below 3 in the measured cases, a dress from the hips to below
 * the knees reaches 5 to 6). Returns the hem: the first point past the foot
 * where the body gets TORSO_DEPTHS times deeper than the leg; -1 when the
 * path never gets SKIRT_DEPTHS times deeper. */
#define SKIRT_DEPTHS 3.5
static int skirt_hem(const limb_path *p)
{
    double leg = limb_radius(p);
    int hem = -1;
    if (!(leg > 0))
        return -1;
    for (int k = p->count / 10; k < p->count; k++) {
        if (hem < 0 && p->depth[k] >= TORSO_DEPTHS * leg)
            hem = k;
        if (p->depth[k] >= SKIRT_DEPTHS * leg)
            return hem;
    }
    return -1;
}

/* Heights of the knee and the hip above the sole, and the ankle's, as
 * shares of the stature (Drillis and Contini: 0.285 H, 0.53 H, 0.039 H). */
#define KNEE_HEIGHT_SHARE 0.285
#define HIP_HEIGHT_SHARE 0.53
#define ANKLE_HEIGHT_SHARE 0.039
/* A leg hidden in a skirt above index hem of its path, its ankle at index
 * ankle: the knee on the shin's axis (the ankle through the hem) carried on
 * upwards to the shin's length, the hip a thigh's length above the knee
 * along up (the thigh as long as the shin), the lengths from the stature
 * (voxels along up). The knee is marked unsure. */
static void place_leg_in_skirt(const limb_path *p, int ankle, int unsure, int hem, const double up[3],
                               double stature, limb_joints *out)
{
    double axis[3], step[3];
    memset(out, 0, sizeof *out);
    mf_v3_copy(out->tip, p->points[0]);
    mf_v3_copy(out->end, p->points[ankle]);
    out->end_unsure = unsure;
    mf_v3_sub(axis, p->points[hem], p->points[ankle]);
    if (hem <= ankle || mf_v3_normalize(axis) == 0 || mf_v3_dot(axis, up) <= 0)
        mf_v3_copy(axis, up);
    mf_v3_scale(step, axis, (KNEE_HEIGHT_SHARE - ANKLE_HEIGHT_SHARE) * stature);
    mf_v3_add(out->middle, out->end, step);
    mf_v3_scale(step, up, (HIP_HEIGHT_SHARE - KNEE_HEIGHT_SHARE) * stature);
    mf_v3_add(out->root, out->middle, step);
    out->middle_unsure = 1;
}

/* Both legs in a skirt (the legs cannot be told apart above the hems), as
 * a standing body's: the ankles where the visible feet turn into the shins,
 * up for the thighs along the line from the middle of the ankles to the
 * head's top (head; the body's up runs from the toes, which tilts it back
 * by the feet's length over the stature, 4 to 7 degrees, and a thigh's
 * length would carry that into the hips), the stature the head's height
 * above the soles along it. */
static void place_legs_in_skirt(const limb_path legs[2], const int hems[2], const double head[3],
                                limb_joints out[2])
{
    double ankles[3] = {0, 0, 0}, axis[3], soles = DBL_MAX;
    int ankle[2], unsure[2];
    for (int i = 0; i < 2; i++) {
        ankle[i] = find_ankle(&legs[i], hems[i], hems[i], &unsure[i]);
        mf_v3_lerp(ankles, ankles, legs[i].points[ankle[i]], i ? 0.5 : 1.0);
    }
    mf_v3_sub(axis, head, ankles);
    if (mf_v3_normalize(axis) == 0)
        mf_v3_sub(axis, legs[0].points[hems[0]], legs[0].points[ankle[0]]);
    for (int i = 0; i < 2; i++)
        for (int k = 0; k < legs[i].count; k++)
            soles = fmin(soles, mf_v3_dot(legs[i].points[k], axis));
    for (int i = 0; i < 2; i++)
        place_leg_in_skirt(&legs[i], ankle[i], unsure[i], hems[i], axis, mf_v3_dot(head, axis) - soles, &out[i]);
}

/* Both legs: the hips level with each other (the pelvis is one rigid
 * piece), HIP_OVER_CROTCH thigh radii above the crotch (on the synthetic
 * bodies; CesiumMan's hips sit at its crotch), but not above where the two
 * legs' paths run together; at the mean height of the two legs' hip
 * corners where the legs never stand apart or part far below the corners
 * (MAX_CROTCH_DROP of the leg); spread across to the thighs' axes. Legs in
 * a skirt or a long coat by the visible shins and the body's proportions. */
#define HIP_OVER_CROTCH 0.8
#define MAX_CROTCH_DROP 0.25
/* The distance across between the legs' paths at a height along up. */
static double legs_apart(const limb_path legs[2], const double up[3], double level)
{
    return mf_v3_distance(legs[0].points[index_at_level(&legs[0], up, level)],
                          legs[1].points[index_at_level(&legs[1], up, level)]);
}

/* The hips' height along up (see place_legs). */
static double hip_level(const mf__autorig_volume *v, const limb_path legs[2], const double up[3])
{
    double corners = 0, crotch = crotch_level(v, legs, up);
    for (int i = 0; i < 2; i++)
        corners += 0.5 * mf_v3_dot(legs[i].points[hip_corner(&legs[i])], up);
    if (!isfinite(crotch) || crotch <= corners - MAX_CROTCH_DROP * 0.5 * (legs[0].length + legs[1].length))
        return corners;
    double a[3], b[3];
    point_at_height(&legs[0], up, crotch, a);
    point_at_height(&legs[1], up, crotch, b);
    double radius = 0.5 * (depth_at(v, a) + depth_at(v, b)), level = crotch + HIP_OVER_CROTCH * radius;
    /* Not above where the two legs' paths run together (there a path's
     * point no longer lies on its own leg): down to the last height at which
     * they still stand a thigh's radius apart, but not below the corners. */
    if (legs_apart(legs, up, level) >= radius)
        return level;
    while (level > corners && legs_apart(legs, up, level) < radius)
        level -= 0.5;
    return fmax(level, corners);
}

static void place_legs(const mf__autorig_volume *v, const limb_path legs[2], const double up[3],
                       const double head[3], limb_joints out[2])
{
    int hems[2] = {skirt_hem(&legs[0]), skirt_hem(&legs[1])};
    if (hems[0] >= 0 && hems[1] >= 0) {
        place_legs_in_skirt(legs, hems, head, out);
        return;
    }
    double level = hip_level(v, legs, up);
    int hips[2];
    for (int i = 0; i < 2; i++) {
        hips[i] = index_at_level(&legs[i], up, level);
        place_leg(&legs[i], hips[i], &out[i]);
    }
    spread_hips(legs, hips, up, out);
}


/* -------------------------------------------------------------- the front */

/* Component of v perpendicular to unit u. */
static void flatten(double out[3], const double v[3], const double u[3])
{
    double along[3];
    mf_v3_scale(along, u, mf_v3_dot(v, u));
    mf_v3_sub(out, v, along);
}

/* How far a limb's middle joint stands off the line from its root to its
 * end, along direction d (voxels). */
static double bend_towards(const limb_joints *l, const double d[3])
{
    double mid[3], off[3];
    mf_v3_lerp(mid, l->root, l->end, 0.5);
    mf_v3_sub(off, l->middle, mid);
    return mf_v3_dot(off, d);
}

typedef struct facing_vote {
    double value[4]; /* per cue (mf_facing_cue index): > 0 for the trial front, < 0 against */
    double weight[4];
} facing_vote;

/* The cues for "the subject faces `front`", each as a signed length in
 * voxels: the feet point forward, the knees bend forward, the elbows back. */
static void vote_facing(const limb_joints legs[2], const limb_joints arms[2], const double up[3],
                        const double front[3], double radius, facing_vote *out)
{
    memset(out, 0, sizeof *out);
    double feet = 0, knees = 0, elbows = 0;
    for (int i = 0; i < 2; i++) {
        double toe[3], flat[3];
        mf_v3_sub(toe, legs[i].tip, legs[i].end);
        flatten(flat, toe, up);
        feet += mf_v3_dot(flat, front);
        knees += bend_towards(&legs[i], front);
        elbows -= bend_towards(&arms[i], front);
    }
    /* A cue counts when it stands out of the voxel noise: a body radius for
     * the feet, a third of one for the bends. */
    out->value[0] = feet;
    out->weight[0] = fabs(feet) > radius ? 1 : 0;
    out->value[1] = knees;
    out->weight[1] = fabs(knees) > radius / 3 ? 1 : 0;
    out->value[2] = elbows;
    out->weight[2] = fabs(elbows) > radius / 3 ? 1 : 0;
}

static const mf_facing_cue vote_cues[3] = {MF_FACING_CUE_FEET, MF_FACING_CUE_KNEES, MF_FACING_CUE_ELBOWS};

/* Decides the sign of the trial front: +1 or -1, with the cue and whether
 * another cue disagreed. */
static int decide_facing(const facing_vote *v, mf_facing_cue *out_cue, int *out_disagree)
{
    int sign = 0;
    *out_cue = MF_FACING_CUE_NONE;
    *out_disagree = 0;
    for (int c = 0; c < 3; c++) {
        if (!v->weight[c])
            continue;
        int s = v->value[c] > 0 ? 1 : -1;
        if (!sign) {
            sign = s;
            *out_cue = vote_cues[c];
        } else if (s != sign) {
            *out_disagree = 1;
        }
    }
    return sign ? sign : 1;
}

/* ---------------------------------------------------------------- results */


static void voxel_world(const mf__autorig_volume *v, uint32_t index, double out[3])
{
    double p[3];
    mf__autorig_voxel_point(v, index, p);
    to_world(v, p, out);
}

/* The neck's base: on the head's medial path, below the skull (the deepest
 * point of the path's upper half above the shoulders) and above the
 * shoulders, the narrowest cross-section is the neck; going down from it,
 * the base is where the section has grown NECK_GROWTH times (the torso's
 * top; the neck itself narrows only slightly). The cross-section reaches
 * NECK_REACH times the neck's depth. Where no such growth is found, the
 * base is NECK_SHARE of the head's height above the shoulders. Returns 1
 * when there is a skull: SKULL_DEPTHS times deeper than the neck below it
 * (a body cut at the neck has none: its path only gets deeper downwards). */
#define NECK_GROWTH 3.0
#define NECK_REACH 3.0
#define SKULL_DEPTHS 1.3
static int place_neck(const mf__autorig_volume *v, const limb_path *p, const double up[3], double shoulders,
                      double top, double out[3])
{
    int skull = -1, low = -1, narrowest = -1;
    for (int k = 0; k < p->count && mf_v3_dot(p->points[k], up) > shoulders; k++) {
        low = k;
        if (mf_v3_dot(p->points[k], up) > 0.5 * (shoulders + top) && (skull < 0 || p->depth[k] > p->depth[skull]))
            skull = k;
    }
    double neck_depth = DBL_MAX, area[PATH_SAMPLES];
    for (int k = skull + 1; skull >= 0 && k <= low; k++)
        neck_depth = fmin(neck_depth, p->depth[k]);
    for (int k = skull + 1; neck_depth < DBL_MAX && k <= low; k++) {
        area[k] = cross_section(v, p, k, NECK_REACH * neck_depth + 1);
        if (narrowest < 0 || area[k] < area[narrowest])
            narrowest = k;
    }
    int skull_found = narrowest >= 0 && p->depth[skull] >= SKULL_DEPTHS * neck_depth;
    for (int k = narrowest + 1; narrowest >= 0 && area[narrowest] > 0 && k <= low; k++)
        if (area[k] >= NECK_GROWTH * area[narrowest]) {
            double want = NECK_GROWTH * area[narrowest], t = (want - area[k - 1]) / (area[k] - area[k - 1]);
            mf_v3_lerp(out, p->points[k - 1], p->points[k], t);
            return skull_found;
        }
    point_at_height(p, up, shoulders + NECK_SHARE * (top - shoulders), out);
    return skull_found;
}

/* The body's extent along up (mesh units). */
static double extent_along(const mf__autorig_volume *v, const double up[3])
{
    double lo = DBL_MAX, hi = -DBL_MAX;
    for (size_t i = 0; i < v->count; i++) {
        double p[3];
        mf__autorig_voxel_point(v, v->voxels[i], p);
        double h = mf_v3_dot(p, up);
        lo = fmin(lo, h);
        hi = fmax(hi, h);
    }
    return (hi - lo + 1) * v->grid.voxel_size;
}

typedef struct body_joints {
    limb_joints legs[2], arms[2];      /* in extremity order until the sides are known */
    double neck[3], head_top[3], pelvis[3];
    double up[3], front[3];
    double radius;                     /* the legs' radius, voxels */
    int headless;
} body_joints;

/* Whether body voxel q (voxel coordinates) belongs to the head: above the
 * neck's level and within 1.5 head heights of the neck. */
static int in_head(const double q[3], const double neck[3], const double up[3], double top)
{
    double level = mf_v3_dot(neck, up);
    return mf_v3_dot(q, up) > level && mf_v3_distance(q, neck) <= 1.5 * (top - level);
}

/* The head's top: on the head's own axis (from the neck through the
 * centroid of the head's voxels), HEAD_TOP_SHARE of the way from the neck
 * to the head's far end along it, so it stays central in a tilted or a
 * large head. */
static void place_head_top(const mf__autorig_volume *v, const double neck[3], const double up[3], double top,
                           double out[3])
{
    double sum[3] = {0, 0, 0};
    size_t n = 0;
    for (size_t i = 0; i < v->count; i++) {
        double q[3];
        mf__autorig_voxel_point(v, v->voxels[i], q);
        if (!in_head(q, neck, up, top))
            continue;
        mf_v3_add(sum, sum, q);
        n++;
    }
    double axis[3];
    if (n == 0) {
        mf_v3_scale(axis, up, top - mf_v3_dot(neck, up));
        mf_v3_add(out, neck, axis);
        return;
    }
    mf_v3_scale(sum, sum, 1.0 / n);
    mf_v3_sub(axis, sum, neck);
    if (mf_v3_normalize(axis) == 0)
        mf_v3_copy(axis, up);
    double reach = 0;
    for (size_t i = 0; i < v->count; i++) {
        double q[3], rel[3];
        mf__autorig_voxel_point(v, v->voxels[i], q);
        if (!in_head(q, neck, up, top))
            continue;
        mf_v3_sub(rel, q, neck);
        reach = fmax(reach, mf_v3_dot(rel, axis));
    }
    mf_v3_scale(axis, axis, HEAD_TOP_SHARE * reach);
    mf_v3_add(out, neck, axis);
}

/* The limbs along their paths, then the neck, head top and pelvis. A limb
 * whose extremity is not known (label -1: a hand on the thigh, feet
 * together) comes from given (not NULL then): a hand's arm alone, both legs
 * for either foot, the neck and head top for the head. */
static mf_status trace_limbs(rig_state *st, body_joints *b, const body_joints *given, mf_error *err)
{
    limb_path *path = malloc(3 * sizeof *path), *legs = path + 1;
    if (!path)
        return mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory");
    int have_feet = st->feet[0] >= 0 && st->feet[1] >= 0, have_hands = st->hands[0] >= 0 && st->hands[1] >= 0;
    assert(given || (have_feet && have_hands && st->head >= 0));
    uint32_t legs_meet = have_feet ? meeting_voxel(st, st->ext[st->feet[0]].voxel, st->ext[st->feet[1]].voxel) : 0;
    uint32_t arms_meet =
        have_hands ? meeting_voxel(st, st->ext[st->hands[0]].voxel, st->ext[st->hands[1]].voxel) : st->root;
    mf_status s = MF_OK;
    for (int i = 0; i < 2 && s == MF_OK; i++) {
        if (have_feet)
            s = trace_path(st, st->ext[st->feet[i]].voxel, legs_meet, &legs[i], err);
        if (st->hands[i] < 0) {
            b->arms[i] = given->arms[i];
            continue;
        }
        if (s == MF_OK)
            s = trace_path(st, st->ext[st->hands[i]].voxel, arms_meet, path, err);
        if (s == MF_OK)
            place_arm(st->v, path, &b->arms[i]);
    }
    if (s == MF_OK && st->head >= 0)
        s = trace_path(st, st->ext[st->head].voxel, st->root, path, err);
    if (s != MF_OK) {
        free(path);
        return s;
    }
    if (have_feet) {
        /* The head's extremity, or the fit's head top without one. */
        place_legs(st->v, legs, b->up, st->head >= 0 ? path->points[0] : given->head_top, b->legs);
        b->radius = 0.5 * (st->ext[st->feet[0]].radius + st->ext[st->feet[1]].radius);
    } else {
        memcpy(b->legs, given->legs, sizeof b->legs);
        b->radius = given->radius;
    }
    double hips[3];
    mf_v3_lerp(hips, b->legs[0].root, b->legs[1].root, 0.5);
    if (st->head < 0) {
        mf_v3_copy(b->neck, given->neck);
        mf_v3_copy(b->head_top, given->head_top);
        mf_v3_lerp(b->pelvis, hips, b->neck, PELVIS_SHARE);
        free(path);
        return MF_OK;
    }
    /* The neck and the head: along the head's path, by height. */
    double top = mf_v3_dot(path->points[0], b->up);
    double shoulders = 0.5 * (mf_v3_dot(b->arms[0].root, b->up) + mf_v3_dot(b->arms[1].root, b->up));
    int skull = place_neck(st->v, path, b->up, shoulders, top, b->neck);
    /* A head rises 0.6 to 2 trunks above the shoulders (the synthetic body
     * 0.59-0.78, 0.36 in a dress, whose hips sit low, CesiumMan's large one
     * 1.0-1.9); a body cut at the neck, 0.1-0.44 (pjump-72, its arms raised
     * in the jump), and it has no skull. */
    double trunk = shoulders - mf_v3_dot(hips, b->up);
    b->headless = trunk > 0 && top - shoulders < HEADLESS_SHARE * trunk && !skull;
    if (b->headless)
        point_at_share(path, 1.0 / (path->count - 1), b->head_top); /* the neck's end */
    else
        place_head_top(st->v, b->neck, b->up, top, b->head_top);
    mf_v3_lerp(b->pelvis, hips, b->neck, PELVIS_SHARE);
    free(path);
    return MF_OK;
}

static void find_up(const rig_state *st, const mf_autorig_options *o, body_joints *b)
{
    if (o->up != MF_AXIS_AUTO) {
        mf_axis_vector(o->up, b->up);
        return;
    }
    double head[3], a[3], c[3], feet[3];
    mf__autorig_voxel_point(st->v, st->ext[st->head].voxel, head);
    mf__autorig_voxel_point(st->v, st->ext[st->feet[0]].voxel, a);
    mf__autorig_voxel_point(st->v, st->ext[st->feet[1]].voxel, c);
    mf_v3_lerp(feet, a, c, 0.5);
    mf_v3_sub(b->up, head, feet);
    mf_v3_normalize(b->up);
}

/* The front, and with it which leg and arm is the left: returns +1 when
 * legs[0] and arms[0] as traced are the subject's left. */
static int find_front(const mf_autorig_options *o, body_joints *b, mf_autorig_result *out)
{
    double across[3], lateral[3], trial[3];
    mf_v3_sub(across, b->legs[0].root, b->legs[1].root);
    flatten(lateral, across, b->up);
    if (mf_v3_normalize(lateral) == 0)
        mf_v3_set(lateral, b->up[1], b->up[2], b->up[0]);
    /* If legs[0] is the left, the front is left x up (so that up x front = left). */
    mf_v3_cross(trial, lateral, b->up);
    mf_v3_normalize(trial);
    int sign;
    if (o->facing != MF_AXIS_AUTO) {
        double given[3];
        mf_axis_vector(o->facing, given);
        sign = mf_v3_dot(given, trial) >= 0 ? 1 : -1;
        out->facing_cue = MF_FACING_CUE_GIVEN;
    } else {
        facing_vote vote;
        vote_facing(b->legs, b->arms, b->up, trial, b->radius, &vote);
        sign = decide_facing(&vote, &out->facing_cue, &out->cues_disagree);
    }
    mf_v3_scale(b->front, trial, sign);
    return sign;
}

static void write_limb(const mf__autorig_volume *v, const limb_joints *l, int root_joint, int middle_joint, int end,
                       mf_autorig_result *out)
{
    to_world(v, l->root, out->rig.joints[root_joint]);
    to_world(v, l->middle, out->rig.joints[middle_joint]);
    to_world(v, l->end, out->rig.ends[end]);
    out->joint_unsure[middle_joint] = (uint8_t)l->middle_unsure;
    out->end_unsure[end] = (uint8_t)l->end_unsure;
}

static void write_result(const rig_state *st, const body_joints *b, int left_first, mf_autorig_result *out)
{
    const mf__autorig_volume *v = st->v;
    int l = left_first > 0 ? 0 : 1, r = 1 - l;
    write_limb(v, &b->legs[l], MF_JOINT_LEFT_HIP, MF_JOINT_LEFT_KNEE, MF_END_LEFT_FOOT, out);
    write_limb(v, &b->legs[r], MF_JOINT_RIGHT_HIP, MF_JOINT_RIGHT_KNEE, MF_END_RIGHT_FOOT, out);
    /* The arms' sides: the arm whose shoulder and elbow lie on the left of
     * the body (the elbow too: a shoulder can lie near the body's middle). */
    double left[3], across[3];
    mf_v3_cross(left, b->up, b->front);
    mf_v3_sub(across, b->arms[0].root, b->arms[1].root);
    mf_v3_add(across, across, b->arms[0].middle);
    mf_v3_sub(across, across, b->arms[1].middle);
    int al = mf_v3_dot(across, left) >= 0 ? 0 : 1, ar = 1 - al;
    write_limb(v, &b->arms[al], MF_JOINT_LEFT_SHOULDER, MF_JOINT_LEFT_ELBOW, MF_END_LEFT_HAND, out);
    write_limb(v, &b->arms[ar], MF_JOINT_RIGHT_SHOULDER, MF_JOINT_RIGHT_ELBOW, MF_END_RIGHT_HAND, out);
    to_world(v, b->pelvis, out->rig.joints[MF_JOINT_TORSO_CENTER]);
    to_world(v, b->neck, out->rig.joints[MF_JOINT_NECK]);
    to_world(v, b->head_top, out->rig.ends[MF_END_HEAD_TOP]);
    memset(out->rig.has_end, 1, sizeof out->rig.has_end);
    mf_v3_copy(out->up, b->up);
    mf_v3_copy(out->facing, b->front);
    out->height = extent_along(v, b->up);
    out->headless = b->headless;
    out->end_unsure[MF_END_HEAD_TOP] = (uint8_t)b->headless;
}

static mf_status no_person(const rig_state *st, mf_error *err)
{
    return mf__error_set(err, MF_ERROR_INVALID,
                         "no person found: %d extremit%s (a person has 5: the head, the hands and the feet)",
                         st->count, st->count == 1 ? "y" : "ies");
}


/* The body's geodesic centre: the middle of its longest path (from the
 * farthest voxel from the deepest one, to the farthest from that), so
 * that a large head or a thick coat does not pull the centre into itself. */
static mf_status find_centre(rig_state *st, mf_error *err)
{
    const mf__autorig_volume *v = st->v;
    size_t n = mf_grid_voxel_count(&v->grid);
    float *from_a = distances_new(v), *from_b = distances_new(v);
    mf_status s = MF_OK;
    if (!from_a || !from_b) {
        s = mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory");
        goto cleanup;
    }
    s = mf__autorig_paths(v, deepest_voxel(v), 0, st->plain, NULL, err);
    if (s != MF_OK)
        goto cleanup;
    uint32_t a = farthest_voxel(v, st->plain);
    s = mf__autorig_paths(v, a, 0, from_a, NULL, err);
    if (s != MF_OK)
        goto cleanup;
    uint32_t b = farthest_voxel(v, from_a);
    s = mf__autorig_paths(v, b, 0, from_b, NULL, err);
    if (s != MF_OK)
        goto cleanup;
    uint32_t best = v->voxels[0];
    for (size_t i = 0; i < v->count; i++) {
        uint32_t q = v->voxels[i];
        if (fmaxf(from_a[q], from_b[q]) < fmaxf(from_a[best], from_b[best]))
            best = q;
    }
    st->root = best;
    for (size_t i = 0; i < n; i++)
        st->plain[i] = FLT_MAX;
    s = mf__autorig_paths(v, st->root, 0, st->plain, NULL, err);
cleanup:
    free(from_a);
    free(from_b);
    return s;
}

/* A limb sticks out of the body: its reach beyond the centre's depth is
 * many times its own thickness (a person's arms 15, legs 10, head 6, a
 * neck stump 5; a cube's corners 2.5, a sphere's bumps 1). */
#define MIN_ELONGATION 4.0

static mf_status check_limbs(const rig_state *st, mf_error *err)
{
    double centre = st->v->depth[st->root];
    const int chosen[5] = {st->head, st->hands[0], st->hands[1], st->feet[0], st->feet[1]};
    for (int k = 0; k < 5; k++) {
        int i = chosen[k];
        const extremity *e = &st->ext[i];
        double elongation = (e->reach - centre) / fmax(e->radius, 1.0);
        if (elongation < MIN_ELONGATION)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "no person found: %d extremities, but extremity %d reaches only %.1f times its "
                                 "thickness out of the body (a person's limbs reach 5 to 15 times theirs): "
                                 "a shape far from a human",
                                 st->count, i + 1, elongation);
    }
    return MF_OK;
}

/* Steps 1 to 5 from the shape: the extremities, which is which, the limbs'
 * paths and the joints on them (voxel coordinates, sides not yet known). */
static mf_status find_by_shape(rig_state *st, const mf_autorig_options *o, mf_autorig_result *out, body_joints *b,
                               mf_error *err)
{
    const mf__autorig_volume *v = st->v;
    mf_status s = find_centre(st, err);
    if (s == MF_OK)
        s = find_extremities(st, err);
    if (s != MF_OK)
        return s;
    out->extremity_count = st->count;
    for (int i = 0; i < st->count; i++)
        voxel_world(v, st->ext[i].voxel, out->extremities[i]);
    /* The medial tree and the limbs' thickness, also for the template fit
     * when the shape alone finds no person. */
    s = mf__autorig_paths(v, st->root, 1, st->centred, st->parent, err);
    if (s != MF_OK)
        return s;
    limb_path *path = malloc(sizeof *path);
    if (!path)
        return mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory");
    for (int i = 0; i < st->count && s == MF_OK; i++) {
        s = trace_path(st, st->ext[i].voxel, st->root, path, err);
        st->ext[i].radius = limb_radius(path);
    }
    free(path);
    st->medial = s == MF_OK;
    if (s != MF_OK)
        return s;
    if (st->count < 5)
        return no_person(st, err);
    if (!assign_by_tree(st))
        assign_extremities(st);
    s = check_limbs(st, err);
    if (s != MF_OK)
        return s;
    memset(b, 0, sizeof *b);
    find_up(st, o, b);
    return trace_limbs(st, b, NULL, err);
}

/* ------------------------------------------------------- the template fit */

/* A fit explains the body when the template's surface leaves at most this
 * share of the body's surface unexplained, at this cost per voxel of the
 * fit's grid (synthetic bodies upright 0.005 to 0.08 and 1.0 to 1.4;
 * upside down 0.14 to 0.49, 2.9 to 5.6; CesiumMan, whose head is a fifth of
 * its height, 0.12 to 0.23 and 2.5 to 3.5). A fit from the shape's own rig
 * confirms it only when it explains the body closely; the standard
 * template may leave more unexplained (basketball-10: a ball, 0.1 and 2.1). */
#define CONFIRM_MAX_UNEXPLAINED 0.1
#define CONFIRM_MAX_COST 1.8
#define FIT_MAX_UNEXPLAINED 0.15
#define FIT_MAX_COST 2.5
/* And when the template, as thick as the body, is a person's build: its
 * radii 0.6 to 1.6 times a standard person's (synthetic bodies 0.95,
 * a coat 1.1; a ball 2.6). */
#define FIT_MIN_THICKNESS 0.6
#define FIT_MAX_THICKNESS 1.6
/* A fitted limb is sound when both its segments cost at most this per voxel
 * (found 0.7 to 1.6; limbs the search missed 1.9 to 10). */
#define FIT_SOUND_COST 1.8
/* The shape's point and the fit's agree within this share of the height. */
#define FIT_AGREE_SHARE 0.08
/* An extremity is the fit's hand, foot or head top when it lies within this
 * share of the height of the fit's fingers, toes or head top. */
#define FIT_MATCH_SHARE 0.08

static int fit_explains(const mf__autorig_fit *f, double max_unexplained, double max_cost)
{
    return f->unexplained <= max_unexplained && f->cost <= max_cost && f->thickness >= FIT_MIN_THICKNESS &&
           f->thickness <= FIT_MAX_THICKNESS;
}

/* A fitted limb in voxels: root, middle and end from the rig, and the tip
 * where a person's fingertip or toe lies: a hand length (0.108 of the
 * height) beyond the wrist along the forearm, a foot's reach (0.11) ahead
 * of the ankle along the fit's front (Drillis and Contini). */
#define HAND_LENGTH_SHARE 0.108
#define FOOT_REACH_SHARE 0.11
static void fitted_limb(const mf__autorig_volume *v, const mf__autorig_fit *f, int root_joint, int end, int foot,
                        double height, limb_joints *out)
{
    memset(out, 0, sizeof *out);
    mf_grid_world_to_voxel(&v->grid, f->rig.joints[root_joint], out->root);
    mf_grid_world_to_voxel(&v->grid, f->rig.joints[root_joint + 1], out->middle);
    mf_grid_world_to_voxel(&v->grid, f->rig.ends[end], out->end);
    double ahead[3];
    if (foot) {
        mf_v3_copy(ahead, f->front);
    } else {
        mf_v3_sub(ahead, out->end, out->middle);
        mf_v3_normalize(ahead);
    }
    double reach = (foot ? FOOT_REACH_SHARE : HAND_LENGTH_SHARE) * height;
    for (int a = 0; a < 3; a++)
        out->tip[a] = out->end[a] + reach * ahead[a];
    /* Its lengths are the template's, not the body's. */
    out->middle_unsure = out->end_unsure = 1;
}

static int limb_sound(const mf__autorig_fit *f, int upper_segment)
{
    return f->segment_cost[upper_segment] <= FIT_SOUND_COST && f->segment_cost[upper_segment + 1] <= FIT_SOUND_COST;
}

/* The body as the fit found it: the template's left limbs first. */
static void body_from_fit(const mf__autorig_volume *v, const mf__autorig_fit *f, body_joints *b)
{
    memset(b, 0, sizeof *b);
    mf_grid_world_to_voxel(&v->grid, f->rig.joints[MF_JOINT_NECK], b->neck);
    mf_grid_world_to_voxel(&v->grid, f->rig.joints[MF_JOINT_TORSO_CENTER], b->pelvis);
    mf_grid_world_to_voxel(&v->grid, f->rig.ends[MF_END_HEAD_TOP], b->head_top);
    double feet[3], a[3], c[3];
    mf_grid_world_to_voxel(&v->grid, f->rig.ends[MF_END_LEFT_FOOT], a);
    mf_grid_world_to_voxel(&v->grid, f->rig.ends[MF_END_RIGHT_FOOT], c);
    mf_v3_lerp(feet, a, c, 0.5);
    mf_v3_sub(b->up, b->head_top, feet);
    double height = mf_v3_normalize(b->up);
    fitted_limb(v, f, MF_JOINT_LEFT_HIP, MF_END_LEFT_FOOT, 1, height, &b->legs[0]);
    fitted_limb(v, f, MF_JOINT_RIGHT_HIP, MF_END_RIGHT_FOOT, 1, height, &b->legs[1]);
    fitted_limb(v, f, MF_JOINT_LEFT_SHOULDER, MF_END_LEFT_HAND, 0, height, &b->arms[0]);
    fitted_limb(v, f, MF_JOINT_RIGHT_SHOULDER, MF_END_RIGHT_HAND, 0, height, &b->arms[1]);
    b->radius = 0.04 * height;
}

/* Whether the shape's pair of limbs (in either order) ends where the fit's
 * does; swapped: the shape's [0] is the fit's [1]. */
static int pair_matches(const limb_joints shape[2], const limb_joints fit[2], double tolerance, int *swapped)
{
    double straight = mf_v3_distance(shape[0].end, fit[0].end) + mf_v3_distance(shape[1].end, fit[1].end);
    double crossed = mf_v3_distance(shape[0].end, fit[1].end) + mf_v3_distance(shape[1].end, fit[0].end);
    *swapped = crossed < straight;
    return fmin(straight, crossed) <= 2 * tolerance;
}

static int limb_agrees(const limb_joints *a, const limb_joints *b, double tolerance)
{
    return mf_v3_distance(a->root, b->root) <= tolerance && mf_v3_distance(a->middle, b->middle) <= tolerance &&
           mf_v3_distance(a->end, b->end) <= tolerance;
}

/* Each of the shape's limbs that the fit does not confirm becomes the
 * fit's: when the fit found it soundly, or when sound is 0 (the fit
 * labelled the shape's extremities, and it explains the body). */
static void merge_pair(limb_joints shape[2], const limb_joints fit[2], const mf__autorig_fit *f, int upper_segment,
                       double tolerance, int sound)
{
    int swapped;
    pair_matches(shape, fit, tolerance, &swapped);
    for (int i = 0; i < 2; i++) {
        int k = swapped ? 1 - i : i, segment = upper_segment + 2 * k;
        if (!limb_agrees(&shape[i], &fit[k], tolerance) && (!sound || limb_sound(f, segment)))
            shape[i] = fit[k];
    }
}

/* The template fitted with the given up and front, or, with up NULL, the
 * better of the body's principal axis either way up (each facing either
 * way). MF_OK with *found 0 when no fit explains the body. */
static mf_status fit_body(const mf__autorig_volume *v, const double *up, const double *front, mf__autorig_fit *out,
                          int *found, mf_error *err)
{
    *found = 0;
    if (up) {
        mf_status s = mf__autorig_fit_template(v, up, front, out, err);
        *found = s == MF_OK && fit_explains(out, FIT_MAX_UNEXPLAINED, FIT_MAX_COST);
        return s == MF_ERROR_INVALID ? MF_OK : s;
    }
    double centroid[3], axes[3][3], up_axis[3], down_axis[3];
    mf__autorig_principal_axes(v, centroid, axes);
    /* Either way up: the way the template overlaps the body more (the fit
     * from the other way up never explained a body in the measured cases). */
    mf_v3_copy(up_axis, axes[0]);
    mf_v3_scale(down_axis, axes[0], -1);
    double overlap_up = mf__autorig_template_overlap(v, up_axis, err);
    double overlap_down = mf__autorig_template_overlap(v, down_axis, err);
    if (overlap_up < 0 || overlap_down < 0)
        return MF_ERROR_NOMEM;
    mf_status s = mf__autorig_fit_template(v, overlap_up >= overlap_down ? up_axis : down_axis, NULL, out, err);
    *found = s == MF_OK && fit_explains(out, FIT_MAX_UNEXPLAINED, FIT_MAX_COST);
    return s == MF_ERROR_INVALID ? MF_OK : s;
}

/* The extremity nearest to each of the fit's five tips (head top, fingers,
 * toes ahead of or behind the ankles), one each, within tolerance
 * (voxels): closest pairs first. Returns the number matched; labels: ext
 * index or -1, in the order head, hand, hand, foot, foot. */
static int match_tips(const rig_state *st, const body_joints *fit, double tolerance, int labels[5])
{
    const double *tips[5] = {fit->head_top, fit->arms[0].tip, fit->arms[1].tip, fit->legs[0].tip, fit->legs[1].tip};
    int used[MF_AUTORIG_MAX_EXTREMITIES] = {0}, matched = 0;
    for (int k = 0; k < 5; k++)
        labels[k] = -1;
    for (int round = 0; round < 5; round++) {
        double best = tolerance;
        int bk = -1, be = -1;
        for (int k = 0; k < 5; k++)
            for (int e = 0; e < st->count && labels[k] < 0; e++) {
                double p[3], behind[3];
                mf__autorig_voxel_point(st->v, st->ext[e].voxel, p);
                double d = mf_v3_distance(p, tips[k]);
                if (k >= 3) { /* the fit's facing may be wrong: a toe either way from the ankle */
                    const double *ankle = fit->legs[k - 3].end;
                    for (int a = 0; a < 3; a++)
                        behind[a] = 2 * ankle[a] - tips[k][a];
                    d = fmin(d, mf_v3_distance(p, behind));
                }
                if (!used[e] && d <= best) {
                    best = d;
                    bk = k;
                    be = e;
                }
            }
        if (bk < 0)
            break;
        labels[bk] = be;
        used[be] = 1;
        matched++;
    }
    return matched;
}

/* The shape's rig again with the fit's labelling of the extremities; the
 * limbs the fit found no extremity for (a hand on the thigh, feet together)
 * stay the fit's. *done: 0 when the fit found none of them at an
 * extremity. */
static mf_status relabel_by_fit(rig_state *st, const mf_autorig_options *o, const body_joints *fitted,
                                double tolerance, body_joints *out, int *done, mf_error *err)
{
    int labels[5];
    *done = 0;
    if (!st->medial || match_tips(st, fitted, tolerance, labels) == 0)
        return MF_OK;
    st->head = labels[0];
    st->hands[0] = labels[1];
    st->hands[1] = labels[2];
    st->feet[0] = labels[3];
    st->feet[1] = labels[4];
    memset(out, 0, sizeof *out);
    if (st->head >= 0 && st->feet[0] >= 0 && st->feet[1] >= 0)
        find_up(st, o, out);
    else
        mf_v3_copy(out->up, fitted->up);
    mf_status s = trace_limbs(st, out, fitted, err);
    *done = s == MF_OK;
    return s;
}

/* A body's joints as a rig in voxel coordinates, legs[0] and arms[0] as
 * the left (the template fit's start). */
static void body_rig(const body_joints *b, mf_rig *out)
{
    memset(out, 0, sizeof *out);
    const limb_joints *limbs[4] = {&b->legs[0], &b->legs[1], &b->arms[0], &b->arms[1]};
    const int roots[4] = {MF_JOINT_LEFT_HIP, MF_JOINT_RIGHT_HIP, MF_JOINT_LEFT_SHOULDER, MF_JOINT_RIGHT_SHOULDER};
    const int ends[4] = {MF_END_LEFT_FOOT, MF_END_RIGHT_FOOT, MF_END_LEFT_HAND, MF_END_RIGHT_HAND};
    for (int i = 0; i < 4; i++) {
        mf_v3_copy(out->joints[roots[i]], limbs[i]->root);
        mf_v3_copy(out->joints[roots[i] + 1], limbs[i]->middle);
        mf_v3_copy(out->ends[ends[i]], limbs[i]->end);
    }
    mf_v3_copy(out->joints[MF_JOINT_TORSO_CENTER], b->pelvis);
    mf_v3_copy(out->joints[MF_JOINT_NECK], b->neck);
    mf_v3_copy(out->ends[MF_END_HEAD_TOP], b->head_top);
    memset(out->has_end, 1, sizeof out->has_end);
}

/* A person's arms reach at least this share of the legs' length from
 * shoulder to wrist (0.68: 0.33 and 0.49 of the height standing straight;
 * pjump-72's raised left arm 0.49; an elbow on the hip taken for a hand,
 * 0.38), the feet lie this share of
 * the height under the hips (0.45), the shoulders this far apart (0.22;
 * the shape puts the T-pose's 0.09 apart): otherwise the shape misread the
 * body. The legs, not the height, measure the arms: raised arms (pjump-72)
 * add to the height. */
#define MIN_ARM_TO_LEG 0.45
#define MIN_FEET_DROP_SHARE 0.25
#define MIN_SHOULDERS_SHARE 0.05

static double limb_length(const limb_joints *l)
{
    return mf_v3_distance(l->root, l->middle) + mf_v3_distance(l->middle, l->end);
}

static int looks_like_a_person(const mf__autorig_volume *v, const body_joints *b)
{
    double height = extent_along(v, b->up) / v->grid.voxel_size;
    double legs = 0.5 * (limb_length(&b->legs[0]) + limb_length(&b->legs[1]));
    for (int i = 0; i < 2; i++) {
        double drop = mf_v3_dot(b->legs[i].root, b->up) - mf_v3_dot(b->legs[i].end, b->up);
        if (limb_length(&b->arms[i]) < MIN_ARM_TO_LEG * legs || drop < MIN_FEET_DROP_SHARE * height)
            return 0;
    }
    return mf_v3_distance(b->arms[0].root, b->arms[1].root) >= MIN_SHOULDERS_SHARE * height;
}

/* Step 6: the template fit checks the shape's rig, and stands in for it
 * where the shape misread the body. First the shape's own rig, fleshed out
 * as the template, is tracked to the body: where that fit explains the
 * body and still agrees with the shape on the neck and the feet, it
 * confirms the shape's labelling, and limbs it moved elsewhere soundly
 * become its own -- when the limbs then have a person's lengths. Otherwise
 * the standard template along the body's principal axis, if it explains
 * the body, relabels the shape's extremities (the limbs it finds no
 * extremity for, such as a hand on a thigh, and those the shape places
 * elsewhere, stay its own). *chosen: 0 when neither applies (the shape's
 * rig, if any, stands). */
static mf_status check_by_fit(rig_state *st, const mf_autorig_options *o, const body_joints *shape, int have_shape,
                              body_joints *out, int *chosen, mf_error *err)
{
    const mf__autorig_volume *v = st->v;
    mf__autorig_fit fit;
    body_joints fitted;
    int found = 0, swapped;
    *chosen = 0;
    if (have_shape) {
        mf_rig start;
        body_rig(shape, &start);
        mf_error refused;
        mf_status s = mf__autorig_fit_rig(v, &start, shape->up, shape->front, &fit, &refused);
        if (s != MF_OK && s != MF_ERROR_INVALID) {
            *err = refused;
            return s;
        }
        /* A rig the tracker refuses (two joints in one place) confirms nothing. */
        found = s == MF_OK && fit_explains(&fit, CONFIRM_MAX_UNEXPLAINED, CONFIRM_MAX_COST);
        body_from_fit(v, &fit, &fitted);
        double tolerance = FIT_AGREE_SHARE * extent_along(v, shape->up) / v->grid.voxel_size;
        if (found && mf_v3_distance(shape->neck, fitted.neck) <= tolerance &&
            pair_matches(shape->legs, fitted.legs, tolerance, &swapped)) {
            *out = *shape;
            merge_pair(out->legs, fitted.legs, &fit, MF_SEGMENT_LEFT_THIGH, tolerance, 1);
            merge_pair(out->arms, fitted.arms, &fit, MF_SEGMENT_LEFT_UPPER_ARM, tolerance, 1);
            *chosen = looks_like_a_person(v, out);
        }
    }
    if (!*chosen) {
        double given_up[3];
        mf_axis_vector(o->up, given_up);
        mf_status s = fit_body(v, o->up != MF_AXIS_AUTO ? given_up : NULL, NULL, &fit, &found, err);
        if (s != MF_OK || !found)
            return s;
        body_from_fit(v, &fit, &fitted);
        double tolerance = FIT_MATCH_SHARE * extent_along(v, fitted.up) / v->grid.voxel_size;
        int relabelled;
        s = relabel_by_fit(st, o, &fitted, tolerance, out, &relabelled, err);
        if (s != MF_OK)
            return s;
        if (!relabelled)
            *out = fitted;
        tolerance = FIT_AGREE_SHARE * extent_along(v, out->up) / v->grid.voxel_size;
        merge_pair(out->legs, fitted.legs, &fit, MF_SEGMENT_LEFT_THIGH, tolerance, 0);
        merge_pair(out->arms, fitted.arms, &fit, MF_SEGMENT_LEFT_UPPER_ARM, tolerance, 0);
        *chosen = 1;
    }
    return MF_OK;
}

static mf_status analyse(rig_state *st, const mf_autorig_options *o, mf_autorig_result *out, mf_error *err)
{
    body_joints shape, b;
    mf_error shape_err;
    memset(&shape_err, 0, sizeof shape_err);
    mf_status s = find_by_shape(st, o, out, &shape, &shape_err);
    if (s == MF_ERROR_NOMEM) {
        *err = shape_err;
        return s;
    }
    int have_shape = s == MF_OK, chosen = 0;
    if (have_shape)
        find_front(o, &shape, out);
    mf_status f = check_by_fit(st, o, &shape, have_shape, &b, &chosen, err);
    if (f != MF_OK)
        return f;
    if (!chosen) {
        if (!have_shape) {
            *err = shape_err;
            return s;
        }
        b = shape;
    }
    int left_first = find_front(o, &b, out);
    write_result(st, &b, left_first, out);
    return MF_OK;
}

mf_status mf_autorig(const mf_mesh *mesh, const mf_autorig_options *options, mf_autorig_result *out,
                     mf_error *err)
{
    assert(mesh && out);
    mf_autorig_options o;
    if (options)
        o = *options;
    else
        mf_autorig_options_default(&o);
    memset(out, 0, sizeof *out);
    mf_status s = check_options(&o, err);
    if (s != MF_OK)
        return s;
    if (mesh->vertex_count == 0 || mesh->triangle_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "the mesh has no triangles: no body to rig");
    mf__autorig_volume v;
    s = mf__autorig_volume_build(mesh, o.resolution, &v, err);
    if (s != MF_OK)
        return s;
    out->voxel_size = v.grid.voxel_size;
    rig_state st;
    memset(&st, 0, sizeof st);
    st.v = &v;
    size_t n = mf_grid_voxel_count(&v.grid);
    st.plain = distances_new(&v);
    st.centred = distances_new(&v);
    st.parent = malloc(n * sizeof *st.parent);
    if (!st.plain || !st.centred || !st.parent)
        s = mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory");
    else
        s = analyse(&st, &o, out, err);
    free(st.plain);
    free(st.centred);
    free(st.parent);
    mf__autorig_volume_free(&v);
    return s;
}
