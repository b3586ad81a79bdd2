/* knn_nanoflann.cpp — the nanoflann side of tests/bench/bench_knn.c: a kd-tree over 3D float
 * points (Debian libnanoflann-dev, header-only) behind a small C interface, so the C bench can
 * compare our photon map with it at equal k and radius. The k-nearest search is bounded by the
 * same maximum radius as ours (a result set whose worst distance starts at r^2), and, like
 * ours, returns the k found unsorted (a binary max-heap). Bench-only: not part of libpmcore. */
#include <cstddef>
#include <cstdint>
#include <vector>

#include <nanoflann.hpp>

namespace {

struct cloud {
    const float *xyz; /* n * 3 */
    size_t n;
    size_t kdtree_get_point_count() const { return n; }
    float kdtree_get_pt(size_t i, size_t d) const { return xyz[i * 3 + d]; }
    template <class BBOX> bool kdtree_get_bbox(BBOX &) const { return false; }
};

using tree_t = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, cloud>, cloud, 3, uint32_t>;

/* k nearest within radius: max-heap of (d2, index) of capacity k; worst = r^2 until full. */
class bounded_knn {
  public:
    using DistanceType = float;
    using IndexType = uint32_t;
    using CountType = size_t;
    bounded_knn(size_t k, float r2, float *d2, uint32_t *idx) : k_(k), r2_(r2), n_(0), d2_(d2), idx_(idx) {}
    size_t size() const { return n_; }
    bool full() const { return n_ == k_; }
    float worstDist() const { return n_ == k_ ? d2_[0] : r2_; }
    bool addPoint(float d, uint32_t i)
    {
        if (d >= worstDist()) return true;
        if (n_ < k_) { /* sift up */
            size_t c = n_++;
            while (c > 0) {
                size_t p = (c - 1) / 2;
                if (d2_[p] >= d) break;
                d2_[c] = d2_[p];
                idx_[c] = idx_[p];
                c = p;
            }
            d2_[c] = d;
            idx_[c] = i;
        } else { /* replace the root, sift down */
            size_t c = 0;
            for (;;) {
                size_t l = 2 * c + 1, r = l + 1, m = c;
                float dm = d;
                if (l < n_ && d2_[l] > dm) { m = l; dm = d2_[l]; }
                if (r < n_ && d2_[r] > dm) { m = r; }
                if (m == c) break;
                d2_[c] = d2_[m];
                idx_[c] = idx_[m];
                c = m;
            }
            d2_[c] = d;
            idx_[c] = i;
        }
        return true;
    }

  private:
    size_t k_;
    float r2_;
    size_t n_;
    float *d2_;
    uint32_t *idx_;
};

struct handle {
    cloud c;
    tree_t *t;
};

} // namespace

extern "C" void *pm_bench_nanoflann_build(const float *xyz, size_t n, int leaf_size)
{
    handle *h = new handle;
    h->c.xyz = xyz;
    h->c.n = n;
    h->t = new tree_t(3, h->c, nanoflann::KDTreeSingleIndexAdaptorParams((size_t)leaf_size));
    return h;
}

/* Returns the number found (<= k) and the largest squared distance among them in *worst_d2
 * (r^2 if fewer than k were found, the same convention as pm_photon_map_knn). */
extern "C" int pm_bench_nanoflann_knn(void *hv, const float q[3], int k, float max_radius, float *d2, uint32_t *idx,
                                      float *worst_d2)
{
    handle *h = static_cast<handle *>(hv);
    bounded_knn rs((size_t)k, max_radius * max_radius, d2, idx);
    h->t->findNeighbors(rs, q, nanoflann::SearchParams(32, 0.0f, false));
    *worst_d2 = rs.full() ? rs.worstDist() : max_radius * max_radius;
    return (int)rs.size();
}

extern "C" size_t pm_bench_nanoflann_bytes(void *hv)
{
    handle *h = static_cast<handle *>(hv);
    return h->t->usedMemory(*h->t);
}

extern "C" void pm_bench_nanoflann_free(void *hv)
{
    handle *h = static_cast<handle *>(hv);
    delete h->t;
    delete h;
}
