/*
 * measure.c - the smallest useful program on libdmc: read two animations and
 * print their STED.  Build after `make`:
 *
 *   cc -std=c99 -Iinclude examples/c/measure.c build/release/lib/libdmc.a \
 *      -llapack -lblas -lm -lpthread -ltinygltf -lstdc++ -o measure
 *   ./measure ORIGINAL.pc2 DISTORTED.pc2 MESH.obj
 *
 * or after `make install PREFIX=P`:
 *
 *   cc measure.c $(PKG_CONFIG_PATH=P/lib/pkgconfig pkg-config --cflags --libs dmc) -o measure
 */
#include "dmc.h"
#include "dmc_io.h"
#include "dmc_metric.h"

#include <stdio.h>

int main(int argc, char **argv)
{
    dmc_animation *orig = NULL, *dist = NULL, *mesh = NULL;
    dmc_metric *metric = NULL;
    dmc_metric_result r;
    dmc_error err = {0};
    int rc = 1;

    if (argc != 4) {
        fprintf(stderr, "usage: measure ORIGINAL DISTORTED MESH.obj\n");
        return 2;
    }
    if (dmc_read_animation(argv[1], DMC_FORMAT_UNKNOWN, NULL, &orig, &err) != DMC_OK ||
        dmc_read_animation(argv[2], DMC_FORMAT_UNKNOWN, NULL, &dist, &err) != DMC_OK ||
        dmc_read_animation(argv[3], DMC_FORMAT_OBJ, NULL, &mesh, &err) != DMC_OK ||
        dmc_animation_take_connectivity(orig, mesh, &err) != DMC_OK)
        goto done;
    if (dmc_animation_vertex_count(dist) != dmc_animation_vertex_count(orig) ||
        dmc_animation_frame_count(dist) != dmc_animation_frame_count(orig)) {
        fprintf(stderr, "measure: the two animations differ in size\n");
        goto done;
    }
    /* NULL parameters: the published STED defaults. */
    if (dmc_metric_create(NULL, dmc_animation_vertex_count(orig), dmc_animation_frame_count(orig),
                          dmc_animation_positions_const(orig), DMC_FLOAT32,
                          dmc_animation_triangles(orig), dmc_animation_triangle_count(orig), NULL,
                          &metric, &err) != DMC_OK ||
        dmc_metric_evaluate(metric, dmc_animation_positions_const(dist), DMC_FLOAT32, &r, &err) != DMC_OK)
        goto done;
    printf("STED %.6g (spatial %.6g, temporal %.6g), KG %.6g\n", r.sted, r.sted_spat, r.sted_temp, r.kg);
    rc = 0;
done:
    if (rc && err.status)
        fprintf(stderr, "measure: %s (%s)\n", err.message, dmc_status_string(err.status));
    dmc_metric_destroy(metric);
    dmc_animation_destroy(orig);
    dmc_animation_destroy(dist);
    dmc_animation_destroy(mesh);
    return rc;
}
