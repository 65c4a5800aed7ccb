// lwl2_ros.core._native: the per-frame LWL² step in one native call (DESIGN §7).
//
// The Python chain crosses into Pinocchio, coal, scipy and numpy some 300 times per frame, and each crossing
// runs cold inside a stream (README, latency analysis). This module keeps the same algorithms on the same
// libraries (Pinocchio kinematics, coal capsule distances and the URDF geometry's collision check through
// Pinocchio's broad phase) behind five objects:
//
//   Robot:  the robot's reduced model, its capsules and the exact URDF geometry; the feasibility verdict of
//           `FeasibilityChecker.feasible_clearance` and the capsule clearance of `CapsuleModel.min_distance`.
//   Lookup: `Lwl2Lookup.query` with `JoiRefiner.refine` after the k-NN (linear fit or K..1 averages, refinement,
//           each candidate checked).
//   Swept:  `SweptChecker.certify`, the certificate that a straight joint-space segment stays capsule-free (the
//           motion between two commands, and the planner's transition lines).
//   Limiter: `CommandLimiter.step`'s motion, fast check and swept check.
//   Frames: `frame_features` and `TargetBuilder.frame_targets` of one skeleton frame.
//
// All are built from the Python objects (lwl2_ros/core/native.py), which stay the reference: the tests
// compare every answer with the Python implementation's.

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/geometry.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/collision/broadphase-manager.hpp>
#include <pinocchio/collision/broadphase.hpp>
#include <pinocchio/collision/collision.hpp>
#include <pinocchio/collision/distance.hpp>
#include <pinocchio/geometry.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <coal/broadphase/broadphase_dynamic_AABB_tree.h>


namespace py = pybind11;
namespace pin = pinocchio;

using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using BroadPhase = pin::BroadPhaseManagerTpl<coal::DynamicAABBTreeCollisionManager>;

namespace {

void require_size(const VectorXd& v, int n, const char* what) {
  if (v.size() != n)
    throw std::invalid_argument(std::string(what) + " has " + std::to_string(v.size()) + " values, expected " +
                                std::to_string(n));
}

// ------------------------------------------------------------------------------------------------ Robot
class Robot {
 public:
  // model, capsules, exact: the Python objects' serialisations (`saveToString`) of the reduced model, the
  // capsule geometry and the URDF's collision geometry with their checked pairs; perm: (n,) Pinocchio q index of
  // each controlled joint; lower/upper: (n,) limits in controlled order; tolerance: `limits.LIMIT_TOLERANCE`.
  // (The capsules' margin comes with each call: it follows the Python capsule model's.)
  Robot(const std::string& model, const std::string& capsules, const std::string& exact, const std::vector<int>& perm,
        const VectorXd& lower, const VectorXd& upper, double tolerance)
      : perm_(perm), lower_(lower), upper_(upper), tolerance_(tolerance) {
    if (!(tolerance_ >= 0.0) || !std::isfinite(tolerance_))
      throw std::invalid_argument("the limit tolerance must be a finite value >= 0");
    model_.loadFromString(model);
    caps_model_.loadFromString(capsules);
    exact_model_ = std::make_unique<pin::GeometryModel>();
    exact_model_->loadFromString(exact);
    n_ = static_cast<int>(perm_.size());
    if (model_.nq != n_ || lower_.size() != n_ || upper_.size() != n_)
      throw std::invalid_argument("the model does not have the controlled joints' size");
    identity_ = true;
    for (int i = 0; i < n_; ++i) identity_ = identity_ && perm_[i] == i;
    data_ = std::make_unique<pin::Data>(model_);
    caps_data_ = std::make_unique<pin::GeometryData>(caps_model_);
    for (auto& req : caps_data_->distanceRequests) req.enable_signed_distance = true;
    exact_data_ = std::make_unique<pin::GeometryData>(*exact_model_);
    broad_ = std::make_unique<BroadPhase>(&model_, exact_model_.get(), exact_data_.get());
    qp_.resize(n_);
  }

  int n() const { return n_; }

  // Controlled order → Pinocchio's q order.
  const VectorXd& to_pin(const VectorXd& q) {
    if (identity_) return q;
    for (int i = 0; i < n_; ++i) qp_[perm_[i]] = q[i];
    return qp_;
  }
  VectorXd from_pin(const VectorXd& qp) const {
    if (identity_) return qp;
    VectorXd q(n_);
    for (int i = 0; i < n_; ++i) q[i] = qp[perm_[i]];
    return q;
  }

  // lower - tolerance <= q <= upper + tolerance for every joint (`FeasibilityChecker.within_limits`).
  bool within_limits(const VectorXd& q) const {
    if (q.size() != n_) return false;
    for (int i = 0; i < n_; ++i)
      if (!(lower_[i] - tolerance_ <= q[i] && q[i] <= upper_[i] + tolerance_)) return false;  // NaN is outside
    return true;
  }

  int n_pairs() const { return static_cast<int>(caps_model_.collisionPairs.size()); }

