#include "datagen/grasp.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace host3r::datagen {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d random_unit(core::Rng& rng) {
  for (;;) {
    const Vector3d v(rng.normal(), rng.normal(), rng.normal());
    if (v.norm() > 1e-6) return v.normalized();
  }
}

// Segment (0..2) of finger f that vertex v belongs to (its dominant joint), -1 if none.
int finger_segment(const HandModel& hand, int v, int f) {
  const int k = hand.dominant_joint()[v];
  if (k == 0 || (k - 1) / 3 != f) return -1;
  return (k - 1) % 3;
}

struct Placement {
  Matrix3d r;
  Vector3d t;
  Vector3d apply(const Vector3d& p) const { return r * p + t; }
};

// Per-finger closing state: the distances and positions of the finger's vertices at the last
// accepted angles, to detect a step that might tunnel through a thin part.
struct FingerProbe {
  std::vector<int> vertices;
  std::vector<Vector3d> position;
  std::vector<double> distance;
};

constexpr double kProbeRange = 0.02;  // m: bounded query radius while closing

// The open starting pose: small random flexion and spread.
HandPose initial_pose(const HandModel& hand, core::Rng& rng) {
  GraspSynergy syn;
  for (int f = 0; f < 4; ++f) syn.flexion[f] = rng.uniform(0.0, 0.15);
  syn.flexion[static_cast<int>(Finger::kThumb)] = rng.uniform(0.0, 0.2);
  syn.spread = rng.uniform(-0.2, 0.6);
  // The thumb approaches beside the index (little opposition) so that it does not touch
  // first and hold the palm off; closing swings it into opposition.
  syn.thumb_opposition = rng.uniform(0.0, 0.25);
  return hand.pose_from_synergy(syn);
}

// The hand placed off the object, palm facing it along the approach direction `n` (returned),
// fingers across the object's long axis (a wrap) or in a random direction.
Placement initial_placement(const HandModel& hand, const MeshSdf& sdf, core::Rng& rng, const GraspOptions& o,
                            Vector3d& n) {
  const Vector3d lo = sdf.lower(), hi = sdf.upper(), center = 0.5 * (lo + hi), ext = hi - lo;
  const double diag = ext.norm();
  n = random_unit(rng);
  int long_axis = 0;
  ext.maxCoeff(&long_axis);
  const Vector3d across = n.cross(Vector3d::Unit(long_axis));
  Vector3d fingers;
  if (rng.bernoulli(o.wrap_probability) && across.norm() > 0.3) {
    fingers = across.normalized() * (rng.bernoulli(0.5) ? 1.0 : -1.0);
    fingers = Eigen::AngleAxisd(rng.uniform(-0.35, 0.35), n) * fingers;
  } else {
    const Vector3d r = random_unit(rng);
    fingers = (r - n * n.dot(r)).normalized();
    if (!fingers.allFinite()) fingers = n.unitOrthogonal();
  }
  Matrix3d object_axes, hand_axes;
  object_axes << fingers, n, fingers.cross(n);
  hand_axes << hand.finger_direction(), hand.palm_normal(), hand.finger_direction().cross(hand.palm_normal());
  Placement place;
  place.r = object_axes * hand_axes.transpose();
  Vector3d aim = center;
  for (int c = 0; c < 3; ++c) aim[c] += rng.uniform(-0.25, 0.25) * ext[c];
  aim -= n * n.dot(aim - center);
  place.t = aim - n * (diag + 0.05) - place.r * hand.palm_center();
  return place;
}

enum class Approach { kTouched, kMissed, kInside };

// Moves the placement along n by sphere tracing until the hand is within approach_gap of the
// object.
Approach approach(const HandModel& hand, const MeshSdf& sdf, const HandPose& pose, const Vector3d& n,
                  const GraspOptions& o, Placement& place) {
  const Vector3d lo = sdf.lower(), hi = sdf.upper();
  const double diag = (hi - lo).norm();
  HandOutput out = hand.forward(pose, o.shape);
  bool touched = false;
  double travelled = 0.0;
  for (int it = 0; it < 300 && travelled < 2.0 * diag + 0.3; ++it) {
    double dmin = std::numeric_limits<double>::infinity();
    bool inside = false;
    for (const auto& v : out.vertices) {
      const MeshSdf::Result q = sdf.query(place.apply(v), dmin);
      if (!q.found()) continue;
      dmin = std::abs(q.distance);
      inside = inside || q.distance < 0;
    }
    if (inside) return Approach::kInside;  // cannot happen from the start pose; refuse rather than guess
    if (dmin <= o.approach_gap) {
      touched = true;
      break;
    }
    const double step = std::max(dmin - 0.5 * o.approach_gap, 0.5 * o.approach_gap);
    place.t += n * step;
    travelled += step;
  }
  return touched ? Approach::kTouched : Approach::kMissed;
}

