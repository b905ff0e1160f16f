// Checks an analytic Jacobian against central differences of the function it claims to
// differentiate. One helper for every Jacobian the code builds, so each is checked the
// same way.
//
//   expectJacobianNear("projection", J, [&](const Eigen::VectorXd& mu) { ... }, mu0);
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

namespace am::test {

// `jacobian` (rows: f's outputs, columns: x's entries) against the central differences of f
// at x0 with step h; the difference's norm must stay within relTol of the Jacobian's.
template <class F>
void expectJacobianNear(const std::string& name, const Eigen::MatrixXd& jacobian, F f,
                        const Eigen::VectorXd& x0, double h = 1e-6, double relTol = 1e-5) {
    const Eigen::VectorXd f0 = f(x0);
    ASSERT_EQ(jacobian.rows(), f0.size()) << name << ": rows";
    ASSERT_EQ(jacobian.cols(), x0.size()) << name << ": columns";
    Eigen::MatrixXd numeric(f0.size(), x0.size());
    for (Eigen::Index j = 0; j < x0.size(); ++j) {
        Eigen::VectorXd plus = x0, minus = x0;
        plus[j] += h;
        minus[j] -= h;
        numeric.col(j) = (f(plus) - f(minus)) / (2 * h);
    }
    EXPECT_LE((jacobian - numeric).norm(), relTol * jacobian.norm()) << name << ": analytic\n"
                                                                     << jacobian << "\nnumeric\n"
                                                                     << numeric;
}

}  // namespace am::test
