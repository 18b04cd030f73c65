#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tumble::rigsim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-9;

// Clips the ray's parameter range [t0, t1] to the axis-aligned rectangle; false when empty.
bool clip_rect(double xa,
               double ya,
               double xb,
               double yb,
               const Vec3& o,
               const Vec3& d,
               double* t0,
               double* t1) {
    const double lo[2] = {xa, ya}, hi[2] = {xb, yb};
    for (int a = 0; a < 2; ++a) {
        if (std::abs(d[a]) < 1e-15) {
            if (o[a] < lo[a] || o[a] > hi[a]) return false;
            continue;
        }
        double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        *t0 = std::max(*t0, ta);
        *t1 = std::min(*t1, tb);
    }
    return *t0 < *t1;
}

// Walks the cells of a 2-D grid that the ray crosses for t in [t0, t1], in order, calling
// f(ix, iy, t_enter, t_exit); f returns true to stop. Amanatides-Woo traversal.
template <class F>
void dda2d(double gx0,
           double gy0,
           double cell,
           int nx,
           int ny,
           const Vec3& o,
           const Vec3& d,
           double t0,
           double t1,
           F&& f) {
    if (!clip_rect(gx0, gy0, gx0 + nx * cell, gy0 + ny * cell, o, d, &t0, &t1)) return;
    const double px = o.x() + d.x() * t0, py = o.y() + d.y() * t0;
    int ix = std::clamp(static_cast<int>(std::floor((px - gx0) / cell)), 0, nx - 1);
    int iy = std::clamp(static_cast<int>(std::floor((py - gy0) / cell)), 0, ny - 1);
    const int sx = d.x() > 0 ? 1 : -1, sy = d.y() > 0 ? 1 : -1;
    double tmx = kInf, tmy = kInf, tdx = kInf, tdy = kInf;
    if (std::abs(d.x()) > 1e-15) {
        tmx = (gx0 + (ix + (sx > 0 ? 1 : 0)) * cell - o.x()) / d.x();
        tdx = cell / std::abs(d.x());
    }
    if (std::abs(d.y()) > 1e-15) {
        tmy = (gy0 + (iy + (sy > 0 ? 1 : 0)) * cell - o.y()) / d.y();
        tdy = cell / std::abs(d.y());
    }
    double t = t0;
    for (;;) {
        const double tn = std::min({tmx, tmy, t1});
        if (f(ix, iy, t, tn)) return;
        if (tn >= t1) return;
        if (tmx < tmy) {
            ix += sx;
            t = tmx;
            tmx += tdx;
            if (ix < 0 || ix >= nx) return;
        } else {
            iy += sy;
            t = tmy;
            tmy += tdy;
            if (iy < 0 || iy >= ny) return;
        }
    }
}

// Smallest t in [ta, tb] where a2 t^2 + a1 t + a0 crosses from > 0 to <= 0.
bool first_root(double a2, double a1, double a0, double ta, double tb, double* t) {
    const auto f = [&](double x) { return (a2 * x + a1) * x + a0; };
    if (f(ta) <= 0.0) {
        *t = ta;
        return true;
    }
    double r[2];
    int n = 0;
    if (std::abs(a2) < 1e-14) {
        if (std::abs(a1) > 1e-300) r[n++] = -a0 / a1;
    } else {
        const double disc = a1 * a1 - 4.0 * a2 * a0;
        if (disc < 0.0) return false;
        const double q = -0.5 * (a1 + std::copysign(std::sqrt(disc), a1));
        r[n++] = q / a2;
        if (std::abs(q) > 1e-300) r[n++] = a0 / q;
        if (n == 2 && r[1] < r[0]) std::swap(r[0], r[1]);
    }
    for (int i = 0; i < n; ++i) {
        if (r[i] >= ta && r[i] <= tb) {
            *t = r[i];
            return true;
        }
    }
    return false;
}

Vec3 to_box(const Box& b, const Vec3& p) {
    const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
    const Vec3 q = p - b.c_m;
    return {c * q.x() + s * q.y(), -s * q.x() + c * q.y(), q.z()};
}
Vec3 from_box_dir(const Box& b, const Vec3& v) {
    const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
    return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}