// Closes finger f (GraspIt-style: joints flex until a link touches, then it and the proximal
// joints stop), updating `pose`.
void close_finger(const HandModel& hand, const MeshSdf& sdf, const Placement& place, int f, const GraspOptions& o,
                  HandPose& pose) {
  const int nv = static_cast<int>(hand.num_vertices());
  HandOutput out;
  out = hand.forward(pose, o.shape);
  FingerProbe probe;
  for (int v = 0; v < nv; ++v) {
    double w = 0;
    for (int s = 0; s < 3; ++s) w += hand.weights()(v, finger_joint(f, s));
    if (w > 0) probe.vertices.push_back(v);
  }
  for (int v : probe.vertices) {
    const Vector3d p = place.apply(out.vertices[v]);
    probe.position.push_back(p);
    probe.distance.push_back(sdf.query(p, kProbeRange).distance);
  }
  const bool thumb = f == static_cast<int>(Finger::kThumb);
  const std::array<double, 3> velocity = thumb ? std::array<double, 3>{1.0, 0.45, 0.6}
                                               : std::array<double, 3>{1.0, 1.0, 0.75};
  // Joint s moves as base_s + q_s dir_s (rest-frame axis-angle): flexion for the fingers;
  // the thumb's first joint swings into opposition (about the hand's long axis) while flexing.
  std::array<Vector3d, 3> base, dir;
  for (int s = 0; s < 3; ++s) {
    const int k = finger_joint(f, s);
    base[s] = pose.segment<3>(3 * k);
    dir[s] = hand.joint_frame(k).col(0);
  }
  if (thumb) {
    const Vector3d opp_axis = hand.thumb_side().cross(hand.palm_normal()).normalized();
    dir[0] = (1.1 * opp_axis + 0.45 * hand.joint_frame(finger_joint(f, 0)).col(0)).normalized();
  }
  std::array<double, 3> q{};
  std::array<bool, 3> active{true, true, true};
  auto set_finger = [&](HandPose& p, const std::array<double, 3>& angles) {
    for (int s = 0; s < 3; ++s) p.segment<3>(3 * finger_joint(f, s)) = base[s] + angles[s] * dir[s];
  };
  auto joint_ok = [&](int s, double angle) {
    const int k = finger_joint(f, s);
    const Vector3d qa = hand.joint_frame(k).transpose() * (base[s] + angle * dir[s]);
    const JointLimit& lim = hand.joint_limit(k);
    return (qa.array() >= lim.min.array() - 1e-12).all() && (qa.array() <= lim.max.array() + 1e-12).all();
  };
  // Depth of the deepest finger vertex at `angles` (or +inf when a vertex may have crossed a
  // thin wall), with the segment of that vertex. Fills `out` and the candidate probe state.
  std::vector<Vector3d> cand_pos(probe.vertices.size());
  std::vector<double> cand_dist(probe.vertices.size());
  auto depth_at = [&](const std::array<double, 3>& angles, int& link) {
    HandPose p = pose;
    set_finger(p, angles);
    out = hand.forward(p, o.shape);
    double deepest = -std::numeric_limits<double>::infinity();
    link = -1;
    for (size_t i = 0; i < probe.vertices.size(); ++i) {
      const Vector3d x = place.apply(out.vertices[probe.vertices[i]]);
      const double d = sdf.query(x, kProbeRange).distance;
      cand_pos[i] = x;
      cand_dist[i] = d;
      double depth = -d;
      if (d > 0 && probe.distance[i] > 0 && (x - probe.position[i]).norm() > d + probe.distance[i])
        depth = std::numeric_limits<double>::infinity();
      if (depth > deepest) {
        deepest = depth;
        link = finger_segment(hand, probe.vertices[i], f);
      }
    }
    return deepest;
  };
  auto accept = [&](const std::array<double, 3>& angles) {
    q = angles;
    probe.position = cand_pos;
    probe.distance = cand_dist;
  };
  for (int it = 0; it < 400; ++it) {
    std::array<double, 3> trial = q;
    bool moved = false;
    for (int s = 0; s < 3; ++s) {
      if (!active[s]) continue;
      trial[s] = q[s] + o.flex_step * velocity[s];
      if (!joint_ok(s, trial[s])) {
        trial[s] = q[s];
        active[s] = false;
      } else {
        moved = true;
      }
    }
    if (!moved) break;
    int link = -1;
    if (depth_at(trial, link) <= o.stop_penetration) {
      accept(trial);
      continue;
    }
    double safe = 0.0, unsafe = 1.0;
    const std::array<double, 3> q0 = q;
    std::array<double, 3> best = q0;
    std::vector<Vector3d> best_pos;
    std::vector<double> best_dist;
    for (int b = 0; b < o.bisection_steps; ++b) {
      const double mid = 0.5 * (safe + unsafe);
      std::array<double, 3> qm;
      for (int s = 0; s < 3; ++s) qm[s] = q0[s] + mid * (trial[s] - q0[s]);
      int l2 = -1;
      if (depth_at(qm, l2) <= o.stop_penetration) {
        safe = mid;
        best = qm;
        best_pos = cand_pos;
        best_dist = cand_dist;
      } else {
        unsafe = mid;
        link = l2;
      }
    }
    if (safe > 0.0) {
      q = best;
      probe.position = std::move(best_pos);
      probe.distance = std::move(best_dist);
    }
    // GraspIt-style: the touching link's joint and the proximal ones stop.
    const int stop_through = link < 0 ? 2 : link;
    for (int s = 0; s <= stop_through; ++s) active[s] = false;
  }
  set_finger(pose, q);
}

