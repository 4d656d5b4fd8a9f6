/* Helpers shared by the shading tests (test_surface.c, test_bsdf.c,
 * test_pt.c, test_photon.c, test_mc.c): small .3ds scenes built chunk by
 * chunk (meshes, quads, materials, a camera, lights), written beside
 * their .tde, the two integrators called on one ray, and the statistics
 * the Monte Carlo tests compare against. */
#ifndef TEST_SHADING_H
#define TEST_SHADING_H

#include "img.h"
#include "pt.h"
#include "scene.h"
#include "surface.h"
#include "util.h"

/* a mesh of nv vertices and nf faces, face k of material mat[k] (one
 * group per material, in the order of first use) and, when smooth is not
 * NULL, of smoothing groups smooth[k] */
void sh_mesh(ut_buf *b, const char *name, int nv, const float (*v)[3], int nf,
             const unsigned (*f)[3], const char *const *mat, const uint32_t *smooth);

/* a quad of one material: the faces (0,1,2) and (0,2,3) */
void sh_quad(ut_buf *b, const float v[4][3], const char *name, const char *mat);

/* a material entry `name`, of diffuse colour grey (none when grey < 0) */
void sh_material_rgb(ut_buf *b, const char *name, float grey);

/* a material entry `name` with the file's default colours */
void sh_material(ut_buf *b, const char *name);

/* a camera "Cam" at p looking at t, no roll, lens 20 */
void sh_camera(ut_buf *b, float px, float py, float pz, float tx, float ty, float tz);

/* an omni light "Lamp" at pos of colour (1, 0.5, 0.25), or with target a
 * spot light aimed there, hotspot 40 and falloff 60 degrees (full cones) */
void sh_lamp(ut_buf *b, const float pos[3], const float *target);

/* a square 100 x 100 plane at z = 0 (two triangles, facing +z), grey
 * material of diffuse 0.5 and no specular part; an omni light at (0,0,h),
 * a spot light pointing down when asked; a camera above, looking down */
void sh_plane_scene(ut_buf *b, double h, int spot);

/* b written to /tmp/r_shade_<pid>_<name>: its path (static storage) */
const char *sh_write_tmp(const ut_buf *b, const char *name);

/* the integrators as these tests call them: with the parameters of the
 * options o, or of ut_options() when o is NULL */
void sh_params(const cfg_options *o, surface_params *sp, pt_params *pp);

/* the radiance by RM_DIRECT_LIGHT (path 0) or the path tracer (1) */
void sh_radiance(int path, const cfg_options *o, const scene_scene *s, const scene_frame *fr,
                 mx_vec3 org, mx_vec3 dir, double L[3], surface_counters *c, rng_state *r);

/* sh_radiance by RM_DIRECT_LIGHT, and by the path tracer */
void sh_dl(const cfg_options *o, const scene_scene *s, const scene_frame *fr, mx_vec3 org,
           mx_vec3 dir, double L[3], surface_counters *c, rng_state *r);

void sh_pt(const cfg_options *o, const scene_scene *s, const scene_frame *fr, mx_vec3 org,
           mx_vec3 dir, double L[3], surface_counters *c, rng_state *r);

/* scene_build of path with ut_options(), RM_DIRECT_LIGHT and the option
 * `set` ("key=value", or NULL); fails the test where it does not build */
void sh_build(scene_scene *s, const char *path, const char *set);

/* the six inward faces of the cube [-1,1]^3 (counter-clockwise seen from
 * inside), material `mat` */
void sh_inward_cube(ut_buf *b, const char *mat);

/* b and the .3de text tde as /tmp/r_mc_<pid>_<name>.3ds and .3de: the
 * .3ds path (static storage); sh_remove_pair removes both */
const char *sh_write_pair(const ut_buf *b, const char *name, const char *tde);

void sh_remove_pair(const char *path);

/* mean and standard error of the pixel values of channel 0 */
void sh_image_mean(const img_rgb *im, double *mean, double *se);

/* irradiance from a Lambertian polygon of exitance M at point x with normal
 * n: E = M/(2 pi) sum_i beta_i n.(R_i x R_i+1)/|R_i x R_i+1| (Lambert) */
double sh_polygon_irradiance(const mx_vec3 *v, int nv, mx_vec3 x, mx_vec3 n, double M);

/* the 0.999 quantile of chi-square with df degrees of freedom */
double sh_chi2_critical(int df);

#endif
