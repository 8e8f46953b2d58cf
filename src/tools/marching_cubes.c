/* Marching cubes (Lorensen and Cline 1987) over a sampled scalar field, the
 * surface being where the field changes sign (negative inside), with every
 * ambiguous face resolved by the asymptotic decider (Nielson and Hamann
 * 1991) computed from the face's own four values. Each cell's polygons are
 * traced face by face from a table of 256 sign configurations times 64 face
 * decisions, so both cells that share a face cut it the same way and the
 * mesh is closed, manifold and consistently oriented (counter-clockwise seen
 * from outside). Polygons whose fan would put an edge on a cell face get a
 * centre vertex instead. The grid is swept one slab of cells at a time,
 * keeping edge vertices for two node layers only; rows of nodes all on one
 * side are skipped. Used by synth.c, general to any field. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "tools/marching_cubes.h"

/* Cell corner c sits at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1). Edge e
 * runs from corner edge_base[e] along axis edge_axis[e]. Face f = 2 * axis + side. */
typedef struct cube_geometry {
    uint8_t edge_base[12], edge_axis[12];
    uint8_t edge_of[8][8];          /* edge joining two corners, 255 if none */
    uint8_t face_corners[6][4];     /* counter-clockwise seen from outside the cell */
    uint8_t face_edges[6][4];       /* face_edges[f][i] joins face_corners[f][i] and [i + 1] */
    uint8_t edges_share_face[12][12];
} cube_geometry;

#define NO_APEX 255
#define MAX_LOOPS 4

typedef struct cell_case {
    uint8_t loop_count;
    uint8_t loop_length[MAX_LOOPS];
    uint8_t loop_edges[MAX_LOOPS][12];
    uint8_t loop_apex[MAX_LOOPS];   /* fan apex, or NO_APEX: fan around a new centre vertex */
    uint8_t either_diagonal;        /* bit l: loop l is a quad whose both diagonals are safe */
} cell_case;

#define CASE_COUNT (256 * 64)

static void build_cube_geometry(cube_geometry *g)
{
    memset(g, 0, sizeof *g);
    memset(g->edge_of, 255, sizeof g->edge_of);
    int e = 0;
    for (int axis = 0; axis < 3; axis++) {
        for (int c = 0; c < 8; c++) {
            if (c & (1 << axis))
                continue;
            g->edge_base[e] = (uint8_t)c;
            g->edge_axis[e] = (uint8_t)axis;
            g->edge_of[c][c | (1 << axis)] = g->edge_of[c | (1 << axis)][c] = (uint8_t)e;
            e++;
        }
    }
    for (int axis = 0; axis < 3; axis++) {
        int u = (axis + 1) % 3, v = (axis + 2) % 3;
        for (int side = 0; side < 2; side++) {
            int f = 2 * axis + side, base = side << axis;
            /* (u, v, axis) is right-handed, so this order is counter-clockwise seen from +axis. */
            int order[4] = {base, base | 1 << u, base | 1 << u | 1 << v, base | 1 << v};
            for (int i = 0; i < 4; i++)
                g->face_corners[f][i] = (uint8_t)(side ? order[i] : order[(4 - i) % 4]);
            for (int i = 0; i < 4; i++)
                g->face_edges[f][i] = g->edge_of[g->face_corners[f][i]][g->face_corners[f][(i + 1) % 4]];
        }
    }
    for (int f = 0; f < 6; f++)
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++)
                g->edges_share_face[g->face_edges[f][i]][g->face_edges[f][j]] = 1;
}

/* Traces one cell's surface polygons for a sign configuration (bit c: corner c
 * inside) and, for each face whose inside corners are diagonal, whether they
 * are connected across the face (bit f of connected). On every face a cut
 * runs from an edge where the walk (counter-clockwise seen from outside) enters
 * the inside to one where it leaves; so the two cells of a face traverse its
 * cuts in opposite directions and loops come out counter-clockwise seen from
 * the outside of the body. */
