/* scene_parts: what scene_build.c, scene_frame.c and scene_query.c share
 * inside the scene layer (nothing outside src/scene includes it).
 *
 * Contract: pure functions of their arguments, static inline: they sit in
 * the per-frame pose and the per-hit queries, as they did in one file.
 */
#ifndef SCENE_PARTS_H
#define SCENE_PARTS_H

#include <math.h>

#include "scene.h"

/* object o's stored vertex k */
static inline mx_vec3 scene_stored_vertex(const scene_object *o, uint32_t k)
{
    return mx_v3(o->sv[k][0], o->sv[k][1], o->sv[k][2]);
}

/* one channel of a light's power, colour x multiplier x light_power
 * (conventions), clamped to 0..SCENE_EMIT_MAX: a negative colour or
 * multiplier (3D Studio's light that takes light away, which no physical
 * light does) or a NaN emits nothing; 1 when clamped */
static inline int scene_light_channel(double color, double mult, double light_power, double *out)
{
    double v = color * mult * light_power;
    *out = v > SCENE_EMIT_MAX ? SCENE_EMIT_MAX : v > 0 ? v : 0;
    return !(v >= 0 && v <= SCENE_EMIT_MAX);
}

/* f[c]: the factor channel c needs to conserve energy (1: none).  With
 * energy_conservation hue every channel takes the smallest of them, so
 * that the ratios between the channels, the hue, are kept; with channel
 * (the thesis) each keeps its own. */
static inline void scene_one_factor(const scene_scene *s, double f[3])
{
    if (s->set.energy_conservation == ENERGY_HUE)
        f[0] = f[1] = f[2] = fmin(f[0], fmin(f[1], f[2]));
}

/* face f's geometric normal in the world, unit, on its front: the stored
 * winding defines the front; stored-space normals reach the world by
 * (file -> world)^-T, flipped with its determinant's sign so that the front
 * stays the counter-clockwise side */
static inline mx_vec3 scene_face_normal(const scene_object *o, const scene_instance *in,
                                        uint32_t f)
{
    mx_vec3 a = scene_stored_vertex(o, o->otri[f][0]), b = scene_stored_vertex(o, o->otri[f][1]),
            c = scene_stored_vertex(o, o->otri[f][2]);
    return mx_scale3(mx_norm(mx_dir(in->fnrm, mx_cross(mx_sub(b, a), mx_sub(c, a)))), in->fsign);
}

#endif