void box_xy_bounds(const Box& b, double* x0, double* y0, double* x1, double* y1) {
    const double c = std::abs(std::cos(b.yaw_rad)), s = std::abs(std::sin(b.yaw_rad));
    const double ex = c * b.half_m.x() + s * b.half_m.y();
    const double ey = s * b.half_m.x() + c * b.half_m.y();
    *x0 = b.c_m.x() - ex;
    *x1 = b.c_m.x() + ex;
    *y0 = b.c_m.y() - ey;
    *y1 = b.c_m.y() + ey;
}

}  // namespace

bool Heightfield::inside(double x, double y) const {
    return x >= x0_m && y >= y0_m && x <= x1_m() && y <= y1_m();
}

double Heightfield::height(double x, double y, double* dhdx, double* dhdy) const {
    const double fx = std::clamp((x - x0_m) / cell_m, 0.0, nx - 1.000001);
    const double fy = std::clamp((y - y0_m) / cell_m, 0.0, ny - 1.000001);
    const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
    const double u = fx - ix, v = fy - iy;
    const double h00 = at(ix, iy), h10 = at(ix + 1, iy), h01 = at(ix, iy + 1),
                 h11 = at(ix + 1, iy + 1);
    if (dhdx) *dhdx = ((h10 - h00) * (1 - v) + (h11 - h01) * v) / cell_m;
    if (dhdy) *dhdy = ((h01 - h00) * (1 - u) + (h11 - h10) * u) / cell_m;
    return h00 * (1 - u) * (1 - v) + h10 * u * (1 - v) + h01 * (1 - u) * v + h11 * u * v;
}

void World::finalize(double grid_cell_m) {
    double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
    if (has_terrain) {
        const Heightfield& T = terrain;
        bx_ = (T.nx - 2) / kBlock + 1;
        by_ = (T.ny - 2) / kBlock + 1;
        block_max_m_.assign(static_cast<size_t>(bx_ * by_), -1e30f);
        terrain_max_m_ = -kInf;
        for (int iy = 0; iy < T.ny; ++iy) {
            for (int ix = 0; ix < T.nx; ++ix) {
                const float h = T.h_m[static_cast<size_t>(iy * T.nx + ix)];
                terrain_max_m_ = std::max(terrain_max_m_, static_cast<double>(h));
                // a sample bounds the cells on both sides of it, so every block touching it
                for (int by = std::max(0, (iy - 1) / kBlock); by <= std::min(by_ - 1, iy / kBlock);
                     ++by)
                    for (int bx = std::max(0, (ix - 1) / kBlock);
                         bx <= std::min(bx_ - 1, ix / kBlock);
                         ++bx) {
                        float& m = block_max_m_[static_cast<size_t>(by * bx_ + bx)];
                        m = std::max(m, h);
                    }
            }
        }
        x0 = T.x0_m;
        y0 = T.y0_m;
        x1 = T.x1_m();
        y1 = T.y1_m();
    }
    struct R {
        double x0, y0, x1, y1;
    };
    std::vector<R> rects;
    prim_zmax_ = -1e9;
    for (const Cylinder& c : cylinders) {
        rects.push_back({c.cx_m - c.r_m, c.cy_m - c.r_m, c.cx_m + c.r_m, c.cy_m + c.r_m});
        prim_zmax_ = std::max(prim_zmax_, c.z1_m);
    }
    for (const Box& b : boxes) {
        R r{};
        box_xy_bounds(b, &r.x0, &r.y0, &r.x1, &r.y1);
        rects.push_back(r);
        prim_zmax_ = std::max(prim_zmax_, b.c_m.z() + b.half_m.z());
    }
    for (const R& r : rects) {
        x0 = std::min(x0, r.x0);
        y0 = std::min(y0, r.y0);
        x1 = std::max(x1, r.x1);
        y1 = std::max(y1, r.y1);
    }
    cell_start_.clear();
    cell_ids_.clear();
    if (rects.empty()) {
        gnx_ = gny_ = 0;
        return;
    }
    gcell_ = grid_cell_m;
    gx0_ = x0 - 1e-3;
    gy0_ = y0 - 1e-3;
    gnx_ = static_cast<int>((x1 - gx0_) / gcell_) + 1;
    gny_ = static_cast<int>((y1 - gy0_) / gcell_) + 1;
    std::vector<std::vector<uint32_t>> cells(static_cast<size_t>(gnx_ * gny_));
    for (size_t i = 0; i < rects.size(); ++i) {
        const int ia = std::max(0, static_cast<int>((rects[i].x0 - gx0_) / gcell_));
        const int ib = std::min(gnx_ - 1, static_cast<int>((rects[i].x1 - gx0_) / gcell_));
        const int ja = std::max(0, static_cast<int>((rects[i].y0 - gy0_) / gcell_));
        const int jb = std::min(gny_ - 1, static_cast<int>((rects[i].y1 - gy0_) / gcell_));
        for (int j = ja; j <= jb; ++j)
            for (int k = ia; k <= ib; ++k)
                cells[static_cast<size_t>(j * gnx_ + k)].push_back(static_cast<uint32_t>(i));
    }
    for (const auto& c : cells) {
        cell_start_.push_back(static_cast<uint32_t>(cell_ids_.size()));
        cell_ids_.insert(cell_ids_.end(), c.begin(), c.end());
    }
    cell_start_.push_back(static_cast<uint32_t>(cell_ids_.size()));
}

