// A C ABI over OMPL's ReedsSheppStateSpace::distance, for the side-by-side benchmark
// `cargo bench -p rs-curves --features ompl --bench vs_ompl`. Built by build.rs only when the
// `ompl` feature is on; needs OMPL 1.5 headers and libompl (Debian: libompl-dev).
#include <ompl/base/spaces/ReedsSheppStateSpace.h>

#include <cstddef>
#include <new>

namespace ob = ompl::base;

namespace {
struct Space {
    ob::ReedsSheppStateSpace space;
    ob::State *a;
    ob::State *b;
    explicit Space(double rho) : space(rho), a(space.allocState()), b(space.allocState()) {}
    ~Space() {
        space.freeState(a);
        space.freeState(b);
    }
    static void set(ob::State *s, const double *pose) {
        auto *se2 = s->as<ob::SE2StateSpace::StateType>();
        se2->setXY(pose[0], pose[1]);
        se2->setYaw(pose[2]);
    }
};
}  // namespace

extern "C" {

// A Reeds-Shepp state space of turning radius `rho`, or null if it could not be made.
void *c2g_ompl_rs_new(double rho) {
    try {
        return new Space(rho);
    } catch (...) {
        return nullptr;
    }
}

void c2g_ompl_rs_free(void *space) { delete static_cast<Space *>(space); }

// Writes OMPL's Reeds-Shepp distance of each of the `n` pairs to `out`. `poses` holds the
// pairs as `x0, y0, theta0, x1, y1, theta1`, six doubles each. The loop is here, in C++, so
// that the timing holds no call across the language boundary per pair.
void c2g_ompl_rs_distances(const void *space, const double *poses, std::size_t n, double *out) {
    const auto *sp = static_cast<const Space *>(space);
    for (std::size_t i = 0; i < n; ++i) {
        Space::set(sp->a, poses + 6 * i);
        Space::set(sp->b, poses + 6 * i + 3);
        out[i] = sp->space.distance(sp->a, sp->b);
    }
}
}