  // FK and the capsules' placements at q, for `pair_distance` (what `computeDistances` does before its pairs).
  void place_capsules(const VectorXd& q) {
    pin::forwardKinematics(model_, *data_, to_pin(q));
    pin::updateGeometryPlacements(model_, *data_, caps_model_, *caps_data_);
  }

  // Signed distance of capsule pair k at the pose of the last `place_capsules`.
  double pair_distance(int k) {
    return pin::computeDistance(caps_model_, *caps_data_, static_cast<std::size_t>(k)).min_distance;
  }

  // Smallest capsule signed distance and its pair index; FK included.
  std::pair<double, int> min_distance(const VectorXd& q) {
    require_size(q, n_, "pose");
    std::size_t k = pin::computeDistances(model_, *data_, caps_model_, *caps_data_, to_pin(q));
    return {caps_data_->distanceResults[k].min_distance, static_cast<int>(k)};
  }

  bool exact_in_collision(const VectorXd& q) {
    require_size(q, n_, "pose");
    return pin::computeCollisions(model_, *data_, *broad_, to_pin(q), true);
  }

  // The capsule clearance of a feasible pose (limits, capsules at least `margin` apart, exact geometry free),
  // nothing when it is not feasible: `FeasibilityChecker.feasible_clearance` in one call.
  std::optional<double> feasible_clearance(const VectorXd& q, double margin) {
    if (!within_limits(q)) return std::nullopt;
    pin::forwardKinematics(model_, *data_, to_pin(q));
    pin::updateGeometryPlacements(model_, *data_, caps_model_, *caps_data_);
    std::size_t k = pin::computeDistances(caps_model_, *caps_data_);
    double d = caps_data_->distanceResults[k].min_distance;
    if (d < margin) return std::nullopt;
    pin::updateGeometryPlacements(model_, *data_, *exact_model_, *exact_data_);
    broad_->update(false);
    if (pin::computeCollisions(*broad_, true)) return std::nullopt;
    return d;
  }

  const pin::Model& model() const { return model_; }
  pin::Data& data() { return *data_; }
  const VectorXd& lower() const { return lower_; }
  const VectorXd& upper() const { return upper_; }

 private:
  pin::Model model_;
  std::unique_ptr<pin::Data> data_;
  pin::GeometryModel caps_model_;
  std::unique_ptr<pin::GeometryData> caps_data_;
  std::unique_ptr<pin::GeometryModel> exact_model_;
  std::unique_ptr<pin::GeometryData> exact_data_;
  std::unique_ptr<BroadPhase> broad_;
  std::vector<int> perm_;
  VectorXd lower_, upper_, qp_;
  double tolerance_ = 0;
  int n_ = 0;
  bool identity_ = true;
};

using Neighbours = std::vector<std::pair<double, unsigned>>;  // (distance, bank index), nearest first

// ------------------------------------------------------------------------------------------------ Swept
// `SweptChecker.certify`: every capsule pair's signed distance stays >= threshold on q0 -> q1, certified per pair
// by the motion bounds (a piece [ta, tb] is certified for pair p when its two end slacks add up to at least
// L_p (tb - ta), L_p = B_p |q1 - q0|), else bisected, within a depth and a number of evaluated poses. The same
// rule, arithmetic and order of work as the Python reference (lwl2_ros/core/safety/swept.py).
class Swept {
 public:
  enum Status { Free = 0, Collision = 1, Uncertified = 2, Limits = 3, Malformed = 4 };
  using Result = std::tuple<int, int, double, double, int>;  // (status, pair, t, distance, evaluations)

  // bounds: (n_pairs, n) how fast each capsule pair's distance can change per radian of each joint.
  Swept(Robot& robot, const RowMatrix& bounds, double threshold, int max_depth, int max_evaluations)
      : robot_(robot), bounds_(bounds), threshold_(threshold), max_depth_(max_depth),
        max_evaluations_(max_evaluations) {
    if (bounds_.cols() != robot.n() || bounds_.rows() != robot.n_pairs())
      throw std::invalid_argument("swept check needs (n_pairs, n) bounds");
    if (!(threshold_ >= 0.0) || !std::isfinite(threshold_) || max_depth_ < 0 || max_evaluations_ < 2)
      throw std::invalid_argument("swept check needs a threshold >= 0, a depth >= 0 and at least 2 evaluations");
  }