static void build_case(const cube_geometry *g, int config, int connected, cell_case *out)
{
    uint8_t next[12];
    memset(next, 255, sizeof next);
    memset(out, 0, sizeof *out);
    for (int f = 0; f < 6; f++) {
        int inside[4], kind[4], crossings = 0; /* kind: 1 enters, 2 leaves, 0 none */
        for (int i = 0; i < 4; i++)
            inside[i] = (config >> g->face_corners[f][i]) & 1;
        for (int i = 0; i < 4; i++) {
            int a = inside[i], b = inside[(i + 1) % 4];
            kind[i] = a == b ? 0 : b ? 1 : 2;
            crossings += kind[i] != 0;
        }
        for (int i = 0; i < 4; i++) {
            if (kind[i] != 1)
                continue;
            int partner = -1;
            if (crossings == 2) {
                for (int j = 0; j < 4; j++)
                    if (kind[j] == 2)
                        partner = j;
            } else {
                /* Separate inside corners: the cut ends on the next edge; joined: on the previous. */
                partner = (connected >> f) & 1 ? (i + 3) % 4 : (i + 1) % 4;
            }
            assert(partner >= 0 && kind[partner] == 2);
            next[g->face_edges[f][i]] = g->face_edges[f][partner];
        }
    }
    uint8_t visited[12] = {0};
    for (int start = 0; start < 12; start++) {
        if (next[start] == 255 || visited[start])
            continue;
        assert(out->loop_count < MAX_LOOPS);
        int l = out->loop_count++, n = 0;
        for (int e = start; !visited[e]; e = next[e]) {
            assert(next[e] != 255);
            visited[e] = 1;
            out->loop_edges[l][n++] = (uint8_t)e;
        }
        out->loop_length[l] = (uint8_t)n;
        /* A fan diagonal between two edges of one face could be a diagonal of the
         * neighbouring cell too (an edge of four triangles): avoid those. */
        out->loop_apex[l] = NO_APEX;
        int safe_apexes = 0;
        for (int apex = 0; apex < n; apex++) {
            int safe = 1;
            for (int j = 2; j < n - 1 && safe; j++)
                safe = !g->edges_share_face[out->loop_edges[l][apex]][out->loop_edges[l][(apex + j) % n]];
            if (safe && out->loop_apex[l] == NO_APEX)
                out->loop_apex[l] = (uint8_t)apex;
            safe_apexes += safe && apex < 2;
        }
        if (n == 4 && safe_apexes == 2)
            out->either_diagonal |= (uint8_t)(1 << l);
    }
}

/* The case tables, built once. */
struct mf__marching_cubes {
    cell_case cases[CASE_COUNT];  /* by config | joined faces << 8, see build_case */
    uint8_t ambiguous_faces[256]; /* bit f: face f's inside corners are diagonal */
    uint8_t edge_base[12], edge_axis[12]; /* as in cube_geometry */
};

mf_status mf__marching_cubes_create(mf__marching_cubes **out_tables, mf_error *err)
{
    assert(out_tables);
    *out_tables = NULL;
    mf__marching_cubes *mc = calloc(1, sizeof *mc);
    if (!mc)
        return mf__error_set(err, MF_ERROR_NOMEM, "marching cubes: out of memory for the case tables");
    cube_geometry cube;
    build_cube_geometry(&cube);
    for (int key = 0; key < CASE_COUNT; key++)
        build_case(&cube, key & 255, key >> 8, &mc->cases[key]);
    memcpy(mc->edge_base, cube.edge_base, sizeof cube.edge_base);
    memcpy(mc->edge_axis, cube.edge_axis, sizeof cube.edge_axis);
    for (int config = 0; config < 256; config++) {
        for (int f = 0; f < 6; f++) {
            int in[4];
            for (int i = 0; i < 4; i++)
                in[i] = (config >> cube.face_corners[f][i]) & 1;
            if (in[0] == in[2] && in[1] == in[3] && in[0] != in[1])
                mc->ambiguous_faces[config] |= (uint8_t)(1 << f);
        }
    }
    *out_tables = mc;
    return MF_OK;
}

void mf__marching_cubes_free(mf__marching_cubes *tables)
{
    free(tables);
}

/* ---------------------------------------------------------------- extraction */

typedef struct vertex_buffer {
    float *positions;
    size_t count, capacity;
} vertex_buffer;

typedef struct triangle_buffer {
    uint32_t *indices;
    size_t count, capacity;
} triangle_buffer;