// The grasp's contacts, penetration and normal spread at its final pose.
void evaluate_contacts(const HandModel& hand, const MeshSdf& sdf, const Placement& place, const GraspOptions& o,
                       Grasp& g) {
  const int nv = static_cast<int>(hand.num_vertices());
  const HandOutput out = hand.forward(g.pose, o.shape);
  std::array<Vector3d, kNumFingers + 1> normal_sum;
  std::array<int, kNumFingers + 1> contact_count{};
  for (auto& s : normal_sum) s.setZero();
  double max_pen = -std::numeric_limits<double>::infinity();
  for (int v = 0; v < nv; ++v) {
    const MeshSdf::Result q = sdf.query(place.apply(out.vertices[v]));
    max_pen = std::max(max_pen, -q.distance);
    if (q.distance >= o.contact_distance) continue;
    const int k = hand.dominant_joint()[v];
    const int group = k == 0 ? kNumFingers : (k - 1) / 3;
    normal_sum[group] += q.normal;
    ++contact_count[group];
  }
  Vector3d total = Vector3d::Zero();
  int groups = 0;
  for (int gi = 0; gi <= kNumFingers; ++gi) {
    if (contact_count[gi] == 0) continue;
    total += normal_sum[gi].normalized();
    ++groups;
  }
  for (int f = 0; f < kNumFingers; ++f) {
    g.finger_contact[f] = contact_count[f] > 0;
    g.fingers_in_contact += g.finger_contact[f];
  }
  g.palm_contact = contact_count[kNumFingers] > 0;
  g.normal_spread = groups > 0 ? 1.0 - total.norm() / groups : 0.0;
  g.max_penetration = std::max(0.0, max_pen);
  g.object_from_hand.setIdentity();
  g.object_from_hand.topLeftCorner<3, 3>() = place.r;
  g.object_from_hand.topRightCorner<3, 1>() = place.t;
}

}  // namespace

Grasp grasp_attempt(const HandModel& hand, const MeshSdf& sdf, core::Rng& rng, const GraspOptions& o) {
  Grasp g;
  g.shape = o.shape;
  g.attempts = 1;
  HandPose pose = initial_pose(hand, rng);
  Vector3d n;
  Placement place = initial_placement(hand, sdf, rng, o, n);
  if (approach(hand, sdf, pose, n, o, place) != Approach::kTouched) return g;
  g.reached = true;
  for (int f = 0; f < kNumFingers; ++f) close_finger(hand, sdf, place, f, o, pose);
  g.pose = pose;
  evaluate_contacts(hand, sdf, place, o, g);
  g.score = 0.5 * g.fingers_in_contact / kNumFingers + 0.15 * g.palm_contact + 0.35 * g.normal_spread -
            0.25 * g.max_penetration / o.max_penetration;
  g.valid = g.max_penetration <= o.max_penetration && g.fingers_in_contact >= o.min_fingers;
  return g;
}

Grasp synthesize_grasp(const HandModel& hand, const MeshSdf& object, uint64_t seed, uint64_t index,
                       const GraspOptions& options, GraspAttemptStats* stats) {
  HOST3R_CHECK(options.max_attempts >= 1);
  const core::Rng base(seed, index);
  Grasp best;
  bool have = false;
  int used = 0;
  for (int k = 0; k < options.max_attempts; ++k) {
    core::Rng rng = base.substream(static_cast<uint64_t>(k));
    Grasp g = grasp_attempt(hand, object, rng, options);
    ++used;
    if (stats) {
      ++stats->attempts;
      stats->missed += !g.reached;
      stats->penetrating += g.reached && g.max_penetration > options.max_penetration;
      if (g.reached) ++stats->fingers[g.fingers_in_contact];
      stats->valid += g.valid;
    }
    if (!have || (g.valid && !best.valid) || (g.valid == best.valid && g.score > best.score)) {
      best = g;
      have = true;
    }
    if (best.valid) break;
  }
  best.attempts = used;
  return best;
}

std::vector<Eigen::Vector3d> grasp_vertices(const HandModel& hand, const Grasp& grasp) {
  const HandOutput out = hand.forward(grasp.pose, grasp.shape);
  std::vector<Eigen::Vector3d> v;
  v.reserve(out.vertices.size());
  const Matrix3d r = grasp.object_from_hand.topLeftCorner<3, 3>();
  const Vector3d t = grasp.object_from_hand.topRightCorner<3, 1>();
  for (const auto& p : out.vertices) v.push_back(r * p + t);
  return v;
}

}  // namespace host3r::datagen