  // d0, d1: the ends' smallest capsule signed distances (or lower bounds), NaN when unknown.
  Result check(const VectorXd& q0, const VectorXd& q1, double d0, double d1) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double thr = threshold_;
    const int n = robot_.n();
    if (q0.size() != n || q1.size() != n || !q0.allFinite() || !q1.allFinite()) return {Malformed, -1, nan, nan, 0};
    if (!robot_.within_limits(q0) || !robot_.within_limits(q1)) return {Limits, -1, nan, nan, 0};
    VectorXd delta = q1 - q0;
    VectorXd rate = bounds_ * delta.cwiseAbs();  // (n_pairs,)
    std::vector<int> open;
    const bool known = d0 - thr >= 0.0 && d1 - thr >= 0.0;  // false for NaN
    for (int p = 0; p < rate.size(); ++p)
      if (!known || (d0 - thr) + (d1 - thr) < rate[p]) open.push_back(p);
    if (open.empty()) return {Free, -1, nan, nan, 0};
    int evaluations = 2;
    std::vector<double> ends[2];
    for (int e = 0; e < 2; ++e) {
      robot_.place_capsules(e == 0 ? q0 : q1);
      ends[e].resize(open.size());
      for (std::size_t i = 0; i < open.size(); ++i) ends[e][i] = robot_.pair_distance(open[i]) - thr;
      std::size_t k = argmin(ends[e]);
      if (ends[e][k] < 0.0) return {Collision, open[k], static_cast<double>(e), ends[e][k] + thr, evaluations};
    }
    struct Piece {
      double ta, tb;
      std::vector<int> pairs;
      std::vector<double> da, db;
      int depth;
    };
    std::vector<Piece> stack;
    stack.push_back({0.0, 1.0, std::move(open), std::move(ends[0]), std::move(ends[1]), 0});
    std::vector<double> gap;
    VectorXd q(n);
    while (!stack.empty()) {
      Piece piece = std::move(stack.back());
      stack.pop_back();
      const double h = piece.tb - piece.ta;
      std::size_t kept = 0;  // keep the pairs this piece does not certify, in order
      for (std::size_t i = 0; i < piece.pairs.size(); ++i) {
        if (piece.da[i] + piece.db[i] < rate[piece.pairs[i]] * h) {
          piece.pairs[kept] = piece.pairs[i];
          piece.da[kept] = piece.da[i];
          piece.db[kept] = piece.db[i];
          ++kept;
        }
      }
      if (kept == 0) continue;
      piece.pairs.resize(kept);
      piece.da.resize(kept);
      piece.db.resize(kept);
      if (piece.depth >= max_depth_ || evaluations >= max_evaluations_) {
        gap.resize(kept);
        for (std::size_t i = 0; i < kept; ++i) gap[i] = piece.da[i] + piece.db[i] - rate[piece.pairs[i]] * h;
        std::size_t k = argmin(gap);
        return {Uncertified, piece.pairs[k], 0.5 * (piece.ta + piece.tb), std::min(piece.da[k], piece.db[k]) + thr,
                evaluations};
      }
      const double tm = 0.5 * (piece.ta + piece.tb);
      for (int j = 0; j < n; ++j) q[j] = q0[j] + tm * delta[j];
      robot_.place_capsules(q);
      std::vector<double> dm(kept);
      for (std::size_t i = 0; i < kept; ++i) dm[i] = robot_.pair_distance(piece.pairs[i]) - thr;
      ++evaluations;
      std::size_t k = argmin(dm);
      if (dm[k] < 0.0) return {Collision, piece.pairs[k], tm, dm[k] + thr, evaluations};
      Piece right{tm, piece.tb, piece.pairs, dm, std::move(piece.db), piece.depth + 1};
      Piece left{piece.ta, tm, std::move(piece.pairs), std::move(piece.da), std::move(dm), piece.depth + 1};
      stack.push_back(std::move(right));
      stack.push_back(std::move(left));
    }
    return {Free, -1, nan, nan, evaluations};
  }

  bool is_free(const VectorXd& q0, const VectorXd& q1, double d0, double d1) {
    return std::get<0>(check(q0, q1, d0, d1)) == Free;
  }

 private:
  // The first index of the smallest value (numpy's argmin).
  static std::size_t argmin(const std::vector<double>& v) {
    std::size_t k = 0;
    for (std::size_t i = 1; i < v.size(); ++i)
      if (v[i] < v[k]) k = i;
    return k;
  }

  Robot& robot_;
  RowMatrix bounds_;
  double threshold_;
  int max_depth_, max_evaluations_;
};

// ------------------------------------------------------------------------------------------------ Limiter
// `CommandLimiter.step`'s motion and fast check: the next command towards a target within the velocity and
// acceleration limits, its feasibility and (with a Swept) the certificate of the motion from the last command.
class Limiter {
 public:
  // vmax (n,) the velocity limits used [rad/s], amax the acceleration limit [rad/s²] of every joint, tolerance
  // `limits.STEP_TOLERANCE`, swept the segment check (or none).
  Limiter(Robot& robot, const VectorXd& vmax, double amax, double tolerance, Swept* swept)
      : robot_(robot), vmax_(vmax), amax_(amax), tolerance_(tolerance), swept_(swept) {
    if (vmax_.size() != robot.n() || !(vmax_.array() > 0).all() || !(amax_ > 0))
      throw std::invalid_argument("limiter needs (n,) positive velocity limits and a positive acceleration");
    if (!(tolerance_ >= 0.0) || !std::isfinite(tolerance_))
      throw std::invalid_argument("the step tolerance must be a finite value >= 0");
    alpha_ = amax_ / vmax_.maxCoeff();
  }

