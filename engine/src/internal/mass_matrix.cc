#include "internal/mass_matrix.h"

#include <Eigen/Geometry>
#include <cmath>

namespace formation::internal {
namespace {

using Mat6 = MassScratch::Mat6;
using Vec6 = MassScratch::Vec6;

Eigen::Matrix3d ToEigen(const btMatrix3x3& m) {
  Eigen::Matrix3d e;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) e(i, j) = m[i][j];
  return e;
}

// [v]x: the matrix of the cross product v x ().
Eigen::Matrix3d Cross(const btVector3& v) {
  Eigen::Matrix3d c;
  c << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return c;
}

// A parent's velocity in a child's axes (btSpatialTransformationMatrix::
// transform): omega = R omega_p, v = R v_p + omega x r, with R parent to
// child and r the parent's centre of mass to the child's, in child axes.
template <class In, class Out>
void ToChild(const Eigen::Matrix3d& r, const Eigen::Matrix3d& cross_r, const In& in, Out&& out) {
  out.template topRows<3>().noalias() = r * in.template topRows<3>();
  out.template bottomRows<3>().noalias() = r * in.template bottomRows<3>();
  out.template bottomRows<3>().noalias() -= cross_r * out.template topRows<3>();
}

}  // namespace

bool HasInverseMass(const btMultiBody& mb) {
  if (mb.isBaseStaticOrKinematic()) return false;
  for (int i = 0; i < mb.getNumLinks(); ++i) {
    const btMultibodyLink& link = mb.getLink(i);
    if (link.m_jointType != btMultibodyLink::eRevolute && link.m_jointType != btMultibodyLink::ePrismatic &&
        link.m_jointType != btMultibodyLink::eFixed)
      return false;
    if (mb.isLinkStaticOrKinematic(i)) return false;
  }
  return true;
}

void MassMatrix(const btMultiBody& mb, MassScratch& s, double* out, double* jacobians, double* to_body) {
  const int bodies = mb.getNumLinks() + 1;
  const int n = 6 + mb.getNumDofs();
  s.from_base.resize(bodies);
  s.to_body.resize(bodies);
  s.first.resize(bodies);
  s.count.resize(bodies);
  s.column.clear();
  s.coordinate.clear();
  Eigen::Map<Eigen::MatrixXd> mass(out, n, n);
  mass.setZero();

  // Kinetic energy sum over bodies of 1/2 (J u)^T diag(I, m) (J u): add
  // each body's J^T diag(I, m) J, block by block.
  auto add_body = [&](int b, double m, const btVector3& inertia) {
    Vec6 w;
    w << inertia.x(), inertia.y(), inertia.z(), m, m, m;
    const Mat6 wj = w.asDiagonal() * s.from_base[b];
    mass.topLeftCorner<6, 6>().noalias() += s.from_base[b].transpose() * wj;
    for (int c = s.first[b]; c < s.first[b] + s.count[b]; ++c) {
      const Vec6 wc = w.asDiagonal() * s.column[c];
      const int j = s.coordinate[c];
      mass.block<6, 1>(0, j).noalias() += s.from_base[b].transpose() * wc;
      for (int c2 = s.first[b]; c2 < s.first[b] + s.count[b]; ++c2) mass(s.coordinate[c2], j) += s.column[c2].dot(wc);
    }
  };

  // The base: its velocities in its own axes are the world ones rotated.
  const Eigen::Matrix3d r0 = ToEigen(btMatrix3x3(mb.getWorldToBaseRot()));
  s.from_base[0].setZero();
  s.from_base[0].topLeftCorner<3, 3>() = r0;
  s.from_base[0].bottomRightCorner<3, 3>() = r0;
  s.to_body[0] = r0;
  s.first[0] = s.count[0] = 0;
  add_body(0, mb.getBaseMass(), mb.getBaseInertia());

  for (int i = 0; i < bodies - 1; ++i) {
    const btMultibodyLink& link = mb.getLink(i);
    const int b = i + 1, p = link.m_parent + 1;
    const Eigen::Matrix3d r = ToEigen(btMatrix3x3(link.m_cachedRotParentToThis));
    const Eigen::Matrix3d cross_r = Cross(link.m_cachedRVector);
    ToChild(r, cross_r, s.from_base[p], s.from_base[b]);
    s.to_body[b].noalias() = r * s.to_body[p];
    s.first[b] = static_cast<int>(s.column.size());
    for (int c = s.first[p]; c < s.first[p] + s.count[p]; ++c) {  // the parent's joints, seen from here
      Vec6 v;
      ToChild(r, cross_r, s.column[c], v);
      s.column.push_back(v);
      s.coordinate.push_back(s.coordinate[c]);
    }
    for (int dof = 0; dof < link.m_dofCount; ++dof) {  // and its own
      Vec6 v;
      v << link.m_axes[dof].m_topVec.x(), link.m_axes[dof].m_topVec.y(), link.m_axes[dof].m_topVec.z(),
          link.m_axes[dof].m_bottomVec.x(), link.m_axes[dof].m_bottomVec.y(), link.m_axes[dof].m_bottomVec.z();
      s.column.push_back(v);
      s.coordinate.push_back(6 + link.m_dofOffset + dof);
    }
    s.count[b] = static_cast<int>(s.column.size()) - s.first[b];
    add_body(b, link.m_mass, link.m_inertiaLocal);
  }
  mass.bottomLeftCorner(n - 6, 6) = mass.topRightCorner(6, n - 6).transpose();

  for (int b = 0; b < bodies; ++b) {
    if (jacobians) {
      Eigen::Map<Eigen::Matrix<double, 6, Eigen::Dynamic>> j(jacobians + 6 * n * b, 6, n);
      j.leftCols<6>() = s.from_base[b];
      j.rightCols(n - 6).setZero();
      for (int c = s.first[b]; c < s.first[b] + s.count[b]; ++c) j.col(s.coordinate[c]) = s.column[c];
    }
    if (to_body) Eigen::Map<Eigen::Matrix3d>(to_body + 9 * b) = s.to_body[b];
  }
}

