// Centre of mass, support-triangle stability margins and capsule self-collision clearance.
#include "gait/statics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace crawl6::gait {

using Eigen::Vector2d;
using Eigen::Vector3d;

Vector3d centre_of_mass_base_m(const RobotDescription& d, const MotorAngles& q,
                               const std::array<LegPose, kLegCount>& legs) {
  Vector3d moment = d.base.mass_kg * d.base.com_m;
  double mass = d.base.mass_kg;
  for (int i = 0; i < kServoCount; ++i) {
    const ServoDescription& s = d.servos[i];
    Vector3d com = s.axis_point_m +
                   Eigen::AngleAxisd(q[i], s.axis) * (s.link_com_at_q0_m - s.axis_point_m);
    moment += s.link_mass_kg * com;
    mass += s.link_mass_kg;
  }
  for (int leg = 0; leg < kLegCount; ++leg) {
    const LegPose& p = legs[leg];
    moment += d.rod.mass_kg * (p.foot_centre_m + d.rod.com_rod_s_m * p.rod_direction);
    mass += d.rod.mass_kg;
    for (int k = 0; k < kLinksPerLeg; ++k) {
      double m = d.legs[leg].links[k].mass_kg;
      moment += m * 0.5 * (p.servo_point_m[k] + p.rod_point_m[k]);
      mass += m;
    }
  }
  return mass > 0 ? Vector3d(moment / mass) : d.base.com_m;
}

Vector3d centre_of_mass_world_m(const RobotDescription& d, const IkResult& stance) {
  return stance.base.position_m +
         stance.base.rotation * centre_of_mass_base_m(d, stance.q_rad, stance.legs);
}

namespace {

double cross2(const Vector2d& a, const Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double point_segment_distance(const Vector2d& p, const Vector2d& a, const Vector2d& b) {
  Vector2d ab = b - a;
  double len2 = ab.squaredNorm();
  double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

}  // namespace

double closest_edge_margin_m(const Vector2d& p, const std::array<Vector2d, 3>& t) {
  double area2 = cross2(t[1] - t[0], t[2] - t[0]);
  double orient = area2 >= 0 ? 1.0 : -1.0;
  bool inside = std::fabs(area2) > 1e-18;
  double edge_min = std::numeric_limits<double>::infinity();
  double outside_dist = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 3; ++e) {
    const Vector2d& a = t[e];
    const Vector2d& b = t[(e + 1) % 3];
    double len = (b - a).norm();
    double signed_dist = len > 0 ? orient * cross2(b - a, p - a) / len : 0.0;
    if (signed_dist < 0) inside = false;
    edge_min = std::min(edge_min, signed_dist);
    outside_dist = std::min(outside_dist, point_segment_distance(p, a, b));
  }
  return inside ? edge_min : -outside_dist;
}

double support_margin_m(const Vector2d& p, const Vector2d* points, int count) {
  // Andrew's monotone chain on <= 4 points, counter-clockwise, collinear points dropped.
  count = std::max(1, std::min(count, 4));
  Vector2d pts[4];
  // Insertion sort by (x, y): four points at most.
  for (int i = 0; i < count; ++i) {
    int j = i;
    while (j > 0 && (points[i].x() < pts[j - 1].x() || (points[i].x() == pts[j - 1].x() && points[i].y() < pts[j - 1].y()))) {
      pts[j] = pts[j - 1];
      --j;
    }
    pts[j] = points[i];
  }
  Vector2d hull[8];
  int h = 0;
  for (int pass = 0; pass < 2; ++pass) {
    const int start = h;
    for (int k = 0; k < count; ++k) {
      const Vector2d& q = pass == 0 ? pts[k] : pts[count - 1 - k];
      while (h >= start + 2 && cross2(hull[h - 1] - hull[h - 2], q - hull[h - 2]) <= 0) --h;
      hull[h++] = q;
    }
    --h;  // the last point starts the other chain
  }
  double dist = std::numeric_limits<double>::infinity();
  bool inside = h >= 3;
  for (int i = 0; i < h; ++i) {
    const Vector2d& a = hull[i];
    const Vector2d& b = hull[(i + 1) % h];
    dist = std::min(dist, point_segment_distance(p, a, b));
    if (cross2(b - a, p - a) < 0) inside = false;
  }
  if (h < 2) dist = (p - hull[0]).norm();
  return inside ? dist : -dist;
}

StabilityReport stability(const Vector3d& com_world_m, const std::array<Vector2d, kLegCount>& feet) {
  StabilityReport r;
  r.com_world_m = com_world_m;
  r.com_xy_m = com_world_m.head<2>();
  for (int f = 0; f < kLegCount; ++f) {
    SupportTriangle& t = r.sp[f];
    t.lifted_leg = f;
    for (int k = 0; k < 3; ++k) {
      t.legs[k] = (f + 1 + k) % kLegCount;
      t.vertices_xy_m[k] = feet[t.legs[k]];
    }
    t.margin_m = closest_edge_margin_m(r.com_xy_m, t.vertices_xy_m);
    t.contains_com = t.margin_m > 0;
  }
  return r;
}

StabilityReport stability(const RobotDescription& d, const IkResult& stance) {
  std::array<Vector2d, kLegCount> feet;
  for (int i = 0; i < kLegCount; ++i) feet[i] = stance.foot_centre_world_m(i).head<2>();
  return stability(centre_of_mass_world_m(d, stance), feet);
}

const char* part_name(int part) { return part == kRodPart ? "rod" : link_role_name(part); }

// Closest points of two segments (Ericson, Real-Time Collision Detection, 5.1.9).
double segment_distance_m(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                          const Vector3d& q1) {
  const double eps = 1e-18;
  Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= eps && e <= eps) return r.norm();
  if (a <= eps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    double c = d1.dot(r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > eps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

ClearanceReport self_clearance(const RobotDescription& d,
                               const std::array<LegPose, kLegCount>& legs) {
  struct Capsule {
    Vector3d a, b;
    double radius_m;
  };
  std::array<std::array<Capsule, kPartsPerLeg>, kLegCount> caps;
  for (int leg = 0; leg < kLegCount; ++leg) {
    for (int k = 0; k < kLinksPerLeg; ++k)
      caps[leg][k] = {legs[leg].servo_point_m[k], legs[leg].rod_point_m[k],
                      d.legs[leg].links[k].capsule_radius_m};
    caps[leg][kRodPart] = {legs[leg].foot_centre_m, legs[leg].rod_top_m(d.rod.length_m),
                           d.rod.capsule_radius_m};
  }
  ClearanceReport r;
  r.min_clearance_m = std::numeric_limits<double>::infinity();
  for (int la = 0; la < kLegCount; ++la)
    for (int lb = la + 1; lb < kLegCount; ++lb)
      for (int pa = 0; pa < kPartsPerLeg; ++pa)
        for (int pb = 0; pb < kPartsPerLeg; ++pb) {
          const Capsule& A = caps[la][pa];
          const Capsule& B = caps[lb][pb];
          double c = segment_distance_m(A.a, A.b, B.a, B.b) - A.radius_m - B.radius_m;
          if (c < r.min_clearance_m) {
            r.min_clearance_m = c;
            r.leg_a = la;
            r.part_a = pa;
            r.leg_b = lb;
            r.part_b = pb;
          }
        }
  r.ok = r.min_clearance_m >= d.min_clearance_m;
  return r;
}

}  // namespace crawl6::gait