  // From (q, v) towards target, dt seconds on (already clamped to (0, period]): (q_next, v_next, within the
  // velocity limits, clearance when feasible, the swept check of q -> q_next when feasible and a Swept is set).
  // q_next is the motion's next pose even when refused; d_prev: q's capsule clearance (NaN when unknown).
  std::tuple<VectorXd, VectorXd, bool, std::optional<double>, std::optional<Swept::Result>> step(
      const VectorXd& q, const VectorXd& v, const VectorXd& target, double dt, double margin, bool check,
      double d_prev) {
    const int n = robot_.n();
    require_size(q, n, "pose");
    require_size(v, n, "velocity");
    require_size(target, n, "target");
    VectorXd error = target - q;
    double reach = (error.cwiseAbs().array() / vmax_.array()).maxCoeff();
    VectorXd v_des = VectorXd::Zero(n);
    if (reach >= 1e-12) {
      double ad = alpha_ * dt;
      double brake = ad * (std::sqrt(0.25 + 2.0 * reach / (ad * dt)) - 0.5);
      double speed = std::min(std::min(1.0, reach / dt), brake);
      v_des = (speed / reach) * error;
    }
    double dv = amax_ * dt;
    // all joints' velocity changes scaled alike (at most dv each): the command stays on the checked line
    VectorXd change = v_des - v;
    double largest = change.cwiseAbs().maxCoeff();
    VectorXd v_new = largest > dv ? VectorXd(v + change * (dv / largest)) : VectorXd(v + change);
    double over = (v_new.cwiseAbs().array() / vmax_.array()).maxCoeff();
    if (over > 1.0) v_new /= over;
    VectorXd step = v_new * dt;
    for (int i = 0; i < n; ++i) {
      bool land = std::abs(step[i]) > std::abs(error[i]) && std::abs(error[i] / dt - v[i]) <= dv + 1e-12;
      if (land) step[i] = error[i];
    }
    VectorXd q_next = (q + step).cwiseMax(robot_.lower()).cwiseMin(robot_.upper());
    step = q_next - q;
    VectorXd v_next = step / dt;
    bool within = (step.cwiseAbs().array() <= (vmax_ * dt).array() + tolerance_).all();
    std::optional<double> clearance;
    if (check && within) clearance = robot_.feasible_clearance(q_next, margin);
    std::optional<Swept::Result> swept;
    if (clearance && swept_ != nullptr) swept = swept_->check(q, q_next, d_prev, *clearance);
    return {q_next, v_next, within, clearance, swept};
  }

 private:
  Robot& robot_;
  VectorXd vmax_;
  double amax_, tolerance_, alpha_ = 0;
  Swept* swept_;
};

// ------------------------------------------------------------------------------------------------ Frames
// `frame_features` and `TargetBuilder.frame_targets` of one skeleton frame, the same float arithmetic in the
// same order (features.py, targets.py).
class Frames {
 public:
  // shoulders: (2, 3) the robot's nominal shoulders in its torso axes; lengths: (2, 2) upper arm and forearm
  // [m], right then left (`TargetBuilder._shoulders_in_torso`, `._lengths`).
  Frames(const RowMatrix& shoulders, const RowMatrix& lengths) : shoulders_(shoulders), lengths_(lengths) {
    if (shoulders_.rows() != 2 || shoulders_.cols() != 3 || lengths_.rows() != 2 || lengths_.cols() != 2)
      throw std::invalid_argument("frames need (2, 3) shoulders and (2, 2) lengths");
  }

  // (7, 3) keypoints and optional (2, 3) hips → (features (15,) or None, targets (18,) or None); None where
  // the Python fast path returns None (the caller then takes the batch path).
  std::pair<std::optional<VectorXd>, std::optional<VectorXd>> prepare(const RowMatrix& kp,
                                                                      const std::optional<RowMatrix>& hips) const {
    if (kp.rows() != 7 || kp.cols() != 3) throw std::invalid_argument("keypoints must be (7, 3)");
    if (hips && (hips->rows() != 2 || hips->cols() != 3)) throw std::invalid_argument("hips must be (2, 3)");
    const double* h = hips ? hips->data() : nullptr;
    return {features(kp, h), targets(kp, h)};
  }

 private:
  static bool heading(const double* rs, const double* ls, const double* hips, double& cx, double& cy) {
    double fx, fy, fz;
    if (hips) {
      fx = hips[3] - hips[0];
      fy = hips[4] - hips[1];
      fz = hips[5] - hips[2];
    } else {
      fx = ls[0] - rs[0];
      fy = ls[1] - rs[1];
      fz = ls[2] - rs[2];
    }
    double norm = std::sqrt(fx * fx + fy * fy);
    if (!(norm >= 0.1 * std::sqrt(fx * fx + fy * fy + fz * fz)) || norm == 0.0) return false;
    cx = fy / norm;
    cy = -fx / norm;
    return true;
  }

