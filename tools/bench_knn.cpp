// make bench: k-nearest-photon queries per second (issue 9) of the photon
// map's left-balanced heap kd-tree (pm_locate, thesis Algorithm 6) against
// nanoflann (a well-kept C++ kd-tree library, benchmark-only) and a brute
// force, on the same photons and query points, single-threaded.
//
//   build/release/bench_knn [--runs N] [--queries Q] [--k 50,300] N1 N2 ...   maps of N photons
//
// Photons lie on the faces of a unit box (surfaces, as photons do) with a
// density that varies 100:1; queries are points on those faces.  Each
// query asks for the k = 50 and k = 300 nearest with no distance limit.
// The three must find the same k-th distance (checked on every query for
// nanoflann, on a sample for the brute force).  Tab-separated lines for
// tools/bench.py: n, k, queries/s of ours, nanoflann, brute force, build
// seconds of ours and nanoflann, and the share of queries that agree.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <nanoflann.hpp>

extern "C" {
#include "pm.h"
}

static double now()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct cloud {
    std::vector<float> p; // x y z per point
    size_t kdtree_get_point_count() const { return p.size() / 3; }
    float kdtree_get_pt(size_t i, size_t d) const { return p[3 * i + d]; }
    template <class B> bool kdtree_get_bbox(B &) const { return false; }
};

typedef nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, cloud>, cloud, 3>
    flann_tree;

static unsigned long long state = 88172645463325252ull;
static double rnd()
{
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return (double)(state >> 11) / 9007199254740992.0;
}

// a point on the unit box's surface, denser towards one corner
static void surface_point(double x[3], double n[3])
{
    int face = (int)(rnd() * 6) % 6, a = face / 2, b = (a + 1) % 3, c = (a + 2) % 3;
    x[a] = face % 2 ? 1 : 0;
    x[b] = std::pow(rnd(), 2.0);
    x[c] = std::pow(rnd(), 2.0);
    n[0] = n[1] = n[2] = 0;
    n[a] = face % 2 ? -1 : 1;
}

static double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

int main(int argc, char **argv)
{
    int runs = 3, nq = 20000;
    std::vector<long> sizes;
    std::vector<int> ks = {50, 300};
    for (int i = 1; i < argc; i++) {
        if (!std::strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--queries") && i + 1 < argc)
            nq = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--k") && i + 1 < argc) { // e.g. --k 10,50,300
            ks.clear();
            for (char *t = std::strtok(argv[++i], ","); t; t = std::strtok(nullptr, ","))
                ks.push_back(std::atoi(t));
        }
        else
            sizes.push_back(std::atol(argv[i]));
    }
    for (long n : sizes) {
        pm_map m;
        cloud pc;
        pm_init(&m);
        for (long i = 0; i < n; i++) {
            double x[3], nr[3], pw[3] = {1, 1, 1};
            surface_point(x, nr);
            pm_store(&m, x, pw, nr, nr);
            for (int d = 0; d < 3; d++)
                pc.p.push_back((float)x[d]);
        }
        double t0 = now();
        pm_balance(&m);
        double build_ours = now() - t0;
        t0 = now();
        flann_tree fl(3, pc, nanoflann::KDTreeSingleIndexAdaptorParams(10));
        fl.buildIndex();
        double build_flann = now() - t0;
        std::vector<double> q(3 * (size_t)nq);
        for (int i = 0; i < nq; i++) {
            double nr[3];
            surface_point(&q[3 * (size_t)i], nr);
            for (int d = 0; d < 3; d++) /* the float query the others get: one point for all */
                q[3 * (size_t)i + d] = (float)q[3 * (size_t)i + d];
        }
        for (int k : ks) {
            std::vector<pm_found> found((size_t)k);
            std::vector<unsigned> idx((size_t)k);
            std::vector<float> d2((size_t)k);
            std::vector<double> r_ours((size_t)nq), r_flann((size_t)nq), tq;
            for (int r = 0; r < runs; r++) {
                t0 = now();
                for (int i = 0; i < nq; i++) {
                    double r2;
                    pm_locate(&m, &q[3 * (size_t)i], nullptr, 0, k, HUGE_VAL, found.data(), &r2);
                    r_ours[(size_t)i] = r2;
                }
                tq.push_back(now() - t0);
            }
            double qs_ours = nq / median(tq);
            tq.clear();
            for (int r = 0; r < runs; r++) {
                t0 = now();
                for (int i = 0; i < nq; i++) {
                    float x[3] = {(float)q[3 * (size_t)i], (float)q[3 * (size_t)i + 1],
                                  (float)q[3 * (size_t)i + 2]};
                    size_t got = fl.knnSearch(x, (size_t)k, idx.data(), d2.data());
                    r_flann[(size_t)i] = got ? d2[got - 1] : 0;
                }
                tq.push_back(now() - t0);
            }
            double qs_flann = nq / median(tq);
            // the brute force: a partial sort of all squared distances
            int nb = std::max(50, (int)std::min<long>(nq, 2000000000L / (n * 4)));
            nb = std::min(nb, nq);
            std::vector<float> all((size_t)n);
            int agree_b = 0;
            t0 = now();
            for (int i = 0; i < nb; i++) {
                for (long j = 0; j < n; j++) {
                    float dx = pc.p[3 * j] - (float)q[3 * (size_t)i],
                          dy = pc.p[3 * j + 1] - (float)q[3 * (size_t)i + 1],
                          dz = pc.p[3 * j + 2] - (float)q[3 * (size_t)i + 2];
                    all[(size_t)j] = dx * dx + dy * dy + dz * dz;
                }
                std::nth_element(all.begin(), all.begin() + (k - 1), all.end());
                agree_b += std::fabs(all[(size_t)k - 1] - r_ours[(size_t)i]) <=
                           1e-5 * (r_ours[(size_t)i] + 1e-12);
            }
            double qs_brute = nb / (now() - t0);
            int agree = 0;
            for (int i = 0; i < nq; i++)
                agree += std::fabs(r_flann[(size_t)i] - r_ours[(size_t)i]) <=
                         1e-5 * (r_ours[(size_t)i] + 1e-12);
            std::printf("%ld\t%d\t%.4g\t%.4g\t%.4g\t%.4g\t%.4g\t%.5f\t%.5f\n", n, k, qs_ours,
                        qs_flann, qs_brute, build_ours, build_flann, (double)agree / nq,
                        (double)agree_b / nb);
            std::fflush(stdout);
        }
        pm_release(&m);
    }
    return 0;
}