bool World::raycast(const Vec3& o, const Vec3& d, double max_m, double* range_m) const {
    double best = max_m;
    bool hit = false;
    double t = 0.0;
    if (has_terrain && ray_terrain(o, d, best, &t)) {
        best = t;
        hit = true;
    }
    if (gnx_ > 0 && ray_prims(o, d, best, &t)) {
        best = t;
        hit = true;
    }
    if (hit) *range_m = best;
    return hit;
}

bool World::ray_terrain(const Vec3& o, const Vec3& d, double t_max, double* t_hit) const {
    const Heightfield& T = terrain;
    // Above the highest sample and rising: nothing to hit.
    if (o.z() > terrain_max_m_ && d.z() >= 0.0) return false;
    double t1 = t_max;
    if (d.z() > 0.0) t1 = std::min(t1, (terrain_max_m_ - o.z()) / d.z());
    if (t1 <= 0.0) return false;
    const double c = T.cell_m;
    bool found = false;
    dda2d(T.x0_m,
          T.y0_m,
          c * kBlock,
          bx_,
          by_,
          o,
          d,
          0.0,
          t1,
          [&](int bx, int by, double ta, double tb) {
              const double zmin = o.z() + d.z() * (d.z() < 0.0 ? tb : ta);
              if (zmin > static_cast<double>(block_max_m_[static_cast<size_t>(by * bx_ + bx)]))
                  return false;
              const int cx0 = bx * kBlock, cy0 = by * kBlock;
              const int ncx = std::min(kBlock, T.nx - 1 - cx0);
              const int ncy = std::min(kBlock, T.ny - 1 - cy0);
              dda2d(T.x0_m + cx0 * c,
                    T.y0_m + cy0 * c,
                    c,
                    ncx,
                    ncy,
                    o,
                    d,
                    ta,
                    tb,
                    [&](int lx, int ly, double ca, double cb) {
                        const int ix = cx0 + lx, iy = cy0 + ly;
                        const double h00 = T.at(ix, iy), h10 = T.at(ix + 1, iy),
                                     h01 = T.at(ix, iy + 1), h11 = T.at(ix + 1, iy + 1);
                        const double hmax = std::max({h00, h10, h01, h11});
                        const double za = o.z() + d.z() * ca, zb = o.z() + d.z() * cb;
                        if (std::min(za, zb) > hmax) return false;
                        const double xc = T.x0_m + ix * c, yc = T.y0_m + iy * c;
                        const double u0 = (o.x() - xc) / c, us = d.x() / c;
                        const double v0 = (o.y() - yc) / c, vs = d.y() / c;
                        const double A = h10 - h00, B = h01 - h00, C = h00 - h10 - h01 + h11;
                        const double a2 = -C * us * vs;
                        const double a1 = d.z() - A * us - B * vs - C * (u0 * vs + v0 * us);
                        const double a0 = o.z() - h00 - A * u0 - B * v0 - C * u0 * v0;
                        double t = 0.0;
                        if (first_root(a2, a1, a0, ca, cb, &t)) {
                            *t_hit = t;
                            found = true;
                            return true;
                        }
                        return false;
                    });
              return found;
          });
    return found;
}