  static bool unit3(double x, double y, double z, double out[3]) {
    double n = std::sqrt(x * x + y * y + z * z);
    if (!(n >= 1e-12 && std::isfinite(n))) return false;
    out[0] = x / n;
    out[1] = y / n;
    out[2] = z / n;
    return true;
  }

  static std::optional<VectorXd> features(const RowMatrix& kp, const double* hips) {
    for (int i = 0; i < 21; ++i)
      if (!std::isfinite(kp.data()[i])) return std::nullopt;
    if (hips)
      for (int i = 0; i < 6; ++i)
        if (!std::isfinite(hips[i])) return std::nullopt;
    const double *hp = kp.data(), *rs = hp + 3, *re = hp + 6, *rh = hp + 9, *ls = hp + 12, *le = hp + 15,
                 *lh = hp + 18;
    double cx, cy;
    if (!heading(rs, ls, hips, cx, cy)) return std::nullopt;
    double bones[5][3] = {{(rs[0] + ls[0]) * 0.5 - hp[0], (rs[1] + ls[1]) * 0.5 - hp[1], (rs[2] + ls[2]) * 0.5 - hp[2]},
                          {re[0] - rs[0], re[1] - rs[1], re[2] - rs[2]},
                          {rh[0] - re[0], rh[1] - re[1], rh[2] - re[2]},
                          {le[0] - ls[0], le[1] - ls[1], le[2] - ls[2]},
                          {lh[0] - le[0], lh[1] - le[1], lh[2] - le[2]}};
    VectorXd out(15);
    for (int b = 0; b < 5; ++b) {
      double x = bones[b][0], y = bones[b][1], z = bones[b][2];
      double length = std::sqrt(x * x + y * y + z * z);
      if (!(length >= 1e-9)) return std::nullopt;
      x = x / length;
      y = y / length;
      z = z / length;
      out[3 * b] = x * cx + y * cy;
      out[3 * b + 1] = y * cx - x * cy;
      out[3 * b + 2] = z;
    }
    return out;
  }

  std::optional<VectorXd> targets(const RowMatrix& kp, const double* hips) const {
    const double* hp = kp.data();
    double cx, cy;
    if (!heading(hp + 3, hp + 12, hips, cx, cy)) return std::nullopt;
    double local[6][3];  // rs, re, rh, ls, le, lh in the heading frame
    for (int j = 0; j < 6; ++j) {
      const double* p = hp + 3 * (j + 1);
      double x = p[0], y = p[1], z = p[2];
      local[j][0] = (x - hp[0]) * cx + (y - hp[1]) * cy;
      local[j][1] = (y - hp[1]) * cx - (x - hp[0]) * cy;
      local[j][2] = z - hp[2];
    }
    const double *r = local[0], *l = local[3];
    double zz[3], yy[3];
    if (!unit3((r[0] + l[0]) * 0.5, (r[1] + l[1]) * 0.5, (r[2] + l[2]) * 0.5, zz)) return std::nullopt;
    double ax = l[0] - r[0], ay = l[1] - r[1], az = l[2] - r[2];
    double along = ax * zz[0] + ay * zz[1] + az * zz[2];
    if (!unit3(ax - along * zz[0], ay - along * zz[1], az - along * zz[2], yy)) return std::nullopt;
    double xx[3] = {yy[1] * zz[2] - yy[2] * zz[1], yy[2] * zz[0] - yy[0] * zz[2], yy[0] * zz[1] - yy[1] * zz[0]};
    VectorXd out(18);
    for (int side = 0; side < 2; ++side) {
      double s0 = shoulders_(side, 0), s1 = shoulders_(side, 1), s2 = shoulders_(side, 2);
      double upper = lengths_(side, 0), fore = lengths_(side, 1);
      double sh[3] = {xx[0] * s0 + yy[0] * s1 + zz[0] * s2, xx[1] * s0 + yy[1] * s1 + zz[1] * s2,
                      xx[2] * s0 + yy[2] * s1 + zz[2] * s2};
      const double *p_sh = local[3 * side], *p_el = local[3 * side + 1], *p_ha = local[3 * side + 2];
      double arm[3], fore_dir[3];
      if (!unit3(p_el[0] - p_sh[0], p_el[1] - p_sh[1], p_el[2] - p_sh[2], arm) ||
          !unit3(p_ha[0] - p_el[0], p_ha[1] - p_el[1], p_ha[2] - p_el[2], fore_dir))
        return std::nullopt;
      double el[3] = {sh[0] + upper * arm[0], sh[1] + upper * arm[1], sh[2] + upper * arm[2]};
      double* o = out.data() + 9 * side;
      for (int i = 0; i < 3; ++i) {
        o[i] = sh[i];
        o[3 + i] = el[i];
        o[6 + i] = el[i] + fore * fore_dir[i];
      }
    }
    return out;
  }

  RowMatrix shoulders_, lengths_;
};