static int grow(void **data, size_t *capacity, size_t needed, size_t item_size)
{
    if (needed <= *capacity)
        return 0;
    size_t next = *capacity ? *capacity : 4096;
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

static int push_vertex(vertex_buffer *b, double x, double y, double z, uint32_t *out_index)
{
    if (b->count >= UINT32_MAX || grow((void **)&b->positions, &b->capacity, b->count + 1, 3 * sizeof(float)))
        return 1;
    float *p = b->positions + 3 * b->count;
    p[0] = (float)x;
    p[1] = (float)y;
    p[2] = (float)z;
    *out_index = (uint32_t)b->count++;
    return 0;
}

static int push_triangle(triangle_buffer *b, uint32_t a, uint32_t c, uint32_t d)
{
    if (b->count >= UINT32_MAX || grow((void **)&b->indices, &b->capacity, b->count + 1, 3 * sizeof(uint32_t)))
        return 1;
    uint32_t *t = b->indices + 3 * b->count++;
    t[0] = a;
    t[1] = c;
    t[2] = d;
    return 0;
}

/* Asymptotic decider: are the two inside corners of an ambiguous face joined
 * across it? Evaluated from the face's corners in grid order, so both cells
 * sharing the face decide alike. */
static int face_joins_inside(const float corner_values[8], int face)
{
    int axis = face / 2, side = face % 2, u = (axis + 1) % 3, v = (axis + 2) % 3;
    int c00 = side << axis;
    double f00 = corner_values[c00], f10 = corner_values[c00 | 1 << u];
    double f11 = corner_values[c00 | 1 << u | 1 << v], f01 = corner_values[c00 | 1 << v];
    double numerator = f00 * f11 - f10 * f01, denominator = f00 + f11 - f10 - f01;
    /* The bilinear saddle value numerator / denominator is negative: inside. */
    return denominator > 0 ? numerator < 0 : numerator > 0;
}

static double squared_distance(const float *a, const float *b)
{
    double s = 0;
    for (int i = 0; i < 3; i++) {
        double d = (double)a[i] - (double)b[i];
        s += d * d;
    }
    return s;
}

static int emit_loop(const cell_case *c, int l, const uint32_t *loop, vertex_buffer *vertices,
                     triangle_buffer *triangles)
{
    int n = c->loop_length[l], apex = c->loop_apex[l];
    if ((c->either_diagonal >> l) & 1) {
        const float *p = vertices->positions;
        double d02 = squared_distance(p + 3 * loop[0], p + 3 * loop[2]);
        double d13 = squared_distance(p + 3 * loop[1], p + 3 * loop[3]);
        apex = d13 < d02 ? 1 : 0;
    }
    if (apex != NO_APEX) {
        for (int m = 0; m + 2 < n; m++)
            if (push_triangle(triangles, loop[apex], loop[(apex + 1 + m) % n], loop[(apex + 2 + m) % n]))
                return 1;
        return 0;
    }
    double centre[3] = {0, 0, 0};
    for (int m = 0; m < n; m++)
        for (int b = 0; b < 3; b++)
            centre[b] += vertices->positions[3 * loop[m] + b] / n;
    uint32_t middle;
    if (push_vertex(vertices, centre[0], centre[1], centre[2], &middle))
        return 1;
    for (int m = 0; m < n; m++)
        if (push_triangle(triangles, middle, loop[m], loop[(m + 1) % n]))
            return 1;
    return 0;
}

/* Per row of nodes (j, k): bit 0 some node inside, bit 1 some node outside. */
enum { ROW_INSIDE = 1, ROW_OUTSIDE = 2 };

static void classify_rows(const mf__sample_grid *grid, const float *field, uint8_t *rows)
{
    const int32_t nx = grid->dims[0];
    size_t row_count = (size_t)grid->dims[1] * (size_t)grid->dims[2];
    for (size_t r = 0; r < row_count; r++) {
        const float *row = field + r * (size_t)nx;
        int inside = 0, outside = 0;
        for (int32_t i = 0; i < nx; i++) {
            inside |= row[i] < 0;
            outside |= !(row[i] < 0);
        }
        rows[r] = (uint8_t)((inside ? ROW_INSIDE : 0) | (outside ? ROW_OUTSIDE : 0));
    }
}

/* No sign change can lie between rows whose nodes are all on one same side. */
static int rows_uniform(uint8_t a, uint8_t b)
{
    return a == b && a != (ROW_INSIDE | ROW_OUTSIDE);
}

/* The working state of one frame's surface extraction, slab by slab: edge
 * vertex numbers are kept only for the two node layers of the current slab. */
typedef struct extraction {
    const mf__marching_cubes *mc;
    const mf__sample_grid *grid;
    const float *field;
    const uint8_t *rows;
    int32_t *layer_edges[2];  /* per node of a layer: vertex of its +x and +y edges */
    int32_t *z_edges;         /* per node of the lower layer: vertex of its +z edge */
    vertex_buffer vertices;
    triangle_buffer triangles;
} extraction;

static int add_crossing(extraction *x, size_t node, size_t neighbour, const int32_t index[3], int axis,
                        int32_t *slot)
{
    const mf__sample_grid *grid = x->grid;
    float f0 = x->field[node], f1 = x->field[neighbour];
    if ((f0 < 0) == (f1 < 0))
        return 0;
    double t = (double)f0 / ((double)f0 - (double)f1);
    t = fmin(fmax(t, 0.001), 0.999); /* keeps every triangle non-degenerate */
    double p[3];
    for (int b = 0; b < 3; b++)
        p[b] = grid->origin[b] + grid->h * (index[b] + (b == axis ? t : 0));
    uint32_t v;
    if (push_vertex(&x->vertices, p[0], p[1], p[2], &v))
        return 1;
    *slot = (int32_t)v;
    return 0;
}

/* Crossings on the +x and +y edges of node layer k. */
static int place_layer_vertices(extraction *x, int32_t k, int32_t *layer)
{
    const int32_t nx = x->grid->dims[0], ny = x->grid->dims[1];
    for (int32_t j = 0; j < ny; j++) {
        size_t r = (size_t)j + (size_t)ny * (size_t)k;
        int x_edges = !rows_uniform(x->rows[r], x->rows[r]);
        int y_edges = j + 1 < ny && !rows_uniform(x->rows[r], x->rows[r + 1]);
        for (int32_t i = 0; i < nx && (x_edges || y_edges); i++) {
            size_t n = (size_t)i + (size_t)nx * r;
            const int32_t index[3] = {i, j, k};
            int32_t *slot = layer + 2 * ((size_t)i + (size_t)nx * (size_t)j);
            if (x_edges && i + 1 < nx && add_crossing(x, n, n + 1, index, 0, &slot[0]))
                return 1;
            if (y_edges && add_crossing(x, n, n + (size_t)nx, index, 1, &slot[1]))
                return 1;
        }
    }
    return 0;
}

/* Crossings on the +z edges from node layer k to k + 1. */
static int place_z_vertices(extraction *x, int32_t k)
{
    const int32_t nx = x->grid->dims[0], ny = x->grid->dims[1];
    const size_t layer = (size_t)nx * (size_t)ny;
    for (int32_t j = 0; j < ny; j++) {
        size_t r = (size_t)j + (size_t)ny * (size_t)k;
        if (rows_uniform(x->rows[r], x->rows[r + (size_t)ny]))
            continue;
        for (int32_t i = 0; i < nx; i++) {
            size_t n = (size_t)i + (size_t)nx * r;
            const int32_t index[3] = {i, j, k};
            if (add_crossing(x, n, n + layer, index, 2, &x->z_edges[(size_t)i + (size_t)nx * (size_t)j]))
                return 1;
        }
    }
    return 0;
}

/* The vertex on edge e of cell (i, j) of the current slab. */
static uint32_t cell_edge_vertex(const extraction *x, int32_t i, int32_t j, int e, int32_t *const layers[2])
{
    int c = x->mc->edge_base[e], axis = x->mc->edge_axis[e];
    size_t node = (size_t)(i + (c & 1)) + (size_t)x->grid->dims[0] * (size_t)(j + ((c >> 1) & 1));
    if (axis == 2)
        return (uint32_t)x->z_edges[node];
    return (uint32_t)layers[(c >> 2) & 1][2 * node + (size_t)axis];
}

/* Triangles of the cells between node layers k and k + 1. */
static int polygonize_slab(extraction *x, int32_t k, int32_t *const layers[2])
{
    const mf__marching_cubes *mc = x->mc;
    const int32_t nx = x->grid->dims[0], ny = x->grid->dims[1];
    const size_t sy = (size_t)nx, sz = (size_t)nx * (size_t)ny;
    size_t corner_offset[8];
    for (int c = 0; c < 8; c++)
        corner_offset[c] = (size_t)(c & 1) + sy * (size_t)((c >> 1) & 1) + sz * (size_t)((c >> 2) & 1);
    for (int32_t j = 0; j + 1 < ny; j++) {
        size_t r = (size_t)j + (size_t)ny * (size_t)k;
        const uint8_t *rows = x->rows;
        if (rows_uniform(rows[r], rows[r + 1]) && rows_uniform(rows[r], rows[r + (size_t)ny]) &&
            rows_uniform(rows[r], rows[r + (size_t)ny + 1]))
            continue;
        for (int32_t i = 0; i + 1 < nx; i++) {
            size_t n = (size_t)i + sy * r;
            float values[8];
            int config = 0;
            for (int c = 0; c < 8; c++) {
                values[c] = x->field[n + corner_offset[c]];
                config |= (values[c] < 0) << c;
            }
            if (config == 0 || config == 255)
                continue;
            int joined = 0, ambiguous = mc->ambiguous_faces[config];
            for (int f = 0; ambiguous && f < 6; f++)
                if (((ambiguous >> f) & 1) && face_joins_inside(values, f))
                    joined |= 1 << f;
            const cell_case *c = &mc->cases[config | joined << 8];
            for (int l = 0; l < c->loop_count; l++) {
                uint32_t loop[12];
                for (int m = 0; m < c->loop_length[l]; m++)
                    loop[m] = cell_edge_vertex(x, i, j, c->loop_edges[l][m], layers);
                if (emit_loop(c, l, loop, &x->vertices, &x->triangles))
                    return 1;
            }
        }
    }
    return 0;
}

/* Marching cubes over the whole grid, one slab of cells at a time. */
static mf_status extract_slabs(extraction *x, mf_error *err)
{
    const int32_t nz = x->grid->dims[2];
    int32_t *layers[2] = {x->layer_edges[0], x->layer_edges[1]};
    if (place_layer_vertices(x, 0, layers[0]))
        return mf__error_set(err, MF_ERROR_NOMEM, "marching cubes: out of memory for vertices");
    for (int32_t k = 0; k + 1 < nz; k++) {
        if (place_layer_vertices(x, k + 1, layers[1]) || place_z_vertices(x, k) || polygonize_slab(x, k, layers))
            return mf__error_set(err, MF_ERROR_NOMEM, "marching cubes: out of memory for the surface");
        int32_t *done = layers[0];
        layers[0] = layers[1];
        layers[1] = done;
    }
    return MF_OK;
}

mf_status mf__marching_cubes_extract(const mf__marching_cubes *tables, const mf__sample_grid *grid, const float *field,
                                     int with_colors, mf_mesh **out_mesh, mf_error *err)
{
    assert(tables && grid && field && out_mesh);
    *out_mesh = NULL;
    const size_t layer = (size_t)grid->dims[0] * (size_t)grid->dims[1];
    const size_t row_count = (size_t)grid->dims[1] * (size_t)grid->dims[2];
    extraction x;
    memset(&x, 0, sizeof x);
    x.mc = tables;
    x.grid = grid;
    x.field = field;
    uint8_t *rows = malloc(row_count);
    x.layer_edges[0] = malloc(2 * layer * sizeof(int32_t));
    x.layer_edges[1] = malloc(2 * layer * sizeof(int32_t));
    x.z_edges = malloc(layer * sizeof(int32_t));
    mf_status status = MF_OK;
    if (!rows || !x.layer_edges[0] || !x.layer_edges[1] || !x.z_edges) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "marching cubes: out of memory for a grid of %zu nodes",
                               grid->nodes);
        goto cleanup;
    }
    classify_rows(grid, field, rows);
    x.rows = rows;
    status = extract_slabs(&x, err);
    if (status != MF_OK)
        goto cleanup;
    mf_mesh *mesh = NULL;
    status = mf_mesh_create((uint32_t)x.vertices.count, (uint32_t)x.triangles.count, with_colors, &mesh, err);
    if (status != MF_OK)
        goto cleanup;
    if (x.vertices.count)
        memcpy(mesh->positions, x.vertices.positions, 3 * x.vertices.count * sizeof(float));
    if (x.triangles.count)
        memcpy(mesh->triangles, x.triangles.indices, 3 * x.triangles.count * sizeof(uint32_t));
    *out_mesh = mesh;
cleanup:
    free(x.vertices.positions);
    free(x.triangles.indices);
    free(x.layer_edges[0]);
    free(x.layer_edges[1]);
    free(x.z_edges);
    free(rows);
    return status;
}