void PointJacobian(const double* jacobians, const double* to_body, int n, int body, const btVector3& com,
                   const btVector3& at, const btVector3& dir, double* out) {
  const Eigen::Map<const Eigen::Matrix3d> r(to_body + 9 * body);
  const Eigen::Vector3d d = r * Eigen::Vector3d(dir.x(), dir.y(), dir.z());
  const Eigen::Vector3d arm = r * Eigen::Vector3d(at.x() - com.x(), at.y() - com.y(), at.z() - com.z());
  Eigen::Matrix<double, 6, 1> w;
  w << arm.cross(d), d;
  Eigen::Map<Eigen::VectorXd>(out, n).noalias() =
      Eigen::Map<const Eigen::Matrix<double, 6, Eigen::Dynamic>>(jacobians + 6 * n * body, 6, n).transpose() * w;
}

// Column-oriented throughout: every inner loop runs down a column
// (contiguous, column-major), none carries a dependency from one step to
// the next.
bool InvertSpd(double* a, int n, double* inverse) {
  // a = L L^T, L into the lower triangle of a: column j is finished, then
  // taken out of the columns to its right. L's diagonal is kept as
  // 1 / L(j, j) (in inverse's first column until the factor is done): no
  // division below.
  double* inv_diag = inverse;
  for (int j = 0; j < n; ++j) {
    double* cj = a + j * n;
    if (!(cj[j] > 0.0)) return false;
    const double inv_d = 1.0 / std::sqrt(cj[j]);
    inv_diag[j] = inv_d;
    for (int i = j + 1; i < n; ++i) cj[i] *= inv_d;
    for (int c = j + 1; c < n; ++c) {
      double* cc = a + c * n;
      const double l = cj[c];
      for (int i = c; i < n; ++i) cc[i] -= cj[i] * l;
    }
  }
  // W = L^-1 (lower), column j solving L w = e_j, into inverse's lower
  // triangle.
  for (int j = 0; j < n; ++j) a[j + j * n] = inv_diag[j];  // now on L's diagonal, as 1 / L(j, j)
  for (int j = 0; j < n; ++j) {
    double* w = inverse + j * n;
    for (int i = j; i < n; ++i) w[i] = 0.0;
    w[j] = 1.0;
    for (int k = j; k < n; ++k) {
      const double* ck = a + k * n;
      const double wk = w[k] * ck[k];
      w[k] = wk;
      for (int i = k + 1; i < n; ++i) w[i] -= ck[i] * wk;
    }
  }
  // a^-1 = W^T W: entry (i, j), i <= j, the dot product of W's columns i
  // and j from row j down. Written to the upper triangle in row order,
  // which reads W only in rows below those already written.
  for (int i = 0; i < n; ++i) {
    const double* wi = inverse + i * n;
    for (int j = i; j < n; ++j) {
      const double* wj = inverse + j * n;
      double v = 0.0;
      for (int k = j; k < n; ++k) v += wi[k] * wj[k];
      inverse[i + j * n] = v;
    }
  }
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i < n; ++i) inverse[i + j * n] = inverse[j + i * n];
  return true;
}

}  // namespace formation::internal