// ------------------------------------------------------------------------------------------------ Lookup
struct RefineConfig {
  int iterations = 0;
  double posture = 0, damping = 0, max_step = 0, tolerance = 0;
  std::vector<pin::FrameIndex> frames;  // the six joints of interest
  VectorXd sqrt_w;                      // (18,) square roots of the JOI weights, repeated per axis
};

enum class Kernel { InverseDistance, Gaussian, Uniform };

// (q, k, clearance, refined)
using QueryResult = std::tuple<VectorXd, int, double, bool>;

class Lookup {
 public:
  // rows: (M, 1 + d + n) the bank's [1, code, pose] rows (kept, not copied); kernel 0/1/2 as `Kernel`.
  Lookup(Robot& robot, py::array_t<double, py::array::c_style> rows, int d, int k_max, int kernel, bool linear,
         int k_fit, double ridge)
      : robot_(robot), rows_(rows), d_(d), n_(robot.n()), k_max_(k_max), kernel_(static_cast<Kernel>(kernel)),
        linear_(linear), k_fit_(k_fit), ridge_(ridge) {
    // (the k-NN stays with scipy's k-d tree: its approximate search took 179 µs per query where boost.geometry's
    // R-tree took 334 here, and the Python path then finds the same neighbours)
    if (rows_.ndim() != 2 || rows_.shape(1) != 1 + d_ + n_ || rows_.shape(0) < 1)
      throw std::invalid_argument("bank rows must be (M, 1 + latent_dim + n_joints)");
    m_ = static_cast<std::size_t>(rows_.shape(0));
    stride_ = static_cast<std::size_t>(rows_.shape(1));
    data_ = rows_.data();
    if (k_max_ < 1 || static_cast<std::size_t>(k_max_) > m_) throw std::invalid_argument("k_max out of range");
    if (linear_ && (k_fit_ < 2 || static_cast<std::size_t>(k_fit_) > m_))
      throw std::invalid_argument("k_fit out of range");
    k_query_ = linear_ ? std::max(k_max_, k_fit_) : k_max_;
    nb_.reserve(k_query_);
  }

  // `Lwl2Lookup.query(z, refine)` over z's k_query nearest neighbours (dist, idx: nearest first) with the capsule
  // margin `margin`: with a refinement `config`, goal (18,) the joints of interest's targets and [lower, upper]
  // (n,) the refinement's box (controlled order), else None. Returns (q, k, clearance, refined).
  QueryResult query(const VectorXd& z, const Eigen::Ref<const VectorXd>& dist,
                    const Eigen::Ref<const Eigen::Matrix<long, Eigen::Dynamic, 1>>& idx, double margin,
                    const RefineConfig* config, const std::optional<VectorXd>& goal,
                    const std::optional<VectorXd>& lower, const std::optional<VectorXd>& upper) {
    if (z.size() != d_ || !z.allFinite()) throw std::invalid_argument("latent code of the wrong size or not finite");
    if (dist.size() != k_query_ || idx.size() != k_query_)
      throw std::invalid_argument("the neighbours must be k_query distances and indices");
    nb_.clear();
    for (int i = 0; i < k_query_; ++i) {
      if (idx[i] < 0 || static_cast<std::size_t>(idx[i]) >= m_) throw std::invalid_argument("neighbour out of the bank");
      nb_.emplace_back(dist[i], static_cast<unsigned>(idx[i]));
    }
    margin_ = margin;
    bool refine = config != nullptr && config->iterations > 0;
    if (refine) {
      if (!goal || !lower || !upper) throw std::invalid_argument("refinement needs a goal and bounds");
      use_refinement(*config, *goal, *lower, *upper);
    }
    if (linear_) {
      std::optional<VectorXd> q = linear_fit(z, k_fit_);
      if (q) {
        if (refine)
          if (auto better = refined(*q, k_fit_, *goal, *lower, *upper)) return *better;
        if (auto c = robot_.feasible_clearance(*q, margin_)) return {*q, k_fit_, *c, false};
      }
    }
    for (int k = k_max_; k > 1; --k) {
      VectorXd q = average(k);
      if (auto c = robot_.feasible_clearance(q, margin_)) return result(q, k, *c, refine, goal, lower, upper);
    }
    VectorXd q = pose(nb_[0].second);
    double c = robot_.min_distance(q).first;
    return result(q, 1, c, refine, goal, lower, upper);
  }

  // `JoiRefiner.refine(q, goal, lower, upper)`, controlled order in and out.
  VectorXd refine_with(const RefineConfig& config, const VectorXd& q, const VectorXd& goal, const VectorXd& lower,
                       const VectorXd& upper) {
    require_size(q, n_, "pose");
    use_refinement(config, goal, lower, upper);
    return refine(q, goal, lower, upper);
  }

 private:
  // Check a refinement's settings, goal (18,) and bounds (n,), and use the settings for what follows.
  void use_refinement(const RefineConfig& config, const VectorXd& goal, const VectorXd& lower,
                      const VectorXd& upper) {
    require_size(goal, 18, "goal");
    require_size(lower, n_, "lower bound");
    require_size(upper, n_, "upper bound");
    if (config.frames.size() != 6 || config.sqrt_w.size() != 18)
      throw std::invalid_argument("refinement needs six frames and 18 weights");
    refine_ = &config;
  }