bool World::ray_prim(uint32_t id, const Vec3& o, const Vec3& d, double t_max, double* t) const {
    const size_t nc = cylinders.size();
    if (id < nc) {
        const Cylinder& C = cylinders[id];
        double best = t_max;
        bool hit = false;
        const double ox = o.x() - C.cx_m, oy = o.y() - C.cy_m;
        const double a = d.x() * d.x() + d.y() * d.y();
        if (a > 1e-18) {
            const double b = ox * d.x() + oy * d.y();
            const double cc = ox * ox + oy * oy - C.r_m * C.r_m;
            const double disc = b * b - a * cc;
            if (disc >= 0.0) {
                const double ts = (-b - std::sqrt(disc)) / a;
                const double z = o.z() + d.z() * ts;
                if (ts > kEps && ts < best && z >= C.z0_m && z <= C.z1_m) {
                    best = ts;
                    hit = true;
                }
            }
        }
        if (std::abs(d.z()) > 1e-15) {
            for (const double zc : {C.z0_m, C.z1_m}) {
                const double tc = (zc - o.z()) / d.z();
                const double x = ox + d.x() * tc, y = oy + d.y() * tc;
                if (tc > kEps && tc < best && x * x + y * y <= C.r_m * C.r_m) {
                    best = tc;
                    hit = true;
                }
            }
        }
        if (hit) *t = best;
        return hit;
    }
    const Box& B = boxes[id - nc];
    const Vec3 ol = to_box(B, o);
    const double c = std::cos(B.yaw_rad), s = std::sin(B.yaw_rad);
    const Vec3 dl(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
    double tn = -kInf, tf = kInf;
    for (int a = 0; a < 3; ++a) {
        if (std::abs(dl[a]) < 1e-15) {
            if (std::abs(ol[a]) > B.half_m[a]) return false;
            continue;
        }
        double ta = (-B.half_m[a] - ol[a]) / dl[a], tb = (B.half_m[a] - ol[a]) / dl[a];
        if (ta > tb) std::swap(ta, tb);
        tn = std::max(tn, ta);
        tf = std::min(tf, tb);
    }
    if (tn > tf || tn <= kEps || tn >= t_max) return false;
    *t = tn;
    return true;
}

bool World::ray_prims(const Vec3& o, const Vec3& d, double t_max, double* t_hit) const {
    double t1 = t_max;
    if (o.z() > prim_zmax_ && d.z() >= 0.0) return false;
    if (d.z() > 0.0) t1 = std::min(t1, (prim_zmax_ - o.z()) / d.z() + 1e-6);
    double best = t1;
    bool found = false;
    dda2d(gx0_, gy0_, gcell_, gnx_, gny_, o, d, 0.0, t1, [&](int ix, int iy, double, double tb) {
        const size_t cell = static_cast<size_t>(iy * gnx_ + ix);
        for (uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
            double t = 0.0;
            if (ray_prim(cell_ids_[k], o, d, best, &t)) {
                best = t;
                found = true;
            }
        }
        return found && best <= tb;
    });
    if (found) *t_hit = best;
    return found;
}

Contact World::contact(const Vec3& p) const {
    Contact best;
    best.depth_m = -kInf;
    if (has_terrain) {
        double gx = 0.0, gy = 0.0;
        const double h = terrain.height(p.x(), p.y(), &gx, &gy);
        const Vec3 n = Vec3(-gx, -gy, 1.0).normalized();
        best.depth_m = (h - p.z()) * n.z();  // vertical depth projected on the normal
        best.n = n;
    }
    if (gnx_ == 0) return best;
    const int ix = static_cast<int>(std::floor((p.x() - gx0_) / gcell_));
    const int iy = static_cast<int>(std::floor((p.y() - gy0_) / gcell_));
    if (ix < 0 || iy < 0 || ix >= gnx_ || iy >= gny_) return best;
    const size_t cell = static_cast<size_t>(iy * gnx_ + ix);
    const size_t nc = cylinders.size();
    for (uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
        const uint32_t id = cell_ids_[k];
        if (id < nc) {
            const Cylinder& C = cylinders[id];
            const double dx = p.x() - C.cx_m, dy = p.y() - C.cy_m;
            const double rho = std::sqrt(dx * dx + dy * dy);
            if (rho >= C.r_m || p.z() < C.z0_m || p.z() > C.z1_m) continue;
            double dep = C.r_m - rho;
            Vec3 n = rho > 1e-9 ? Vec3(dx / rho, dy / rho, 0.0) : Vec3::UnitX();
            if (C.z1_m - p.z() < dep) {
                dep = C.z1_m - p.z();
                n = Vec3::UnitZ();
            }
            if (dep > best.depth_m) best = {dep, n};
        } else {
            const Box& B = boxes[id - nc];
            const Vec3 l = to_box(B, p);
            int axis = -1;
            double dep = kInf;
            for (int a = 0; a < 3; ++a) {
                const double da = B.half_m[a] - std::abs(l[a]);
                if (da <= 0.0) {
                    axis = -1;
                    break;
                }
                if (da < dep) {
                    dep = da;
                    axis = a;
                }
            }
            if (axis < 0 || dep <= best.depth_m) continue;
            Vec3 nl = Vec3::Zero();
            nl[axis] = l[axis] >= 0.0 ? 1.0 : -1.0;
            best = {dep, from_box_dir(B, nl)};
        }
    }
    return best;
}

int World::convex_contacts(const ConvexBody& b, ContactPoint* out, int max) const {
    int n_out = 0;
    const Vec3& c = b.centre_m;
    if (has_terrain && max > 0) {
        const Heightfield& G = has_soil ? soil : terrain;
        // The plane the body meets is the terrain's at the scale of its footprint: the normal
        // from central differences over the body's radius. (The bilinear cells' own gradients
        // jump at every cell border; under a flat-bottomed cage such a jump would move the
        // support point across the face to a spot a grass-blade higher: a force step.)
        const double d = std::max(b.radius_m, G.cell_m);
        const auto normal_at = [&](double x, double y) -> Vec3 {
            const double gx = (G.height(x + d, y) - G.height(x - d, y)) / (2.0 * d);
            const double gy = (G.height(x, y + d) - G.height(x, y - d)) / (2.0 * d);
            return Vec3(-gx, -gy, 1.0).normalized();
        };
        Vec3 n = normal_at(c.x(), c.y());
        // Far above the tangent plane under the centre (with 0.1 m for the terrain's curvature
        // across the body): no contact.
        if ((c.z() - G.height(c.x(), c.y())) * n.z() < b.radius_m + 0.1) {
            Vec3 s = c;
            for (int it = 0; it < 3; ++it) {  // the plane under the support point, settled
                s = b.support(-n);
                n = normal_at(s.x(), s.y());
            }
            s = b.support(-n);
            const double depth = (G.height(s.x(), s.y()) - s.z()) * n.z();
            if (depth > 0.0) out[n_out++] = {s, n, depth};
        }
    }
    if (gnx_ == 0) return n_out;
    const double R = b.radius_m;
    const int ia = std::max(0, static_cast<int>(std::floor((c.x() - R - gx0_) / gcell_)));
    const int ib = std::min(gnx_ - 1, static_cast<int>(std::floor((c.x() + R - gx0_) / gcell_)));
    const int ja = std::max(0, static_cast<int>(std::floor((c.y() - R - gy0_) / gcell_)));
    const int jb = std::min(gny_ - 1, static_cast<int>(std::floor((c.y() + R - gy0_) / gcell_)));
    uint32_t seen[32];
    int n_seen = 0;
    const size_t nc = cylinders.size();
    for (int j = ja; j <= jb; ++j)
        for (int i = ia; i <= ib; ++i) {
            const size_t cell = static_cast<size_t>(j * gnx_ + i);
            for (uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
                const uint32_t id = cell_ids_[k];
                if (std::find(seen, seen + n_seen, id) != seen + n_seen) continue;
                if (n_seen < 32) seen[n_seen++] = id;
                if (n_out >= max) return n_out;
                if (id < nc) {
                    const Cylinder& C = cylinders[id];
                    const double dx = c.x() - C.cx_m, dy = c.y() - C.cy_m;
                    const double rho = std::sqrt(dx * dx + dy * dy);
                    if (rho > C.r_m + R || rho < 1e-9 || c.z() - R > C.z1_m || c.z() + R < C.z0_m)
                        continue;
                    const Vec3 n(dx / rho, dy / rho, 0.0);
                    const Vec3 s = b.support(-n);
                    const double depth =
                        C.r_m - ((s.x() - C.cx_m) * n.x() + (s.y() - C.cy_m) * n.y());
                    if (depth > 0.0 && s.z() >= C.z0_m && s.z() <= C.z1_m)
                        out[n_out++] = {s, n, depth};
                    continue;
                }
                const Box& B = boxes[id - nc];
                const Vec3 lc = to_box(B, c);
                if ((lc.cwiseAbs() - B.half_m).maxCoeff() > R) continue;
                // Separating-axis test on the three faces that look at the body.
                double best = kInf;
                ContactPoint cp{};
                for (int a = 0; a < 3; ++a) {
                    Vec3 nl = Vec3::Zero();
                    nl[a] = lc[a] >= 0.0 ? 1.0 : -1.0;
                    const Vec3 nw = from_box_dir(B, nl);
                    const Vec3 s = b.support(-nw);
                    const double pen = B.half_m[a] - nl[a] * to_box(B, s)[a];
                    if (pen <= 0.0) {
                        best = kInf;
                        break;
                    }
                    if (pen < best) {
                        best = pen;
                        cp = {s, nw, pen};
                    }
                }
                if (best < kInf) out[n_out++] = cp;
            }
        }
    return n_out;
}

std::vector<Eigen::Vector3f> World::sample_surfaces(double spacing_m,
                                                    const std::vector<Eigen::Vector2d>& keep_xy,
                                                    double keep_radius_m) const {
    // Mask of 1 m cells within keep_radius of a centre, so each sample is an O(1) test.
    const double mc = 1.0;
    double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
    for (const auto& k : keep_xy) {
        x0 = std::min(x0, k.x() - keep_radius_m);
        y0 = std::min(y0, k.y() - keep_radius_m);
        x1 = std::max(x1, k.x() + keep_radius_m);
        y1 = std::max(y1, k.y() + keep_radius_m);
    }
    std::vector<Eigen::Vector3f> out;
    if (keep_xy.empty()) return out;
    const int mx = static_cast<int>((x1 - x0) / mc) + 1, my = static_cast<int>((y1 - y0) / mc) + 1;
    std::vector<uint8_t> mask(static_cast<size_t>(mx * my), 0);
    const int rr = static_cast<int>(keep_radius_m / mc) + 1;
    for (const auto& k : keep_xy) {
        const int cx = static_cast<int>((k.x() - x0) / mc),
                  cy = static_cast<int>((k.y() - y0) / mc);
        for (int j = std::max(0, cy - rr); j <= std::min(my - 1, cy + rr); ++j)
            for (int i = std::max(0, cx - rr); i <= std::min(mx - 1, cx + rr); ++i) {
                const double ex = x0 + (i + 0.5) * mc - k.x(), ey = y0 + (j + 0.5) * mc - k.y();
                if (ex * ex + ey * ey <= keep_radius_m * keep_radius_m)
                    mask[static_cast<size_t>(j * mx + i)] = 1;
            }
    }
    const auto keep = [&](double x, double y) {
        const int i = static_cast<int>(std::floor((x - x0) / mc));
        const int j = static_cast<int>(std::floor((y - y0) / mc));
        return i >= 0 && j >= 0 && i < mx && j < my && mask[static_cast<size_t>(j * mx + i)];
    };
    const auto add = [&](const Vec3& p) {
        if (keep(p.x(), p.y())) out.emplace_back(p.cast<float>());
    };
    if (has_terrain) {
        const Heightfield& T = terrain;
        for (double y = T.y0_m; y <= T.y1_m(); y += spacing_m)
            for (double x = T.x0_m; x <= T.x1_m(); x += spacing_m)
                if (keep(x, y))
                    out.emplace_back(Eigen::Vector3f(static_cast<float>(x),
                                                     static_cast<float>(y),
                                                     static_cast<float>(T.height(x, y))));
    }
    for (const Cylinder& C : cylinders) {
        const int na = std::max(8, static_cast<int>(2.0 * M_PI * C.r_m / spacing_m));
        for (double z = C.z0_m; z <= C.z1_m; z += spacing_m)
            for (int a = 0; a < na; ++a) {
                const double ang = 2.0 * M_PI * a / na;
                add({C.cx_m + C.r_m * std::cos(ang), C.cy_m + C.r_m * std::sin(ang), z});
            }
    }
    for (const Box& B : boxes) {
        for (int axis = 0; axis < 3; ++axis) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            for (const double sgn : {-1.0, 1.0})
                for (double a = -B.half_m[u]; a <= B.half_m[u]; a += spacing_m)
                    for (double b = -B.half_m[v]; b <= B.half_m[v]; b += spacing_m) {
                        Vec3 l;
                        l[axis] = sgn * B.half_m[axis];
                        l[u] = a;
                        l[v] = b;
                        add(B.c_m + from_box_dir(B, l));
                    }
        }
    }
    return out;
}

}  // namespace tumble::rigsim