  VectorXd refine(const VectorXd& q, const VectorXd& goal, const VectorXd& lower, const VectorXd& upper) {
    const RefineConfig& cfg = *refine_;
    const pin::Model& model = robot_.model();
    pin::Data& data = robot_.data();
    VectorXd lo = robot_.to_pin(lower), hi = robot_.to_pin(upper);
    VectorXd start = robot_.to_pin(q).cwiseMax(lo).cwiseMin(hi);
    VectorXd qp = start;
    double last = std::numeric_limits<double>::infinity();
    MatrixXd jac(18, n_), frame_jac(6, n_);
    VectorXd err(18);
    const VectorXd& sw = cfg.sqrt_w;
    for (int it = 0; it < cfg.iterations; ++it) {
      pin::computeJointJacobians(model, data, qp);
      double mean = 0;
      for (int f = 0; f < 6; ++f) {
        const pin::SE3& m = pin::updateFramePlacement(model, data, cfg.frames[f]);
        frame_jac.setZero();
        pin::getFrameJacobian(model, data, cfg.frames[f], pin::LOCAL_WORLD_ALIGNED, frame_jac);
        jac.middleRows<3>(3 * f) = frame_jac.topRows<3>();
        err.segment<3>(3 * f) = goal.segment<3>(3 * f) - m.translation();
        mean += err.segment<3>(3 * f).norm();
      }
      mean /= 6.0;
      if (last - mean < cfg.tolerance) break;
      last = mean;
      MatrixXd a = sw.asDiagonal() * jac;  // (18, n)
      VectorXd rhs = a.transpose() * err.cwiseProduct(sw);
      if (cfg.posture != 0) rhs += cfg.posture * (start - qp);
      MatrixXd h = a.transpose() * a;
      h.diagonal().array() += cfg.damping + cfg.posture;
      Eigen::LLT<MatrixXd> llt(h);
      if (llt.info() != Eigen::Success) break;
      VectorXd dq = llt.solve(rhs);
      double biggest = dq.cwiseAbs().maxCoeff();
      if (biggest > cfg.max_step) dq *= cfg.max_step / biggest;
      qp = (qp + dq).cwiseMax(lo).cwiseMin(hi);
    }
    return robot_.from_pin(qp);
  }

  const double* row(unsigned i) const { return data_ + static_cast<std::size_t>(i) * stride_; }
  VectorXd pose(unsigned i) const { return Eigen::Map<const VectorXd>(row(i) + 1 + d_, n_); }

  VectorXd clip(const VectorXd& q) const { return q.cwiseMax(robot_.lower()).cwiseMin(robot_.upper()); }

  // `Lwl2Lookup.linear_fit` over the first k neighbours in nb_.
  std::optional<VectorXd> linear_fit(const VectorXd& z, int k) const {
    MatrixXd x(k, d_ + 1);
    MatrixXd poses(k, n_);
    VectorXd w(k);
    double far = nb_[k - 1].first;
    double scale = -0.5 / (far * far + 1e-18);
    for (int i = 0; i < k; ++i) {
      const double* r = row(nb_[i].second);
      x(i, 0) = r[0];
      for (int j = 0; j < d_; ++j) x(i, 1 + j) = r[1 + j] - z[j];
      for (int j = 0; j < n_; ++j) poses(i, j) = r[1 + d_ + j];
      double di = nb_[i].first;
      w[i] = std::exp(di * di * scale);
    }
    MatrixXd xw = x.transpose() * w.asDiagonal();  // (d + 1, k)
    MatrixXd a = xw * x;                           // (d + 1, d + 1)
    double reg = ridge_ * a(0, 0);
    for (int j = 1; j <= d_; ++j) a(j, j) += reg;
    Eigen::LLT<MatrixXd> llt(a);
    if (llt.info() != Eigen::Success) return std::nullopt;
    VectorXd e0 = VectorXd::Zero(d_ + 1);
    e0[0] = 1.0;
    VectorXd u = llt.solve(e0);
    VectorXd q = poses.transpose() * (xw.transpose() * u);
    return clip(q);
  }

  // The weighted average of the k nearest poses (`Lwl2Lookup.weights`).
  VectorXd average(int k) const {
    VectorXd w(k);
    for (int i = 0; i < k; ++i) {
      double di = nb_[i].first;
      if (kernel_ == Kernel::Uniform) w[i] = 1.0;
      else if (kernel_ == Kernel::Gaussian) {
        double h = std::max(nb_[k - 1].first, 1e-9);
        w[i] = std::exp(-0.5 * (di / h) * (di / h));
      } else w[i] = 1.0 / (di + 1e-9);
    }
    w /= w.sum();
    VectorXd q = VectorXd::Zero(n_);
    for (int i = 0; i < k; ++i) q += w[i] * pose(nb_[i].second);
    return q;
  }

  // The refinement of the k-candidate q when it is feasible (`Lwl2Lookup._refined`), else nothing.
  std::optional<QueryResult> refined(const VectorXd& q, int k, const VectorXd& goal, const VectorXd& lower,
                                     const VectorXd& upper) {
    VectorXd better = refine(q, goal, lower, upper);
    if (auto c = robot_.feasible_clearance(better, margin_)) return QueryResult{better, k, *c, true};
    return std::nullopt;
  }

  // The feasible k-candidate q (its clearance known), or its refinement when that is feasible.
  QueryResult result(const VectorXd& q, int k, double clearance, bool refine, const std::optional<VectorXd>& goal,
                     const std::optional<VectorXd>& lower, const std::optional<VectorXd>& upper) {
    if (refine)
      if (auto better = refined(q, k, *goal, *lower, *upper)) return *better;
    return {q, k, clearance, false};
  }

  Robot& robot_;
  py::array_t<double, py::array::c_style> rows_;
  const double* data_ = nullptr;
  std::size_t m_ = 0, stride_ = 0;
  int d_, n_, k_max_;
  Kernel kernel_;
  bool linear_;
  int k_fit_;
  double ridge_;
  const RefineConfig* refine_ = nullptr;
  double margin_ = 0;
  int k_query_ = 1;
  Neighbours nb_;
};

}  // namespace

PYBIND11_MODULE(_native, m) {
  m.doc() = "The per-frame LWL² step in one native call: see lwl2_ros/core/native.py";
  py::class_<Robot>(m, "Robot")
      .def(py::init<const std::string&, const std::string&, const std::string&, const std::vector<int>&,
                    const VectorXd&, const VectorXd&, double>(),
           py::arg("model"), py::arg("capsules"), py::arg("exact"), py::arg("perm"), py::arg("lower"), py::arg("upper"),
           py::arg("tolerance"))
      .def("within_limits", &Robot::within_limits, py::arg("q"))
      .def("min_distance", &Robot::min_distance)
      .def("exact_in_collision", &Robot::exact_in_collision)
      .def("feasible_clearance", &Robot::feasible_clearance, py::arg("q"), py::arg("margin"));
  py::class_<RefineConfig>(m, "RefineConfig")
      .def(py::init<>())
      .def_readwrite("iterations", &RefineConfig::iterations)
      .def_readwrite("posture", &RefineConfig::posture)
      .def_readwrite("damping", &RefineConfig::damping)
      .def_readwrite("max_step", &RefineConfig::max_step)
      .def_readwrite("tolerance", &RefineConfig::tolerance)
      .def_readwrite("frames", &RefineConfig::frames)
      .def_readwrite("sqrt_w", &RefineConfig::sqrt_w);
  py::class_<Lookup>(m, "Lookup")
      .def(py::init<Robot&, py::array_t<double, py::array::c_style>, int, int, int, bool, int, double>(),
           py::arg("robot"), py::arg("rows"), py::arg("latent_dim"), py::arg("k_max"), py::arg("kernel"),
           py::arg("linear"), py::arg("k_fit"), py::arg("ridge"), py::keep_alive<1, 2>())
      .def("query", &Lookup::query, py::arg("z"), py::arg("dist"), py::arg("idx"), py::arg("margin"),
           py::arg("config") = nullptr, py::arg("goal") = py::none(), py::arg("lower") = py::none(),
           py::arg("upper") = py::none())
      .def("refine", &Lookup::refine_with, py::arg("config"), py::arg("q"), py::arg("goal"), py::arg("lower"),
           py::arg("upper"));
  py::class_<Frames>(m, "Frames")
      .def(py::init<const RowMatrix&, const RowMatrix&>(), py::arg("shoulders"), py::arg("lengths"))
      .def("prepare", &Frames::prepare, py::arg("keypoints"), py::arg("hips") = py::none());
  py::class_<Swept>(m, "Swept")
      .def(py::init<Robot&, const RowMatrix&, double, int, int>(), py::arg("robot"), py::arg("bounds"),
           py::arg("threshold"), py::arg("max_depth"), py::arg("max_evaluations"), py::keep_alive<1, 2>())
      .def("check", &Swept::check, py::arg("q0"), py::arg("q1"), py::arg("d0"), py::arg("d1"))
      .def("is_free", &Swept::is_free, py::arg("q0"), py::arg("q1"), py::arg("d0"), py::arg("d1"));
  py::class_<Limiter>(m, "Limiter")
      .def(py::init<Robot&, const VectorXd&, double, double, Swept*>(), py::arg("robot"), py::arg("vmax"),
           py::arg("amax"), py::arg("tolerance"), py::arg("swept").none(true), py::keep_alive<1, 2>(),
           py::keep_alive<1, 6>())
      .def("step", &Limiter::step, py::arg("q"), py::arg("v"), py::arg("target"), py::arg("dt"), py::arg("margin"),
           py::arg("check"), py::arg("d_prev"));
}
